"""Trial marks: which trial is open, the next number, and the entries each mark logs.

`TrialMarks` is the small state machine a `Telemetry` marks trials with
(`tel.trials.start`, `end`, `abort`, `log`); it writes through the recorder's
`write(t, event, trial, info)` under the recorder's lock.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Mapping

import rerun as rr

from app.telemetry.entries import any_values, fmt

TrialId = int | str
Write = Callable[[float, str, TrialId, dict], None]


def trial_entries(event: str, trial: TrialId, info: Mapping[str, object]) -> list[tuple]:
    """The (path, parts) a trial mark logs: the event with its values, and `trials/active`."""
    parts = ", ".join(f"{k}={fmt(v)}" for k, v in info.items())
    text = f"trial {trial} {event}" + (f": {parts}" if parts else "")
    return [
        (
            "trials",
            (
                rr.AnyValues(event=event, trial=str(trial), **any_values(info)),
                rr.TextLog(text, level="INFO"),
            ),
        ),
        ("trials/active", (rr.Scalars([1.0 if event == "start" else 0.0]),)),
    ]


class TrialMarks:
    """The open trial (or None) and the highest trial number marked so far."""

    def __init__(self, lock: threading.RLock, write: Write) -> None:
        self._lock = lock
        self._write = write
        self.open: TrialId | None = None  # the trial started and not yet ended
        self.highest = 0  # the highest trial number marked

    def log(self, result: object) -> None:
        """Mark a finished trial (a `scenes.tasks.TrialResult`) with its metrics; its
        start too unless `start` already marked it."""
        if self.open is None:
            info = {"kind": result.kind, "setting": result.setting}
            if result.target is not None:
                info["target"] = result.target
            self.start(result.t_start, **info)
        self.end(result.t_end, result.metrics())

    def start(self, t: float, trial: TrialId | None = None, **info: object) -> TrialId:
        """Mark the start of a trial at sim time t (s); trial defaults to the next
        number (1, 2, ...). Returns the trial's id."""
        with self._lock:
            if trial is None:
                trial = self.highest + 1
            if isinstance(trial, int):
                self.highest = max(self.highest, trial)
            self.open = trial
            self._write(t, "start", trial, info)
            return trial

    def end(
        self, t: float, metrics: Mapping[str, float] | None = None, trial: TrialId | None = None
    ) -> None:
        """Mark the end of a trial (default: the open one) at sim time t (s)."""
        self._close(t, "end", trial, dict(metrics or {}))

    def abort(self, t: float) -> None:
        """Mark the open trial (if any) as aborted at sim time t (s)."""
        if self.open is not None:
            self._close(t, "abort", None, {})

    def _close(self, t: float, event: str, trial: TrialId | None, info: dict) -> None:
        with self._lock:
            if trial is None:
                trial = self.open if self.open is not None else self.highest
            self.open = None
            self._write(t, event, trial, info)
