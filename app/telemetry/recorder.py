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
from app.telemetry.columns import Times, scalars
from app.telemetry.entries import any_values, fmt, infer_has_tau, settings_markdown
from app.telemetry.plots import NO_LIMITS, STYLES, limits_of, styles
from app.telemetry.schema import (
    COLUMN,
    SATURATED,
    SIGNAL_COLUMNS,
    TAU,
    TAU_COLUMNS,
    TIMELINE,
    sim_time_ns,
)
from app.telemetry.streams import Stream, open_streams
from app.telemetry.viewer import (
    ViewerProcess,
    shared_web_viewer,
    start_native_viewer,
)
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
        if live not in LIVE_MODES:
            raise ValueError(f"live must be one of {LIVE_MODES}, got {live!r}")
        for name, n in (
            ("flush_rows", flush_rows),
            ("file_flush_rows", file_flush_rows),
            ("file_every", file_every),
        ):
            if not (isinstance(n, int) and n >= 1):
                raise ValueError(f"{name} must be an integer >= 1, got {n!r}")
        if flush_interval_s is not None and not (0 < flush_interval_s < math.inf):
            raise ValueError(f"flush_interval_s must be > 0 s or None, got {flush_interval_s!r}")
        self.path = Path(record) if record is not None else None
        self.live = live
        self.viewer_url: str | None = None
        self.viewer: ViewerProcess | None = None
        self._plots = bool(plots)
        self._has_tau = has_tau if has_tau is not None else infer_has_tau(settings or {})
        self._lock = threading.RLock()
        self._buf: list[Sample] = []
        self._settings: dict[str, object] | None = None
        self._limits = NO_LIMITS
        self._offset_ns = 0  # added to world time on the timeline (see `rebase`)
        self._last_ns: int | None = None  # timeline time of the newest sample queued
        self._open_trial: int | str | None = None  # the trial started and not yet ended
        self._trials = 0  # the highest trial number marked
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
            if blueprint:
                bp = make_blueprint(has_tau=self._has_tau is not False, live=True)
                for s in self._streams:
                    s.rec.send_blueprint(bp, make_active=True, make_default=True)
            for path, style in styles(plots=self._plots, tau=bool(self._has_tau)):
                self._log(path, style)  # names, colours, interpolation: static
        if settings is not None:
            self.log_settings(settings)
        if flush_interval_s is not None and self.enabled:
            self._flusher = threading.Thread(
                target=self._flush_loop, args=(flush_interval_s,), name="telemetry", daemon=True
            )
            self._flusher.start()
        if live == "web":
            self.viewer = shared_web_viewer(host=host, web_port=web_port)
            self.viewer_url = self.viewer.url_for(self.grpc_uri)
        elif live == "spawn":
            self.viewer = start_native_viewer(self.grpc_uri)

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
            b = a
            if s.every > 1:
                b = a[(-s.phase) % s.every :: s.every]
                s.phase = (s.phase + len(a)) % s.every
                if len(b) == 0:
                    continue
            s.pending.append(b)
            s.n_pending += len(b)

    def _send_due(self, *, force: bool) -> None:
        """Send each stream's pending samples if its batch is full (or force)."""
        self._take_buffer()
        for s in self._streams:
            if s.pending and (force or s.n_pending >= s.batch_rows):
                a = s.pending[0] if len(s.pending) == 1 else np.concatenate(s.pending)
                s.pending, s.n_pending = [], 0
                self._send(s, a)

    def _send(self, s: Stream, a: np.ndarray) -> None:
        send = s.rec.send_columns
        ns = sim_time_ns(a[:, _T]) + self._offset_ns
        times = [Times(ns)]
        for path, cols in SIGNAL_COLUMNS.items():
            send(path, times, [scalars(a[:, cols])])
        if self._has_tau is None:
            self._has_tau = bool(np.isfinite(a[:, TAU_COLUMNS]).any())
            if self._has_tau:
                self._log(TAU, STYLES[TAU])
        if self._has_tau:
            send(TAU, times, [scalars(a[:, TAU_COLUMNS])])
        send(SATURATED, times, [scalars(a[:, _SAT])])
        if self._plots:
            s.plots.send(a, ns, self._limits)

    def _log(self, path: str, *parts: object, t_ns: int | None = None) -> None:
        """rr.log to every stream: static when t_ns is None, else at sim time t_ns."""
        for s in self._streams:
            if t_ns is None:
                s.rec.log(path, *parts, static=True)
                continue
            s.rec.set_time(TIMELINE, duration=np.timedelta64(t_ns, "ns"))
            try:
                s.rec.log(path, *parts)
            finally:
                s.rec.reset_time()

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
            changed = {k: v for k, v in settings.items() if old is None or old.get(k) != v}
            changed.update({k: None for k in (old or {}) if k not in settings})
            if old is not None and not changed:
                return
            self._settings = settings
            self._limits = limits_of(settings)
            if not self.enabled:
                return
            values = any_values(settings)
            doc = rr.TextDocument(settings_markdown(settings), media_type="text/markdown")
            if old is None:
                self._log("session", rr.AnyValues(**values), doc)
                return
            if t is not None:
                t_ns = self._t_ns(t)
            else:
                t_ns = self._last_ns if self._last_ns is not None else 0
            text = "settings: " + ", ".join(
                f"{k} {fmt(old.get(k))} -> {fmt(v)}" for k, v in changed.items()
            )
            self._log(
                "session/changes",
                rr.AnyValues(**values, changed=",".join(sorted(changed))),
                rr.TextLog(text, level="INFO"),
                doc,
                t_ns=t_ns,
            )
            if self._plots:
                for s in self._streams:
                    if s.plots.limits_sent:
                        s.plots.send_limits(np.array([t_ns], dtype=np.int64), self._limits)

    @property
    def settings(self) -> dict[str, object] | None:
        """The settings logged last (a copy), or None."""
        return dict(self._settings) if self._settings is not None else None

    def log_trial(self, result: object) -> None:
        """Mark a finished trial (a `scenes.tasks.TrialResult`) with its metrics; its
        start too unless `trial_start` already marked it."""
        if self._open_trial is None:
            info = {"kind": result.kind, "setting": result.setting}
            if result.target is not None:
                info["target"] = result.target
            self.trial_start(result.t_start, **info)
        self.trial_end(result.t_end, result.metrics())

    def trial_start(self, t: float, trial: int | str | None = None, **info: object) -> int | str:
        """Mark the start of a trial at sim time t (s); trial defaults to the next
        number (1, 2, ...). Returns the trial's id."""
        with self._lock:
            if trial is None:
                trial = self._trials + 1
            if isinstance(trial, int):
                self._trials = max(self._trials, trial)
            self._open_trial = trial
            self._trial_event(t, "start", trial, info)
            return trial

    def trial_end(
        self, t: float, metrics: Mapping[str, float] | None = None, trial: int | str | None = None
    ) -> None:
        """Mark the end of a trial (default: the open one) at sim time t (s) with its
        metrics (T and D for positioning, L for tracking)."""
        self._close_trial(t, "end", trial, dict(metrics or {}))

    def trial_abort(self, t: float) -> None:
        """Mark the open trial (if any) as aborted at sim time t (s)."""
        if self._open_trial is not None:
            self._close_trial(t, "abort", None, {})

    def _close_trial(self, t: float, event: str, trial: int | str | None, info: dict) -> None:
        with self._lock:
            if trial is None:
                trial = self._open_trial if self._open_trial is not None else self._trials
            self._open_trial = None
            self._trial_event(t, event, trial, info)

    def _trial_event(self, t: float, event: str, trial: int | str, info: dict) -> None:
        if self._closed or not self.enabled:
            return
        t_ns = self._t_ns(t)
        parts = ", ".join(f"{k}={fmt(v)}" for k, v in info.items())
        text = f"trial {trial} {event}" + (f": {parts}" if parts else "")
        self._log(
            "trials",
            rr.AnyValues(event=event, trial=str(trial), **any_values(info)),
            rr.TextLog(text, level="INFO"),
            t_ns=t_ns,
        )
        self._log("trials/active", rr.Scalars([1.0 if event == "start" else 0.0]), t_ns=t_ns)

    @property
    def open_trial(self) -> int | str | None:
        """The trial started and not yet ended, or None."""
        return self._open_trial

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
