"""`haptic-guide serve`: the interactive web demonstrator (Contract 2).

    haptic-guide serve [--host 127.0.0.1] [--port 8080|0|auto] [--scene NAME]
                       [--setting C2] [--record PATH.rrd] [--rerun web|spawn|off]
                       [--recordings DIR] [--token TOKEN] [--max-sessions N]
                       [--max-sessions-per-address N] [--idle-pause S] [--idle-timeout S]
                       [--max-recording-mb MB] [--recordings-budget-mb MB]

One viser server; every browser tab is a client with its own `Session` (a
world stepped in real time on its own thread), its own scene and GUI
(`app.web.page.Page`) and a refresh thread that redraws the page at `REFRESH_HZ`.
A tab that closes stops its threads and frees its world. An error in one
tab's session or page is logged and shown in that tab only.

`session_hooks` are called with every new `TabApp` (and `close_hooks` when it
goes): the telemetry layer attaches its recorder there (`--record`,
`--rerun`). The page's Record toggle is each tab's own `app.web.tab_record.TabRecorder`:
tab n writes `tabN-YYYYmmdd-HHMMSS.rrd` files to `--recordings DIR` (default
`recordings/` in the current folder, created on first use); a tab that closes
closes its file.

The front door (`app.web.front_door`) refuses requests from other origins and, on a
non-loopback `--host` (or with `--token`), without the join token. Sessions are
bounded (`app.web.capacity`): a tab over `--max-sessions` or the per-address limit
gets a "server full" message and no session; a session without input pauses
after `--idle-pause` s and is freed after `--idle-timeout` s (the tab can start
a fresh one). A taken `--port` is an error (exit 2) unless `--port 0` / `auto`.
"""

from __future__ import annotations

import asyncio
import itertools
import logging
import os
import sys
import threading
import time
import traceback
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from app.web.capacity import (
    Limits,
    minutes,
)
from app.web.tab_record import DEFAULT_BUDGET_BYTES, DEFAULT_MAX_BYTES

if TYPE_CHECKING:  # viser is imported when serving, not when the CLI parses arguments
    import viser

log = logging.getLogger(__name__)

REFRESH_HZ = 30.0  # page redraws per second
SWITCH_INTERVAL = 0.001  # GIL switch interval while serving, s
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
DEFAULT_RECORDINGS = "recordings"  # the Record toggle's folder, under the current directory
HOUSEKEEPING_PERIOD = 1.0  # wall time between idle checks, s


class TabApp:
    """One browser tab: session thread + page + refresh thread."""

    def __init__(
        self,
        client: viser.ClientHandle,
        device: str,
        task: str,
        setting: str,
        seed: int = 0,
        recordings: str | os.PathLike[str] | None = DEFAULT_RECORDINGS,
        number: int = 1,
        *,
        max_recording_bytes: int = DEFAULT_MAX_BYTES,
        recordings_budget_bytes: int = DEFAULT_BUDGET_BYTES,
    ) -> None:
        from app.realtime.session import Session
        from app.realtime.world_view import build_world, view_of
        from app.web.page import Page
        from app.web.tab_record import TabRecorder

        self.client = client
        self.session = Session(
            build_world(device, task, setting, seed),
            view=view_of,
            name=f"session-{client.client_id}",
        )
        self.page = Page(client, self.session)
        self.recorder: TabRecorder | None = None
        if recordings is not None:
            self.recorder = TabRecorder(
                self.session,
                recordings,
                f"tab{number}",
                scene=self._scene,
                on_status=self.page.show_recording,
                on_error=self.page.record_failed,
                on_capped=self.page.record_stopped,
                max_bytes=max_recording_bytes,
                budget_bytes=recordings_budget_bytes,
            )
            self.page.on_record = self.recorder.want
        self._stop = threading.Event()
        self._thread = threading.Thread(
            target=self._refresh_loop, name=f"refresh-{client.client_id}", daemon=True
        )
        self.refresh_errors = 0
        self.on_error: Callable[[str], None] | None = None  # called with each traceback
        self.idle_paused = False  # paused by the idle timeout (not by the Pause box)
        self.page.on_input = self._wake

    def start(self) -> TabApp:
        url = getattr(self, "rerun_url", None)  # set by the telemetry hook, if any
        ready = getattr(self, "rerun_ready", None)  # waits for the viewer to answer
        note = getattr(self, "rerun_note", None)  # why there is no link
        if url and ready is not None:
            threading.Thread(target=self._link_when_ready, args=(url, ready), daemon=True).start()
        elif url:
            self.page.show_link("Live plots in rerun", url)
        elif note:
            self.page.show_note(note)
        self.session.start()
        self._thread.start()
        return self

    def _link_when_ready(self, url: str, ready: Callable[[], str | None]) -> None:
        """Show the rerun link once the viewer answers, else one line why not."""
        why = ready()
        if why is None:
            self.page.show_link("Live plots in rerun", url)
        else:
            self.page.show_note(f"Live plots in rerun: not available ({why})")

    def idle_check(self, now: float, limits: Limits) -> str:
        """Pause after `limits.idle_pause_s` without input; returns the idle state
        ("active", "paused" or "free": the server then frees the tab)."""
        idle = now - self.page.last_input
        state = limits.idle_state(idle)
        if state == "paused" and not self.idle_paused:
            self.idle_paused = True
            self.session.pause(True)
            self.page.show_note(
                f"**Paused:** no input for {minutes(limits.idle_pause_s)}. Any input resumes"
                + (f"; after {minutes(limits.idle_free_s)} the session is freed." if
                   limits.idle_free_s else ".")
            )  # fmt: skip
        return state

    def _wake(self) -> None:
        """Input arrived: undo an idle pause (the Pause box keeps its own say)."""
        if self.idle_paused:
            self.idle_paused = False
            self.session.pause(bool(self.page.gui_pause.value))
            self.page.show_note("Resumed.")

    def _scene(self) -> str:
        """The scene logged with a recording: the tab's device/task as of now."""
        v = self.session.snapshot().view
        return f"{v.device}/{v.task}" if v is not None else ""

    def close(self) -> None:
        self._stop.set()
        if self.recorder is not None:
            self.recorder.close()  # the file is complete before the session stops
        self.page.close()
        self.session.stop()
        if self._thread.is_alive() and self._thread is not threading.current_thread():
            self._thread.join(2.0)

    def _refresh_loop(self) -> None:
        period = 1.0 / REFRESH_HZ
        next_t = time.perf_counter()
        while not self._stop.is_set():
            try:
                self.page.refresh(self.session.snapshot(), time.perf_counter())
            except Exception:  # one tab's page error never stops the others
                self.refresh_errors += 1
                if self.on_error is not None:
                    self.on_error(traceback.format_exc())
                if self.refresh_errors <= 3:
                    log.exception("tab %s: refresh failed", self.client.client_id)
            next_t += period
            delay = next_t - time.perf_counter()
            if delay < 0:
                next_t = time.perf_counter()
            else:
                self._stop.wait(delay)


class DemoServer:
    """The viser server and its tabs. `stop()` closes everything.

    port 0: a free port picked by the OS; a taken port raises
    `app.web.front_door.PortInUse` unless next_free_port. token: the join token
    (None: none needed on loopback; a random one is made for a non-loopback
    host). limits: sessions in all, per address, idle pause / free.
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
    ) -> None:
        from app.realtime.world_view import build_world, view_of
        from app.web.front_door import FrontDoor, is_loopback, new_token, start_viser
        from app.web.workspace import CAMERA_FOV, camera_height, workspace_frame
        from scenes.presets import experiment_for, get_setting

        if scene not in SCENES:
            raise ValueError(f"unknown scene {scene!r}; choose one of {tuple(SCENES)}")
        self.device, self.task = SCENES[scene]
        get_setting(self.device, setting, experiment_for(self.device, self.task))  # validate
        self.setting = setting
        self.limits = limits or Limits()
        for name, n in (("max_recording_bytes", max_recording_bytes),
                        ("recordings_budget_bytes", recordings_budget_bytes)):  # fmt: skip
            if not (isinstance(n, int) and n > 0):
                raise ValueError(f"{name} must be > 0 bytes, got {n!r}")
        self.max_recording_bytes = max_recording_bytes
        self.recordings_budget_bytes = recordings_budget_bytes
        # The Record toggle's folder (None: no toggle), fixed now against the current folder.
        self.recordings = Path(recordings).expanduser().absolute() if recordings else None
        self._tab_numbers = itertools.count(1)
        # The session threads must get the GIL within ~1 ms of waking, also
        # while a page refresh or a viser callback runs (default: 5 ms).
        sys.setswitchinterval(min(sys.getswitchinterval(), SWITCH_INTERVAL))
        # A tab that closes mid-refresh gets one last frame queued on its dead
        # connection; viser warns, nothing is wrong.
        warnings.filterwarnings("ignore", message="Queued a .* on a closed connection")
        quiet_bad_messages()
        self.tabs: dict[int, TabApp] = {}
        self.addresses: dict[int, str | None] = {}  # client id -> address, per admitted session
        self.refused: dict[int, str] = {}  # client id -> why it got no session
        self.freed: dict[int, viser.GuiButtonHandle] = {}  # freed tab -> its "fresh session" button
        self.errors: list[str] = []  # page refresh tracebacks of all tabs (for tests)
        self.session_hooks: list[Callable[[TabApp], None]] = []
        self.close_hooks: list[Callable[[TabApp], None]] = []
        self._lock = threading.Lock()
        self._closing: set[int] = set()  # tabs being closed
        self.loopback = is_loopback(host)
        if token is None and not self.loopback:
            token = new_token()
        self.door = FrontDoor(host, token)
        self.viser = start_viser(
            self.door, port, next_free_port=next_free_port, label="haptic-guide", verbose=verbose
        )
        self.viser.scene.configure_environment_map(None)
        (cx, cy), extent = workspace_frame(view_of(build_world(self.device, self.task, setting)))
        cam = self.viser.initial_camera  # straight down on the first world of every tab
        cam.up = (0.0, 1.0, 0.0)
        cam.fov = CAMERA_FOV
        cam.position = (cx, cy, camera_height(extent))
        cam.look_at = (cx, cy, 0.0)
        self.viser.on_client_connect(self._on_connect)
        self.viser.on_client_disconnect(self._disconnect)
        self._stopping = threading.Event()
        self._housekeeper = threading.Thread(target=self._housekeeping, daemon=True)
        self._housekeeper.start()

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
        import socket

        from app.telemetry.viewer import url_host

        host = self.viser.get_host()
        if host in ("0.0.0.0", "::", ""):
            host = socket.gethostname()
        base = f"http://{url_host(host)}:{self.port}"
        return f"{base}/?token={self.token}" if self.token else base

    @property
    def local_url(self) -> str:
        """The address on this machine (loopback for wildcard binds), with the token."""
        from app.telemetry.viewer import url_host

        host = self.viser.get_host()
        host = {"0.0.0.0": "127.0.0.1", "::": "::1", "": "127.0.0.1"}.get(host, host)
        base = f"http://{url_host(host)}:{self.port}"
        return f"{base}/?token={self.token}" if self.token else base

    async def _on_connect(self, client: viser.ClientHandle) -> None:
        """viser's connect callback, on its event loop: note the websocket's address
        (the front door's `CONNECTION`), then admit the tab on a worker thread."""
        from app.web.front_door import CONNECTION

        peer = getattr(CONNECTION.get(), "remote_address", None)
        address = str(peer[0]) if peer else None
        asyncio.get_running_loop().run_in_executor(None, self._connect, client, address)

    def _connect(self, client: viser.ClientHandle, address: str | None = None) -> None:
        cid = client.client_id
        with self._lock:
            reason = self.limits.refusal(address, self.addresses.values())
            if reason is None:
                self.addresses[cid] = address  # the slot is taken from now on
            else:
                self.refused[cid] = reason
        if reason is not None:
            log.warning("tab %s from %s: no session: %s", cid, address, reason)
            _tell(client, f"**{reason[0].upper()}{reason[1:]}.** This tab gets no session; "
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
            )
            tab.on_error = self.errors.append
            with self._lock:
                self.tabs[cid] = tab
            for hook in self.session_hooks:
                hook(tab)
            tab.start()
        except Exception:
            with self._lock:
                self.addresses.pop(cid, None)
            log.exception("tab %s: could not start a session", cid)

    def _disconnect(self, client: viser.ClientHandle) -> None:
        with self._lock:
            self.refused.pop(client.client_id, None)
            self.freed.pop(client.client_id, None)
        self._close_tab(client.client_id)

    def _close_tab(self, cid: int) -> TabApp | None:
        """Close a tab's session; it leaves `tabs` (and frees its slot) once closed."""
        with self._lock:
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
            with self._lock:
                self.tabs.pop(cid, None)
                self.addresses.pop(cid, None)
                self._closing.discard(cid)
        return tab

    def _housekeeping(self) -> None:
        """Every second: pause idle sessions, free those idle for too long."""
        while not self._stopping.wait(HOUSEKEEPING_PERIOD):
            now = time.monotonic()
            with self._lock:
                tabs = list(self.tabs.items())
            for cid, tab in tabs:
                try:
                    if tab.idle_check(now, self.limits) == "free":
                        self.free(cid)
                except Exception:
                    log.exception("tab %s: idle check failed", cid)

    def free(self, cid: int) -> None:
        """Free a tab's session (idle too long); the tab keeps a button for a fresh one."""
        address = self.addresses.get(cid)
        tab = self._close_tab(cid)
        if tab is None:
            return
        client = tab.client
        log.info("tab %s: session freed after %s without input", cid,
                 minutes(self.limits.idle_free_s))  # fmt: skip
        try:
            client.scene.reset()
            client.gui.reset()
            _tell(client, f"**Session freed:** no input for {minutes(self.limits.idle_free_s)}.")
            button = client.gui.add_button("Start a fresh session", color="green")
        except Exception:  # the tab went away meanwhile
            return
        with self._lock:
            self.freed[cid] = button

        def fresh(_event) -> None:
            with self._lock:
                if self.freed.pop(cid, None) is None:
                    return  # already restarted
            client.gui.reset()
            self._connect(client, address)
            tab = self.tabs.get(cid)
            if tab is not None:
                tab.page.show_note(
                    "A fresh session: the previous one was freed after "
                    f"{minutes(self.limits.idle_free_s)} without input."
                )

        button.on_click(fresh)

    def stop(self) -> None:
        self._stopping.set()
        with self._lock:
            tabs, self.tabs = list(self.tabs.values()), {}
            self.addresses.clear()
        for tab in tabs:
            for hook in self.close_hooks:
                try:
                    hook(tab)
                except Exception:
                    log.exception("close hook failed")
            tab.close()
        self.viser.stop()


def _tell(client: viser.ClientHandle, markdown: str) -> None:
    """A message at the top of a tab that has no session."""
    try:
        client.gui.configure_theme(control_width="medium", show_logo=False)
        client.gui.add_markdown(markdown)
    except Exception:  # the tab went away meanwhile
        log.debug("could not tell tab %s: %s", client.client_id, markdown)


class _OneLine(logging.Filter):
    """Bad client messages: one line each (no traceback), at most one a second."""

    def __init__(self) -> None:
        super().__init__()
        self._last = 0.0
        self._quiet = 0

    def filter(self, record: logging.LogRecord) -> bool:
        if not record.exc_info:
            return True
        exc = record.exc_info[1]
        now = time.monotonic()
        if now - self._last < 1.0:
            self._quiet += 1
            return False
        more = f" (+{self._quiet} more)" if self._quiet else ""
        self._last, self._quiet = now, 0
        record.msg = f"{record.getMessage()}: {type(exc).__name__}: {exc}"[:300] + more
        record.args = ()
        record.exc_info = record.exc_text = None
        return True


_ONE_LINE = _OneLine()


def quiet_bad_messages() -> None:
    """websockets logs each connection a bad message broke with a traceback:
    make it one rate-limited line (idempotent)."""
    for name in ("websockets.server", "websockets"):
        logger = logging.getLogger(name)
        if _ONE_LINE not in logger.filters:
            logger.addFilter(_ONE_LINE)
