"""One sink of a `Telemetry`: a private RecordingStream with its batch and decimation.

`app.telemetry.sinks` opens them (a live gRPC server and/or a `.rrd` file, two
RecordingStreams of one recording id); each `Stream` keeps its own batch size
and decimation, and sends a batch's columns.
"""

from __future__ import annotations

import numpy as np
import rerun as rr

from app.telemetry.columns import Times, scalars
from app.telemetry.plots import Plots
from app.telemetry.schema import COLUMN, SATURATED, SIGNAL_COLUMNS, TAU, TAU_COLUMNS, TIMELINE

_SAT = COLUMN["saturated"]


class Stream:
    """One RecordingStream with its own batch size and decimation state."""

    def __init__(
        self, rec: rr.RecordingStream, batch_rows: int, every: int = 1, *, live: bool = False
    ) -> None:
        self.rec = rec
        self.live = live  # a viewer may be watching (a gRPC server), not a file
        self.batch_rows = batch_rows
        self.every = every  # keep every n-th sample (1: all of them)
        self.phase = 0  # samples queued, mod every
        self.pending: list[np.ndarray] = []
        self.n_pending = 0
        self.plots = Plots(rec, every)

    def queue(self, a: np.ndarray) -> None:
        """Add samples (n, len(FIELDS)) to the pending batch, every `every`-th across calls."""
        b = a
        if self.every > 1:
            b = a[(-self.phase) % self.every :: self.every]
            self.phase = (self.phase + len(a)) % self.every
            if len(b) == 0:
                return
        self.pending.append(b)
        self.n_pending += len(b)

    def take_due(self, *, force: bool) -> np.ndarray | None:
        """The pending samples as one array if the batch is full (or force), else None."""
        if not self.pending or not (force or self.n_pending >= self.batch_rows):
            return None
        a = self.pending[0] if len(self.pending) == 1 else np.concatenate(self.pending)
        self.pending, self.n_pending = [], 0
        return a

    def send_signals(self, a: np.ndarray, ns: np.ndarray) -> list[Times]:
        """send_columns of the signals at timeline ns; returns the time column for `send_rest`."""
        times = [Times(ns)]
        for path, cols in SIGNAL_COLUMNS.items():
            self.rec.send_columns(path, times, [scalars(a[:, cols])])
        return times

    def send_rest(
        self,
        a: np.ndarray,
        ns: np.ndarray,
        times: list[Times],
        *,
        tau: bool,
        limits: tuple[float, ...] | None,
    ) -> None:
        """Joint torques if tau, saturation, and the teaching plots unless limits is None."""
        if tau:
            self.rec.send_columns(TAU, times, [scalars(a[:, TAU_COLUMNS])])
        self.rec.send_columns(SATURATED, times, [scalars(a[:, _SAT])])
        if limits is not None:
            self.plots.send(a, ns, limits)

    def log(self, path: str, *parts: object, t_ns: int | None = None) -> None:
        """rr.log: static when t_ns is None, else at sim time t_ns."""
        if t_ns is None:
            self.rec.log(path, *parts, static=True)
            return
        self.rec.set_time(TIMELINE, duration=np.timedelta64(t_ns, "ns"))
        try:
            self.rec.log(path, *parts)
        finally:
            self.rec.reset_time()
