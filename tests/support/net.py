"""Sockets for the tests: who listens where, and waiting for a port to answer."""

from __future__ import annotations

import socket
import time
import urllib.parse
from pathlib import Path


def listening_addresses(port: int) -> set[str]:
    """Local addresses (hex, as in /proc/net/tcp*) of the sockets listening on port."""
    found = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            lines = Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            local, state = line.split()[1], line.split()[3]
            addr, hex_port = local.split(":")
            if state == "0A" and int(hex_port, 16) == port:  # 0A = LISTEN
                found.add(addr)
    return found


LOOPBACK_V4 = "0100007F"  # 127.0.0.1, little-endian hex


def non_loopback_address() -> str | None:
    """An IPv4 address of this machine that is not loopback, if it has one."""
    try:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            s.connect(("192.0.2.1", 9))  # no packet is sent for a UDP connect
            addr = s.getsockname()[0]
    except OSError:
        return None
    return None if addr.startswith("127.") else addr


def port_of(url: str) -> int:
    return int(urllib.parse.urlsplit(url.replace("rerun+http", "http")).port)


def connects(host: str, port: int) -> bool:
    try:
        with socket.create_connection((host, port), timeout=1.0):
            return True
    except OSError:
        return False


def wait_for(host: str, port: int, timeout: float = 15.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if connects(host, port):
            return
        time.sleep(0.1)
    raise AssertionError(f"nothing answers on {host}:{port}")


def assert_loopback_only(port: int) -> None:
    assert listening_addresses(port) == {LOOPBACK_V4}, listening_addresses(port)
    assert connects("127.0.0.1", port)
    other = non_loopback_address()
    if other is not None:
        assert not connects(other, port), f"{other}:{port} answered"
