"""`serve --workers N` as a real process: its front's port, its /stats.json, its output."""

from __future__ import annotations

import http.client
import json
import subprocess
import threading
import urllib.parse

# The keys of /stats.json (docs/serving.md, "Several processes"), the same for --workers 1 and N.
TOP_KEYS = {"time", "last_s", "max_sessions", "n_sessions", "workers"}
WORKER_KEYS = {"worker", "state", "pid", "port", "generation", "restarts", "last_exit", "fresh",
               "report_age_s", "share", "pending", "n_sessions", "sessions"}  # fmt: skip
SESSION_KEYS = {"tab", "sim_time", "lag", "lag_max", "lag_p99", "rtf", "stalls", "steps",
                "batches", "paused", "error", "fps"}  # fmt: skip


def front_port(line: str) -> int:
    """The port of the URL in serve's "haptic-guide: open URL ..." line."""
    return int(urllib.parse.urlsplit(line.split()[2]).port)


def get(port: int, target: str, *, source: str | None = None, **headers: str
        ) -> http.client.HTTPResponse:  # fmt: skip
    """One GET to 127.0.0.1:port (redirects not followed), from the loopback address
    `source` if given; the body is in `.body`."""
    return request(port, "GET", target, source=source, **headers)


def post(port: int, target: str, body: bytes = b"", **headers: str) -> http.client.HTTPResponse:
    """One POST of `body` to 127.0.0.1:port; the answer's body is in `.body`."""
    return request(port, "POST", target, body, **headers)


def request(port: int, method: str, target: str, body: bytes | None = None, *,
            source: str | None = None, **headers: str) -> http.client.HTTPResponse:  # fmt: skip
    headers.setdefault("Host", f"127.0.0.1:{port}")
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=10,
                                      source_address=(source, 0) if source else None)  # fmt: skip
    try:
        conn.request(method, target, body=body, headers=headers)
        response = conn.getresponse()
        response.body = response.read()
    finally:
        conn.close()
    return response


def stats(port: int, last: float | None = None) -> dict:
    """The front's /stats.json (lags over the last `last` s, if given)."""
    return json.loads(get(port, "/stats.json" + (f"?last={last:g}" if last else "")).body)


def worker(port: int, number: int | None = None, *, on_port: int | None = None) -> dict:
    """One worker's entry of /stats.json, by its number or by the port it serves on."""
    for w in stats(port)["workers"]:
        if w["worker"] == number or (on_port is not None and w["port"] == on_port):
            return w
    raise AssertionError(f"no worker {number or on_port} in /stats.json")


def collect_output(proc: subprocess.Popen) -> list[str]:
    """Read the process's output from now on, in a thread; returns the growing list of lines."""
    lines: list[str] = []

    def read() -> None:
        for line in proc.stdout:
            lines.append(line)

    threading.Thread(target=read, daemon=True).start()
    return lines
