"""A new class in the same folder: the current class's files move into a dated
sub-folder, and nothing is deleted (the class view's "Start a new class").

`archive(folder, now)` moves trials.csv, summary.json, tables.txt, the plots, every
participant's .rrd and the count of virtual participants (.virtual), every regular
file of DIR but its lock, its temp files and its running tabs' progress
(app/lab/class_progress.py), into DIR/class-YYYYmmdd-HHMMSS (-2, -3, ... if taken),
then fsyncs both folders. Called under the folder's lock (`ClassDir.new_class`,
which refuses while participants run or are being written). Sub-folders (earlier
classes) stay where they are. A rename does not copy: DIR and its sub-folder are
on one file system.
"""

from __future__ import annotations

import datetime as dt
import os
from pathlib import Path

from app.lab.class_files import LOCK, VIRTUAL
from app.lab.safe_files import fsync_dir, is_temp

ARCHIVE_PREFIX = "class-"  # of the dated sub-folders


def class_files(folder: Path) -> list[Path]:
    """The files of the class now in `folder` (what `archive` moves)."""
    out = []
    for entry in sorted(folder.iterdir()):
        hidden = entry.name.startswith(".") and entry.name != VIRTUAL
        if hidden or entry.name == LOCK or is_temp(entry.name) or entry.is_symlink():
            continue
        if entry.is_file():
            out.append(entry)
    return out


def archive(folder: Path, now: dt.datetime) -> Path:
    """Move the class's files into a new dated sub-folder of `folder`; that folder."""
    stamp = f"{ARCHIVE_PREFIX}{now:%Y%m%d-%H%M%S}"
    target, n = folder / stamp, 1
    while True:
        try:
            target.mkdir()
            break
        except FileExistsError:
            n += 1
            target = folder / f"{stamp}-{n}"
    for entry in class_files(folder):
        os.rename(entry, target / entry.name)
    fsync_dir(target)
    fsync_dir(folder)
    return target
