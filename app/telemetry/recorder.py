"""Rerun telemetry: one session's signals, settings and trials, buffered and sent.

What a recording holds is `app.telemetry.schema` (Contract 3); the teaching extras and
the series styles are `app.telemetry.plots`; the sinks and viewers are opened by
`app.telemetry.sinks.open_telemetry`; the glue to worlds, sessions and the server is
`app.telemetry.feed`.

A `Telemetry` sends to its streams (one private `rr.RecordingStream` per sink,
never rerun's global one: several sessions share a server process). Samples are
buffered and sent in batches with `send_columns`; nothing is logged per step.
"""

from __future__ import annotations

import logging
import math
import threading
from collections.abc import Iterable, Mapping, Sequence

import numpy as np
import rerun as rr

from app.telemetry.blueprint import make_blueprint
from app.telemetry.entries import infer_has_tau, settings_changes, settings_entry
from app.telemetry.plots import NO_LIMITS, STYLES, limits_of, styles
from app.telemetry.schema import COLUMN, TAU, TAU_COLUMNS, sim_time_ns
from app.telemetry.streams import Stream
from app.telemetry.timeline import Timeline
from app.telemetry.trials import TrialMarks, trial_entries
from app.telemetry.viewer import ViewerProcess
from scenes.sample import FIELDS, Sample

log = logging.getLogger(__name__)

MAX_BUFFER_ROWS = 16000  # with a flusher thread: send inline only past 10 s at 1600 Hz

_T = COLUMN["t"]


def check_flush_interval(flush_interval_s: float | None) -> None:
    """ValueError unless the flush interval is > 0 s (or None)."""
    if flush_interval_s is not None and not (0 < flush_interval_s < math.inf):
        raise ValueError(f"flush_interval_s must be > 0 s or None, got {flush_interval_s!r}")


class Telemetry:
    """One session's telemetry: buffers samples and sends them to its streams.

    streams: the `app.telemetry.streams.Stream`s to send to, live first, then the
    file (`open_telemetry` opens them); none: silent (a RecordingStream without a
    sink would keep everything in memory). grpc_uri, viewer, viewer_url: where the
    live stream can be watched, kept for the page.

    Feed samples with `extend` (Samples or an array of them) from the session
    thread; each stream sends them in batches of its own size. With
    `flush_interval_s` a flusher thread sends what is due that often and the
    callers only buffer. `flush()` and `close()` send everything.
    settings: logged at once (see `log_settings`). has_tau: whether joint torques
    are logged (None: as the settings say, else the first samples tell).
    plots=False logs the schema only (no |f|, |e|, limits, workspace); blueprint
    sends the teaching layout. Trials are marked through `trials`
    (`app.telemetry.trials.TrialMarks`). `log_settings` and `trials` may be used
    from any thread. `blind(True)` keeps everything from the live streams (a viewer
    watching) while the file gets it all: a protocol's setting stays hidden.
    """

    def __init__(
        self,
        streams: Sequence[Stream] = (),
        *,
        settings: Mapping[str, object] | None = None,
        has_tau: bool | None = None,
        plots: bool = True,
        blueprint: bool = True,
        flush_interval_s: float | None = None,
        grpc_uri: str | None = None,
        viewer: ViewerProcess | None = None,
        viewer_url: str | None = None,
    ) -> None:
        check_flush_interval(flush_interval_s)
        self.grpc_uri, self.viewer, self.viewer_url = grpc_uri, viewer, viewer_url
        self._streams = list(streams)
        self.enabled = bool(self._streams)
        self._plots = bool(plots)
        self._has_tau = has_tau if has_tau is not None else infer_has_tau(settings or {})
        self._lock = threading.RLock()
        self._buf: list[Sample] = []
        self._settings: dict[str, object] | None = None
        self._limits = NO_LIMITS
        self._time = Timeline()
        self._closed = False
        self._blind = False  # the live streams get nothing (see `blind`)
        self._live_settings: dict[str, object] | None = None  # as the live streams last saw them
        self.trials = TrialMarks(self._lock, self._mark_trial)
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
        self._stop_flusher = threading.Event()
        self._flusher = self._start_flusher(flush_interval_s) if self.enabled else None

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

    def extend(self, samples: Iterable[Sample] | np.ndarray) -> None:
        """Buffer samples: `Sample`s (e.g. the result of `world.run(n)`) or an array of
        them (n, len(FIELDS)) as `samples_to_array` stacks them. What is due is sent
        every few hundred samples."""
        if isinstance(samples, np.ndarray):
            self._extend_array(samples)
            return
        with self._lock:
            self._buf.extend(samples)
            if len(self._buf) >= self._buffer_rows:
                self._send_due(force=False)

    def _extend_array(self, array: np.ndarray) -> None:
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
            self._time.rebase(t, float((self._settings or {}).get("T", 1e-3)))

    def _start_flusher(self, interval: float | None) -> threading.Thread | None:
        if interval is None:
            return None
        flusher = threading.Thread(
            target=self._flush_loop, args=(interval,), name="telemetry", daemon=True
        )
        flusher.start()
        return flusher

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
        self._time.last_ns = self._time.ns(a[-1, _T])
        for s in self._open_streams():
            s.queue(a)

    def _send_due(self, *, force: bool) -> None:
        """Send each stream's pending samples if its batch is full (or force)."""
        self._take_buffer()
        for s in self._streams:
            a = s.take_due(force=force)
            if a is not None:
                self._send(s, a)

    def _send(self, s: Stream, a: np.ndarray) -> None:
        ns = sim_time_ns(a[:, _T]) + self._time.offset_ns
        times = s.send_signals(a, ns)
        if self._has_tau is None:
            self._has_tau = bool(np.isfinite(a[:, TAU_COLUMNS]).any())
            if self._has_tau:
                self._log(TAU, STYLES[TAU])
        limits = self._limits if self._plots else None
        s.send_rest(a, ns, times, tau=self._has_tau, limits=limits)

    def _log(self, path: str, *parts: object, t_ns: int | None = None) -> None:
        """rr.log to every open stream: static when t_ns is None, else at sim time t_ns."""
        for s in self._open_streams():
            s.log(path, *parts, t_ns=t_ns)

    def _open_streams(self) -> list[Stream]:
        """The streams that get what is logged now: all but the live ones while blind."""
        return [s for s in self._streams if not (self._blind and s.live)]

    # -- blind while a protocol runs -------------------------------------------

    def blind(self, on: bool) -> None:
        """While on, the live streams get nothing (no samples, settings, limits or trial
        marks); the file still gets everything. Turned off, the live streams are told
        the settings as they are now, if they changed meanwhile (at the newest sample)."""
        with self._lock:
            if bool(on) == self._blind or self._closed or not self.enabled:
                return
            self._send_due(force=True)  # what is queued came before the switch
            self._blind = bool(on)
            new, old = self._settings, self._live_settings
            if self._blind or new is None or new == old:
                return
            path, parts = settings_entry(old, new, settings_changes(old, new))
            t_ns = None if old is None else (self._time.last_ns or 0)
            for s in self._streams:
                if s.live:
                    s.log(path, *parts, t_ns=t_ns)
            self._live_settings = new

    # -- settings and trial marks -----------------------------------------------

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
            if not self._blind:
                self._live_settings = settings
            path, parts = settings_entry(old, settings, changed)
            if old is None:
                self._log(path, *parts)
                return
            if t is not None:
                t_ns = self._time.ns(t)
            else:
                t_ns = self._time.last_ns if self._time.last_ns is not None else 0
            self._log(path, *parts, t_ns=t_ns)
            if self._plots:
                for s in self._open_streams():
                    if s.plots.limits_sent:
                        s.plots.send_limits(np.array([t_ns], dtype=np.int64), self._limits)

    def _mark_trial(self, t: float, event: str, trial: int | str, info: dict) -> None:
        """How `trials` writes a mark: at sim time t (s), on every stream."""
        if self._closed or not self.enabled:
            return
        t_ns = self._time.ns(t)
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
