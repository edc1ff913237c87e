"""The viser page of one browser tab: the workspace seen from above, the controls.

Thin by design (viser's examples/02_gui): `Page` builds the whole page for one
client, GUI handles are named `gui_*`, and every callback only queues a
command on the tab's `Session` (set the hand target, change a setting, start
a trial). Nothing here steps the world or touches its pymunk space.
`Page.refresh(snapshot)` redraws from the latest session snapshot, 30-60
times a second, inside `client.atomic()`.

The page is the workspace (app/web/workspace.py: the paper's screen seen
from above, with the forces, proxy and hand drawn) beside the panel, which
holds the live plots (app/web/plots.py); what it reads of a world is a
`WorldView` (app/realtime/world_view.py).

Dragging the tool is the human force: on press the hand grabs the tool, the
pointer (offset so the tool does not jump to it) is the arm's equilibrium
point (the person's intention), and the arm (scenes/arm.py: mass, stiffness,
damping, gripping the tool) turns it into h; release lets go (h = 0). The
workspace draws the pointer, the hand and the tool apart, so the robot's
push shows as their offsets while you drag. The "Arm" folder chooses the
person's arm: a preset (relaxed / normal / stiff / rigid, with the device's
grip), the feed-forward internal model, and each parameter.

"Compare H" (app/realtime/compare.py) lets the autopilot's virtual person reach one
target under C0, C1, C2, C3 in turn, live, and overlays the four paths with
their T, D and overshoot; any other choice or a drag cancels it. Optional
aids that change no physics: the proxy displacement e drawn magnified
(device B) and a force sound whose pitch and loudness follow |f|.

"Autopilot (virtual participant)" hands the grip to a virtual participant
(app/realtime/autopilot.py) that also starts trial after trial, for a demonstration
without dragging; a drag takes over (the autopilot goes off), and a change of
task or device keeps it on, driving the new world.

"Record (.rrd)" hands this tab's session to its recorder (`Page.on_record`,
app/web/tab_record.py, wired by app/web/server.py), which writes a new timestamped
`.rrd` and reports back with `show_recording` / `record_failed`.
"""

from __future__ import annotations

import base64
import io
import logging
import math
import time
import wave
from collections.abc import Callable
from concurrent.futures import Future
from dataclasses import replace

import numpy as np
import viser

from app.realtime import compare
from app.realtime.autopilot import carry_arm, carry_over, disengage, engage, own_arm, set_own_arm
from app.realtime.session import Session, Snapshot
from app.realtime.world_view import WorldView, build_world, five_bar_available
from app.web.numbers import NumberField
from app.web.plots import ComparePlot, LivePlots
from app.web.results import ResultsTable
from app.web.workspace import COMPARE_COLORS, Workspace
from scenes.arm import (
    ARM_PRESETS,
    ARM_RANGES,
    DEFAULT_FEEDFORWARD,
    PAGE_DEFAULT_ARM,
    arm_preset,
    preset_of,
)

log = logging.getLogger(__name__)

# What the controls accept: (unit, low, high, step). Values outside get a
# visible message and change nothing. Typed values are parsed by app/web/numbers.py.
LAW_FIELDS: dict[str, tuple[str, float, float, float]] = {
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
PAGE_SPAN = 10.0  # the page accepts the arm's cited ranges widened this much either way
_k, _m, _b = ARM_RANGES["stiffness"], ARM_RANGES["mass"], ARM_RANGES["damping"]
# The arm's fields: name -> (label, unit, low, high, step). Values outside get a
# visible message and change nothing.
ARM_FIELDS: dict[str, tuple[str, str, float, float, float]] = {
    "mass": ("mass", "kg", _m[0] / PAGE_SPAN, _m[1] * PAGE_SPAN, 0.01),
    "stiffness": ("stiffness", "N/m", _k[0] / PAGE_SPAN, _k[1] * PAGE_SPAN, 1.0),
    "damping": ("damping", "N s/m", 0.0, _b[1] * PAGE_SPAN, 0.1),
    "grip_stiffness": ("grip stiffness", "N/m", 0.0, 1e5, 1.0),
    "grip_damping": ("grip damping", "N s/m", 0.0, 1e4, 0.1),
    "force_cap": ("force cap", "N", 0.0, 500.0, 0.1),
    "smoothing": ("pointer smoothing", "s", 1e-3, 1.0, 0.001),
}
COMPARE_HINT = "One click: the same person, the same target, four settings (about 10 s)."
CUSTOM_ARM = "custom"  # shown in the preset selector when the arm is no preset
E_GAINS = {"off": 1.0, "x10": 10.0, "x100": 100.0}  # magnified view of e (device B)
CONTROLLER_MENU = {
    "PSMC (eq. 11)": "psmc",
    "saturated PD (eq. 15)": "pd",
    "torque-limited PSMC (eq. 16)": "tl_psmc",
    "none": "none",
}
PRESETS = ("C0", "C1", "C2", "C3", "C4", "C5", "PD")
DEVICES = {"B: lightweight stylus": "B", "A: five-bar linkage": "A"}
TASK_MENU = {"positioning": "positioning", "tracking": "tracking", "free play": "free"}
FLOOR_GRAB_RADIUS = 0.03  # a press on empty space this close to the tool grabs it, m
PLOT_PERIOD = 0.1  # wall time between plot updates, s
IDLE_PLOT_PERIOD = 1.0  # the same while nothing moves, s
STATUS_PERIOD = 0.25  # wall time between status-line updates, s
SOUND_PERIOD = 0.25  # wall time between force-sound tones, s
SOUND_TONE = 0.22  # length of one force-sound tone, s
SOUND_LEVELS = 8  # |f| / F is heard in this many steps
SOUND_QUIET = 0.05  # below this |f| / F: silence
BEEP_QUIET = 0.4  # no force tone this long after a countdown beep, s


# ----------------------------------------------------------------- helpers


def beep_wav(
    freq: float = 880.0, seconds: float = 0.12, rate: int = 8000, amplitude: float = 100.0
) -> bytes:
    """A short sine beep as 8-bit mono WAV bytes (amplitude in 8-bit steps, <= 127)."""
    n = int(seconds * rate)
    t = np.arange(n) / rate
    env = np.minimum(1.0, np.minimum(t, seconds - t) / 0.01)
    pcm = (128 + amplitude * env * np.sin(2 * np.pi * freq * t)).astype(np.uint8)
    buf = io.BytesIO()
    with wave.open(buf, "wb") as w:
        w.setnchannels(1)
        w.setsampwidth(1)
        w.setframerate(rate)
        w.writeframes(pcm.tobytes())
    return buf.getvalue()


_BEEP = base64.b64encode(beep_wav(880.0)).decode()
_GO = base64.b64encode(beep_wav(1320.0, 0.25)).decode()


def force_level(sample, setting) -> float:
    """How hard the robot pushes, 0..1: |f| / F, or max|tau_i| / F_tau under eq. 16."""
    if setting is None or sample is None:
        return 0.0
    if setting.controller == "tl_psmc":
        limit, push = setting.F_tau, max(abs(sample.tau1), abs(sample.tau2))
    else:
        limit, push = setting.F, math.hypot(sample.fx, sample.fy)
    if not (limit > 0.0 and math.isfinite(push)):
        return 0.0
    return min(push / limit, 1.0)


def tone_step(level: float) -> int:
    """The step (0 = silence .. SOUND_LEVELS) a force level is heard at."""
    if not level >= SOUND_QUIET:
        return 0
    return max(1, min(SOUND_LEVELS, math.ceil(level * SOUND_LEVELS - 1e-9)))


_TONES: dict[int, str] = {}


def force_tone(step: int) -> str:
    """The tone of step 1..SOUND_LEVELS (base64 WAV): pitch 220 -> 880 Hz and loudness
    rising with the force."""
    if step not in _TONES:
        a = step / SOUND_LEVELS
        wav = beep_wav(220.0 * 4.0**a, SOUND_TONE, amplitude=20.0 + 100.0 * a)
        _TONES[step] = base64.b64encode(wav).decode()
    return _TONES[step]


def arm_line(p) -> str:
    """The arm in words: its natural frequency and damping ratio, and what a 1 N push
    moves at rest (pointer -> hand 1 N / k_a, hand -> tool 1 N / k_g)."""
    grip = f"{1e3 / p.grip_stiffness:.2g} mm" if p.grip_stiffness > 0 else "inf"
    if p.rigid:
        return f"Arm: rigid (the hand is the pointer, k_a -> inf); 1 N moves the tool {grip}."
    wn = p.natural_frequency
    return (
        f"Arm: natural frequency {wn / (2 * math.pi):.2g} Hz ({wn:.3g} rad/s), "
        f"damping ratio {p.damping_ratio:.2f}; at 1 N the hand gives "
        f"{1e3 / p.stiffness:.2g} mm, the grip {grip}."
    )


def _finite(*v: float) -> bool:
    return all(isinstance(x, (int, float)) and math.isfinite(x) for x in v)


def _take_over(world, px: float, py: float) -> None:
    """A drag starts: the human takes the handle (the autopilot or a Compare H, if on,
    goes off)."""
    compare.cancel(world, "cancelled: a drag took over")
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
        self._synced_arm = None
        self._compare_shown = None
        self._last_sound = -math.inf
        self._last_beep = -math.inf
        self._view: WorldView | None = None
        self._synced_autopilot = False
        self._grab_offset = (0.0, 0.0)
        self._target_offset = (0.0, 0.0)
        self._last_plot = -math.inf
        self._last_status = -math.inf
        self._beeps_done: set[int] = set()
        self._beep_n = 0
        self._error_shown: str | None = None
        self._closed = False
        self.on_record: Callable[[bool], None] | None = None  # the Record toggle (set by serve)
        self.on_input: Callable[[], None] | None = None  # called on any input (set by serve)
        self.last_input = time.monotonic()  # wall time of the last input from this tab
        self.number_fields: list[NumberField] = []  # every numeric field (settled each refresh)
        self.workspace = Workspace(client)
        self._floor_grab = False
        self.workspace.n_floor.on_drag(self._on_drag_floor)
        self.workspace.n_grab.on_drag(self._on_drag)
        self.workspace.n_pd_grab.on_drag(self._on_drag_target)
        self._build_panel()
        client.camera.on_update(lambda _camera: self.touch())

    def touch(self) -> None:
        """Input from this tab: it is not idle."""
        self.last_input = time.monotonic()
        if self.on_input is not None and not self._closed:
            self.on_input()

    def number_field(self, label: str, name: str, unit: str, lo: float, hi: float,
                     on_value: Callable[[float], None]) -> NumberField:  # fmt: skip
        """A numeric field parsed as typed (app/web/numbers.py): one call per field."""
        field = NumberField(self.client.gui, f"{label} ({unit})", name=name, unit=unit,
                            lo=lo, hi=hi, on_value=on_value)  # fmt: skip
        field.handle.on_update(lambda e: self.touch() if e.client is not None else None)
        self.number_fields.append(field)
        return field

    # ----------------------------------------------------------- commands

    def _do(self, fn: Callable, what: str = "") -> Future:
        """Queue fn(world) on the session; show its error, if any, on the page.

        A choice made on the page cancels a running Compare H first."""
        note = f"cancelled: {what.rstrip(': ') or 'another choice'}"

        def cmd(w):
            compare.cancel(w, note)
            return fn(w)

        self.touch()
        fut = self.session.submit(cmd)
        fut.add_done_callback(lambda f: self._report(f, what))
        return fut

    def _report(self, fut: Future, what: str) -> None:
        exc = fut.exception() if not fut.cancelled() else None
        if exc is not None:
            self.show_error(f"{what}{exc}" if what else str(exc))
            self._synced_setting = self._synced_arm = None  # show the values in use again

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

    def show_note(self, markdown: str) -> None:
        """A line at the top of the panel (why there is no link, an idle pause, ...)."""
        if self._closed:
            return
        self.gui_note.content = markdown
        self.gui_note.visible = True

    def show_recording(self, text: str) -> None:
        """The line under the Record toggle ("Recording to ...", "Saved ...")."""
        if self._closed:
            return
        self.gui_recording.content = text
        self.gui_recording.visible = True

    def record_failed(self, message: str) -> None:
        """Recording could not start (or end): a visible message, the toggle back off."""
        self.show_error(message)
        if self._closed:
            return
        self.gui_recording.content = f"**Not recording:** {message}"
        self.gui_recording.visible = True
        self.gui_record.value = False

    def record_stopped(self, message: str) -> None:
        """A cap closed the recording: say why and where, the toggle back off."""
        if self._closed:
            return
        self.gui_recording.content = f"**Recording stopped:** {message}"
        self.gui_recording.visible = True
        self.gui_record.value = False
        try:
            self.client.add_notification("Recording stopped", message, color="yellow")
        except Exception:
            log.debug("could not notify %r", message)

    def _clear_message(self) -> None:
        self.gui_message.visible = False

    # ----------------------------------------------------------- drags (thin)

    async def _on_drag(self, event) -> None:
        """Pointer -> hand target. Async keeps start / update / end in order."""
        self.touch()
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
        self.touch()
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

    def _new_world(self, v: WorldView, first: bool) -> None:
        """A new world: its geometry, and its task and device in the panel."""
        self.gui_task.value = {k: n for n, k in TASK_MENU.items()}[v.task]
        self.gui_device.value = {k: n for n, k in DEVICES.items()}[v.device]
        self.workspace.draw_geometry(v, first)

    # ----------------------------------------------------------- panel

    def _build_panel(self) -> None:
        gui = self.client.gui
        gui.configure_theme(control_width="medium", show_logo=False)
        gui.main_panel.dock_right()  # beside the workspace, not over it
        self.gui_message = gui.add_markdown("", visible=False)
        self.gui_link = gui.add_markdown("", visible=False)
        self.gui_note = gui.add_markdown("", visible=False)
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
            self.gui_task = gui.add_dropdown("Task", tuple(TASK_MENU), initial_value="positioning")
            self.gui_device = gui.add_dropdown("Device", tuple(DEVICES))
            self.gui_record = gui.add_checkbox(
                "Record (.rrd)",
                False,
                hint="write this tab's session, settings and trials to a new timestamped "
                ".rrd in the recordings folder (serve --recordings DIR)",
            )
            self.gui_recording = gui.add_markdown("", visible=False)
        self.gui_start.on_click(lambda e: self._do(lambda w: w.start_trial(), "start trial: "))
        self.gui_reset.on_click(lambda e: self._reset())
        self.gui_pause.on_update(self._on_pause)
        self.gui_autopilot.on_update(self._on_autopilot)
        self.gui_record.on_update(self._on_record)
        self.gui_task.on_update(self._on_world_choice)
        self.gui_device.on_update(self._on_world_choice)

        with gui.add_folder("Compare H"):
            self.gui_compare = gui.add_button(
                "Compare H (C0, C1, C2, C3)",
                hint="the virtual participant reaches the top target under no guidance, "
                "H = 0.5 s (too slow), 0.1 s and 0.01 s (too fast), one after the other; "
                "any other choice or a drag cancels it",
            )
            self.gui_compare_status = gui.add_markdown(COMPARE_HINT)
            self.gui_compare_table = gui.add_html("")
            self.compare_plot = ComparePlot(gui, compare.SETTINGS, COMPARE_COLORS)
        self.gui_compare.on_click(lambda e: self._on_compare())

        with gui.add_folder("Guidance"):
            self.gui_presets = gui.add_button_group("Preset", PRESETS)
            self.gui_controller = gui.add_dropdown("Controller", tuple(CONTROLLER_MENU))
            self.gui_params: dict[str, NumberField] = {}
            for name, (unit, lo, hi, _step) in LAW_FIELDS.items():
                self.gui_params[name] = self.number_field(
                    name, name, unit, lo, hi, lambda x, n=name: self._set_param(n, x)
                )
            self.gui_log: dict[str, viser.GuiSliderHandle] = {}
            for name, (lo, hi, step) in LOG_SLIDERS.items():
                unit = LAW_FIELDS[name][0]
                self.gui_log[name] = h = gui.add_slider(
                    f"log10 {name}", lo, hi, step, lo, hint=f"{name} on a log scale ({unit})"
                )
                h.on_update(lambda e, n=name: self._on_log_param(e, n))
            self.gui_setting = gui.add_markdown("")
        self.gui_presets.on_click(lambda e: self._on_preset(e.target.value))
        self.gui_controller.on_update(self._on_controller)

        with gui.add_folder("Arm (the person)"):
            self.gui_arm_preset = gui.add_dropdown(
                "Arm preset",
                ARM_PRESETS,
                initial_value=PAGE_DEFAULT_ARM,
                hint="co-contraction: relaxed, normal, stiff; rigid = the arm as a "
                "position source (only the grip gives). The device's grip is kept.",
            )
            self.gui_feedforward = gui.add_checkbox(
                "Feed-forward (internal model)",
                DEFAULT_FEEDFORWARD,
                hint="the arm adds the force its own mass needs to follow the pointer",
            )
            self.gui_arm_line = gui.add_markdown("")
            with gui.add_folder("Arm parameters", expand_by_default=False):
                self.gui_arm: dict[str, NumberField] = {}
                for name, (label, unit, lo, hi, _step) in ARM_FIELDS.items():
                    self.gui_arm[name] = self.number_field(
                        label, label, unit, lo, hi, lambda x, n=name: self._set_arm(n, x)
                    )
        self.gui_arm_preset.on_update(self._on_arm_preset)
        self.gui_feedforward.on_update(self._on_feedforward)

        with gui.add_folder("View"):
            self.gui_trail = gui.add_checkbox("Show trail", True)
            self.gui_forces = gui.add_checkbox(
                "Show forces, proxy, pointer, hand",
                True,
                hint="black cross: the pointer (your intention); grey ring: your hand; "
                "blue dot: the tool; purple: the proxy",
            )
            self.gui_e_gain = gui.add_dropdown(
                "Magnify e (device B)",
                tuple(E_GAINS),
                hint="draw the proxy at p + gain e (|e| <= F/K = 1.25 mm): the physics "
                "is unchanged",
            )
            self.gui_sound = gui.add_checkbox(
                "Force sound",
                False,
                hint="pitch and loudness follow the robot force |f| / F",
            )
            gui.add_markdown(
                "**+** pointer · grey ring hand · blue dot tool · purple proxy · "
                "orange robot force f · green hand force h"
            )
        with gui.add_folder("Live plots"):
            self.plots = LivePlots(gui)

        with gui.add_folder("Results"):
            self.gui_results = gui.add_markdown(self.results.markdown())
            self.gui_export = gui.add_button("Export CSV")
            self.gui_clear = gui.add_button("Clear results")
        self.gui_export.on_click(lambda e: self._export())
        self.gui_clear.on_click(lambda e: self._clear_results())

        self.gui_audio = gui.add_html("")

    # ----------------------------------------------------------- callbacks (thin)

    def _reset(self) -> None:
        self.session.clear_error()
        self.session.pause(False)
        self.gui_pause.value = False
        self._do(lambda w: w.reset(), "reset: ")
        self._clear_message()

    def _unexpected(self, control: str, value: object, choices) -> None:
        """A value no control of this page can send (a crafted client): say so in
        this tab only, log one line, and show the values in use again."""
        shown = repr(value) if len(repr(value)) <= 40 else repr(value)[:40] + "..."
        log.warning("tab %s: unexpected %s value %s", self.client.client_id, control, shown)
        self.show_error(f"unexpected {control} {shown}; choose one of {', '.join(choices)}")
        self._world_key = None  # the next refresh shows the task and device in use again
        self._synced_setting = None

    def _on_pause(self, event) -> None:
        if event.client is None:
            return
        self.touch()
        self.session.pause(bool(self.gui_pause.value))

    def _on_world_choice(self, event) -> None:
        if event.client is None:
            return
        device = DEVICES.get(self.gui_device.value)
        task = TASK_MENU.get(self.gui_task.value)
        if device is None:
            return self._unexpected("device", self.gui_device.value, DEVICES)
        if task is None:
            return self._unexpected("task", self.gui_task.value, TASK_MENU)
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
            carry_arm(old, world)  # the person's arm, with the new device's grip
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

    def _on_record(self, event) -> None:
        if event.client is None:
            return  # our own reset after a failure
        self.touch()
        if self.on_record is None:
            self.show_error("recording is not available here")
            return
        self.on_record(self.gui_record.value)  # only sets: the recorder's thread opens the file
        self._clear_message()

    def _on_preset(self, name: str) -> None:
        from scenes.presets import get_setting

        if name not in PRESETS:
            return self._unexpected("preset", name, PRESETS)

        def apply(w) -> None:
            w.set_setting(get_setting(w.device.name, name, getattr(w, "experiment", None)))

        self._do(apply, f"preset {name}: ")
        self._clear_message()

    def _on_controller(self, event) -> None:
        if event.client is None:
            return
        c = CONTROLLER_MENU.get(self.gui_controller.value)
        if c is None:
            return self._unexpected("controller", self.gui_controller.value, CONTROLLER_MENU)
        self._do(lambda w: w.set_setting(w.setting.with_(controller=c)), "controller: ")
        self._clear_message()

    def _on_log_param(self, event, name: str) -> None:
        if event.client is None:
            return
        x = self.gui_log[name].value
        lo, hi, _ = LOG_SLIDERS[name]
        if not (_finite(x) and lo <= x <= hi):
            return self._unexpected(f"log10 {name}", x, (f"[{lo:g}, {hi:g}]",))
        self._set_param(name, float(f"{10.0**x:.3g}"))

    def _set_param(self, name: str, value: float) -> None:
        unit, lo, hi, _ = LAW_FIELDS[name]
        if not (_finite(value) and lo <= value <= hi):
            self.show_error(f"{name} must be in [{lo:g}, {hi:g}] {unit}, got {value!r}")
            return
        self._do(lambda w: w.set_setting(w.setting.with_(**{name: value})), f"{name}: ")
        self._clear_message()

    def _set_arm(self, name: str, value: float) -> None:
        label, unit, lo, hi, _ = ARM_FIELDS[name]
        if not (_finite(value) and lo <= value <= hi):
            self.show_error(f"{label} must be in [{lo:g}, {hi:g}] {unit}, got {value!r}")
            return
        self._do(lambda w: set_own_arm(w, replace(own_arm(w), **{name: value})), f"{label}: ")
        self._clear_message()

    def _on_arm_preset(self, event) -> None:
        name = self.gui_arm_preset.value
        if event.client is None or name == CUSTOM_ARM:
            return

        def apply(w) -> None:
            ff = own_arm(w).feedforward
            set_own_arm(w, arm_preset(name, w.device.name, feedforward=ff))

        self._do(apply, f"arm {name}: ")
        self._clear_message()

    def _on_feedforward(self, event) -> None:
        if event.client is None:
            return
        on = bool(self.gui_feedforward.value)
        self._do(lambda w: set_own_arm(w, replace(own_arm(w), feedforward=on)), "feed-forward: ")
        self._clear_message()

    def _on_compare(self) -> None:
        v = self._view
        world = None
        if v is not None and v.task != "positioning":  # Compare H reaches: positioning
            try:
                world = build_world(v.device, "positioning", "C2")
            except Exception as exc:
                self.show_error(f"compare H: {exc}")
                return
        session = self.session

        def go(w) -> None:
            if world is not None:
                carry_arm(w, world)
                disengage(w)
                session.replace_world(world)
                w = world
            arm = own_arm(w)
            compare.start(w, arm=preset_of(arm), feedforward=arm.feedforward)

        self._do(go, "compare H: ")
        self._clear_message()

    def _export(self) -> None:
        self.touch()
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
        self._view = v
        with self.client.atomic():
            if v.key != self._world_key:
                self._new_world(v, first=self._world_key is None)
                self._world_key = v.key
                self._beeps_done.clear()
            self.workspace.apply_camera()
            self._sync_panel(v)
            self._collect_results(v)
            ws = self.workspace
            e_gain = E_GAINS[self.gui_e_gain.value] if v.device == "B" else 1.0
            forces, trail = self.gui_forces.value, self.gui_trail.value
            ws.draw_state(snap, v, forces=forces, trail=trail, e_gain=e_gain)
            if ws.draw_compare(v.compare, wall) and v.compare is not None:
                self.compare_plot.draw(v.compare, v.compare.rate)
            self._draw_compare_table(v.compare)
            if wall - self._last_status >= STATUS_PERIOD:
                self._last_status = wall
                self._draw_status(snap, v)
            self._countdown(v, wall)
            if self.gui_sound.value and wall - self._last_sound >= SOUND_PERIOD:
                self._last_sound = wall
                self._force_sound(snap, wall)
            for field in self.number_fields:
                field.settle()  # typing that stopped a while ago counts as Enter
            if wall - self._last_plot >= (IDLE_PLOT_PERIOD if ws.still else PLOT_PERIOD):
                self._last_plot = wall
                self.plots.draw(snap, self._synced_setting)
        self.client.flush()  # send now, not at the next 1/60 s message window

    def _sync_panel(self, v: WorldView) -> None:
        s = v.setting
        if s != self._synced_setting:
            self._synced_setting = s
            self.workspace.redraw()  # the proxy shown or not, ...
            for name, h in self.gui_params.items():
                h.set_value(float(getattr(s, name)))
            for name, h in self.gui_log.items():
                x = float(getattr(s, name))
                lo, hi, _ = LOG_SLIDERS[name]
                h.value = min(max(math.log10(x), lo), hi) if x > 0 else lo
            label = {c: k for k, c in CONTROLLER_MENU.items()}[s.controller]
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
        arm = v.arm_params
        if arm != self._synced_arm:
            self._synced_arm = arm
            for name, h in self.gui_arm.items():
                h.set_value(float(getattr(arm, name)))
            preset = preset_of(arm) or CUSTOM_ARM
            options = ARM_PRESETS if preset != CUSTOM_ARM else (*ARM_PRESETS, CUSTOM_ARM)
            if tuple(self.gui_arm_preset.options) != options:
                self.gui_arm_preset.options = options
            self.gui_arm_preset.value = preset
            self.gui_feedforward.value = bool(arm.feedforward)
            self.gui_arm_line.content = arm_line(arm)
        if self.gui_e_gain.visible != (v.device == "B"):  # the magnified e: device B only
            self.gui_e_gain.visible = v.device == "B"

    def _collect_results(self, v: WorldView) -> None:
        seen = self._seen_results.get(v.key, 0)
        if len(v.results) > seen:
            for r in v.results[seen:]:
                if compare.is_compare_trial(r):
                    continue  # in the Compare H table, not here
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

    def _countdown(self, v: WorldView, wall: float = 0.0) -> None:
        """Countdown digits and beeps at -3, -2, -1 s and the start beep at 0."""
        text = ""
        if v.phase == "countdown":
            text = str(max(1, math.ceil(-v.trial_time - 1e-9)))
            k = -math.ceil(-v.trial_time - 1e-9)  # -3, -2, -1
            if k not in self._beeps_done:
                self._beeps_done.add(k)
                self._beep(_BEEP)
                self._last_beep = wall
        elif v.phase in ("reach", "track"):
            text = "GO" if v.trial_time < 0.6 else ""
            if 0 not in self._beeps_done:
                self._beeps_done.add(0)
                self._beep(_GO)
                self._last_beep = wall
        elif v.phase == "idle":
            self._beeps_done.clear()
        self.workspace.show_countdown(text)

    def _force_sound(self, snap: Snapshot, wall: float) -> None:
        """One short tone for the robot force now (silent when it hardly pushes)."""
        if wall - self._last_beep < BEEP_QUIET:
            return  # the countdown's beeps come first
        step = tone_step(force_level(snap.sample, self._synced_setting))
        if step:
            self._beep(force_tone(step), kind=f"force{step}")

    def _beep(self, b64: str, kind: str = "beep") -> None:
        self._beep_n += 1
        self.gui_audio.content = (
            f'<audio autoplay data-n="{self._beep_n}" data-kind="{kind}" '
            f'src="data:audio/wav;base64,{b64}"></audio>'
        )

    def _draw_compare_table(self, c) -> None:
        """The Compare H table and status line (only when they change)."""
        key = None if c is None else (c.serial, c.status, c.current, len(c.rows))
        if key == self._compare_shown:
            return
        self._compare_shown = key
        if c is None:  # a new world: nothing compared in it yet
            self.gui_compare_table.content = ""
            self.gui_compare_status.content = COMPARE_HINT
            return
        self.gui_compare_table.content = compare_table(c)
        if c.status == "running":
            i = c.settings.index(c.current) if c.current in c.settings else len(c.rows)
            text = f"Running **{c.current}** ({i + 1} of {len(c.settings)}), {c.arm}."
        elif c.status == "done":
            text = (
                f"Done in {c.duration:.1f} s, {c.arm}: the paths in the workspace, "
                "the approach in the plot."
            )
        else:
            text = f"Stopped after {len(c.rows)} of {len(c.settings)} ({c.note})."
        self.gui_compare_status.content = text


def compare_table(c) -> str:
    """HTML table of a comparison (`app.realtime.compare.CompareView`): legend swatch, setting,
    T (s), D (mm), overshoot (mm); a row per setting, "..." until it is run."""
    done = {r.setting: r for r in c.rows}
    head = "".join(
        f'<th style="text-align:{a};padding:1px 5px">{h}</th>'
        for h, a in (("", "left"), ("setting", "left"), ("T (s)", "right"), ("D (mm)", "right"))
    )
    head += '<th style="text-align:right;padding:1px 5px">overshoot (mm)</th>'
    rows = []
    for i, (name, legend) in enumerate(zip(c.settings, c.legend, strict=True)):
        r = done.get(name) if i < len(c.rows) else None
        color = "rgb({},{},{})".format(*COMPARE_COLORS.get(name, (0, 0, 0)))
        swatch = (
            f'<span style="display:inline-block;width:18px;height:5px;background:{color}"></span>'
        )
        if r is None:
            cells = ["..." if name == c.current else "", "", ""]
        else:
            T = f"{r.T:.2f}" if r.reached else "not reached"
            cells = [T, f"{r.D * 1e3:.1f}", f"{r.overshoot * 1e3:.2f}"]
        tds = "".join(f'<td style="text-align:right;padding:1px 5px">{x}</td>' for x in cells)
        rows.append(
            f'<tr data-setting="{name}"><td style="padding:1px 5px">{swatch}</td>'
            f'<td style="padding:1px 5px">{name} ({legend})</td>{tds}</tr>'
        )
    return (
        '<table class="compare-h" style="font-size:0.85em;border-collapse:collapse">'
        f"<tr>{head}</tr>{''.join(rows)}</table>"
    )
