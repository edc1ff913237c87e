"""Live telemetry: the gRPC server and the web viewer answer on 127.0.0.1 only,
on ports of their own: every test here runs with something else already
listening on rerun's default port 9876 (a user's own viewer, a second serve)."""

from __future__ import annotations

import socket
import time
import urllib.parse
import urllib.request
from pathlib import Path

import pytest

from app.telemetry.sinks import open_telemetry
from app.telemetry.viewer import start_web_viewer, stop_shared_web_viewers
from tests.support.net import assert_loopback_only, connects, port_of, wait_for
from tests.support.recordings import SETTINGS, read_back, series, synthetic

RERUN_DEFAULT_PORT = 9876


@pytest.fixture(autouse=True, scope="module")
def blocker_on_9876():
    """Someone else's server on rerun's default port for the whole module (if the
    port is taken already, someone else is there already: the same situation)."""
    sock = socket.socket()
    try:
        sock.bind(("127.0.0.1", RERUN_DEFAULT_PORT))
        sock.listen()
    except OSError:
        pass
    assert connects("127.0.0.1", RERUN_DEFAULT_PORT)  # it is taken, by whoever
    try:
        yield
    finally:
        sock.close()


def test_grpc_server_and_file_at_once_bind_loopback_only(tmp_path: Path) -> None:
    path = tmp_path / "live.rrd"
    tel = open_telemetry(record=path, live="grpc", settings=SETTINGS, server_memory_limit="32MiB")
    try:
        assert tel.grpc_uri is not None and tel.grpc_uri.startswith("rerun+http://127.0.0.1:")
        port = port_of(tel.grpc_uri)
        wait_for("127.0.0.1", port)
        assert_loopback_only(port)
        # the live stream and the file are one recording (two streams, one id)
        assert len(tel.recordings) == 2
        assert len({rec.get_recording_id() for rec in tel.recordings}) == 1
        tel.extend(synthetic(500))
    finally:
        tel.close()
    # the file sink recorded everything while the server was serving
    assert len(series(read_back(path)["signals/p"])[0]) == 500
    # closing the recording shuts the server down
    deadline = time.monotonic() + 5
    while connects("127.0.0.1", port) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not connects("127.0.0.1", port)


def test_web_viewer_is_served_from_the_wheel_on_loopback_only() -> None:
    tel = open_telemetry(live="web", settings=SETTINGS)
    try:
        url = tel.viewer_url
        assert url is not None and url.startswith("http://127.0.0.1:")
        query = urllib.parse.parse_qs(urllib.parse.urlsplit(url).query)
        assert query["url"] == [tel.grpc_uri]  # the link opens this session's stream
        web_port = urllib.parse.urlsplit(url).port
        wait_for("127.0.0.1", web_port)
        with urllib.request.urlopen(url, timeout=10) as response:
            assert response.status == 200
            assert b"<html" in response.read(4096).lower()
        assert_loopback_only(web_port)
        assert_loopback_only(port_of(tel.grpc_uri))
        # a second session in the same process shares the web viewer
        other = open_telemetry(live="web", settings=SETTINGS)
        try:
            assert urllib.parse.urlsplit(other.viewer_url).port == web_port
            assert other.grpc_uri != tel.grpc_uri
        finally:
            other.close()
    finally:
        tel.close()
        stop_shared_web_viewers()
    assert not connects("127.0.0.1", web_port)


def test_web_viewer_process_stops_cleanly() -> None:
    viewer = start_web_viewer()
    try:
        port = urllib.parse.urlsplit(viewer.url).port
        wait_for("127.0.0.1", port)
        assert viewer.running()
    finally:
        viewer.stop()
    assert not viewer.running()


@pytest.mark.parametrize("host", ["127.0.0.1"])
def test_explicit_host_and_port_are_used(host: str) -> None:
    with socket.socket() as s:
        s.bind((host, 0))
        port = s.getsockname()[1]
    tel = open_telemetry(live="grpc", host=host, grpc_port=port)
    try:
        assert tel.grpc_uri == f"rerun+http://{host}:{port}/proxy"
        wait_for(host, port)
    finally:
        tel.close()


def test_spawn_without_a_display_keeps_serving_grpc(monkeypatch) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    tel = open_telemetry(live="spawn", settings=SETTINGS)
    try:
        assert tel.viewer is None  # no window to open
        wait_for("127.0.0.1", port_of(tel.grpc_uri))  # a viewer can still connect
    finally:
        tel.close()


def test_the_viewer_owns_its_ports_and_says_when_it_answers() -> None:
    viewer = start_web_viewer()
    try:
        assert viewer.wait_ready() is None  # it answers
        args = viewer.args
        ports = {int(args[args.index(flag) + 1]) for flag in ("--web-viewer-port", "--port")}
        assert RERUN_DEFAULT_PORT not in ports and len(ports) == 2
        for port in ports:
            wait_for("127.0.0.1", port)
    finally:
        viewer.stop()
    why = viewer.wait_ready(timeout=1.0)
    assert why is not None and why.startswith("the rerun viewer exited")
