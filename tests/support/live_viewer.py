"""A real rerun client on a live gRPC stream: rerun's own executable, saving what it gets.

`saving_live(grpc_uri, path)` runs `rerun <grpc_uri> --save path` (the viewer's
loader, streaming into a file instead of a window; its own gRPC server bound to
127.0.0.1 on a free port), and `live_entities(path)` reads what arrived so far with
rerun's reader. On exit the client is stopped; the file holds everything it
received.
"""

from __future__ import annotations

import contextlib
import subprocess
from collections.abc import Iterator
from pathlib import Path

import rerun as rr

from app.telemetry.viewer import free_port, rerun_executable


@contextlib.contextmanager
def saving_live(grpc_uri: str, path: Path) -> Iterator[subprocess.Popen]:
    """rerun connected to `grpc_uri`, saving its stream to `path`, while inside."""
    cmd = [rerun_executable(), grpc_uri, "--save", str(path),
           "--bind", "127.0.0.1", "--port", str(free_port())]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        yield proc
    finally:
        proc.terminate()
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(10)


def live_rows(path: Path) -> dict[str, list[dict]]:
    """What the client saved so far, as `tests.support.recordings.read_back` gives it
    (empty while it has nothing readable yet: the file's last message may be half
    written while the client runs)."""
    from tests.support.recordings import read_back

    try:
        return read_back(path)
    except Exception:  # not there yet, or a message still being written
        return {}


def live_entities(path: Path) -> set[str]:
    """The entity paths in what the client saved so far (empty while it has nothing
    readable yet)."""
    try:
        return {c.entity_path.lstrip("/") for c in rr.chunk.RrdReader(path).stream()}
    except Exception:  # not there yet, or a message still being written
        return set()
