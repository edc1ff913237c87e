"""The viser page of one browser tab: the workspace seen from above, the controls.

Thin by design (viser's examples/02_gui): `Page` builds the whole page for one
client, GUI handles are named `gui_*`, and every callback only queues a
command on the tab's `Session` (set the hand target, change a setting, start
a trial). Nothing here steps the world or touches its pymunk space.
`Page.refresh(snapshot)` redraws from the latest session snapshot, 30-60
times a second, inside `client.atomic()`.

The workspace is the paper's screen, to scale in metres on the z = 0 plane,
camera straight down: centre and target circles, the red desired dot p_d,
the blue tool dot p. And what the participants could not see: the proxy p_s
and the virtual coupling (tool to proxy), the robot force f (orange, red
and labelled when |f| = F) and the human force h (green) as arrows, the hand
(grey) and its grip line, and a fading trail of the tool.

Dragging the tool is the human force: on press the hand grabs the tool, the
pointer (offset so the tool does not jump to it) is the hand target, and the
hand model (scenes/hand.py) turns it into h; release lets go (h = 0).

"Autopilot (virtual participant)" hands the grip to a virtual participant
(app/autopilot.py) that also starts trial after trial, for a demonstration
without dragging; a drag takes over (the autopilot goes off), and a change of
task or device keeps it on, driving the new world.
"""

from __future__ import annotations

import base64
import io
import itertools
import logging
import math
import wave
import weakref
from collections.abc import Callable
from concurrent.futures import Future
from dataclasses import dataclass

import numpy as np
import viser

from app.autopilot import carry_over, disengage, engage, engaged
from app.results import ResultsTable
from app.session import Session, Snapshot
from scenes.sample import FIELDS

log = logging.getLogger(__name__)

# What the controls accept: (unit, low, high, step). Values outside get a
# visible message and change nothing.
RANGES: dict[str, tuple[str, float, float, float]] = {
    "K": ("N/m", 1e-3, 1e6, 1.0),
    "B": ("N s/m", 0.0, 1e5, 0.1),
    "H": ("s", 0.0, 10.0, 0.001),
    "F": ("N", 0.0, 100.0, 0.01),
    "F_tau": ("N m", 0.0, 100.0, 0.01),
    "T": ("s", 1e-4, 1e-2, 1e-6),
}
# Log-scale sliders next to the number inputs: (log10 low, log10 high, step).
LOG_SLIDERS: dict[str, tuple[float, float, float]] = {
    "K": (-1.0, 6.0, 0.05),
    "H": (-3.0, 0.5, 0.05),
}
HAND_RANGES: dict[str, tuple[str, str, float, float, float]] = {
    "stiffness": ("grip stiffness", "N/m", 0.0, 1e5, 1.0),
    "damping": ("grip damping", "N s/m", 0.0, 1e4, 0.1),
    "force_cap": ("force cap", "N", 0.0, 500.0, 0.1),
    "smoothing": ("pointer smoothing", "s", 1e-3, 1.0, 0.001),
}
CONTROLLERS = {
    "PSMC (eq. 11)": "psmc",
    "saturated PD (eq. 15)": "pd",
    "torque-limited PSMC (eq. 16)": "tl_psmc",
    "none": "none",
}
PRESETS = ("C0", "C1", "C2", "C3", "C4", "C5", "PD")
DEVICES = {"B: lightweight stylus": "B", "A: five-bar linkage": "A"}
TASKS = {"positioning": "positioning", "tracking": "tracking", "free play": "free"}
# (device, task) -> experiment whose geometry and table are used.
EXPERIMENT_OF = {
    ("B", "positioning"): "III",
    ("B", "tracking"): "IV",
    ("B", "free"): "III",
    ("A", "positioning"): "I",
    ("A", "tracking"): "II",
    ("A", "free"): "I",
}

CAMERA_FOV = math.radians(30.0)  # vertical field of view, rad
MIN_ASPECT = 0.8  # narrowest canvas (width / height) the initial view must fit
GRAB_RADIUS = 0.012  # grab area around the tool dot, m (the 4 mm dot is too small for a mouse)
FLOOR_GRAB_RADIUS = 0.03  # a press on empty space this close to the tool grabs it, m
TARGET_GRAB_RADIUS = 0.025  # free play: the red ring outside the tool's grab area, m
FORCE_SCALE = 0.03  # arrow length per newton, m/N (the robot's 1 N: 3 cm)
ARROW_MAX = 0.08  # longest arrow drawn (the hand's force is capped there), m
ARROW_MIN = 0.004  # shorter arrows are not drawn (their head would dwarf them), m
TRAIL_SECONDS = 2.0  # fading trail length, s
TRAIL_STILL = 2e-4  # a trail spanning less than this is not drawn, m
PLOT_SECONDS = 4.0  # live plot window, s
PLOT_PERIOD = 0.1  # wall time between plot updates, s
IDLE_PLOT_PERIOD = 1.0  # the same while nothing moves, s
STATUS_PERIOD = 0.25  # wall time between status-line updates, s
BLUE, RED, ORANGE, GREEN = (30, 90, 255), (230, 30, 30), (255, 140, 0), (20, 160, 60)
GREY, PURPLE, DARK = (120, 120, 120), (150, 60, 200), (60, 60, 60)
TRAIL_OLD = (215, 225, 255)  # the colour the trail fades to


# (title, series) of the force plot: Cartesian limit F, or joint-torque limit F_tau.
PLOT_F = (
    "robot force |f| and its limit F",
    (
        viser.uplot.Series(label="t (s)"),
        viser.uplot.Series(label="|f| (N)", stroke="orange", width=2),
        viser.uplot.Series(label="F (N)", stroke="red", dash=[4, 4]),
    ),
)
PLOT_F_JOINT = (
    "joint torques max|tau_i| and their limit F_tau",
    (
        viser.uplot.Series(label="t (s)"),
        viser.uplot.Series(label="max|tau_i| (N m)", stroke="orange", width=2),
        viser.uplot.Series(label="F_tau (N m)", stroke="red", dash=[4, 4]),
    ),
)


# ----------------------------------------------------------------- the view


@dataclass(frozen=True)
class WorldView:
    """What the page needs from a world, copied under the session lock."""

    key: int  # the world's serial number: changes when the world is replaced
    experiment: str
    device: str
    task: str  # "positioning", "tracking", "free"
    phase: str
    trial_time: float  # s since the start beep (negative in the countdown)
    countdown: float  # s
    setting: object  # scenes.presets.Setting
    hand: object  # scenes.hand.HandState
    hand_params: object  # scenes.hand.HandParams
    centre: tuple[float, float]
    targets: tuple[tuple[float, float], ...]
    target: int | None
    tolerance: float
    target_diameter: float
    tool_diameter: float
    curve: np.ndarray | None  # (n, 2) Lissajous points (tracking)
    segments: tuple  # device links to draw
    results: tuple  # TrialResult, all of this world
    autopilot: bool = False  # a virtual participant drives the hand (app/autopilot.py)


def view_of(world) -> WorldView:
    """Extract a `WorldView` (called by `Session.snapshot()` under its lock)."""
    task = world.task
    kind = getattr(task, "kind", "free")
    geo = getattr(task, "geometry", None)
    if kind == "tracking":
        target_d = geo.dot_diameter
        curve = _CURVES.get(task)
        if curve is None:
            curve = _CURVES[task] = task.curve(400)
    else:
        target_d = getattr(geo, "target_diameter", 0.005)
        curve = None
    t_beep = getattr(task, "t_beep", math.inf)
    return WorldView(
        key=getattr(world, "serial", id(world)),
        experiment=getattr(world, "experiment", "III"),
        device=world.device.name,
        task=kind,
        phase=task.phase,
        trial_time=world.t - t_beep if math.isfinite(t_beep) else -math.inf,
        countdown=getattr(task, "countdown", 0.0),
        setting=world.setting,
        hand=world.hand.state,
        hand_params=world.hand.params,
        centre=tuple(task.centre),
        targets=tuple(getattr(task, "targets", ())),
        target=getattr(task, "target", None),
        tolerance=getattr(task, "tolerance", 0.0),
        target_diameter=target_d,
        tool_diameter=getattr(geo, "tool_diameter", 0.004),
        curve=curve,
        segments=tuple(world.device.segments()),
        results=tuple(world.results),
        autopilot=engaged(world),
    )


_CURVES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()  # task -> its Lissajous


def build_world(device: str, task: str, setting: str | object = "C2", seed: int = 0):
    """A world for the page: the experiment of (device, task), its table's setting."""
    from scenes.world import make_world

    exp = EXPERIMENT_OF[(device, task)]
    world = make_world(exp, setting, task, seed)
    world.experiment = exp
    world.serial = next(_SERIAL)  # unlike id(), never reused: the page redraws on a change
    return world


_SERIAL = itertools.count(1)


def five_bar_available() -> bool:
    import importlib.util

    return importlib.util.find_spec("scenes.fivebar") is not None


def workspace_frame(v: WorldView) -> tuple[tuple[float, float], float]:
    """Centre (m) and half-size (m) of the area to show for a world."""
    pts = [v.centre, *v.targets]
    if v.curve is not None:
        pts += [tuple(q) for q in np.asarray(v.curve)]
    xy = np.asarray(pts, float)
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    mid = (lo + hi) / 2
    half_w, half_h = (hi - lo) / 2 + 0.02
    # Vertical half-size to show, for a canvas as narrow as MIN_ASPECT.
    extent = max(float(half_h), float(half_w) / MIN_ASPECT, 0.12)
    return (float(mid[0]), float(mid[1])), extent


def camera_height(extent: float) -> float:
    """Camera height (m) that shows +-extent vertically with CAMERA_FOV."""
    return extent / math.tan(CAMERA_FOV / 2)


# ----------------------------------------------------------------- helpers


def beep_wav(freq: float = 880.0, seconds: float = 0.12, rate: int = 8000) -> bytes:
    """A short sine beep as 8-bit mono WAV bytes."""
    n = int(seconds * rate)
    t = np.arange(n) / rate
    env = np.minimum(1.0, np.minimum(t, seconds - t) / 0.01)
    pcm = (128 + 100 * env * np.sin(2 * np.pi * freq * t)).astype(np.uint8)
    buf = io.BytesIO()
    with wave.open(buf, "wb") as w:
        w.setnchannels(1)
        w.setsampwidth(1)
        w.setframerate(rate)
        w.writeframes(pcm.tobytes())
    return buf.getvalue()


_BEEP = base64.b64encode(beep_wav(880.0)).decode()
_GO = base64.b64encode(beep_wav(1320.0, 0.25)).decode()


def _ring(centre, radius: float, z: float, n: int = 48) -> np.ndarray:
    a = np.linspace(0, 2 * np.pi, n + 1)
    pts = np.column_stack(
        (centre[0] + radius * np.cos(a), centre[1] + radius * np.sin(a), np.full(n + 1, z))
    )
    return np.stack((pts[:-1], pts[1:]), axis=1)


def _grid_lines(half: float) -> tuple[np.ndarray, np.ndarray]:
    """x = const and y = const lines every 1 cm over [-half, half]; True every 5 cm."""
    n = round(half / 0.01)
    k = np.arange(-n, n + 1)
    c = k * 0.01
    vert = np.stack(
        (np.column_stack((c, -half + 0 * c, 0 * c)), np.column_stack((c, half + 0 * c, 0 * c))),
        axis=1,
    )
    horiz = vert[:, :, [1, 0, 2]]
    major = np.concatenate((k % 5 == 0, k % 5 == 0))
    return np.concatenate((vert, horiz)).astype(np.float32), major


def _grid(half: float) -> np.ndarray:
    return _grid_lines(half)[0]


def GRID_COLORS(half: float) -> np.ndarray:  # noqa: N802 (reads like the constant it is)
    major = _grid_lines(half)[1]
    c = np.where(major[:, None], 200, 235).astype(np.uint8)
    return np.repeat(np.repeat(c[:, None, :], 2, axis=1), 3, axis=2)


def _polyline(xy: np.ndarray, z: float) -> np.ndarray:
    pts = np.column_stack((xy, np.full(len(xy), z)))
    return np.stack((pts[:-1], pts[1:]), axis=1)


def _arrow(start, vec, z: float) -> np.ndarray:
    n = math.hypot(*vec)
    k = FORCE_SCALE if n * FORCE_SCALE <= ARROW_MAX else ARROW_MAX / n
    return np.array(
        [[[start[0], start[1], z], [start[0] + k * vec[0], start[1] + k * vec[1], z]]],
        dtype=np.float32,
    )


def _finite(*v: float) -> bool:
    return all(isinstance(x, (int, float)) and math.isfinite(x) for x in v)


def _take_over(world, px: float, py: float) -> None:
    """A drag starts: the human takes the handle (the autopilot, if on, goes off)."""
    disengage(world)
    world.hand.grab((px, py))


# ----------------------------------------------------------------- the page


class Page:
    """The whole page of one client, bound to its session."""

    def __init__(self, client: viser.ClientHandle, session: Session) -> None:
        self.client = client
        self.session = session
        self.results = ResultsTable()
        self._seen_results: dict[int, int] = {}  # world key -> results counted
        self._world_key: int | None = None
        self._synced_setting = None
        self._synced_hand = None
        self._synced_autopilot = False
        self._grab_offset = (0.0, 0.0)
        self._target_offset = (0.0, 0.0)
        self._last_plot = -math.inf
        self._last_status = -math.inf
        self._last_drawn: tuple | None = None
        self._plot_joint = False
        self._still = False
        self._beeps_done: set[int] = set()
        self._beep_n = 0
        self._error_shown: str | None = None
        self._closed = False
        self._camera_pending = None
        self._build_scene()
        self._build_panel()

    # ----------------------------------------------------------- commands

    def _do(self, fn: Callable, what: str = "") -> Future:
        """Queue fn(world) on the session; show its error, if any, on the page."""
        fut = self.session.submit(fn)
        fut.add_done_callback(lambda f: self._report(f, what))
        return fut

    def _report(self, fut: Future, what: str) -> None:
        exc = fut.exception() if not fut.cancelled() else None
        if exc is not None:
            self.show_error(f"{what}{exc}" if what else str(exc))

    def show_error(self, message: str) -> None:
        """A visible message that changes nothing else."""
        if self._closed:
            return
        try:
            self.gui_message.content = f"**Not applied:** {message}"
            self.gui_message.visible = True
            self.client.add_notification(
                "Input not applied", message, color="red", auto_close_seconds=6.0
            )
        except Exception:  # the tab may have gone away meanwhile
            log.debug("could not show error %r", message)

    def show_link(self, text: str, url: str) -> None:
        """A link at the top of the panel (e.g. to this tab's rerun viewer)."""
        self.gui_link.content = f"[{text}]({url})"
        self.gui_link.visible = True

    def _clear_message(self) -> None:
        self.gui_message.visible = False

    # ----------------------------------------------------------- scene

    def _build_scene(self) -> None:
        sc = self.client.scene
        sc.configure_environment_map(None)
        sc.set_up_direction("+z")
        # Scale: 1 cm grid lines, every 5th darker (plain lines: cheap in software WebGL).
        self.grid = sc.add_line_segments(
            "/ws/grid", _grid(0.3), GRID_COLORS(0.3), thickness=1.0, thickness_units="screen"
        )
        self.n_centre = sc.add_line_segments(
            "/ws/centre", _ring((0, 0), 0.0025, 0.0), DARK, thickness=1.5, thickness_units="screen"
        )
        self.n_targets = sc.add_line_segments(
            "/ws/targets", _ring((0, 0), 0.0025, 0.0), DARK, thickness=1.5, thickness_units="screen"
        )
        self.n_curve = sc.add_line_segments(
            "/ws/curve", _ring((0, 0), 0.01, 0.0), RED, thickness=1.5, thickness_units="screen"
        )
        self.n_trail = sc.add_line_segments(
            "/ws/trail",
            np.zeros((1, 2, 3), np.float32),
            BLUE,
            thickness=3.0,
            thickness_units="screen",
        )
        self.n_pd = sc.add_cylinder(
            "/ws/p_d", radius=0.0025, height=0.0005, color=RED, position=(0, 0, 0.001)
        )
        self.n_coupling = sc.add_line_segments(
            "/ws/coupling",
            np.zeros((1, 2, 3), np.float32),
            PURPLE,
            thickness=2.0,
            thickness_units="screen",
        )
        self.n_proxy = sc.add_line_segments(
            "/ws/p_s", _ring((0, 0), 0.0015, 0.0), PURPLE, thickness=2.0, thickness_units="screen"
        )
        self.n_links = sc.add_line_segments(
            "/ws/links", np.zeros((1, 2, 3), np.float32), GREY, thickness=0.006, visible=False
        )
        self.n_tool = sc.add_cylinder(
            "/ws/tool", radius=0.002, height=0.0005, color=BLUE, position=(0, 0, 0.002)
        )
        self.n_grab = sc.add_cylinder(
            "/ws/tool_grab",
            radius=GRAB_RADIUS,
            height=0.0002,
            color=BLUE,
            opacity=0.12,
            position=(0, 0, 0.0015),
            cast_shadow=False,
            receive_shadow=False,
        )
        self.n_hand = sc.add_cylinder(
            "/ws/hand", radius=0.003, height=0.0003, color=GREY, opacity=0.6, visible=False
        )
        self.n_grip = sc.add_line_segments(
            "/ws/grip",
            np.zeros((1, 2, 3), np.float32),
            GREY,
            thickness=1.0,
            thickness_units="screen",
            visible=False,
        )
        arrow = {"shaft_radius": 0.0012, "head_radius": 0.0035, "head_length": 0.007}
        self.n_f = sc.add_arrows("/ws/f", np.zeros((1, 2, 3)) + 1e-4, ORANGE, **arrow)
        self.n_h = sc.add_arrows("/ws/h", np.zeros((1, 2, 3)) + 1e-4, GREEN, **arrow)
        self.n_sat = sc.add_label(
            "/ws/saturated", "|f| = F (saturated)", anchor="bottom-center", visible=False
        )
        self.n_countdown = sc.add_label(
            "/ws/countdown",
            "",
            position=(0.0, 0.13, 0.01),
            font_screen_scale=2.0,
            anchor="center-center",
        )
        self.n_pd_grab = sc.add_cylinder(  # free play: a ring around the tool's grab area
            "/ws/p_d_grab",
            radius=TARGET_GRAB_RADIUS,
            height=0.0002,
            color=RED,
            opacity=0.08,
            position=(0, 0, 0.0008),
            cast_shadow=False,
            receive_shadow=False,
            visible=False,
        )
        # Under everything: a transparent floor that takes left-drags on empty
        # space, so they do not orbit the camera off the top-down view (wheel
        # zooms, right-drag pans, "Reset View" returns). A press near the tool
        # grabs it, as on the tool.
        self.n_floor = sc.add_cylinder(
            "/ws/floor",
            radius=2.0,
            height=0.0001,
            color=(255, 255, 255),
            opacity=0.0,
            position=(0, 0, -0.003),
            cast_shadow=False,
            receive_shadow=False,
        )
        self._floor_grab = False
        self.n_floor.on_drag(self._on_drag_floor)
        self.n_grab.on_drag(self._on_drag)
        self.n_pd_grab.on_drag(self._on_drag_target)

    async def _on_drag(self, event) -> None:
        """Pointer -> hand target. Async keeps start / update / end in order."""
        x, y, _ = event.end_position
        if event.phase == "start":
            snap = self.session.snapshot()
            p = snap.sample.p if snap.sample is not None else (x, y)
            self._grab_offset = (p[0] - x, p[1] - y) if _finite(x, y) else (0.0, 0.0)
            px, py = p
            self.session.submit(lambda w: _take_over(w, px, py))
        elif event.phase == "update":
            if not _finite(x, y):
                return  # pointer off the plane: keep the last target
            tx, ty = x + self._grab_offset[0], y + self._grab_offset[1]
            self.session.submit(lambda w: w.hand.set_target(tx, ty))
        else:  # "end", also on blur / cancel / pointer outside the canvas
            self.session.submit(lambda w: w.hand.release())

    async def _on_drag_floor(self, event) -> None:
        """A drag on empty space: grab the tool if it starts near it, else nothing."""
        if event.phase == "start":
            snap = self.session.snapshot()
            x, y, _ = event.end_position
            p = snap.sample.p if snap.sample is not None else (math.inf, math.inf)
            self._floor_grab = _finite(x, y) and math.dist(p, (x, y)) <= FLOOR_GRAB_RADIUS
        if self._floor_grab:
            await self._on_drag(event)
        if event.phase == "end":
            self._floor_grab = False

    async def _on_drag_target(self, event) -> None:
        """Free play: drag the red ring to move the desired position."""
        x, y, _ = event.end_position
        if not _finite(x, y):
            return
        if event.phase == "start":
            snap = self.session.snapshot()
            p_d = snap.sample.p_d if snap.sample is not None else (x, y)
            self._target_offset = (p_d[0] - x, p_d[1] - y)
            return
        tx, ty = x + self._target_offset[0], y + self._target_offset[1]
        self._do(lambda w: w.task.set_target(tx, ty), "target: ")

    def _draw_geometry(self, v: WorldView, first: bool) -> None:
        """Static parts: circles, curve, camera, task and device choice. On every new world."""
        self._last_drawn = None
        self.gui_task.value = {k: n for n, k in TASKS.items()}[v.task]
        self.gui_device.value = {k: n for n, k in DEVICES.items()}[v.device]
        z = 0.0
        self.n_centre.points = _ring(v.centre, max(v.target_diameter / 2, 0.002), z)
        self.n_centre.visible = v.task == "positioning"
        if v.task == "positioning" and v.targets:
            rings = [_ring(t, v.target_diameter / 2, z) for t in v.targets]
            rings += [_ring(t, v.tolerance, z, 24) for t in v.targets]
            self.n_targets.points = np.concatenate(rings)
            self.n_targets.visible = True
        else:
            self.n_targets.visible = False
        if v.curve is not None:
            self.n_curve.points = _polyline(np.asarray(v.curve), -0.0005)
            self.n_curve.visible = True
        else:
            self.n_curve.visible = False
        self.n_pd.radius = v.target_diameter / 2 * (0.999 if v.task != "positioning" else 0.9)
        self.n_tool.radius = v.tool_diameter / 2
        self.n_links.visible = bool(v.segments)
        (cx, cy), extent = workspace_frame(v)
        half = math.ceil(2 * extent / 0.05) * 0.05
        self.grid.points = _grid(half)
        self.grid.colors = GRID_COLORS(half)
        self.grid.position = (round(cx / 0.05) * 0.05, round(cy / 0.05) * 0.05, -0.002)
        self.n_countdown.position = (cx, cy + extent - 0.015, 0.01)
        if first:  # the server's initial camera already shows the first world
            return
        self._set_camera((cx, cy), extent)

    def _set_camera(self, centre, extent: float) -> None:
        self._camera_pending = (centre, extent)
        self._apply_camera()

    def _apply_camera(self) -> None:
        """Look straight down on the workspace (once the client has sent its camera)."""
        if self._camera_pending is None:
            return
        (cx, cy), extent = self._camera_pending
        cam = self.client.camera
        if cam._state.update_timestamp == 0.0:
            return  # no camera state from the browser yet: try again next frame
        cam.fov = CAMERA_FOV
        cam.up_direction = (0.0, 1.0, 0.0)
        cam.position = (cx, cy, camera_height(extent))  # moves look_at along
        cam.look_at = (cx, cy, 0.0)
        self._camera_pending = None

    # ----------------------------------------------------------- panel

    def _build_panel(self) -> None:
        gui = self.client.gui
        gui.configure_theme(control_width="medium", show_logo=False)
        gui.main_panel.dock_right()  # beside the workspace, not over it
        self.gui_message = gui.add_markdown("", visible=False)
        self.gui_link = gui.add_markdown("", visible=False)
        self.gui_status = gui.add_markdown("starting...")

        with gui.add_folder("Trial"):
            self.gui_start = gui.add_button("Start trial", color="green")
            self.gui_reset = gui.add_button("Reset")
            self.gui_pause = gui.add_checkbox("Pause", False)
            self.gui_autopilot = gui.add_checkbox(
                "Autopilot (virtual participant)",
                False,
                hint="a virtual participant moves the handle and runs trial after trial; "
                "a drag takes over",
            )
            self.gui_task = gui.add_dropdown("Task", tuple(TASKS), initial_value="positioning")
            self.gui_device = gui.add_dropdown("Device", tuple(DEVICES))
        self.gui_start.on_click(lambda e: self._do(lambda w: w.start_trial(), "start trial: "))
        self.gui_reset.on_click(lambda e: self._reset())
        self.gui_pause.on_update(lambda e: self.session.pause(self.gui_pause.value))
        self.gui_autopilot.on_update(self._on_autopilot)
        self.gui_task.on_update(self._on_world_choice)
        self.gui_device.on_update(self._on_world_choice)

        with gui.add_folder("Guidance"):
            self.gui_presets = gui.add_button_group("Preset", PRESETS)
            self.gui_controller = gui.add_dropdown("Controller", tuple(CONTROLLERS))
            self.gui_params: dict[str, viser.GuiNumberHandle] = {}
            for name, (unit, lo, hi, step) in RANGES.items():
                self.gui_params[name] = h = gui.add_number(
                    f"{name} ({unit})",
                    0.0,
                    step=step,
                    hint=f"{name} in [{lo:g}, {hi:g}] {unit}",
                )
                h.on_update(lambda e, n=name: self._on_param(e, n))
            self.gui_log: dict[str, viser.GuiSliderHandle] = {}
            for name, (lo, hi, step) in LOG_SLIDERS.items():
                unit = RANGES[name][0]
                self.gui_log[name] = h = gui.add_slider(
                    f"log10 {name}", lo, hi, step, lo, hint=f"{name} on a log scale ({unit})"
                )
                h.on_update(lambda e, n=name: self._on_log_param(e, n))
            self.gui_setting = gui.add_markdown("")
        self.gui_presets.on_click(lambda e: self._on_preset(e.target.value))
        self.gui_controller.on_update(self._on_controller)

        with gui.add_folder("Live plots"):
            empty = (np.zeros(2), np.zeros(2), np.zeros(2))
            self.gui_plot_f = gui.add_uplot(
                empty,
                PLOT_F[1],
                title=PLOT_F[0],
                scales={"x": {"time": False}},
                aspect=2.0,
            )
            self.gui_plot_e = gui.add_uplot(
                empty,
                (
                    viser.uplot.Series(label="t (s)"),
                    viser.uplot.Series(label="|e| (mm)", stroke="purple", width=2),
                    viser.uplot.Series(label="F/K (mm)", stroke="red", dash=[4, 4]),
                ),
                title="proxy displacement |e| and F/K",
                scales={"x": {"time": False}},
                aspect=2.0,
            )

        with gui.add_folder("Results"):
            self.gui_results = gui.add_markdown(self.results.markdown())
            self.gui_export = gui.add_button("Export CSV")
            self.gui_clear = gui.add_button("Clear results")
        self.gui_export.on_click(lambda e: self._export())
        self.gui_clear.on_click(lambda e: self._clear_results())

        with gui.add_folder("Hand model (advanced)", expand_by_default=False):
            self.gui_hand: dict[str, viser.GuiNumberHandle] = {}
            for name, (label, unit, lo, hi, step) in HAND_RANGES.items():
                self.gui_hand[name] = h = gui.add_number(
                    f"{label} ({unit})", 0.0, step=step, hint=f"in [{lo:g}, {hi:g}] {unit}"
                )
                h.on_update(lambda e, n=name: self._on_hand_param(e, n))
            self.gui_trail = gui.add_checkbox("Show trail", True)
            self.gui_forces = gui.add_checkbox("Show forces, proxy, hand", True)
        self.gui_audio = gui.add_html("")

    # ----------------------------------------------------------- callbacks (thin)

    def _reset(self) -> None:
        self.session.clear_error()
        self.session.pause(False)
        self.gui_pause.value = False
        self._do(lambda w: w.reset(), "reset: ")
        self._clear_message()

    def _on_world_choice(self, event) -> None:
        if event.client is None:
            return
        device = DEVICES[self.gui_device.value]
        task = TASKS[self.gui_task.value]
        if device == "A" and not five_bar_available():
            self.show_error("the five-bar device (A) is not available in this build")
            return
        name = self._synced_setting.name if self._synced_setting is not None else "C2"
        name = name if name in PRESETS else "C2"
        try:  # built here, handed over whole: only the session thread touches it after
            world = build_world(device, task, name)
        except Exception as exc:
            self.show_error(f"change task/device: {exc}")
            return
        session = self.session

        def swap(old) -> None:
            carry_over(old, world)  # the autopilot, if on, stays on
            session.replace_world(world)

        self._do(swap, "change task/device: ")
        self._clear_message()

    def _on_autopilot(self, event) -> None:
        if event.client is None:
            return  # our own sync from the session
        on = self.gui_autopilot.value
        self._do(engage if on else disengage, "autopilot: ")
        self._clear_message()

    def _on_preset(self, name: str) -> None:
        from scenes.presets import get_setting

        def apply(w) -> None:
            w.set_setting(get_setting(w.device.name, name, getattr(w, "experiment", None)))

        self._do(apply, f"preset {name}: ")
        self._clear_message()

    def _on_controller(self, event) -> None:
        if event.client is None:
            return
        c = CONTROLLERS[self.gui_controller.value]
        self._do(lambda w: w.set_setting(w.setting.with_(controller=c)), "controller: ")
        self._clear_message()

    def _on_log_param(self, event, name: str) -> None:
        if event.client is None:
            return
        value = float(f"{10.0 ** self.gui_log[name].value:.3g}")
        self._set_param(name, value)

    def _on_param(self, event, name: str) -> None:
        if event.client is None:
            return  # our own sync from the session
        self._set_param(name, self.gui_params[name].value)

    def _set_param(self, name: str, value: float) -> None:
        unit, lo, hi, _ = RANGES[name]
        if not (_finite(value) and lo <= value <= hi):
            self.show_error(f"{name} must be in [{lo:g}, {hi:g}] {unit}, got {value!r}")
            return
        self._do(lambda w: w.set_setting(w.setting.with_(**{name: value})), f"{name}: ")
        self._clear_message()

    def _on_hand_param(self, event, name: str) -> None:
        if event.client is None:
            return
        value = self.gui_hand[name].value
        label, unit, lo, hi, _ = HAND_RANGES[name]
        if not (_finite(value) and lo <= value <= hi):
            self.show_error(f"{label} must be in [{lo:g}, {hi:g}] {unit}, got {value!r}")
            return
        self._do(lambda w: w.hand.set_params(**{name: value}), f"{label}: ")
        self._clear_message()

    def _export(self) -> None:
        data = self.results.to_csv().encode()
        self.client.send_file_download("haptic-guide-results.csv", data, save_immediately=True)

    def _clear_results(self) -> None:
        self.results.clear()
        self.gui_results.content = self.results.markdown()

    # ----------------------------------------------------------- refresh

    def close(self) -> None:
        self._closed = True

    def refresh(self, snap: Snapshot, wall: float) -> None:
        """Redraw from a snapshot (call 30-60 times a second, any thread)."""
        v: WorldView | None = snap.view
        if v is None or self._closed:
            return
        with self.client.atomic():
            if v.key != self._world_key:
                self._draw_geometry(v, first=self._world_key is None)
                self._world_key = v.key
                self._beeps_done.clear()
            self._apply_camera()
            self._sync_panel(v)
            self._collect_results(v)
            self._draw_state(snap, v)
            if wall - self._last_status >= STATUS_PERIOD:
                self._last_status = wall
                self._draw_status(snap, v)
            self._countdown(v)
            if wall - self._last_plot >= (IDLE_PLOT_PERIOD if self._still else PLOT_PERIOD):
                self._last_plot = wall
                self._draw_plots(snap)
        self.client.flush()  # send now, not at the next 1/60 s message window

    def _sync_panel(self, v: WorldView) -> None:
        s = v.setting
        if s != self._synced_setting:
            self._synced_setting = s
            self._last_drawn = None  # redraw the state (proxy shown or not, ...)
            for name, h in self.gui_params.items():
                h.value = float(getattr(s, name))
            for name, h in self.gui_log.items():
                x = float(getattr(s, name))
                lo, hi, _ = LOG_SLIDERS[name]
                h.value = min(max(math.log10(x), lo), hi) if x > 0 else lo
            label = {c: k for k, c in CONTROLLERS.items()}[s.controller]
            self.gui_controller.value = label
            FK = s.F / s.K if s.K > 0 else math.inf
            self.gui_setting.content = (
                f"Setting **{s.name}**: {s.controller}, K {s.K:g} N/m, B {s.B:g} N s/m, "
                f"H {s.H:g} s, F {s.F:g} N, T {s.T * 1e3:.4g} ms; F/K = {FK * 1e3:.3g} mm"
            )
            self.gui_params["F_tau"].visible = s.controller == "tl_psmc"
            self.gui_params["F"].visible = s.controller != "tl_psmc"
        if v.autopilot != self._synced_autopilot:
            self._synced_autopilot = v.autopilot
            self.gui_autopilot.value = v.autopilot
        hp = v.hand_params
        if hp != self._synced_hand:
            self._synced_hand = hp
            for name, h in self.gui_hand.items():
                h.value = float(getattr(hp, name))

    def _collect_results(self, v: WorldView) -> None:
        seen = self._seen_results.get(v.key, 0)
        if len(v.results) > seen:
            for r in v.results[seen:]:
                row = self.results.add(v.experiment, r)
                text = ", ".join(
                    f"{k} = {val:.3g} {u}"
                    for k, val, u in (("T", row.T, "s"), ("D", row.D, "m"), ("L", row.L, ""))
                    if val is not None
                )
                self.client.add_notification(
                    f"Trial {row.n} done ({row.setting})", text, auto_close_seconds=8.0
                )
            self._seen_results[v.key] = len(v.results)
            self.gui_results.content = self.results.markdown()

    def _draw_state(self, snap: Snapshot, v: WorldView) -> None:
        s = snap.sample
        if s is None:
            return
        show = self.gui_forces.value
        hs = v.hand
        drawn = (*s[1:13], s.saturated, hs.gripping, hs.x, hs.y, show, self.gui_trail.value)
        last = self._last_drawn
        self._still = (
            last is not None
            and not self.n_trail.visible  # a fading trail still changes
            and max(abs(a - b) for a, b in zip(drawn, last, strict=True)) < 1e-7
        )
        if self._still:
            return  # nothing moved: no messages (an idle tab costs next to nothing)
        self._last_drawn = drawn
        z = 0.002
        self.n_tool.position = (s.px, s.py, z)
        self.n_grab.position = (s.px, s.py, 0.0015)
        self.n_pd.position = (s.pdx, s.pdy, 0.001)
        self.n_pd_grab.position = (s.pdx, s.pdy, 0.0008)
        self.n_pd_grab.visible = v.task == "free"
        self.n_proxy.position = (s.psx, s.psy, 0.0025)
        self.n_proxy.visible = show and v.setting.controller != "none"
        self.n_coupling.points = np.array(
            [[[s.px, s.py, 0.0025], [s.psx, s.psy, 0.0025]]], np.float32
        )
        self.n_coupling.visible = self.n_proxy.visible
        fmag, hmag = math.hypot(s.fx, s.fy), math.hypot(s.hx, s.hy)
        self.n_f.visible = show and fmag * FORCE_SCALE > ARROW_MIN
        if self.n_f.visible:
            self.n_f.points = _arrow(s.p, s.f, 0.003)
            self.n_f.colors = np.array([RED if s.saturated else ORANGE], np.uint8)
        self.n_h.visible = show and hmag * FORCE_SCALE > ARROW_MIN
        if self.n_h.visible:
            self.n_h.points = _arrow(s.p, s.h, 0.0032)
        self.n_sat.visible = bool(s.saturated) and show
        self.n_sat.position = (s.px, s.py + 0.01, 0.004)
        hs = v.hand
        grip = bool(hs.gripping) and show
        self.n_hand.visible = self.n_grip.visible = grip
        if grip:
            self.n_hand.position = (hs.x, hs.y, 0.0005)
            self.n_grip.points = np.array(
                [[[hs.x, hs.y, 0.0005], [s.px, s.py, 0.0005]]], np.float32
            )
        if v.segments:
            seg = np.array([[[a[0], a[1], 0.0], [b[0], b[1], 0.0]] for a, b in v.segments])
            self.n_links.points = seg.astype(np.float32)
        self._draw_trail(snap)

    def _draw_trail(self, snap: Snapshot) -> None:
        h = snap.history
        ix, iy = FIELDS.index("px"), FIELDS.index("py")
        keep = h[h[:, 0] >= h[-1, 0] - TRAIL_SECONDS] if len(h) else h
        moving = len(keep) >= 2 and (
            np.ptp(keep[:, ix]) > TRAIL_STILL or np.ptp(keep[:, iy]) > TRAIL_STILL
        )
        self.n_trail.visible = bool(self.gui_trail.value and moving)
        if not self.n_trail.visible:
            return  # a tool at rest has no trail to draw (and costs no messages)
        pts = _polyline(keep[:, (ix, iy)], 0.0008).astype(np.float32)
        age = (keep[-1, 0] - keep[:, 0]) / TRAIL_SECONDS  # 0 newest .. 1 oldest
        a = np.clip(np.stack((age[:-1], age[1:]), axis=1), 0, 1)[..., None]
        colors = (np.array(BLUE) * (1 - a) + np.array(TRAIL_OLD) * a).astype(np.uint8)
        self.n_trail.points = pts
        self.n_trail.colors = colors

    def _draw_status(self, snap: Snapshot, v: WorldView) -> None:
        st = snap.stats
        phase = v.phase
        if phase == "countdown":
            phase = f"countdown {-v.trial_time:.1f} s"
        err = f"\n\n**Stopped:** {st.error} (press Reset)" if st.error else ""
        self.gui_status.content = (
            f"**{v.task}** (Exp. {v.experiment}, device {v.device}) · phase **{phase}**  \n"
            f"sim t {st.sim_time:.2f} s · lag {st.lag * 1e3:.1f} ms · RTF {st.rtf:.2f} · "
            f"stalls {st.stalls}{' · **paused**' if st.paused else ''}"
            f"{' · **autopilot**' if v.autopilot else ''}{err}"
        )

    def _countdown(self, v: WorldView) -> None:
        """Countdown digits and beeps at -3, -2, -1 s and the start beep at 0."""
        text = ""
        if v.phase == "countdown":
            text = str(max(1, math.ceil(-v.trial_time - 1e-9)))
            k = -math.ceil(-v.trial_time - 1e-9)  # -3, -2, -1
            if k not in self._beeps_done:
                self._beeps_done.add(k)
                self._beep(_BEEP)
        elif v.phase in ("reach", "track"):
            text = "GO" if v.trial_time < 0.6 else ""
            if 0 not in self._beeps_done:
                self._beeps_done.add(0)
                self._beep(_GO)
        elif v.phase == "idle":
            self._beeps_done.clear()
        self.n_countdown.text = text
        self.n_countdown.visible = bool(text)

    def _beep(self, b64: str) -> None:
        self._beep_n += 1
        self.gui_audio.content = (
            f'<audio autoplay data-n="{self._beep_n}" src="data:audio/wav;base64,{b64}"></audio>'
        )

    def _draw_plots(self, snap: Snapshot) -> None:
        h = snap.history
        if len(h) < 2:
            return
        keep = h[h[:, 0] >= h[-1, 0] - PLOT_SECONDS]
        t = keep[:, 0]
        f = np.hypot(keep[:, FIELDS.index("fx")], keep[:, FIELDS.index("fy")])
        e = np.hypot(keep[:, FIELDS.index("ex")], keep[:, FIELDS.index("ey")]) * 1e3
        s = self._synced_setting
        joint = s is not None and s.controller == "tl_psmc"
        if joint != self._plot_joint:  # eq. 16 limits the joint torques, not |f|
            self._plot_joint = joint
            self.gui_plot_f.title, self.gui_plot_f.series = PLOT_F_JOINT if joint else PLOT_F
        if joint:
            tau = np.abs(keep[:, [FIELDS.index("tau1"), FIELDS.index("tau2")]])
            f = np.nan_to_num(tau.max(axis=1))
            F = np.full(len(t), s.F_tau)
            FK = np.full(len(t), np.nan)  # no F/K bound on e under a torque limit
        else:
            F = np.full(len(t), s.F if s is not None else np.nan)
            FK = np.full(len(t), s.F / s.K * 1e3 if s is not None and s.K > 0 else np.nan)
        self.gui_plot_f.data = (t, f, F)
        self.gui_plot_e.data = (t, e, FK)
