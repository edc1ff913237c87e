"""Rerun telemetry: one session's signals, settings and trials, live and/or to a `.rrd`.

What a recording holds is `app.telemetry.schema` (Contract 3); the teaching extras and
the series styles are `app.telemetry.plots`; the viewers are `app.telemetry.viewer`; the
glue to worlds, sessions and the server is `app.telemetry.feed`.

One `Telemetry` owns one `rr.RecordingStream` per sink (never rerun's global one:
several sessions share a server process). Samples are buffered and sent in
batches with `send_columns`; nothing is logged per step.

The live sinks bind to 127.0.0.1 (or the host asked for).
"""

from __future__ import annotations

import logging
import math
import os
import threading
import uuid
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Literal

import numpy as np
import rerun as rr

from app.telemetry.blueprint import make_blueprint
from app.telemetry.entries import infer_has_tau, settings_changes, settings_entry
from app.telemetry.plots import NO_LIMITS, STYLES, limits_of, styles
from app.telemetry.schema import (
    COLUMN,
    TAU,
    TAU_COLUMNS,
    sim_time_ns,
)
from app.telemetry.streams import Stream, open_streams
from app.telemetry.trials import TrialMarks, trial_entries
from app.telemetry.viewer import ViewerProcess, open_viewer
from scenes.sample import FIELDS, Sample

log = logging.getLogger(__name__)

APPLICATION_ID = "haptic-guide"
LiveMode = Literal["off", "grpc", "web", "spawn"]
LIVE_MODES: tuple[str, ...] = ("off", "grpc", "web", "spawn")

DEFAULT_SERVER_MEMORY_LIMIT = "64MiB"  # gRPC server's buffer for late viewers, oldest dropped
DEFAULT_FLUSH_ROWS = 200  # samples per send_columns batch: 125 ms at 1600 Hz, 200 ms at 1 kHz
FILE_FLUSH_ROWS = 1600  # without a live viewer: bigger chunks, smaller files (1 s at 1600 Hz)
MAX_BUFFER_ROWS = 16000  # with a flusher thread: send inline only past 10 s at 1600 Hz

_T, _SAT = COLUMN["t"], COLUMN["saturated"]


def _check_options(live: str, flush_interval_s: float | None, **counts: int) -> None:
    """ValueError unless live is a LIVE_MODE, each count an integer >= 1 and the flush
    interval > 0 s (or None)."""
    if live not in LIVE_MODES:
        raise ValueError(f"live must be one of {LIVE_MODES}, got {live!r}")
    for name, n in counts.items():
        if not (isinstance(n, int) and n >= 1):
            raise ValueError(f"{name} must be an integer >= 1, got {n!r}")
    if flush_interval_s is not None and not (0 < flush_interval_s < math.inf):
        raise ValueError(f"flush_interval_s must be > 0 s or None, got {flush_interval_s!r}")


class Telemetry:
    """One session's telemetry: private RecordingStreams and their sinks.

    record: write everything to this `.rrd` (closed cleanly by `close`).
    live: "off"; "grpc" (a gRPC server on `host` that a viewer can connect to,
    `grpc_uri`); "web" (plus rerun's web viewer on `host`, `viewer_url`);
    "spawn" (plus a native viewer window where a display exists).
    server_memory_limit bounds what the gRPC server keeps for late viewers.

    Feed samples with `extend` (Samples) or `extend_array` (arrays) from the session
    thread. The live stream gets them in batches of `flush_rows` (default 200:
    125 ms at 1600 Hz), the file in batches of `file_flush_rows` (default 1600:
    fewer, bigger chunks make smaller files and a smaller footer in memory);
    with both, they are two RecordingStreams of the same recording id. With
    `flush_interval_s` a flusher thread sends what is due that often and the
    callers only buffer. `flush()` and `close()` send everything.
    plots=False logs the schema only (no |f|, |e|, limits, workspace).
    file_every=n keeps every n-th sample in the file only (n = 2 halves it; the
    default 1 keeps every sample, exactly as the world made it).
    write_footer=False drops the file's manifest (rerun keeps ~2 KB per chunk in
    memory for it, ~2 MB per minute here) for very long recordings.
    `log_settings`, `trial_*` may be called from any thread.
    """

    def __init__(
        self,
        *,
        record: str | os.PathLike[str] | None = None,
        live: LiveMode = "off",
        settings: Mapping[str, object] | None = None,
        host: str = "127.0.0.1",
        grpc_port: int = 0,
        web_port: int = 0,
        server_memory_limit: str = DEFAULT_SERVER_MEMORY_LIMIT,
        flush_rows: int = DEFAULT_FLUSH_ROWS,
        file_flush_rows: int = FILE_FLUSH_ROWS,
        file_every: int = 1,
        flush_interval_s: float | None = None,
        plots: bool = True,
        write_footer: bool = True,
        has_tau: bool | None = None,
        blueprint: bool = True,
        application_id: str = APPLICATION_ID,
        recording_id: str | None = None,
    ) -> None:
        _check_options(
            live,
            flush_interval_s,
            flush_rows=flush_rows,
            file_flush_rows=file_flush_rows,
            file_every=file_every,
        )
        self.path = Path(record) if record is not None else None
        self.live = live
        self.viewer_url: str | None = None
        self.viewer: ViewerProcess | None = None  # set last, by `open_viewer`
        self._plots = bool(plots)
        self._has_tau = has_tau if has_tau is not None else infer_has_tau(settings or {})
        self._lock = threading.RLock()
        self._buf: list[Sample] = []
        self._settings: dict[str, object] | None = None
        self._limits = NO_LIMITS
        self._offset_ns = 0  # added to world time on the timeline (see `rebase`)
        self._last_ns: int | None = None  # timeline time of the newest sample queued
        self._marks = TrialMarks(self._lock, self._mark_trial)
        self._closed = False
        self._flusher: threading.Thread | None = None
        self._stop_flusher = threading.Event()

        self._streams, self.grpc_uri = open_streams(
            record=self.path,
            live=live != "off",
            host=host,
            grpc_port=grpc_port,
            server_memory_limit=server_memory_limit,
            flush_rows=flush_rows,
            file_flush_rows=file_flush_rows,
            file_every=file_every,
            write_footer=write_footer,
            application_id=application_id,
            recording_id=recording_id or uuid.uuid4().hex,
        )
        # Without a sink a RecordingStream buffers everything in memory: stay silent instead.
        self.enabled = bool(self._streams)
        # With a flusher thread, extend only buffers (up to a cap that bounds memory).
        self._buffer_rows = (
            MAX_BUFFER_ROWS
            if flush_interval_s is not None
            else min((s.batch_rows for s in self._streams), default=MAX_BUFFER_ROWS)
        )
        if self.enabled:
            self._log_static(blueprint=blueprint)
        if settings is not None:
            self.log_settings(settings)
        if flush_interval_s is not None and self.enabled:
            self._start_flusher(flush_interval_s)
        self.viewer, self.viewer_url = open_viewer(
            live, self.grpc_uri, host=host, web_port=web_port
        )

    def _log_static(self, *, blueprint: bool) -> None:
        """The blueprint (if asked) and the series' names, colours and interpolation."""
        if blueprint:
            bp = make_blueprint(has_tau=self._has_tau is not False, live=True)
            for s in self._streams:
                s.rec.send_blueprint(bp, make_active=True, make_default=True)
        for path, style in styles(plots=self._plots, tau=bool(self._has_tau)):
            self._log(path, style)  # static

    @property
    def buffered(self) -> int:
        """Samples not yet sent to every sink."""
        with self._lock:
            return len(self._buf) + max((s.n_pending for s in self._streams), default=0)

    @property
    def recordings(self) -> list[rr.RecordingStream]:
        """The RecordingStreams (live first, then file), all with the same recording id."""
        return [s.rec for s in self._streams]

    # -- samples --------------------------------------------------------------

    def extend(self, samples: Iterable[Sample]) -> None:
        """Buffer samples (e.g. the result of `world.run(n)`); what is due is sent every
        few hundred samples. The other way in is `extend_array`."""
        with self._lock:
            self._buf.extend(samples)
            if len(self._buf) >= self._buffer_rows:
                self._send_due(force=False)

    def extend_array(self, array: np.ndarray) -> None:
        """Buffer samples already stacked by `samples_to_array` (n, len(FIELDS))."""
        array = np.asarray(array, dtype=np.float64)
        if array.ndim != 2 or array.shape[1] != len(FIELDS):
            raise ValueError(f"array must have shape (n, {len(FIELDS)}), got {array.shape}")
        with self._lock:
            self._take_buffer()
            self._queue(array)
            self._send_due(force=False)

    def flush(self) -> None:
        """Send every buffered sample now, to every sink."""
        with self._lock:
            self._send_due(force=True)

    def rebase(self, t: float) -> None:
        """The next samples restart at world time t (s): a new world in the same
        session. If that would go back in time, the timeline continues one step
        after the newest sample instead (everything after is shifted alike)."""
        with self._lock:
            self._send_due(force=True)  # what is queued keeps the old offset
            if self._last_ns is None:
                return
            step_ns = int(sim_time_ns(float((self._settings or {}).get("T", 1e-3))))
            t_ns = int(sim_time_ns(t))
            if t_ns + self._offset_ns <= self._last_ns:
                self._offset_ns = self._last_ns + step_ns - t_ns

    def _t_ns(self, t: float) -> int:
        """World time t (s) -> timeline ns (with the rebase offset)."""
        return int(sim_time_ns(t)) + self._offset_ns

    def _start_flusher(self, interval: float) -> None:
        self._flusher = threading.Thread(
            target=self._flush_loop, args=(interval,), name="telemetry", daemon=True
        )
        self._flusher.start()

    def _flush_loop(self, interval: float) -> None:
        while not self._stop_flusher.wait(interval):
            try:
                with self._lock:
                    self._send_due(force=False)
            except Exception:  # telemetry must never take the session down
                log.exception("telemetry flush failed")

    def _take_buffer(self) -> None:
        buf, self._buf = self._buf, []
        if buf:
            self._queue(np.asarray(buf, dtype=np.float64))

    def _queue(self, a: np.ndarray) -> None:
        if len(a) == 0 or self._closed or not self.enabled:
            return
        self._last_ns = self._t_ns(a[-1, _T])
        for s in self._streams:
            s.queue(a)

    def _send_due(self, *, force: bool) -> None:
        """Send each stream's pending samples if its batch is full (or force)."""
        self._take_buffer()
        for s in self._streams:
            a = s.take_due(force=force)
            if a is not None:
                self._send(s, a)

    def _send(self, s: Stream, a: np.ndarray) -> None:
        ns = sim_time_ns(a[:, _T]) + self._offset_ns
        times = s.send_signals(a, ns)
        if self._has_tau is None:
            self._has_tau = bool(np.isfinite(a[:, TAU_COLUMNS]).any())
            if self._has_tau:
                self._log(TAU, STYLES[TAU])
        limits = self._limits if self._plots else None
        s.send_rest(a, ns, times, tau=self._has_tau, limits=limits)

    def _log(self, path: str, *parts: object, t_ns: int | None = None) -> None:
        """rr.log to every stream: static when t_ns is None, else at sim time t_ns."""
        for s in self._streams:
            s.log(path, *parts, t_ns=t_ns)

    # -- settings and trials --------------------------------------------------

    def log_settings(self, settings: Mapping[str, object], t: float | None = None) -> None:
        """Log the session settings (device, controller, K, B, H, F or F_tau, T, scene,
        setting name): static under `session` the first time; afterwards, only if
        something changed, on `sim_time` under `session/changes` at t (s; default: the
        newest sample's time). Also moves the plotted limits (F, F/K, F_tau)."""
        settings = dict(settings)
        with self._lock:
            if self._closed:
                return
            self._send_due(force=True)  # the samples so far ran under the old settings
            old = self._settings
            changed = settings_changes(old, settings)
            if old is not None and not changed:
                return
            self._settings = settings
            self._limits = limits_of(settings)
            if not self.enabled:
                return
            path, parts = settings_entry(old, settings, changed)
            if old is None:
                self._log(path, *parts)
                return
            if t is not None:
                t_ns = self._t_ns(t)
            else:
                t_ns = self._last_ns if self._last_ns is not None else 0
            self._log(path, *parts, t_ns=t_ns)
            if self._plots:
                for s in self._streams:
                    if s.plots.limits_sent:
                        s.plots.send_limits(np.array([t_ns], dtype=np.int64), self._limits)

    @property
    def settings(self) -> dict[str, object] | None:
        """The settings logged last (a copy), or None."""
        return dict(self._settings) if self._settings is not None else None

    # The trial marks are `app.telemetry.trials.TrialMarks`, written through `_mark_trial`.

    def log_trial(self, result: object) -> None:
        """Mark a finished trial (a `scenes.tasks.TrialResult`) with its metrics; its
        start too unless `trial_start` already marked it."""
        self._marks.log_trial(result)

    def trial_start(self, t: float, trial: int | str | None = None, **info: object) -> int | str:
        """Mark the start of a trial at sim time t (s); trial defaults to the next
        number (1, 2, ...). Returns the trial's id."""
        return self._marks.start(t, trial, **info)

    def trial_end(
        self, t: float, metrics: Mapping[str, float] | None = None, trial: int | str | None = None
    ) -> None:
        """Mark the end of a trial (default: the open one) at sim time t (s) with its
        metrics (T and D for positioning, L for tracking)."""
        self._marks.end(t, metrics, trial)

    def trial_abort(self, t: float) -> None:
        """Mark the open trial (if any) as aborted at sim time t (s)."""
        self._marks.abort(t)

    @property
    def open_trial(self) -> int | str | None:
        """The trial started and not yet ended, or None."""
        return self._marks.open

    def _mark_trial(self, t: float, event: str, trial: int | str, info: dict) -> None:
        if self._closed or not self.enabled:
            return
        t_ns = self._t_ns(t)
        for path, parts in trial_entries(event, trial, info):
            self._log(path, *parts, t_ns=t_ns)

    # -- lifetime -------------------------------------------------------------

    def close(self) -> None:
        """Send what is buffered, then flush and close every sink (the file is complete)."""
        self._stop_flusher.set()
        if self._flusher is not None and self._flusher is not threading.current_thread():
            self._flusher.join(5.0)
        with self._lock:
            if self._closed:
                return
            self._send_due(force=True)
            self._closed = True
            for s in self._streams:
                s.rec.flush()
                s.rec.disconnect()

    @property
    def closed(self) -> bool:
        return self._closed

    def __enter__(self) -> Telemetry:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
