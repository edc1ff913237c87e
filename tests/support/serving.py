"""`haptic-guide serve` as a real process: started, its URL line awaited, stopped."""

from __future__ import annotations

import contextlib
import subprocess
import sys
import threading
from collections.abc import Iterator
from pathlib import Path

from app.telemetry.viewer import free_port

ROOT = str(Path(__file__).resolve().parents[2])  # the repository
URL_LINE = "haptic-guide: open"


@contextlib.contextmanager
def serving(*args: str, timeout: float = 30.0) -> Iterator[tuple[subprocess.Popen, str]]:
    """Run `python -m app serve *args`; yields (process, the "haptic-guide: open" line).
    No such line within `timeout` s (or the process ended first) fails the test with
    what it printed and its exit code. The process is killed on the way out."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "app", "serve", *args],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    lines: list[str] = []
    seen = threading.Event()

    def read() -> None:  # up to the URL line; the test may read the rest
        for line in proc.stdout:
            lines.append(line)
            if URL_LINE in line:
                break
        seen.set()

    try:
        threading.Thread(target=read, daemon=True).start()
        seen.wait(timeout)
        url = next((x for x in lines if URL_LINE in x), "")
        assert url, (
            f"serve {' '.join(args)} printed no URL within {timeout:g} s (exit code "
            f"{proc.poll()}); it printed:\n{''.join(lines)[-3000:]}"
        )
        yield proc, url
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait(15)


@contextlib.contextmanager
def serving_on_a_free_port(
    *args: str, tries: int = 3
) -> Iterator[tuple[int, subprocess.Popen, str]]:
    """`serving("--port", N, *args)` on a port free when picked; yields (N, process,
    URL line). Another process may take N before serve binds it (serve then says
    "is in use" and exits 2): then another port, up to `tries`."""
    for k in range(tries):
        port = free_port()
        stack = contextlib.ExitStack()
        try:
            proc, url = stack.enter_context(serving("--port", str(port), *args))
        except AssertionError as exc:
            if "is in use" in str(exc) and k + 1 < tries:
                continue
            raise
        with stack:
            yield port, proc, url
        return
