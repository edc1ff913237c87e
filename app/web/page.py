"""The viser page of one browser tab: the workspace seen from above, the controls.

Thin by design (viser's examples/02_gui): `Page` builds the whole page for one
client, GUI handles are named `gui_*`, and every callback only queues a
command on the tab's `Session` (set the hand target, change a setting, start
a trial). Nothing here steps the world or touches its pymunk space.
`Page.refresh(snapshot)` redraws from the latest session snapshot, 30-60
times a second, inside `client.atomic()`.

The page is the workspace (app/web/workspace.py: the paper's screen seen
from above, with the forces, proxy and hand drawn) beside the panel; what it
reads of a world is a `WorldView` (app/realtime/world_view.py). `Page` keeps
the Trial folder, the messages, the status line and the results, and hands
the rest to one small object each:

    app/web/drags.py           drags on the workspace -> the hand's target
    app/web/guidance_panel.py  Guidance: presets, the law (from the table), its parameters
    app/web/arm_panel.py       Arm (the person): preset, feed-forward, parameters
    app/web/compare_panel.py   Compare H: C0, C1, C2, C3 by one virtual person
    app/web/sound.py           the countdown's beeps and the optional force sound
    app/web/plots.py           the live plots and the Compare H plot

"Autopilot (virtual participant)" hands the grip to a virtual participant
(app/realtime/autopilot.py) that also starts trial after trial, for a demonstration
without dragging; a drag takes over (the autopilot goes off), and a change of
task or device keeps it on, driving the new world.

"Record (.rrd)" hands this tab's session to its recorder (`Page.on_record`,
app/web/tab_record.py, wired by app/web/server.py), which writes a new timestamped
`.rrd` and reports back with `show_recording` / `record_failed`.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from concurrent.futures import Future

import viser

from app.realtime import compare
from app.realtime.autopilot import carry_arm, carry_over, disengage, engage
from app.realtime.session import Session, Snapshot
from app.realtime.world_view import WorldView, build_world
from app.web.arm_panel import ArmPanel
from app.web.compare_panel import ComparePanel
from app.web.drags import Drags
from app.web.guidance_panel import PRESETS, GuidancePanel
from app.web.numbers import NumberField
from app.web.plots import LivePlots
from app.web.results import ResultsTable
from app.web.sound import Sounds
from app.web.workspace import Workspace
from controllers.laws import LawError

log = logging.getLogger(__name__)

# magnified view of e on a device without joints (B, the point tool: |e| <= F/K ~ 1 mm)
E_GAINS = {"off": 1.0, "x10": 10.0, "x100": 100.0}
DEVICES = {"B: lightweight stylus": "B", "A: five-bar linkage": "A"}
TASK_MENU = {"positioning": "positioning", "tracking": "tracking", "free play": "free"}
PLOT_PERIOD = 0.1  # wall time between plot updates, s
IDLE_PLOT_PERIOD = 1.0  # the same while nothing moves, s
STATUS_PERIOD = 0.25  # wall time between status-line updates, s


# ----------------------------------------------------------------- helpers


# ----------------------------------------------------------------- the page


class Page:
    """The whole page of one client, bound to its session."""

    def __init__(self, client: viser.ClientHandle, session: Session) -> None:
        self.client = client
        self.session = session
        self.results = ResultsTable()
        self._seen_results: dict[int, int] = {}  # world key -> results counted
        self._world_key: int | None = None
        self._view: WorldView | None = None
        self._synced_autopilot = False
        self._last_plot = -math.inf
        self._last_status = -math.inf
        self._error_shown: str | None = None
        self._law_error_shown: str | None = None  # the world's law_error last shown
        self._closed = False
        self.on_record: Callable[[bool], None] | None = None  # the Record toggle (set by serve)
        self.on_input: Callable[[], None] | None = None  # called on any input (set by serve)
        self.last_input = time.monotonic()  # wall time of the last input from this tab
        self.number_fields: list[NumberField] = []  # every numeric field (settled each refresh)
        self.workspace = Workspace(client)
        self.drags = Drags(self)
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
            message = f"{what}{exc}" if what else str(exc)
            shown = self.guidance.shown
            if isinstance(exc, LawError) and shown is not None:  # the world kept its law
                message += f"; still on {shown.name} ({shown.law.label})"
            self.show_error(message)
            self.guidance.forget()  # show the values in use again
            self.arm_panel.forget()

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

    def show_law_error(self, message: str) -> None:
        """The world left a law that failed mid-run: say so, in this tab."""
        if self._closed:
            return
        try:
            self.gui_message.content = f"**Law failed:** {message}"
            self.gui_message.visible = True
            self.client.add_notification(
                "Guidance law failed", message, color="red", auto_close_seconds=10.0
            )
        except Exception:  # the tab may have gone away meanwhile
            log.debug("could not show law error %r", message)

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
            self.compare_panel = ComparePanel(self)

        with gui.add_folder("Guidance"):
            self.guidance = GuidancePanel(self)

        with gui.add_folder("Arm (the person)"):
            self.arm_panel = ArmPanel(self)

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
        self.sounds = Sounds(self.gui_audio)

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
        self.guidance.forget()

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
        name = self.guidance.shown.name if self.guidance.shown is not None else "C2"
        name = name if name in PRESETS else "C2"
        try:  # built here, handed over whole: only the session thread touches it after
            world = build_world(device, task, name)
        except ImportError as exc:  # e.g. the five-bar without pinocchio
            self.show_error(f"{self.gui_device.value} is not available in this build ({exc})")
            return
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
                self.sounds.new_world()
            self.workspace.apply_camera()
            self._sync_panel(v)
            self._collect_results(v)
            ws = self.workspace
            e_gain = 1.0 if v.has_joints else E_GAINS[self.gui_e_gain.value]
            forces, trail = self.gui_forces.value, self.gui_trail.value
            ws.draw_state(snap, v, forces=forces, trail=trail, e_gain=e_gain)
            if ws.draw_compare(v.compare, wall) and v.compare is not None:
                self.compare_panel.plot.draw(v.compare, v.compare.rate)
            self.compare_panel.draw_table(v.compare)
            if wall - self._last_status >= STATUS_PERIOD:
                self._last_status = wall
                self._draw_status(snap, v)
            ws.show_countdown(self.sounds.countdown(v.phase, v.trial_time, wall))
            if self.gui_sound.value:
                self.sounds.force(snap.sample, self.guidance.shown, wall)
            for field in self.number_fields:
                field.settle()  # typing that stopped a while ago counts as Enter
            if wall - self._last_plot >= (IDLE_PLOT_PERIOD if ws.still else PLOT_PERIOD):
                self._last_plot = wall
                self.plots.draw(snap, self.guidance.shown)
        self.client.flush()  # send now, not at the next 1/60 s message window

    def _sync_panel(self, v: WorldView) -> None:
        if self.guidance.sync(v.setting):
            self.workspace.redraw()  # the proxy shown or not, ...
        if v.autopilot != self._synced_autopilot:
            self._synced_autopilot = v.autopilot
            self.gui_autopilot.value = v.autopilot
        self.arm_panel.sync(v.arm_params)
        if self.gui_e_gain.visible == v.has_joints:  # the magnified e: the point tool only
            self.gui_e_gain.visible = not v.has_joints
        if v.law_error != self._law_error_shown:  # a law failed mid-run (or a new setting)
            self._law_error_shown = v.law_error
            if v.law_error:
                self.show_law_error(v.law_error)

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
        if v.law_error:
            err += f"\n\n**Law failed:** {v.law_error}"
        self.gui_status.content = (
            f"**{v.task}** (Exp. {v.experiment}, device {v.device}) · phase **{phase}**  \n"
            f"sim t {st.sim_time:.2f} s · lag {st.lag * 1e3:.1f} ms · RTF {st.rtf:.2f} · "
            f"stalls {st.stalls}{' · **paused**' if st.paused else ''}"
            f"{' · **autopilot**' if v.autopilot else ''}{err}"
        )
