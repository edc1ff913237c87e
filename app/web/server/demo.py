"""The interactive web demonstrator that `haptic-guide serve` starts (Contract 2; its
flags, `--law`, `--workers` and `--class` among them: app/cli/serve_args.py).

One viser server; every browser tab is a client with its own `TabApp`: a
`Session` (a world stepped in real time), its own scene and GUI (a `Page`),
redrawn at `REFRESH_HZ`.
A tab that closes stops its threads and frees its world. An error in one
tab's session or page is logged and shown in that tab only.

`session_hooks` are called with every new `TabApp` (and `close_hooks` when it
goes): the telemetry layer attaches its recorder there (`--record`, `--rerun`);
what a hook returns (`TabLinks`, or None) the tab shows. The page's Record
toggle is each tab's own `TabRecorder`: tab n writes
`tabN-YYYYmmdd-HHMMSS.rrd` files to `--recordings DIR` (default `recordings/`
in the current folder, created on first use); a tab that closes closes its file.

The front door refuses requests from other origins and, on a non-loopback
`--host` (or with `--token`), without the join token. Sessions are bounded
(`Limits`, `Seats`; the idle checks of an `IdleKeeper`): a tab over
`--max-sessions` or the per-address limit gets a "server full" message and no
session; a session without input pauses after `--idle-pause` s and is freed
after `--idle-timeout` s (the tab can start a fresh one). A taken `--port` is
an error (exit 2) unless `--port 0` / `auto`.

With a class folder (`--class DIR`, app/lab/class_dir.py) every tab's Take part
runs the class's experiment, and each finished run is pooled there.
"""

from __future__ import annotations

import asyncio
import itertools
import logging
import os
import threading
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from app.telemetry.schema import DEFAULT_MAX_BYTES
from app.web.server.capacity import Limits, Seats
from app.web.server.idle import IdleKeeper, tell
from app.web.server.quiet_log import log_refusal
from app.web.server.startup import quiet_serving, start_page_server
from app.web.server.tab import DEFAULT_RECORDINGS, TabApp
from app.web.server.tab_record import DEFAULT_BUDGET_BYTES, check_bytes

if TYPE_CHECKING:  # viser is imported when serving, not when the CLI parses arguments
    import viser

    from app.telemetry.viewer import TabLinks

log = logging.getLogger(__name__)

# --scene NAME -> (device, task)
SCENES = {
    "positioning": ("B", "positioning"),
    "tracking": ("B", "tracking"),
    "free": ("B", "free"),
    "III": ("B", "positioning"),
    "IV": ("B", "tracking"),
    "I": ("A", "positioning"),
    "II": ("A", "tracking"),
}
DEFAULT_SCENE = "positioning"


class DemoServer:
    """The viser server and its tabs. `stop()` closes everything.

    port 0: a free port picked by the OS; a taken port raises
    `PortInUse` unless next_free_port. token: the join token
    (None: none needed on loopback; a random one is made for a non-loopback
    host). limits: sessions in all, per address, idle pause / free. seats: who
    admits a tab (default: this server alone, under `limits`; a worker's ask the front).
    teacher_token: the class view's (with a class folder and a join token, a random one
    unless given; `FrontDoor.is_teacher`).
    """

    def __init__(
        self,
        host: str = "127.0.0.1",
        port: int = 8080,
        scene: str = DEFAULT_SCENE,
        setting: str = "C2",
        verbose: bool = True,
        recordings: str | os.PathLike[str] | None = DEFAULT_RECORDINGS,
        *,
        token: str | None = None,
        next_free_port: bool = False,
        limits: Limits | None = None,
        max_recording_bytes: int = DEFAULT_MAX_BYTES,
        recordings_budget_bytes: int = DEFAULT_BUDGET_BYTES,
        seats: Seats | None = None,
        class_dir: str | os.PathLike[str] | None = None,
        class_experiment: str | None = None,
        teacher_token: str | None = None,
    ) -> None:
        from app.web.server.gate import FrontDoor, is_loopback, new_token

        self.device, self.task = _scene(scene, setting)
        self.setting = setting
        self.limits = limits or Limits()
        self.seats = seats or Seats(self.limits)
        check_bytes(max_recording_bytes=max_recording_bytes,
                     recordings_budget_bytes=recordings_budget_bytes)  # fmt: skip
        self.max_recording_bytes = max_recording_bytes
        self.recordings_budget_bytes = recordings_budget_bytes
        # The Record toggle's folder (None: no toggle), fixed now against the current folder.
        self.recordings = Path(recordings).expanduser().absolute() if recordings else None
        self._tab_numbers = itertools.count(1)
        self.class_dir = None  # the class's folder (`serve --class DIR`): Take part pools there
        if class_dir is not None:
            from app.lab.class_dir import ClassDir

            self.class_dir = ClassDir(class_dir, class_experiment, max_recording_bytes)
        quiet_serving()
        self.tabs: dict[int, TabApp] = {}
        self.refused: dict[int, str] = {}  # client id -> why it got no session
        self.errors: list[str] = []  # page refresh tracebacks of all tabs (for tests)
        self.session_hooks: list[Callable[[TabApp], TabLinks | None]] = []
        self.close_hooks: list[Callable[[TabApp], None]] = []
        self.lock = threading.Lock()  # guards tabs, refused and idle.freed
        self._closing: set[int] = set()  # tabs being closed
        self.loopback = is_loopback(host)
        if token is None and not self.loopback:
            token = new_token()
        if teacher_token is None and token is not None and class_dir is not None:
            teacher_token = new_token()  # the class view's own: never the students' token
        self.door = FrontDoor(host, token, teacher_token)
        self.viser = start_page_server(
            self.door, port, self.device, self.task, setting,
            next_free_port=next_free_port, verbose=verbose,
        )  # fmt: skip
        self.viser.on_client_connect(self._on_connect)
        self.viser.on_client_disconnect(self._disconnect)
        self.idle = IdleKeeper(self)

    @property
    def addresses(self) -> dict[int, str | None]:
        """Client id -> address, per admitted session (tabs still starting included)."""
        return self.seats.taken

    @property
    def port(self) -> int:
        return self.viser.get_port()

    @property
    def token(self) -> str | None:
        return self.door.token

    @property
    def url(self) -> str:
        """The address to open (with `?token=` when one is needed). For a wildcard
        bind, this machine's host name."""
        from app.web.server.gate import urls

        return urls(self.viser.get_host(), self.port, self.token)[0]

    @property
    def local_url(self) -> str:
        """The address on this machine (loopback for wildcard binds), with the token."""
        from app.web.server.gate import urls

        return urls(self.viser.get_host(), self.port, self.token)[1]

    async def _on_connect(self, client: viser.ClientHandle) -> None:
        """viser's connect callback, on its event loop: note the websocket's address
        (the front door's `CONNECTION`), then admit the tab on a worker thread."""
        from app.web.server.gate import CONNECTION, host_of

        address = host_of(CONNECTION.get())
        asyncio.get_running_loop().run_in_executor(None, self.admit, client, address)

    def admit(self, client: viser.ClientHandle, address: str | None = None) -> None:
        """Give the tab a session, unless the limits refuse it (then it is told why)."""
        cid = client.client_id
        reason = self.seats.take(cid, address)  # the seat is taken from now on
        if reason is not None:
            with self.lock:
                self.refused[cid] = reason
            log_refusal(log, (address,), f"tab {cid}: no session: {reason}", "no session")
            tell(client, f"**{reason[0].upper()}{reason[1:]}.** This tab gets no session; "
                  "close another tab or try again later (reload the page).")  # fmt: skip
            return
        try:
            tab = TabApp(
                client,
                self.device,
                self.task,
                self.setting,
                recordings=self.recordings,
                number=next(self._tab_numbers),
                max_recording_bytes=self.max_recording_bytes,
                recordings_budget_bytes=self.recordings_budget_bytes,
                class_dir=self.class_dir,
            )
            tab.on_error = self.errors.append
            with self.lock:
                self.tabs[cid] = tab
            for hook in self.session_hooks:
                tab.take(hook(tab))
            tab.start()
        except Exception:
            self.seats.free(cid)
            log.exception("tab %s: could not start a session", cid)

    def _disconnect(self, client: viser.ClientHandle) -> None:
        with self.lock:
            self.refused.pop(client.client_id, None)
        self.idle.forget(client.client_id)
        self.close_tab(client.client_id)

    def close_tab(self, cid: int) -> TabApp | None:
        """Close a tab's session; it leaves `tabs` (and frees its slot) once closed."""
        with self.lock:
            tab = self.tabs.get(cid)
            if tab is None or cid in self._closing:
                return None
            self._closing.add(cid)
        try:
            for hook in self.close_hooks:
                try:
                    hook(tab)
                except Exception:
                    log.exception("tab %s: close hook failed", cid)
            tab.close()
        finally:
            with self.lock:
                self.tabs.pop(cid, None)
                self._closing.discard(cid)
            self.seats.free(cid)
        return tab

    @property
    def freed(self) -> dict:
        """Freed tab -> its "Start a fresh session" button."""
        return self.idle.freed

    def stop(self) -> None:
        self.idle.stop()
        with self.lock:
            tabs, self.tabs = list(self.tabs.values()), {}
        for cid in list(self.seats.taken):
            self.seats.free(cid)
        for tab in tabs:
            for hook in self.close_hooks:
                try:
                    hook(tab)
                except Exception:
                    log.exception("close hook failed")
            tab.close()
        if self.class_dir is not None:
            self.class_dir.close()  # the runs that finished are written before we go
        self.viser.stop()


def _scene(scene: str, setting: str) -> tuple[str, str]:
    """--scene NAME -> (device, task), with the setting checked against it."""
    from scenes.presets import experiment_for, get_setting

    if scene not in SCENES:
        raise ValueError(f"unknown scene {scene!r}; choose one of {tuple(SCENES)}")
    device, task = SCENES[scene]
    get_setting(device, setting, experiment_for(device, task))  # validate
    return device, task
