"""Files that are always whole: a temp file, fsynced, then renamed; and a folder's lock.

`replace_whole(path, write)` has `write` make a hidden temp file next to `path`
(`.NAME.XXXXXXXX.tmp`, `temp_path`), fsyncs it and `os.replace`s it onto `path`: a
reader, a crash or a signal sees the old file or the new one, never a part. A temp
file left by a crash is recognised by `is_temp`. `exclusive(lock_path)` holds an
`flock` on a lock file (a regular file, never a symlink: a dangling one would make its
target): writers in other processes (and threads, each opening it anew) wait for each
other. `open_regular` opens a file to read only if it is a regular one (a FIFO would
block its reader forever). `app.lab.class_dir` writes a class's folder with them.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import re
import secrets
import stat
from collections.abc import Callable, Iterator
from pathlib import Path

_TEMP = re.compile(r"^\..+\.[0-9a-f]{8}\.tmp(\.\w+)?$")  # what temp_path makes


def temp_path(path: Path, suffix: str = "") -> Path:
    """A new hidden name next to `path` for its temp file, ending in `suffix`."""
    return path.with_name(f".{path.name}.{secrets.token_hex(4)}.tmp{suffix}")


def is_temp(name: str) -> bool:
    """Whether a file name is one `temp_path` makes."""
    return _TEMP.match(name) is not None


def replace_whole(path: Path, write: Callable[[Path], object], suffix: str = "") -> None:
    """`write(tmp)` to a temp file next to `path` (ending in `suffix`: matplotlib takes
    the format from it), fsync it, then `os.replace` it onto `path`. The temp file is
    removed if anything fails (the old `path` stays as it was)."""
    tmp = synced_temp(path, write, suffix)
    try:
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def synced_temp(path: Path, write: Callable[[Path], object], suffix: str = "") -> Path:
    """`write(tmp)` to a temp file next to `path`, fsynced; the temp file (the caller
    renames it onto `path` when it is time). Removed if anything fails."""
    tmp = temp_path(path, suffix)
    try:
        write(tmp)
        _fsync(tmp)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return tmp


def fsync_dir(folder: Path) -> None:
    """A folder's entries (a rename in it) to disk."""
    _fsync(folder)


def _fsync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


class NotRegularFile(OSError):
    """A file to read or lock that is not a regular file (one line: which, and what it is)."""


def kind_of(mode: int) -> str:
    """What a file of `st_mode` is, in words ("a regular file", "a FIFO", ...)."""
    kinds = {
        stat.S_ISREG: "a regular file",
        stat.S_ISDIR: "a folder",
        stat.S_ISFIFO: "a FIFO",
        stat.S_ISSOCK: "a socket",
        stat.S_ISCHR: "a device",
        stat.S_ISBLK: "a device",
    }
    return next((name for test, name in kinds.items() if test(mode)), "not a regular file")


def _only_regular(fd: int, path: Path) -> None:
    mode = os.fstat(fd).st_mode
    if not stat.S_ISREG(mode):
        raise NotRegularFile(f"{path} is {kind_of(mode)}, not a regular file (refused)")


def open_regular(path: Path, encoding: str = "utf-8-sig"):
    """`path` open to read as text (csv's newline=""), if it is a regular file (a symlink
    to one too): a FIFO, a folder or a device raise `NotRegularFile` at once, never
    block. `encoding` utf-8-sig: a UTF-8 BOM (a spreadsheet's re-save) is skipped."""
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)  # a FIFO opens at once, then is refused
    try:
        _only_regular(fd, path)
        os.set_blocking(fd, True)
        return open(fd, newline="", encoding=encoding)  # noqa: SIM115  (the caller's)
    except BaseException:
        os.close(fd)
        raise


@contextlib.contextmanager
def exclusive(lock_path: Path) -> Iterator[None]:
    """An exclusive `flock` on `lock_path` (created if missing), held while inside.
    `NotRegularFile` if it is a symlink (dangling or not: nothing is made elsewhere), a
    FIFO or anything but a regular file."""
    try:
        fd = os.open(lock_path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_NONBLOCK, 0o666)
    except OSError:
        if os.path.islink(lock_path):
            raise NotRegularFile(f"{lock_path} is a symlink, not a regular file (refused; "
                                 "remove it: the lock is made anew)") from None  # fmt: skip
        raise
    try:
        _only_regular(fd, lock_path)
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # releases the lock
