"""A running participant's samples on disk as they come: one hidden temp file.

A protocol run (app/realtime/protocol.py) makes a `Spool` the world's tap: the world
appends each new `Sample`; the spool keeps at most `CHUNK_ROWS` of them in memory
and writes them to its file as float64 rows (columns `FIELDS`). The file is a hidden
temp file of the class's folder (`.run.samples.XXXXXXXX.tmp`, `safe_files.temp_path`:
one a crash leaves behind is removed when a `ClassDir` next opens the folder), or of
the system's temp folder without a class. `view(start, stop)` maps rows back
(read-only, from the page cache, not the heap); `truncate(rows)` drops the rows from
`rows` on (a practice trial, a timeout: the next rows are written over them; the file
never shrinks, so a view never loses its pages); `close()` removes the file (views made
before stay readable: the mapping holds the data), and so does a spool dropped
unclosed (a tab closed mid-run) when it is collected.

Only the physics loop touches a spool (it owns the world and its protocol).
"""

from __future__ import annotations

import mmap
import os
import tempfile
import weakref
from pathlib import Path

import numpy as np

from app.lab.safe_files import temp_path
from scenes.sample import FIELDS, Sample, samples_to_array

CHUNK_ROWS = 512  # samples kept in memory before a write (0.3 s at 1600 Hz, ~0.3 MB)
ROW_BYTES = 8 * len(FIELDS)  # one float64 row of the file, bytes


class Spool:
    """An append-only file of samples in `folder` (None: the system's temp folder)."""

    def __init__(self, folder: Path | None = None) -> None:
        if folder is None:
            fd, name = tempfile.mkstemp(prefix=".run.samples.", suffix=".tmp")
            self.path = Path(name)
        else:
            self.path = temp_path(Path(folder) / "run.samples")
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_EXCL, 0o600)
        self._fd: int | None = fd  # read and written through: another process's tidy may unlink it
        self._remove = weakref.finalize(self, _remove, fd, self.path)
        self._buf: list[Sample] = []
        self._written = 0  # rows in the file

    @property
    def rows(self) -> int:
        """Samples appended so far (written or not)."""
        return self._written + len(self._buf)

    def append(self, sample: Sample) -> None:
        self._buf.append(sample)
        if len(self._buf) >= CHUNK_ROWS:
            self._write()

    def _write(self) -> None:
        if not self._buf or self._fd is None:
            return
        data = samples_to_array(self._buf).tobytes()
        os.pwrite(self._fd, data, self._written * ROW_BYTES)
        self._written += len(self._buf)
        self._buf = []

    def truncate(self, rows: int) -> None:
        """Keep only the first `rows` samples."""
        self._write()
        self._written = min(max(int(rows), 0), self._written)

    def view(self, start: int, stop: int) -> np.ndarray:
        """Rows start..stop as a read-only (n, len(FIELDS)) float64 array mapped from the
        file (it stays valid after `close`)."""
        self._write()
        start, stop = max(int(start), 0), min(int(stop), self._written)
        if stop <= start or self._fd is None:
            return np.empty((0, len(FIELDS)))
        mapped = mmap.mmap(self._fd, stop * ROW_BYTES, access=mmap.ACCESS_READ)
        return np.frombuffer(mapped, dtype=np.float64).reshape(-1, len(FIELDS))[start:stop]

    def close(self) -> None:
        """Close and remove the file (idempotent)."""
        self._fd, self._buf = None, []
        self._remove()


def _remove(fd: int, path: Path) -> None:
    os.close(fd)
    path.unlink(missing_ok=True)
