"""A session's timing: lag, real-time factor, stalls, step and batch counts.

`Timing` is the bookkeeping `app.realtime.session.Session` does after each batch,
kept apart from the stepping; the session reads it under its own lock.
"""

from __future__ import annotations

import collections
from dataclasses import dataclass

import numpy as np

LAG_WINDOW = 12000  # lag samples kept for percentiles (60 s at 200 Hz)
RTF_WINDOW = 1.0  # wall time over which the real-time factor is averaged, s


@dataclass(frozen=True)
class SessionStats:
    """Timing of a session. Times in s.

    lag: wall time minus sim time just before the last batch (how stale the
    state was when it was brought up to date); rtf: sim time / wall time over
    the last second; stalls: re-syncs after falling behind by more than
    `max_catchup`; error: the last stepping error (the session pauses), or None.
    """

    sim_time: float
    lag: float
    lag_max: float
    rtf: float
    stalls: int
    steps: int
    batches: int
    paused: bool
    error: str | None


class Timing:
    """Counters and windows of one session (not thread-safe: the session's lock guards it)."""

    def __init__(self) -> None:
        self.stalls = 0
        self.steps = 0
        self.batches = 0
        self.lag = 0.0
        self.lag_max = 0.0
        self._lags = np.zeros(LAG_WINDOW)
        self._walls = np.full(LAG_WINDOW, -np.inf)  # the wall time of each lag, s
        self._n_lags = 0
        self._rtf_marks: collections.deque[tuple[float, float]] = collections.deque()

    def record_batch(self, steps: int, lag: float, *, stalled: bool, now: float) -> None:
        """One batch of `steps` steps that started `lag` s behind at wall time `now`
        (s; a stall if stalled)."""
        self.steps += steps
        self.batches += 1
        self.lag = lag
        self.lag_max = max(self.lag_max, lag)
        i = self._n_lags % LAG_WINDOW
        self._lags[i], self._walls[i] = lag, now
        self._n_lags += 1
        if stalled:
            self.stalls += 1

    def mark(self, now: float, sim_time: float) -> None:
        """Wall time now reached sim time `sim_time` (s): one point of the rtf window."""
        self._rtf_marks.append((now, sim_time))
        while len(self._rtf_marks) > 2 and now - self._rtf_marks[0][0] > RTF_WINDOW:
            self._rtf_marks.popleft()

    def clear_marks(self) -> None:
        """Forget the rtf window (after a re-sync)."""
        self._rtf_marks.clear()

    def rtf(self) -> float:
        """Sim time / wall time over the rtf window; 0 with fewer than two marks."""
        if len(self._rtf_marks) >= 2:
            (w0, s0), (w1, s1) = self._rtf_marks[0], self._rtf_marks[-1]
            if w1 > w0:
                return (s1 - s0) / (w1 - w0)
        return 0.0

    def lag_percentile(self, q: float, since: float | None = None) -> float:
        """Percentile q (0-100) of the lags of the batches at wall time >= `since` (s;
        default: all of the last LAG_WINDOW batches), s; 0 when there are none."""
        n = min(self._n_lags, LAG_WINDOW)
        lags, walls = self._lags[:n], self._walls[:n]
        if since is not None:
            lags = lags[walls >= since]
        return float(np.percentile(lags, q)) if len(lags) else 0.0

    def stats(self, sim_time: float, *, paused: bool, error: str | None) -> SessionStats:
        return SessionStats(
            sim_time=sim_time,
            lag=self.lag,
            lag_max=self.lag_max,
            rtf=self.rtf(),
            stalls=self.stalls,
            steps=self.steps,
            batches=self.batches,
            paused=paused,
            error=error,
        )
