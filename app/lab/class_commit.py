"""Adding one finished participant to a class's folder: check the run, give it an id,
write its .rrd to a hidden temp file, commit its rows to trials.csv, rename the .rrd
into place, then its results (the order of app/lab/class_dir.py's docstring): a kill
at any moment leaves no .rrd without its rows: at worst their rows and the .rrd
still in its (whole) temp file, which the next `ClassDir` renames into place
(`finish_pending`). Called under the folder's lock."""

from __future__ import annotations

import io
import logging
import os
import re
import secrets
from collections.abc import Mapping
from pathlib import Path

from app.lab.class_files import (
    HEADER,
    TRIALS,
    ClassDirError,
    FinishedRun,
    Folder,
    parse_trials,
    read_text,
    text_of,
)
from app.lab.class_results import write_results
from app.lab.outputs import write_recording
from app.lab.safe_files import fsync_dir, replace_whole, synced_temp
from app.lab.trial_row import CLASS_FIELDS, CSV_FIELDS, KINDS, csv_lines

log = logging.getLogger(__name__)

ID_BYTES = 4  # random bytes of a participant id: "p" + 8 hex digits
_PENDING = re.compile(r"^\.(p[0-9a-f]{8})\.rrd\.[0-9a-f]{8}\.tmp$")  # a .rrd's temp file


def finish_pending(f: Folder) -> list[str]:
    """Under the lock, before the stale temp files go: each participant's .rrd that a
    kill left in its temp file after their rows were committed is renamed into place
    (it was whole and fsynced before the rows); their ids."""
    pending = [(m.group(1), e) for e in f.path.iterdir() if (m := _PENDING.match(e.name))]
    if not pending:
        return []
    text = read_text(f.path / TRIALS)
    rows = parse_trials(io.StringIO(text), str(f.path / TRIALS)) if text else []
    have = {r["participant"] for r in rows}
    done = []
    for pid, tmp in pending:
        path = f.path / f"{pid}.rrd"
        if pid in have and not path.exists():
            _into_place(tmp, path)
            done.append(pid)
            log.info("class %s: %s's recording put in place after a crash", f.experiment, pid)
    return done


def add_run(f: Folder, run: FinishedRun) -> str:
    """Add one finished participant now, under the folder's locks; their id.
    ClassDirError for a run of another experiment, a bad kind, rows without the
    columns `CSV_FIELDS` or cells that would not read back, or a trials.csv that
    changed its columns; nothing is written then."""
    rows = _check(f, run)
    old_text = read_text(f.path / TRIALS)
    old = parse_trials(io.StringIO(old_text), str(f.path / TRIALS)) if old_text else []
    others = sorted({r["experiment"] for r in old} - {f.experiment})
    if others:
        raise ClassDirError(
            f"{f.path / TRIALS} now holds experiment "
            f"{', '.join(others)}, not {f.experiment}: refused"
        )
    pid = _new_id(f, {r["participant"] for r in old})
    body = csv_lines(
        ({**r, "participant": pid, "kind": run.kind} for r in rows), CLASS_FIELDS, False
    )
    added = parse_trials(io.StringIO(HEADER + body), f"the rows of {pid}")
    recording = _record(f, pid, run.recorded)  # a temp file until the rows are in
    if old_text and not old_text.endswith("\n"):
        old_text += "\n"
    try:
        replace_whole(f.path / TRIALS, text_of((old_text or HEADER) + body))
        fsync_dir(f.path)
    except BaseException:
        if recording is not None:
            recording.unlink(missing_ok=True)
        raise
    if recording is not None:
        _into_place(recording, f.path / f"{pid}.rrd")
    try:
        write_results(f, old + added)
    except Exception:  # the participant is saved; the next one redoes these
        log.exception(
            "class %s: %s saved; its summary, tables or plots were not",
            f.experiment,
            pid,
        )
    log.info(
        "class %s (%s): %s (%s) saved, %d trials",
        f.experiment,
        f.path,
        pid,
        run.kind,
        len(rows),
    )
    return pid


def _check(f: Folder, run: FinishedRun) -> list[Mapping]:
    if run.kind not in KINDS:
        raise ClassDirError(f"kind must be one of {', '.join(KINDS)}, got {run.kind!r}")
    if run.experiment != f.experiment:
        raise ClassDirError(
            f"the class in {f.path} is experiment {f.experiment}; "
            f"a run of experiment {run.experiment!r} is refused"
        )
    if not run.rows:
        raise ClassDirError("a finished run has trials; this one has none")
    for n, row in enumerate(run.rows):
        missing = [k for k in CSV_FIELDS if k not in row]
        if missing:
            raise ClassDirError(
                f"trial row {n} lacks {', '.join(missing)} (a row has the "
                f"columns {', '.join(CSV_FIELDS)})"
            )
        if row["experiment"] != run.experiment:
            raise ClassDirError(
                f"trial row {n} is of experiment {row['experiment']!r}, "
                f"the run of {run.experiment!r}"
            )
    return list(run.rows)


def _new_id(f: Folder, taken: set[str]) -> str:
    while True:
        pid = "p" + secrets.token_hex(ID_BYTES)
        if pid not in taken and not (f.path / f"{pid}.rrd").exists():
            return pid


def _into_place(tmp: Path, path: Path) -> None:
    """The participant's .rrd, once their rows are committed (a failure loses only it)."""
    try:
        os.replace(tmp, path)
        fsync_dir(path.parent)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        log.warning("%s: its trials are saved, its recording is not: %s", path.name, exc)


def _record(f: Folder, pid: str, recorded: tuple) -> Path | None:
    """A hidden temp file (fsynced) holding DIR/<pid>.rrd of the measured trials within
    the cap, or None (no trials, or no recording could be written: the trials are
    saved without one)."""
    if not recorded:
        return None
    path = f.path / f"{pid}.rrd"
    kept = []

    def write(tmp: Path) -> None:
        kept.append(write_recording(tmp, f.experiment, recorded, f.max_recording_bytes))

    try:
        tmp = synced_temp(path, write)
    except Exception as exc:
        log.warning("class %s: no recording of %s: %s", f.experiment, pid, exc)
        return None
    if kept[0] < len(recorded):
        log.warning(
            "class %s: %s keeps %d of %d trials (the %.3g MB cap per recording)",
            f.experiment,
            path.name,
            kept[0],
            len(recorded),
            f.max_recording_bytes / 1e6,
        )
    return tmp
