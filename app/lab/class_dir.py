"""A class's folder (`serve --class DIR`): the participants of one experiment who finished.

Each participant who finishes the paper's protocol in a browser tab (a person, or a
virtual participant run for comparison) is handed over as a `FinishedRun` and added
to DIR by `ClassDir` (`submit`: on one background writer thread). DIR holds:

- trials.csv: one row per trial, practice and main, columns `CLASS_FIELDS`: the
  experiment's `CSV_FIELDS` (app/lab/trial_row.py: its cells, and how they read back) with
  the participant a random id (`p` + 8 hex digits: no names) and its `kind`, human
  or virtual. A participant's rows are contiguous.
- summary.json: Contract 4, the same `summarize` call as `haptic-guide experiment`,
  over the main trials of the humans who finished (participants: how many; seed: null).
- tables.txt: the paper-style tables of that summary (`format_tables`).
- T.png and D.png, or L.png: `bar_plot` of it, once a human has finished.
- .virtual: the index in cohort 0 of the class's next virtual participant (a whole
  number: `next_virtual` takes it under the lock), so virtual participants are 0, 1,
  2, ... per class across workers, serves and restarts.
- <id>.rrd: the participant's measured trials (`app.lab.outputs.write_recording`),
  no trial begun once the file would pass `max_recording_bytes`.

Every participant is added under an exclusive `flock` on DIR/.class.lock, so several
servers (processes) on one DIR never interleave rows; trials.csv is re-read and its
header re-checked under the lock (other columns: refused, never rewritten). Every
file is written to a hidden temp file in DIR (`.NAME.XXXXXXXX.tmp`), fsynced, then
`os.replace`d: a crash or a signal at any moment leaves every file whole and loses
at most the participant being written. The order is the .rrd (to its temp file),
trials.csv (the commit), the .rrd renamed into place, the plots, tables.txt,
summary.json: no .rrd is ever without its rows. A `ClassDir` opened on DIR puts a
.rrd whose rename a crash cut off into place (`finish_pending`), removes the other
stale temp files (a running participant's spooled samples among them,
app/lab/spool.py) and redoes the summary, tables and plots if a crash left them
behind trials.csv.

- .running/: one small file per tab running the protocol now, its trial and no more,
  and one per finished run still being written (app/lab/class_progress.py: the class
  view's live progress; a new class waits for both).
- class-YYYYmmdd-HHMMSS/: an earlier class (`new_class`: its files moved there).

`ClassDir` is the writer thread and the locks; the jobs are modules of their own:
app/lab/class_files.py (the files, the checks, reading the rows back),
class_commit.py (adding a participant), class_results.py (summary, tables, plots
and their repair), class_reads.py (the cached reads of trials.csv),
class_progress.py (the runs in progress), class_archive.py (a new class).
"""

from __future__ import annotations

import concurrent.futures
import datetime as dt
import logging
import os
import threading

from app.lab.class_archive import archive
from app.lab.class_commit import add_run, finish_pending
from app.lab.class_files import (  # noqa: F401  (the class folder's names, importable here)
    LOCK,
    ClassDirError,
    FinishedRun,
    Folder,
    check_class_dir,
    class_summary,
    parse_trials,
    read_trials,
    take_virtual,
)
from app.lab.class_progress import SAVING, Progress, ProgressFile, running
from app.lab.class_reads import TrialsReader
from app.lab.class_results import tidy
from app.lab.safe_files import exclusive
from app.lab.trial_row import CLASS_FIELDS, KINDS  # noqa: F401  (as above)
from app.telemetry.schema import DEFAULT_MAX_BYTES
from scenes.presets import get_experiment

log = logging.getLogger(__name__)


class ClassBusy(ClassDirError):
    """A new class was asked for while participants run or are being saved."""


class ClassDir:
    """The class in a folder (`check_class_dir` at construction): `.path`, `.experiment`.

    `submit(run)` hands a finished participant to the one writer thread and returns at
    once (a Future of the participant's id); `add(run)` is what that thread does.
    `next_virtual()` numbers the class's virtual participants.
    `summary`, `counts` and `rows` read trials.csv as it is now, `running` the runs in
    progress; `new_class` moves the class's files into a dated sub-folder; `close`
    finishes the writes in progress (serve calls it on SIGTERM or Ctrl-C).
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        experiment: str | None = None,
        max_recording_bytes: int = DEFAULT_MAX_BYTES,
    ) -> None:
        if not (isinstance(max_recording_bytes, int) and max_recording_bytes > 0):
            raise ValueError(f"max_recording_bytes must be > 0 bytes, got {max_recording_bytes!r}")
        self.path, self.experiment = check_class_dir(path, experiment)
        self.max_recording_bytes = max_recording_bytes
        self.task = get_experiment(self.experiment).task
        self._lock = threading.Lock()  # the pending writes and closed (submit: never long)
        self._add_lock = threading.Lock()  # one add at a time here (the flock: other processes)
        self._pending: set[concurrent.futures.Future] = set()
        self._closed = False
        self._folder = Folder(self.path, self.experiment, self.task, max_recording_bytes)
        self._reader = TrialsReader(self.path, self.experiment)
        self._writer = concurrent.futures.ThreadPoolExecutor(1, thread_name_prefix="class-writer")
        with self._add_lock, exclusive(self.path / LOCK):
            finish_pending(self._folder)
            tidy(self._folder)

    # -- handing over ------------------------------------------------------------------

    def submit(self, run: FinishedRun) -> concurrent.futures.Future:
        """`add(run)` on the writer thread; returns at once. The Future gives the
        participant's id, or the ClassDirError or OSError (also logged)."""
        saving = ProgressFile(self.path)  # still taking part until written (`new_class`)
        saving.show(Progress(run.kind, len(run.rows), len(run.rows), SAVING))
        with self._lock:
            future = None if self._closed else self._writer.submit(self.add, run)
            if future is not None:
                self._pending.add(future)
        if future is None:
            future = concurrent.futures.Future()
            future.set_exception(ClassDirError(f"the class in {self.path} is closed"))
        future.add_done_callback(lambda _: saving.close())
        future.add_done_callback(self._done)
        return future

    def _done(self, future: concurrent.futures.Future) -> None:
        with self._lock:
            self._pending.discard(future)
        exc = None if future.cancelled() else future.exception()
        if exc is not None:
            log.warning(
                "class %s (%s): a participant was not saved: %s", self.experiment, self.path, exc
            )

    def close(self, timeout: float = 30.0) -> None:
        """Refuse new runs; wait up to `timeout` s for the ones handed over to be written."""
        with self._lock:
            self._closed = True
            pending = list(self._pending)
        _, left = concurrent.futures.wait(pending, timeout)
        if left:
            log.warning(
                "class %s (%s): %d participants still being written after %g s",
                self.experiment,
                self.path,
                len(left),
                timeout,
            )
        self._writer.shutdown(wait=not left)

    def __enter__(self) -> ClassDir:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def add(self, run: FinishedRun) -> str:
        """Add one finished participant now (see the module's docstring: under both
        locks, `class_commit.add_run`); their id. ClassDirError for a run that cannot be
        added (nothing is written then)."""
        with self._add_lock, exclusive(self.path / LOCK):
            return add_run(self._folder, run)

    def next_virtual(self) -> int:
        """The index in cohort 0 of the class's next virtual participant, taken: 0, 1,
        2, ... per folder in the order their runs start, across threads, workers, serves
        and restarts (DIR/.virtual, under the folder's flock). Any thread."""
        with exclusive(self.path / LOCK):
            return take_virtual(self.path)

    # -- reading (any thread) ----------------------------------------------------------

    def rows(self) -> list[dict]:
        """trials.csv's rows now (`read_trials`; [] before the first participant)."""
        return self._reader.rows()

    def summary(self, include_virtual: bool = False) -> dict | None:
        """summary.json of the humans who finished (everyone's if include_virtual), as of
        now; None when no such participant has."""
        return self._reader.summary(include_virtual)

    def counts(self) -> dict:
        """Finished participants per kind: {"human": n, "virtual": n}."""
        return self._reader.counts()

    def running(self) -> list[Progress]:
        """The runs in progress in DIR now (every server's tabs), their trial only."""
        return running(self.path)

    # -- a new class -------------------------------------------------------------------

    def new_class(self, now: dt.datetime | None = None) -> str:
        """Move the class's files into DIR/class-YYYYmmdd-HHMMSS (`class_archive.archive`,
        local time; nothing deleted) and return that sub-folder's name. ClassBusy while a
        participant runs the protocol or is being written: nothing moves then."""
        self._refuse_if_busy()  # at once, not after the writes in progress
        with self._add_lock, exclusive(self.path / LOCK):
            self._refuse_if_busy()
            target = archive(self.path, now or dt.datetime.now())
        log.info("class %s (%s): a new class; the last one is in %s",
                 self.experiment, self.path, target.name)  # fmt: skip
        return target.name

    def _refuse_if_busy(self) -> None:
        """ClassBusy while a run is on or a finished one is being written (any server)."""
        with self._lock:
            pending = len(self._pending)
        busy = self.running()
        if busy or pending:
            who = f"{len(busy)} running the protocol" if busy else f"{pending} being saved"
            raise ClassBusy(
                f"participants are still taking part ({who}): no new class until "
                "they finish (or close their tabs); nothing was moved"
            )
