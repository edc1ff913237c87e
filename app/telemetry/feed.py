"""Telemetry glue to sessions, worlds and the server: what to record and when.

`settings_of` turns a world into the settings logged under `session`;
`recorder_for_world` opens a `Telemetry` for a world; a `WorldFeed` is the
session listener that forwards samples, setting changes and trials;
`record_session` records a running session from now on (a Record toggle);
`attach_to_server` gives every browser tab of `serve --record / --rerun` its own
recording.
"""

from __future__ import annotations

import itertools
import logging
import os
import threading
import time
from collections.abc import Callable
from pathlib import Path

from app.telemetry.recorder import Telemetry
from app.telemetry.sinks import open_telemetry
from app.telemetry.viewer import TabLinks
from scenes.sample import Sample

log = logging.getLogger(__name__)


def settings_of(world: object, scene: str = "") -> dict[str, object]:
    """The session settings of a `World` as logged under `session`:
    device, controller, K, B, H, F or F_tau, T, scene, setting (name)."""
    setting = world.setting
    d = setting.as_dict()
    out: dict[str, object] = {
        "device": world.device.name,
        "setting": d.pop("name"),
        "controller": d.pop("controller"),
    }
    limit = setting.law.limit or "F"
    for key in ("K", "B", "H", limit, "T"):
        out[key] = float(d[key])
    for key, value in setting.extra:  # a plug-in law's own parameters
        out[key] = float(value)
    out["joints"] = int(world.device.joints)
    out["task"] = world.task.kind
    out["scene"] = scene
    return out


def recorder_for_world(
    world: object, path: str | os.PathLike[str] | None = None, scene: str = "", **kw: object
) -> Telemetry:
    """A Telemetry for a world's session (its settings logged), recording to path.

    Keyword arguments go to `open_telemetry` (live=..., flush_interval_s=...)."""
    has_tau = world.device.has_joints
    return open_telemetry(record=path, settings=settings_of(world, scene), has_tau=has_tau, **kw)


class WorldFeed:
    """A session listener: `session.add_listener(WorldFeed(tel, get_world, scene))`.

    Called on the batch's thread with each batch of samples, it forwards them
    and, by looking at the world (safe there: that thread owns it), logs
    setting changes (at the batch's first sample) and trial starts and ends.
    While the world runs a protocol (Take part), and in the batch it ends in, the
    telemetry is blind (`Telemetry.blind`): a live viewer sees nothing of the run,
    the file everything.
    """

    def __init__(self, telemetry: Telemetry, get_world, scene: str = "") -> None:
        self.telemetry = telemetry
        self.get_world = get_world
        self.scene = scene
        self._world = None
        self._setting = None
        self._results = None  # (task, number of results seen)
        self._running = False
        self._protocol = False  # a protocol ran at the end of the last batch

    def __call__(self, samples: list[Sample]) -> None:
        if not samples:
            return
        tel, world = self.telemetry, self.get_world()
        protocol = protocol_running(world)
        tel.blind(protocol or self._protocol)  # the batch a run ends in holds its samples
        self._protocol = protocol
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
            if task.target is not None:
                info["target"] = task.target
            tel.trials.start(task.t_beep, **info)
        new = results[self._results[1] :]
        for result in new:
            tel.trials.log(result)
        if self._running and not running and not new:
            tel.trials.abort(samples[-1].t)  # reset or scene change mid-trial
        self._results = (task, len(results))
        self._running = running


def protocol_running(world: object) -> bool:
    """Whether the world runs a protocol now (app/realtime/protocol.py: its setting hidden)."""
    run = world.protocol
    return run is not None and run.status == "running"


def recording_path(folder: str | os.PathLike[str], label: str = "session") -> Path:
    """A new timestamped `.rrd` path in folder: `<label>-YYYYmmdd-HHMMSS[-n].rrd`."""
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
    """Start recording a (running) `Session` to path now, e.g. from a
    Record toggle; returns `stop()`, which detaches, closes the file and returns
    its path. Keyword arguments go to `open_telemetry` (live=..., plots=...)."""
    settings, joints = session.call(lambda w: (settings_of(w, scene), w.device.has_joints))
    kw.setdefault("flush_interval_s", 0.15)
    tel = open_telemetry(record=path, settings=settings, has_tau=joints, **kw)
    feed = WorldFeed(tel, lambda: session.world, scene=scene)
    session.add_listener(feed)

    def stop() -> Path:
        session.remove_listener(feed)
        tel.close()
        return Path(path)

    return stop


_NOT_ON_NETWORK = (
    "Live plots in rerun: not offered on a classroom network (the rerun viewer "
    "has no join token); use Record and `haptic-guide review` instead."
)


def _live_mode(server: object, rerun: str) -> tuple[str, str | None]:
    """`--rerun` as a live mode, and the note for the tab when it is refused."""
    live = {"web": "web", "spawn": "spawn", "off": "off"}[rerun]
    if live != "off" and not server.loopback:
        # rerun's viewer and gRPC server have no join token or Origin check: never
        # open them to the network, and never link a student to their own 127.0.0.1.
        return "off", _NOT_ON_NETWORK
    return live, None


class _TabRecorders:
    """One Telemetry per browser tab: PATH.rrd for the first, PATH-2.rrd, ... after."""

    def __init__(
        self, server: object, base: Path | None, live: str, note: str | None, interval: float
    ) -> None:
        self._server, self._base, self._live, self._note = server, base, live, note
        self._interval = interval
        self._lock = threading.Lock()
        self._open: dict[int, Telemetry] = {}
        self._counter = itertools.count(1)

    def _path(self) -> Path | None:
        with self._lock:
            n = next(self._counter)
        base = self._base
        if base is None:
            return None
        return base if n == 1 else base.with_name(f"{base.stem}-{n}{base.suffix}")

    def on_session(self, tab: object) -> TabLinks:
        """Record this new tab's session; returns what the tab shows of the viewer."""
        path = self._path()
        session = tab.session
        server = self._server
        scene = f"{server.device}/{server.task}"
        tel = recorder_for_world(
            session.world, path=path, scene=scene, live=self._live, flush_interval_s=self._interval
        )
        session.add_listener(WorldFeed(tel, lambda: session.world, scene=scene))
        with self._lock:
            self._open[id(tab)] = tel
        where = ", ".join(x for x in (str(path) if path else "", tel.viewer_url or "") if x)
        log.info("tab %s: telemetry %s", tab.client.client_id, where)
        ready = None
        if tel.viewer is not None and tel.viewer_url:
            ready = tel.viewer.wait_ready  # the link only once the viewer answers
        return TabLinks(tel.viewer_url, ready, self._note)

    def on_close(self, tab: object) -> None:
        with self._lock:
            tel = self._open.pop(id(tab), None)
        if tel is not None:
            tel.close()

    def close_all(self) -> None:
        with self._lock:
            tels = list(self._open.values())
            self._open.clear()
        for tel in tels:
            tel.close()


def attach_to_server(
    server: object, args: object, *, flush_interval_s: float = 0.15
) -> Callable[[], None] | None:
    """`serve --record PATH.rrd --rerun web|spawn|off`: one Telemetry per browser tab.

    `args`: `record` (a path or None) and `rerun` ("web", "spawn", "off" or None).
    Adds a session hook (a `WorldFeed` listener on the tab's session; it returns
    the tab's `TabLinks`, the web viewer's link with --rerun web) and a close hook
    (closes that tab's Telemetry) to the server. The first tab records to
    PATH.rrd, later tabs to PATH-2.rrd, PATH-3.rrd, ... Returns a function that
    closes every recording (for Ctrl-C / SIGTERM), or None when neither option
    is given.
    """
    record, rerun = args.record, args.rerun or "off"
    if record is None and rerun == "off":
        return None
    live, note = _live_mode(server, rerun)
    if record is None and live == "off":
        server.session_hooks.append(lambda tab: TabLinks(note=note))
        return lambda: None
    base = Path(record) if record is not None else None
    tabs = _TabRecorders(server, base, live, note, flush_interval_s)
    server.session_hooks.append(tabs.on_session)
    server.close_hooks.append(tabs.on_close)
    return tabs.close_all
