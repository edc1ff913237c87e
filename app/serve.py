"""`haptic-guide serve`: the interactive web demonstrator (Contract 2).

    haptic-guide serve [--host 127.0.0.1] [--port 8080] [--scene NAME]
                       [--setting C2] [--record PATH.rrd] [--rerun web|spawn|off]
                       [--recordings DIR]

One viser server; every browser tab is a client with its own `Session` (a
world stepped in real time on its own thread), its own scene and GUI
(`app.ui.Page`) and a refresh thread that redraws the page at `REFRESH_HZ`.
A tab that closes stops its threads and frees its world. An error in one
tab's session or page is logged and shown in that tab only.

`session_hooks` are called with every new `TabApp` (and `close_hooks` when it
goes): the telemetry layer attaches its recorder there (`--record`,
`--rerun`). The page's Record toggle is each tab's own `app.tab_record.TabRecorder`:
tab n writes `tabN-YYYYmmdd-HHMMSS.rrd` files to `--recordings DIR` (default
`recordings/` in the current folder, created on first use); a tab that closes
closes its file.
"""

from __future__ import annotations

import argparse
import itertools
import logging
import os
import signal
import sys
import threading
import time
import traceback
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from app.paths import recordings_dir, rrd_output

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
    ) -> None:
        from app.session import Session
        from app.tab_record import TabRecorder
        from app.ui import Page
        from app.world_view import build_world, view_of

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
            )
            self.page.on_record = self.recorder.want
        self._stop = threading.Event()
        self._thread = threading.Thread(
            target=self._refresh_loop, name=f"refresh-{client.client_id}", daemon=True
        )
        self.refresh_errors = 0
        self.on_error: Callable[[str], None] | None = None  # called with each traceback

    def start(self) -> TabApp:
        url = getattr(self, "rerun_url", None)  # set by the telemetry hook, if any
        if url:
            self.page.show_link("Live plots in rerun", url)
        self.session.start()
        self._thread.start()
        return self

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
    """The viser server and its tabs. `stop()` closes everything."""

    def __init__(
        self,
        host: str = "127.0.0.1",
        port: int = 8080,
        scene: str = DEFAULT_SCENE,
        setting: str = "C2",
        verbose: bool = True,
        recordings: str | os.PathLike[str] | None = DEFAULT_RECORDINGS,
    ) -> None:
        import viser

        from app.workspace_view import CAMERA_FOV, camera_height, workspace_frame
        from app.world_view import build_world, view_of
        from scenes.presets import experiment_for, get_setting

        if scene not in SCENES:
            raise ValueError(f"unknown scene {scene!r}; choose one of {tuple(SCENES)}")
        self.device, self.task = SCENES[scene]
        get_setting(self.device, setting, experiment_for(self.device, self.task))  # validate
        self.setting = setting
        # The Record toggle's folder (None: no toggle), fixed now against the current folder.
        self.recordings = Path(recordings).expanduser().absolute() if recordings else None
        self._tab_numbers = itertools.count(1)
        # The session threads must get the GIL within ~1 ms of waking, also
        # while a page refresh or a viser callback runs (default: 5 ms).
        sys.setswitchinterval(min(sys.getswitchinterval(), SWITCH_INTERVAL))
        # A tab that closes mid-refresh gets one last frame queued on its dead
        # connection; viser warns, nothing is wrong.
        warnings.filterwarnings("ignore", message="Queued a .* on a closed connection")
        self.tabs: dict[int, TabApp] = {}
        self.errors: list[str] = []  # page refresh tracebacks of all tabs (for tests)
        self.session_hooks: list[Callable[[TabApp], None]] = []
        self.close_hooks: list[Callable[[TabApp], None]] = []
        self._lock = threading.Lock()
        self.viser = viser.ViserServer(host=host, port=port, label="haptic-guide", verbose=verbose)
        self.viser.scene.configure_environment_map(None)
        (cx, cy), extent = workspace_frame(view_of(build_world(self.device, self.task, setting)))
        cam = self.viser.initial_camera  # straight down on the first world of every tab
        cam.up = (0.0, 1.0, 0.0)
        cam.fov = CAMERA_FOV
        cam.position = (cx, cy, camera_height(extent))
        cam.look_at = (cx, cy, 0.0)
        self.viser.on_client_connect(self._connect)
        self.viser.on_client_disconnect(self._disconnect)

    @property
    def port(self) -> int:
        return self.viser.get_port()

    @property
    def url(self) -> str:
        host = self.viser.get_host()
        return f"http://{'127.0.0.1' if host in ('0.0.0.0', '') else host}:{self.port}"

    def _connect(self, client: viser.ClientHandle) -> None:
        try:
            tab = TabApp(
                client,
                self.device,
                self.task,
                self.setting,
                recordings=self.recordings,
                number=next(self._tab_numbers),
            )
            tab.on_error = self.errors.append
            with self._lock:
                self.tabs[client.client_id] = tab
            for hook in self.session_hooks:
                hook(tab)
            tab.start()
        except Exception:
            log.exception("tab %s: could not start a session", client.client_id)

    def _disconnect(self, client: viser.ClientHandle) -> None:
        with self._lock:
            tab = self.tabs.pop(client.client_id, None)
        if tab is None:
            return
        for hook in self.close_hooks:
            try:
                hook(tab)
            except Exception:
                log.exception("tab %s: close hook failed", client.client_id)
        tab.close()

    def stop(self) -> None:
        with self._lock:
            tabs, self.tabs = list(self.tabs.values()), {}
        for tab in tabs:
            for hook in self.close_hooks:
                try:
                    hook(tab)
                except Exception:
                    log.exception("close hook failed")
            tab.close()
        self.viser.stop()


# ----------------------------------------------------------------- the CLI


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add `serve` to an argparse subparsers object; returns the parser."""
    p = subparsers.add_parser(
        "serve",
        help="open the interactive guidance demonstrator in the browser",
        description="Serve the web demonstrator: drag the guided tool, feel PSMC.",
    )
    p.add_argument("--host", default="127.0.0.1", help="bind address (default 127.0.0.1)")
    p.add_argument("--port", type=_port, default=8080, help="port 1-65535 (default 8080)")
    p.add_argument(
        "--scene",
        default=DEFAULT_SCENE,
        choices=tuple(SCENES),
        help="starting task: positioning (Exp. III), tracking (Exp. IV), free; "
        "or an experiment I-IV (default positioning)",
    )
    p.add_argument("--setting", default="C2", help="starting setting C0-C5 or PD (default C2)")
    p.add_argument(
        "--record", type=rrd_output, default=None, metavar="PATH.rrd", help="record to one .rrd"
    )
    p.add_argument(
        "--recordings",
        type=recordings_dir,
        default=None,  # DEFAULT_RECORDINGS, checked on first use (serving needs no writable cwd)
        metavar="DIR",
        help="folder for the page's Record toggle, one timestamped .rrd per recording "
        f"(default {DEFAULT_RECORDINGS}/ in the current folder, created on first use)",
    )
    p.add_argument(
        "--rerun",
        default="web",
        choices=("web", "spawn", "off"),
        help="live rerun plots: web viewer on 127.0.0.1 linked from the page (default), "
        "native viewer (spawn), or off",
    )
    p.set_defaults(func=run)
    return p


def _port(text: str) -> int:
    """argparse type: a TCP port number 1-65535."""
    try:
        port = int(text)
    except ValueError:
        port = -1
    if not 1 <= port <= 65535:
        raise argparse.ArgumentTypeError(f"must be a whole number 1-65535, got {text!r}")
    return port


def attach_telemetry(server: DemoServer, args: argparse.Namespace) -> Callable[[], None] | None:
    """--record / --rerun: one rerun Telemetry per tab (`app.telemetry_feed.attach_to_server`).

    Adds to `server.session_hooks` / `server.close_hooks`; returns a function
    that flushes and closes every recording, or None when neither flag is given.
    """
    if not getattr(args, "record", None) and getattr(args, "rerun", "off") in (None, "off"):
        return None
    from app.telemetry_feed import attach_to_server  # rerun is imported only when asked for

    return attach_to_server(server, args)


def run(args: argparse.Namespace) -> int:
    """Serve until Ctrl-C or SIGTERM. Returns the exit status."""
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    try:
        server = DemoServer(
            args.host,
            args.port,
            args.scene,
            args.setting,
            verbose=False,
            recordings=getattr(args, "recordings", None) or DEFAULT_RECORDINGS,
        )
    except (ValueError, OSError) as exc:
        print(f"haptic-guide serve: {exc}")
        return 2
    close_telemetry = attach_telemetry(server, args)
    done = threading.Event()
    previous = signal.signal(signal.SIGTERM, lambda *_: done.set())
    print(f"haptic-guide: open {server.url} in a browser (Ctrl-C to stop)", flush=True)
    try:
        while not done.wait(0.5):
            pass
    except KeyboardInterrupt:
        pass
    finally:
        signal.signal(signal.SIGTERM, previous)
        server.stop()
        if close_telemetry is not None:
            close_telemetry()
        print("haptic-guide: stopped", flush=True)
    return 0


def main(argv: list[str] | None = None) -> int:
    """`python -m app.serve` without the umbrella CLI."""
    parser = argparse.ArgumentParser(prog="haptic-guide")
    sub = parser.add_subparsers(dest="command", required=True)
    add_parser(sub)
    args = parser.parse_args(["serve", *(sys.argv[1:] if argv is None else argv)])
    return args.func(args)


if __name__ == "__main__":
    raise SystemExit(main())
