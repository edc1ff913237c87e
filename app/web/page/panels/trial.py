"""The page's "Trial" folder: start, reset, pause, autopilot, task, device, Record.

Callbacks only queue commands on the tab's session (`PageContext.submit`) and post
what they show to the page's refresh (`PageContext.post`).
A change of task or device builds the new world here and hands it over
whole; only the session's batches touch it after. The Record toggle calls
`on_record` (the tab's recorder, if it has one); the line under it says what
the recorder did.
"""

from __future__ import annotations

from collections.abc import Callable

from app.realtime.autopilot import carry_over, disengage, engage
from app.realtime.drivers import carry_arm
from app.realtime.world_view import WorldView, build_world
from app.web.page.context import PageContext
from app.web.page.inputs import on_input
from app.web.page.panels.guidance import PRESETS

DEVICES = {"B: lightweight stylus": "B", "A: five-bar linkage": "A"}
TASK_MENU = {"positioning": "positioning", "tracking": "tracking", "free play": "free"}


class TrialPanel:
    """The Trial controls of one page (built inside its open GUI folder)."""

    def __init__(self, ctx: PageContext) -> None:
        self.ctx = ctx
        self.on_record: Callable[[bool], None] | None = None  # the tab's recorder wants this
        gui = ctx.gui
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
        self.gui_start.on_click(
            lambda e: ctx.submit(lambda w: w.start_trial(), "start trial: ", keep_message=True)
        )
        self.gui_reset.on_click(lambda e: self.reset())
        on_input(self.gui_pause, self.on_pause)
        on_input(self.gui_autopilot, self.on_autopilot)
        on_input(self.gui_record, self.on_record_toggle)
        on_input(self.gui_task, self.on_world_choice, self._world_menus)
        on_input(self.gui_device, self.on_world_choice, self._world_menus)

    def _world_menus(self) -> tuple[str, str]:
        return self.gui_device.value, self.gui_task.value

    # ----------------------------------------------------------- from the session

    def show_world(self, v: WorldView) -> None:
        """A new world: its task and device in the menus."""
        self.gui_task.value = {k: n for n, k in TASK_MENU.items()}[v.task]
        self.gui_device.value = {k: n for n, k in DEVICES.items()}[v.device]

    def show_autopilot(self, on: bool) -> None:
        self.gui_autopilot.value = on

    def show_recording(self, text: str) -> None:
        self.gui_recording.content = text
        self.gui_recording.visible = True

    def record_off(self, text: str) -> None:
        """The line under the toggle says why, the toggle back off."""
        self.show_recording(text)
        self.gui_record.value = False

    # ----------------------------------------------------------- callbacks (thin)

    def reset(self) -> None:
        session = self.ctx.session
        session.clear_error()
        session.pause(False)
        self.ctx.post(self._unpaused)
        self.ctx.submit(lambda w: w.reset(), "reset: ")

    def _unpaused(self) -> None:
        self.gui_pause.value = False

    def on_pause(self, on: bool) -> None:
        self.ctx.touch()
        self.ctx.session.pause(bool(on))

    def on_world_choice(self, chosen: tuple[str, str]) -> None:
        """The (device, task) menus as the person set them."""
        ctx = self.ctx
        device, task = DEVICES.get(chosen[0]), TASK_MENU.get(chosen[1])
        if device is None:
            return ctx.refuse("device", chosen[0], DEVICES)
        if task is None:
            return ctx.refuse("task", chosen[1], TASK_MENU)
        name = ctx.view.setting.name if ctx.view is not None else "C2"
        name = name if name in PRESETS else "C2"
        try:  # built here, handed over whole: only the session's batches touch it after
            world = build_world(device, task, name)
        except ImportError as exc:  # e.g. the five-bar without pinocchio
            ctx.show_error(f"{chosen[0]} is not available in this build ({exc})")
            return
        except Exception as exc:
            ctx.show_error(f"change task/device: {exc}")
            return
        session = ctx.session

        def swap(old) -> None:
            carry_arm(old, world)  # the person's arm, with the new device's grip
            carry_over(old, world)  # the autopilot, if on, stays on
            session.replace_world(world)

        ctx.submit(swap, "change task/device: ")

    def on_autopilot(self, on: bool) -> None:
        self.ctx.submit(engage if on else disengage, "autopilot: ")

    def on_record_toggle(self, on: bool) -> None:
        ctx = self.ctx
        ctx.touch()
        if self.on_record is None:
            ctx.show_error("recording is not available here")
            return
        self.on_record(on)  # only sets: the recorder's thread opens the file
        ctx.clear_error()
