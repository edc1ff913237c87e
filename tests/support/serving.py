"""`haptic-guide serve` as a real process: started, its URL line awaited, stopped."""

from __future__ import annotations

import contextlib
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

ROOT = str(Path(__file__).resolve().parents[2])  # the repository


@contextlib.contextmanager
def serving(*args: str, timeout: float = 30.0) -> Iterator[tuple[subprocess.Popen, str]]:
    """Run `python -m app serve *args`; yields (process, the "haptic-guide: open" line,
    or "" if none came within `timeout` s). The process is killed on the way out."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "app", "serve", *args],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        line, end = "", time.monotonic() + timeout
        while "haptic-guide: open" not in line and time.monotonic() < end:
            line = proc.stdout.readline()
        yield proc, line if "haptic-guide: open" in line else ""
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait(15)
