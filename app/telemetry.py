"""Rerun telemetry: one session's signals, settings and trials, live and/or to a `.rrd`.

The recording schema (Contract 3 of the design, documented in the README):

    timeline `sim_time` (duration, integer ns = round(t * 1e9))
    signals/p, p_d, p_s, e, f, h   rr.Scalars [x, y], every sample, SI units
    signals/tau                    rr.Scalars [tau1, tau2] (linkage devices only)
    signals/saturated              rr.Scalars [0 or 1], every sample
    session                        the settings, static (rr.AnyValues + a rr.TextDocument)
    session/changes                settings changed mid-session, on sim_time
    trials                         rr.TextLog + rr.AnyValues (event, trial, metrics) per
                                   trial start / end, on sim_time
    trials/active                  rr.Scalars [1 inside a trial, 0 outside]

and, for the teaching layout only (`app/blueprint.py`; `plots=False` leaves them out):

    derived/norms      rr.Scalars [|f|, |e|], every DERIVED_EVERY-th sample
    limits             rr.Scalars [F, -F, F/K, -F/K, F_tau, -F_tau] at each batch's end and
                       at setting changes (NaN where the controller has no such limit)
    workspace/paths    rr.LineStrips2D: the p, p_s, p_d paths, one decimated piece per batch
    workspace/now      rr.Points2D: tool, proxy and desired position at each batch's end

One `Telemetry` owns one `rr.RecordingStream` (never rerun's global one: several
sessions share a server process). Samples are buffered and sent in batches with
`send_columns`; nothing is logged per step.

The live sinks bind to 127.0.0.1. The web viewer and the native viewer are the
`rerun` executable of the installed wheel run with `--bind 127.0.0.1`: the
in-process `rr.serve_web_viewer` of rerun 0.41 always binds 0.0.0.0.
"""

from __future__ import annotations

import atexit
import functools
import json
import logging
import math
import os
import shutil
import socket
import subprocess
import threading
import urllib.parse
import uuid
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Literal

import numpy as np
import pyarrow as pa
import rerun as rr

from app.blueprint import make_blueprint
from scenes.sample import FIELDS, Sample

log = logging.getLogger(__name__)

APPLICATION_ID = "haptic-guide"
TIMELINE = "sim_time"
LiveMode = Literal["off", "grpc", "web", "spawn"]
LIVE_MODES: tuple[str, ...] = ("off", "grpc", "web", "spawn")

# Entity path of each two-component signal -> its two columns in `FIELDS`.
SIGNALS: dict[str, tuple[str, str]] = {
    "signals/p": ("px", "py"),
    "signals/p_d": ("pdx", "pdy"),
    "signals/p_s": ("psx", "psy"),
    "signals/e": ("ex", "ey"),
    "signals/f": ("fx", "fy"),
    "signals/h": ("hx", "hy"),
}
TAU = "signals/tau"
SATURATED = "signals/saturated"
SCHEMA_ENTITIES: tuple[str, ...] = (*SIGNALS, TAU, SATURATED)
DERIVED = "derived/norms"
LIMITS = "limits"

DEFAULT_SERVER_MEMORY_LIMIT = "64MiB"  # gRPC server's buffer for late viewers, oldest dropped
DEFAULT_VIEWER_MEMORY_LIMIT = "1GiB"  # native viewer's own store limit (spawn mode)
DEFAULT_FLUSH_ROWS = 200  # samples per send_columns batch: 125 ms at 1600 Hz, 200 ms at 1 kHz
FILE_FLUSH_ROWS = 1600  # without a live viewer: bigger chunks, smaller files (1 s at 1600 Hz)
MAX_BUFFER_ROWS = 16000  # with a flusher thread: send inline only past 10 s at 1600 Hz
DERIVED_EVERY = 4  # |f| and |e| are logged every 4th sample (400 Hz at T = 1/1600 s)
WORKSPACE_EVERY = 16  # workspace paths keep every 16th sample (100 Hz at T = 1/1600 s)

_COL = {name: i for i, name in enumerate(FIELDS)}
_SIGNAL_COLS = {path: [_COL[a], _COL[b]] for path, (a, b) in SIGNALS.items()}
_TAU_COLS = [_COL["tau1"], _COL["tau2"]]
_T, _SAT = _COL["t"], _COL["saturated"]
_FX, _FY, _EX, _EY = _COL["fx"], _COL["fy"], _COL["ex"], _COL["ey"]


def sim_time_ns(t: np.ndarray | float) -> np.ndarray:
    """Sim time in s -> integer ns on the `sim_time` timeline (round to nearest)."""
    return np.rint(np.asarray(t, dtype=np.float64) * 1e9).astype(np.int64)


class _Stream:
    """One RecordingStream with its own batch size and decimation state."""

    def __init__(self, rec: rr.RecordingStream, batch_rows: int, every: int = 1) -> None:
        self.rec = rec
        self.batch_rows = batch_rows
        self.every = every  # keep every n-th sample (1: all of them)
        self.phase = 0  # samples queued, mod every
        self.derived_every = max(1, DERIVED_EVERY // every)
        self.workspace_every = max(1, WORKSPACE_EVERY // every)
        self.pending: list[np.ndarray] = []
        self.n_pending = 0
        self.derived_phase = 0  # samples sent, mod derived_every
        self.workspace_phase = 0  # samples sent, mod workspace_every
        self.last: np.ndarray | None = None  # newest sample sent (joins workspace pieces)
        self.limits_sent = False


class Telemetry:
    """One session's telemetry: private RecordingStreams and their sinks.

    record: write everything to this `.rrd` (closed cleanly by `close`).
    live: "off"; "grpc" (a gRPC server on `host` that a viewer can connect to,
    `grpc_uri`); "web" (plus rerun's web viewer on `host`, `viewer_url`);
    "spawn" (plus a native viewer window where a display exists).
    server_memory_limit bounds what the gRPC server keeps for late viewers.

    Feed samples with `append` / `extend` / `extend_array` from the session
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
        self.grpc_uri: str | None = None
        self.viewer_url: str | None = None
        self.viewer: ViewerProcess | None = None
        self._plots = bool(plots)
        self._has_tau = has_tau if has_tau is not None else _infer_has_tau(settings or {})
        self._lock = threading.RLock()
        self._buf: list[Sample] = []
        self._settings: dict[str, object] | None = None
        self._limits = (math.nan,) * 6  # F, -F, F/K, -F/K, F_tau, -F_tau
        self._offset_ns = 0  # added to world time on the timeline (see `rebase`)
        self._last_ns: int | None = None  # timeline time of the newest sample queued
        self._open_trial: int | str | None = None  # the trial started and not yet ended
        self._trials = 0  # the highest trial number marked
        self._closed = False
        self._flusher: threading.Thread | None = None
        self._stop_flusher = threading.Event()

        recording_id = recording_id or uuid.uuid4().hex
        self._streams: list[_Stream] = []
        if live != "off":
            port = grpc_port or free_port(host)
            sink = rr.GrpcServerSink(
                bind_ip=host, port=port, server_memory_limit=server_memory_limit
            )
            self._streams.append(
                _Stream(_recording(application_id, recording_id, sink), flush_rows)
            )
            self.grpc_uri = f"rerun+http://{_url_host(host)}:{port}/proxy"
        if self.path is not None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            sink = rr.FileSink(str(self.path), write_footer=write_footer)
            rec = _recording(application_id, recording_id, sink)
            self._streams.append(_Stream(rec, file_flush_rows, file_every))
        # Without a sink a RecordingStream buffers everything in memory: stay silent instead.
        self.enabled = bool(self._streams)
        # With a flusher thread, append/extend only buffer (up to a cap that bounds memory).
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
            self._log_styles()
        if settings is not None:
            self.log_settings(settings)
        if flush_interval_s is not None and self.enabled:
            self._flusher = threading.Thread(
                target=self._flush_loop, args=(flush_interval_s,), name="telemetry", daemon=True
            )
            self._flusher.start()
        if live == "web":
            self.viewer_url = shared_web_viewer(host=host, web_port=web_port).url_for(self.grpc_uri)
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

    def append(self, sample: Sample) -> None:
        """Buffer one sample; what is due is sent every few hundred samples."""
        with self._lock:
            self._buf.append(sample)
            if len(self._buf) >= self._buffer_rows:
                self._send_due(force=False)

    def extend(self, samples: Iterable[Sample]) -> None:
        """Buffer many samples (e.g. the result of `world.run(n)`)."""
        with self._lock:
            self._buf.extend(samples)
            if len(self._buf) >= self._buffer_rows:
                self._send_due(force=False)

    def log_samples(self, samples: Iterable[Sample]) -> None:
        """Same as `extend`."""
        self.extend(samples)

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

    def _send(self, s: _Stream, a: np.ndarray) -> None:
        send = s.rec.send_columns
        ns = sim_time_ns(a[:, _T]) + self._offset_ns
        times = [_Times(ns)]
        for path, cols in _SIGNAL_COLS.items():
            send(path, times, [_scalars(a[:, cols])])
        if self._has_tau is None:
            self._has_tau = bool(np.isfinite(a[:, _TAU_COLS]).any())
            if self._has_tau:
                self._log_tau_styles()
        if self._has_tau:
            send(TAU, times, [_scalars(a[:, _TAU_COLS])])
        send(SATURATED, times, [_scalars(a[:, _SAT])])
        if self._plots:
            self._send_plots(s, a, ns)

    def _send_plots(self, s: _Stream, a: np.ndarray, ns: np.ndarray) -> None:
        """What only the teaching layout needs: |f|, |e|, the limits, the workspace."""
        every = s.derived_every  # every n-th sample of the session, across batches
        start = (-s.derived_phase) % every
        s.derived_phase = (s.derived_phase + len(a)) % every
        if start < len(a):
            sub = a[start::every]
            norms = np.column_stack(
                (np.hypot(sub[:, _FX], sub[:, _FY]), np.hypot(sub[:, _EX], sub[:, _EY]))
            )
            s.rec.send_columns(DERIVED, [_Times(ns[start::every])], [_scalars(norms)])
        self._send_limits(s, ns[-1:] if s.limits_sent else ns[[0, -1]])
        self._send_workspace(s, a, ns[-1:])

    def _send_limits(self, s: _Stream, ns: np.ndarray) -> None:
        col = np.tile(self._limits, (len(ns), 1))
        s.rec.send_columns(LIMITS, [_Times(ns)], [_scalars(col)])
        s.limits_sent = True

    def _send_workspace(self, s: _Stream, a: np.ndarray, t_ns: np.ndarray) -> None:
        """One decimated piece of each path for this batch (joined to the previous
        piece), and the newest tool, proxy and desired points."""
        every = s.workspace_every
        start = (-s.workspace_phase) % every
        s.workspace_phase = (s.workspace_phase + len(a)) % every
        keep = list(range(start, len(a), every))
        if not keep or keep[-1] != len(a) - 1:
            keep.append(len(a) - 1)  # the piece ends at the newest sample
        rows = a[keep]
        if s.last is not None:
            rows = np.vstack([s.last[None, :], rows])  # joins the previous piece
        s.last = a[-1].copy()
        times = [_Times(t_ns)]
        strips = [rows[:, _SIGNAL_COLS[f"signals/{n}"]] for n in _PATHS]
        s.rec.send_columns("workspace/paths", times, [_strips(strips)])
        now = a[-1, [i for n in _PATHS for i in _SIGNAL_COLS[f"signals/{n}"]]]
        s.rec.send_columns("workspace/now", times, [_points(now.reshape(3, 2))])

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
            self._limits = _limits(settings)
            if not self.enabled:
                return
            values = _any_values(settings)
            doc = rr.TextDocument(_settings_markdown(settings), media_type="text/markdown")
            if old is None:
                self._log("session", rr.AnyValues(**values), doc)
                return
            if t is not None:
                t_ns = self._t_ns(t)
            else:
                t_ns = self._last_ns if self._last_ns is not None else 0
            text = "settings: " + ", ".join(
                f"{k} {_fmt(old.get(k))} -> {_fmt(v)}" for k, v in changed.items()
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
                    if s.limits_sent:
                        self._send_limits(s, np.array([t_ns], dtype=np.int64))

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
        parts = ", ".join(f"{k}={_fmt(v)}" for k, v in info.items())
        text = f"trial {trial} {event}" + (f": {parts}" if parts else "")
        self._log(
            "trials",
            rr.AnyValues(event=event, trial=str(trial), **_any_values(info)),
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

    def _log_tau_styles(self) -> None:
        for path in _TAU_STYLES:
            self._log(path, _STYLES[path])

    def _log_styles(self) -> None:
        """Names, colours and step interpolation of every plotted series, static."""
        for path, style in _STYLES.items():
            if path not in _TAU_STYLES and (self._plots or not path.startswith(_PLOT_ONLY)):
                self._log(path, style)
        if self._has_tau:
            self._log_tau_styles()
        if not self._plots:
            return
        colors = [_BLUE, _ORANGE, _GREEN]
        self._log(
            "workspace/now",
            rr.Points2D.from_fields(colors=colors, labels=list(_PATHS), radii=[-4.0]),
        )
        self._log("workspace/paths", rr.LineStrips2D.from_fields(colors=colors, radii=[-1.5]))
        # Workspace y points up, rerun's 2-D views point y down: mirror below the origin.
        for path in ("workspace/paths", "workspace/now"):
            self._log(path, rr.Transform3D(scale=[1.0, -1.0, 1.0]))


def _recording(application_id: str, recording_id: str, sink: object) -> rr.RecordingStream:
    """A private RecordingStream (never rerun's global one) feeding one sink."""
    rec = rr.RecordingStream(application_id, recording_id=recording_id)
    rec.set_log_time_enabled(False)  # one timeline: sim_time
    rec.set_log_tick_enabled(False)
    rec.set_sinks(sink)
    return rec


# -- worlds ---------------------------------------------------------------------


def settings_of(world: object, scene: str = "") -> dict[str, object]:
    """The session settings of a `scenes.world.World` as logged under `session`:
    device, controller, K, B, H, F or F_tau, T, scene, setting (name)."""
    setting = world.setting
    d = setting.as_dict()
    out: dict[str, object] = {
        "device": world.device.name,
        "setting": d.pop("name"),
        "controller": d.pop("controller"),
    }
    limit = "F_tau" if out["controller"] == "tl_psmc" else "F"
    for key in ("K", "B", "H", limit, "T"):
        out[key] = float(d[key])
    out["task"] = getattr(world.task, "kind", "")
    out["scene"] = scene
    return out


def recorder_for_world(
    world: object, path: str | os.PathLike[str] | None = None, scene: str = "", **kw: object
) -> Telemetry:
    """A Telemetry for a world's session (its settings logged), recording to path.

    Keyword arguments go to `Telemetry` (live=..., flush_interval_s=...)."""
    device = world.device.name
    return Telemetry(record=path, settings=settings_of(world, scene), has_tau=device == "A", **kw)


class WorldFeed:
    """A session listener: `session.add_listener(WorldFeed(tel, get_world, scene))`.

    Called on the session thread with each batch of samples, it forwards them
    and, by looking at the world (safe there: that thread owns it), logs
    setting changes (at the batch's first sample) and trial starts and ends.
    """

    def __init__(self, telemetry: Telemetry, get_world, scene: str = "") -> None:
        self.telemetry = telemetry
        self.get_world = get_world
        self.scene = scene
        self._world = None
        self._setting = None
        self._results = None  # (task, number of results seen)
        self._running = False

    def __call__(self, samples: list[Sample]) -> None:
        if not samples:
            return
        tel, world = self.telemetry, self.get_world()
        if world is not self._world:
            if self._world is not None:
                tel.rebase(samples[0].t)  # a new world restarts its clock: keep time going
            self._world = world
        if world.setting is not self._setting:
            self._setting = world.setting
            tel.log_settings(settings_of(world, self.scene), t=samples[0].t)
        tel.extend(samples)
        task = world.task
        results = task.results
        if self._results is None or self._results[0] is not task:
            self._results, self._running = (task, len(results)), False
        running = task.phase == task.running_phase and task.kind != "free"
        if running and not self._running:
            info = {"kind": task.kind, "setting": task.label}
            if getattr(task, "target", None) is not None:
                info["target"] = task.target
            tel.trial_start(task.t_beep, **info)
        new = results[self._results[1] :]
        for result in new:
            tel.log_trial(result)
        if self._running and not running and not new:
            tel.trial_abort(samples[-1].t)  # reset or scene change mid-trial
        self._results = (task, len(results))
        self._running = running


def recording_path(folder: str | os.PathLike[str], label: str = "session") -> Path:
    """A new timestamped `.rrd` path in folder: `<label>-YYYYmmdd-HHMMSS[-n].rrd`."""
    import time

    folder = Path(folder)
    stem = f"{label}-{time.strftime('%Y%m%d-%H%M%S')}"
    path, n = folder / f"{stem}.rrd", 1
    while path.exists():
        n += 1
        path = folder / f"{stem}-{n}.rrd"
    return path


def record_session(
    session: object, path: str | os.PathLike[str], *, scene: str = "", **kw: object
) -> Callable[[], Path]:
    """Start recording a (running) `app.session.Session` to path now, e.g. from a
    Record toggle; returns `stop()`, which detaches, closes the file and returns
    its path. Keyword arguments go to `Telemetry` (live=..., plots=...)."""
    settings, device = session.call(lambda w: (settings_of(w, scene), w.device.name))
    kw.setdefault("flush_interval_s", 0.15)
    tel = Telemetry(record=path, settings=settings, has_tau=device == "A", **kw)
    feed = WorldFeed(tel, lambda: session.world, scene=scene)
    session.add_listener(feed)

    def stop() -> Path:
        session.remove_listener(feed)
        tel.close()
        return Path(path)

    return stop


def attach_to_server(
    server: object, args: object, *, flush_interval_s: float = 0.15
) -> Callable[[], None] | None:
    """`serve --record PATH.rrd --rerun web|spawn|off`: one Telemetry per browser tab.

    Adds a session hook (a `WorldFeed` listener on the tab's session) and a close
    hook (closes that tab's Telemetry) to the `app.serve.DemoServer`. The first
    tab records to PATH.rrd, later tabs to PATH-2.rrd, PATH-3.rrd, ... The tab
    gets `tab.telemetry` (and `tab.rerun_url`, the web viewer link, with
    --rerun web). Returns a function that closes every recording (for Ctrl-C /
    SIGTERM), or None when neither option is given.
    """
    record = getattr(args, "record", None)
    live = {"web": "web", "spawn": "spawn", "off": "off"}[getattr(args, "rerun", "off") or "off"]
    if record is None and live == "off":
        return None
    base = Path(record) if record is not None else None
    lock = threading.Lock()
    open_: dict[int, Telemetry] = {}
    counter = [0]

    def on_session(tab: object) -> None:
        with lock:
            counter[0] += 1
            n = counter[0]
        path = None
        if base is not None:
            path = base if n == 1 else base.with_name(f"{base.stem}-{n}{base.suffix}")
        session = tab.session
        world = session.world
        scene = f"{getattr(server, 'device', '')}/{getattr(server, 'task', '')}"
        tel = recorder_for_world(
            world, path=path, scene=scene, live=live, flush_interval_s=flush_interval_s
        )
        session.add_listener(WorldFeed(tel, lambda: session.world, scene=scene))
        tab.telemetry = tel
        tab.rerun_url = tel.viewer_url
        with lock:
            open_[id(tab)] = tel
        where = ", ".join(x for x in (str(path) if path else "", tel.viewer_url or "") if x)
        log.info("tab %s: telemetry %s", getattr(tab.client, "client_id", "?"), where)

    def on_close(tab: object) -> None:
        with lock:
            tel = open_.pop(id(tab), None)
        if tel is not None:
            tel.close()

    server.session_hooks.append(on_session)
    server.close_hooks.append(on_close)

    def close_all() -> None:
        with lock:
            tels = list(open_.values())
            open_.clear()
        for tel in tels:
            tel.close()

    return close_all


# -- arrow columns for send_columns -----------------------------------------------
# rr.Scalars.columns() costs ~60 us per call in conversions; these build the same
# arrow arrays directly (send_columns only asks for the descriptor and the array).

_SCALARS = rr.Scalars.descriptor_scalars()
_STRIPS = rr.LineStrips2D.descriptor_strips()
_POSITIONS = rr.Points2D.descriptor_positions()
_VEC2 = pa.list_(pa.field("item", pa.float32(), nullable=False), 2)
_STRIP = pa.list_(pa.field("item", _VEC2, nullable=False))
_DURATION = pa.duration("ns")


class _Times:
    """A `sim_time` index column from integer ns (what rr.TimeColumn builds)."""

    __slots__ = ("array",)

    def __init__(self, ns: np.ndarray) -> None:
        ns = np.ascontiguousarray(ns, dtype=np.int64)
        self.array = pa.Array.from_buffers(_DURATION, len(ns), [None, pa.py_buffer(ns)])

    def timeline_name(self) -> str:
        return TIMELINE

    def as_arrow_array(self) -> pa.Array:
        return self.array


class _Column:
    __slots__ = ("array", "descriptor")

    def __init__(self, descriptor: rr.ComponentDescriptor, array: pa.Array) -> None:
        self.descriptor, self.array = descriptor, array

    def component_descriptor(self) -> rr.ComponentDescriptor:
        return self.descriptor

    def as_arrow_array(self) -> pa.Array:
        return self.array


@functools.lru_cache(maxsize=256)
def _offsets(n: int, width: int) -> pa.Array:
    """List offsets of n rows of `width` values (arrow arrays are immutable: cached)."""
    return pa.array(np.arange(0, n * width + 1, width, dtype=np.int32))


def _scalars(values: np.ndarray) -> _Column:
    """Rows of Scalars: (n,) -> one value per row, (n, k) -> k values per row (float64)."""
    values = np.ascontiguousarray(values, dtype=np.float64)
    width = 1 if values.ndim == 1 else values.shape[1]
    flat = pa.array(values.reshape(-1), type=pa.float64())
    return _Column(_SCALARS, pa.ListArray.from_arrays(_offsets(len(values), width), flat))


def _vec2(points: np.ndarray) -> pa.Array:
    flat = pa.array(np.ascontiguousarray(points, dtype=np.float32).reshape(-1), pa.float32())
    return pa.FixedSizeListArray.from_arrays(flat, type=_VEC2)


def _strips(strips: list[np.ndarray]) -> _Column:
    """One row holding one line strip per (n_i, 2) array."""
    lengths = np.cumsum([0] + [len(p) for p in strips], dtype=np.int32)
    inner = pa.ListArray.from_arrays(pa.array(lengths), _vec2(np.vstack(strips)), type=_STRIP)
    return _Column(_STRIPS, pa.ListArray.from_arrays(_offsets(1, len(strips)), inner))


def _points(points: np.ndarray) -> _Column:
    """One row holding the (n, 2) points."""
    return _Column(_POSITIONS, pa.ListArray.from_arrays(_offsets(1, len(points)), _vec2(points)))


# -- styles ---------------------------------------------------------------------

_BLUE, _ORANGE, _GREEN = (31, 119, 180), (255, 127, 14), (44, 160, 44)
_RED, _PURPLE, _GREY = (214, 39, 40), (148, 103, 189), (127, 127, 127)
_LIMIT, _BLACK = (200, 60, 60), (20, 20, 20)
_STEP = rr.components.InterpolationMode.StepAfter


def _pair(names: list[str], colors: list, step: bool = False) -> rr.SeriesLines:
    return rr.SeriesLines(names=names, colors=colors, interpolation_mode=_STEP if step else None)


_STYLES: dict[str, rr.SeriesLines] = {
    "signals/p": _pair(["p_x", "p_y"], [_BLUE, _BLUE]),
    "signals/p_s": _pair(["p_s,x", "p_s,y"], [_ORANGE, _ORANGE]),
    "signals/p_d": _pair(["p_d,x", "p_d,y"], [_GREEN, _GREEN]),
    "signals/e": _pair(["e_x", "e_y"], [_BLUE, _ORANGE]),
    "signals/f": _pair(["f_x", "f_y"], [_BLUE, _ORANGE]),
    "signals/h": _pair(["h_x", "h_y"], [_PURPLE, _GREEN]),
    "signals/tau": _pair(["tau_1", "tau_2"], [_BLUE, _ORANGE]),
    "signals/saturated": rr.SeriesLines(
        names=["saturated"], colors=[_RED], interpolation_mode=_STEP
    ),
    "trials/active": rr.SeriesLines(names=["in trial"], colors=[_GREY], interpolation_mode=_STEP),
    DERIVED: rr.SeriesLines(names=["|f|", "|e|"], colors=[_BLACK, _BLACK], widths=[2.0, 2.0]),
    LIMITS: rr.SeriesLines(
        names=["+F", "-F", "+F/K", "-F/K", "+F_tau", "-F_tau"],
        colors=[_LIMIT] * 6,
        interpolation_mode=_STEP,
    ),
}
_TAU_STYLES = ("signals/tau",)
_PLOT_ONLY = ("derived/", "limits", "workspace")
_PATHS = ("p", "p_s", "p_d")


# -- helpers --------------------------------------------------------------------


def _limits(settings: Mapping[str, object]) -> tuple[float, ...]:
    """(F, -F, F/K, -F/K, F_tau, -F_tau) for the plots; NaN where there is no such limit."""

    def num(key: str) -> float:
        try:
            x = float(settings.get(key))  # type: ignore[arg-type]
        except (TypeError, ValueError):
            return math.nan
        return x if math.isfinite(x) and x > 0 else math.nan

    F, K, F_tau = num("F"), num("K"), num("F_tau")
    if settings.get("controller") in ("tl_psmc", "none"):
        F = math.nan  # the torque-limited law limits joint torques, not the force
    return F, -F, F / K, -F / K, F_tau, -F_tau


def _infer_has_tau(settings: Mapping[str, object]) -> bool | None:
    """Linkage devices (device "A", torque-limited PSMC) log joint torques."""
    if settings.get("controller") == "tl_psmc" or settings.get("device") == "A":
        return True
    if settings.get("device") == "B":
        return False
    return None


def _any_values(values: Mapping[str, object]) -> dict[str, object]:
    """Scalars and strings as they are; anything else as JSON text; None dropped."""
    out: dict[str, object] = {}
    for k, v in values.items():
        if v is None:
            continue
        if isinstance(v, bool | int | float | str):
            out[k] = v
        elif isinstance(v, np.generic):
            out[k] = v.item()
        else:
            out[k] = json.dumps(v, default=str)
    return out


def _fmt(v: object) -> str:
    return f"{v:.6g}" if isinstance(v, float) else str(v)


def _settings_markdown(settings: Mapping[str, object]) -> str:
    rows = "\n".join(f"| {k} | {_fmt(v)} |" for k, v in settings.items())
    return f"### Session settings\n\n| setting | value |\n|---|---|\n{rows}\n"


def _url_host(host: str) -> str:
    return f"[{host}]" if ":" in host else host


def free_port(host: str = "127.0.0.1") -> int:
    """A TCP port that is free on host right now (the OS picks it)."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as s:
        s.bind((host, 0))
        return int(s.getsockname()[1])


# -- viewer processes -----------------------------------------------------------


def rerun_executable() -> str:
    """The `rerun` executable of the installed rerun-sdk wheel."""
    try:
        import rerun_cli

        exe = Path(rerun_cli.__file__).parent / "rerun"
        if exe.is_file():
            return str(exe)
    except ImportError:
        pass
    found = shutil.which("rerun")
    if found is None:
        raise RuntimeError("the rerun executable was not found (is rerun-sdk installed?)")
    return found


def has_display() -> bool:
    """True when a native window can open (X11 or Wayland)."""
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


class ViewerProcess:
    """A `rerun` viewer subprocess (web or native) that this process started."""

    def __init__(self, args: list[str], *, url: str | None = None, quiet: bool = True) -> None:
        env = {**os.environ, "BROWSER": "true"}  # never open a browser tab by itself
        out = subprocess.DEVNULL if quiet else None
        self.args = args
        self.url = url
        self.proc = subprocess.Popen(
            [rerun_executable(), *args], stdout=out, stderr=out, env=env, stdin=subprocess.DEVNULL
        )

    def url_for(self, grpc_uri: str | None) -> str:
        """This web viewer's address, opening the given gRPC stream."""
        if grpc_uri is None or self.url is None:
            return self.url or ""
        return f"{self.url}/?url={urllib.parse.quote(grpc_uri, safe='')}"

    def running(self) -> bool:
        return self.proc.poll() is None

    def wait(self) -> int:
        return self.proc.wait()

    def stop(self, timeout: float = 5.0) -> None:
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()


def start_web_viewer(
    *,
    host: str = "127.0.0.1",
    web_port: int = 0,
    extra: list[str] | None = None,
    quiet: bool = True,
) -> ViewerProcess:
    """rerun's web viewer (from the wheel) over HTTP on host:web_port."""
    port = web_port or free_port(host)
    args = ["--web-viewer", "--bind", host, "--web-viewer-port", str(port), *(extra or [])]
    return ViewerProcess(args, url=f"http://{_url_host(host)}:{port}", quiet=quiet)


def start_native_viewer(
    grpc_uri: str | None, *, memory_limit: str = DEFAULT_VIEWER_MEMORY_LIMIT
) -> ViewerProcess | None:
    """A native viewer window reading the given gRPC stream; None (and a warning
    naming the stream to connect to) when there is no display."""
    if not has_display():
        log.warning("no display (DISPLAY / WAYLAND_DISPLAY unset): not opening a rerun viewer; "
                    "connect one with: rerun %s", grpc_uri)  # fmt: skip
        return None
    args = ["--bind", "127.0.0.1", "--memory-limit", memory_limit]
    return ViewerProcess([*args, *([grpc_uri] if grpc_uri else [])])


_shared: dict[tuple[str, int], ViewerProcess] = {}
_shared_lock = threading.Lock()


def shared_web_viewer(*, host: str = "127.0.0.1", web_port: int = 0) -> ViewerProcess:
    """One web viewer per process and address: every session links to it with its own
    `?url=` (its gRPC stream). Stopped when the process exits."""
    with _shared_lock:
        key = (host, web_port)
        viewer = _shared.get(key)
        if viewer is None or not viewer.running():
            viewer = start_web_viewer(host=host, web_port=web_port)
            _shared[key] = viewer
        return viewer


@atexit.register
def stop_shared_web_viewers() -> None:
    """Stop the web viewers started by `shared_web_viewer` (also done at exit)."""
    with _shared_lock:
        viewers = list(_shared.values())
        _shared.clear()
    for viewer in viewers:
        viewer.stop()
