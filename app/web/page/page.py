"""The viser page of one browser tab: the workspace seen from above, the controls.

Thin by design (viser's examples/02_gui): `Page` builds the whole page for one
client, GUI handles are named `gui_*`, and a callback queues a command on the
tab's `Session` (set the hand target, change a setting, start a trial) and posts
what it shows to the tab's inbox (app/web/page/inbox.py); it writes no widget itself.
Nothing here steps the world or touches its pymunk space.

The page has one writer, `Page.refresh(snapshot, wall)`, on the physics loop's
thread: it first empties the inbox (what viser's callback threads, the physics
loop, the recorder, the class folder's writer, the idle check and the rerun
link's waiter posted), then redraws from the latest session snapshot, inside
`client.atomic()`, whatever the caller's rate: the workspace at most
30 times a second of `wall` time, the plots 10 (1 while nothing moves, and none
once drawn still until something moves or the setting changes), the
status line 4; and it sends only what changed (app/web/draw/sending.py). The
session's state is copied into the widgets through one echo guard
(app/web/page/echo.py, `_sync_panel`).

The page is the workspace (the paper's screen seen from above, with the
forces, proxy and hand drawn) beside the panel; what it reads of a world is a
`WorldView`. `Page` builds the panel in order and redraws (`refresh`). Each
panel knows of the page only one `PageContext` (app/web/page/context.py: submit a
command, refuse a value, show an error, make a number field, read the world
shown); the page hands everything else to one small object each:

    app/web/page/messages.py        the error, link and note lines at the top
    app/web/page/status_line.py     the status line
    app/web/page/panels/take_part.py  Take part: the paper's protocol, the setting hidden
    app/web/page/panels/trial.py     Trial: start, reset, pause, autopilot, task, device, Record
    app/web/page/drags.py           drags on the workspace -> the hand's target
    app/web/page/panels/guidance.py  Guidance: presets, the law (from the table), its parameters
    app/web/page/panels/arm.py       Arm (the person): preset, feed-forward, parameters
    app/web/page/panels/compare.py   Compare H: C0, C1, C2, C3 by one virtual person
    app/web/page/sound.py           the countdown's beeps and the optional force sound
    app/web/page/panels/view.py      View: trail, forces, magnified e, force sound
    app/web/page/plots.py           the live plots (the Compare H plot is compare_overlay.py's)
    app/web/page/panels/results.py   Results: the table, Export CSV, Clear
    app/web/page/echo.py            the one echo guard between the session and the widgets

"Autopilot (virtual participant)" hands the grip to a virtual participant
(app/realtime/autopilot.py) that also starts trial after trial, for a demonstration
without dragging; a drag takes over (the autopilot goes off), and a change of
task or device keeps it on, driving the new world.

While a protocol runs (Take part) the page is the paper's screen: every
folder but Take part is hidden, and the forces, proxy, hand, trail, plots,
force sound and the link to rerun's live plots are not shown
(`WorldView.hidden`).

"Record (.rrd)" hands this tab's session to its recorder (the Trial panel's
`on_record`, set by the tab), which writes a new timestamped `.rrd` and reports
back with `show_recording` / `record_failed`.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import viser

from app.realtime.session import Session
from app.realtime.snapshot import Snapshot
from app.realtime.world_view import WorldView
from app.web.draw.sending import FRAME_SLACK, Every
from app.web.draw.workspace import Workspace, canvas_aspect
from app.web.page.context import PageContext
from app.web.page.drags import Drags
from app.web.page.echo import EchoGuard
from app.web.page.inbox import Inbox
from app.web.page.messages import Messages
from app.web.page.panels.arm import ArmPanel
from app.web.page.panels.compare import ComparePanel, table_key
from app.web.page.panels.guidance import GuidancePanel
from app.web.page.panels.results import ResultsPanel
from app.web.page.panels.take_part import ProtocolPanel, protocol_key
from app.web.page.panels.trial import TrialPanel
from app.web.page.panels.view import ViewPanel
from app.web.page.plots import LivePlots
from app.web.page.results import ResultsTable
from app.web.page.sound import Sounds
from app.web.page.status_line import FrameRate, StatusLine

WORKSPACE_PERIOD = 1 / 30  # wall time between workspace draws, s (what the eye follows)
PLOT_PERIOD = 0.1  # wall time between plot updates, s
IDLE_PLOT_PERIOD = 1.0  # the same while nothing moves, s
# A canvas narrower than this (width / height) beside the docked panel is a portrait or
# narrow screen (a tablet upright: 0.43): the panel starts minimized there.
NARROW_ASPECT = 0.6


class Page:
    """The whole page of one client, bound to its session."""

    def __init__(self, client: viser.ClientHandle, session: Session,
                 class_experiment: str | None = None, on_finish=None,
                 next_virtual=None, spool_dir=None) -> None:  # fmt: skip
        """class_experiment, on_finish, next_virtual, spool_dir: for the Take part folder
        (`ProtocolPanel`)."""
        self.client = client
        self.session = session
        self.results = ResultsTable()
        self.echo = EchoGuard()  # what of the session the widgets show (the refresh's own)
        self.inbox = Inbox()  # what other threads want shown: the refresh shows it
        self._draw_due = Every(WORKSPACE_PERIOD, FRAME_SLACK)  # each refresh of the loop's
        self._plot_due = Every(PLOT_PERIOD)
        self.frame_rate = FrameRate()  # the workspace's frames a second (status, /stats.json)
        self._closed = False
        self.on_input: Callable[[], None] | None = None  # called on any input (set by TabApp)
        self.last_input = time.monotonic()  # wall time of the last input (set by callbacks)
        self.workspace = Workspace(client)
        self.panel_folded = False  # the panel was minimized for a narrow canvas (once)
        self._plots_still = False  # the plots were drawn while nothing moved
        self._build_panel(class_experiment, on_finish, next_virtual, spool_dir)
        client.camera.on_update(lambda _camera: self.touch())

    def touch(self) -> None:
        """Input from this tab: it is not idle."""
        self.last_input = time.monotonic()
        if self.on_input is not None and not self._closed:
            self.on_input()

    # ----------------------------------------------------------- panel

    def _build_panel(self, class_experiment: str | None, on_finish, next_virtual,
                     spool_dir) -> None:  # fmt: skip
        gui = self.client.gui
        gui.configure_theme(control_width="medium", show_logo=False)
        gui.main_panel.dock_right()  # beside the workspace, not over it
        self.messages = Messages(self.client)
        ctx = self.context = PageContext(self.client, self.session, self.messages, self.echo,
                                         self.touch, self.inbox)  # fmt: skip
        self.drags = Drags(ctx, self.workspace)
        self.status = StatusLine(gui)
        with gui.add_folder("Take part", expand_by_default=class_experiment is not None):
            self.take_part = ProtocolPanel(ctx, class_experiment, on_finish, next_virtual,
                                           spool_dir)  # fmt: skip
        self.folders = []  # hidden while a protocol runs
        with self._folder("Trial"):
            self.trial = TrialPanel(ctx)
        with self._folder("Compare H"):
            self.compare_panel = ComparePanel(ctx)
        with self._folder("Guidance"):
            self.guidance = GuidancePanel(ctx)
        with self._folder("Arm (the person)"):
            self.arm_panel = ArmPanel(ctx)
        with self._folder("View"):
            self.view = ViewPanel(gui)
        with self._folder("Live plots"):
            self.plots = LivePlots(gui)
        with self._folder("Results"):
            self.results_panel = ResultsPanel(ctx, self.results)
        self.sounds = Sounds(gui.add_html(""))

    def _folder(self, label: str):
        folder = self.client.gui.add_folder(label)
        self.folders.append(folder)
        return folder

    # ----------------------------------------------------------- messages (any thread)

    def show_error(self, message: str) -> None:
        """A visible message that changes nothing else (at the next refresh)."""
        self.inbox.post(self.messages.error, message)

    def show_link(self, text: str, url: str) -> None:
        """A link at the top of the panel (e.g. to this tab's rerun viewer)."""
        self.inbox.post(self.messages.link, text, url)

    def show_note(self, markdown: str) -> None:
        """A line at the top of the panel (why there is no link, an idle pause, ...)."""
        self.inbox.post(self.messages.note, markdown)

    def show_recording(self, text: str) -> None:
        """The line under the Record toggle ("Recording to ...", "Saved ...")."""
        self.inbox.post(self.trial.show_recording, text)

    def record_failed(self, message: str) -> None:
        """Recording could not start (or end): a visible message, the toggle back off."""
        self.show_error(message)
        self.inbox.post(self.trial.record_off, f"**Not recording:** {message}")

    def record_stopped(self, message: str) -> None:
        """A cap closed the recording: say why and where, the toggle back off."""
        self.inbox.post(self.trial.record_off, f"**Recording stopped:** {message}")
        self.inbox.post(self.messages.notify, "Recording stopped", message, "yellow")

    # ----------------------------------------------------------- refresh

    def close(self) -> None:
        self._closed = True
        self.inbox.close()
        self.messages.closed = True

    def refresh(self, snap: Snapshot, wall: float) -> None:
        """Show what the inbox holds and redraw from a snapshot (30-60 times a second, on
        one thread: the page's one writer); `wall`: the wall time now, s (any clock
        that only goes forward)."""
        v: WorldView | None = snap.view
        if self._closed:
            return
        with self.client.atomic():
            posted = self.inbox.empty()
            if v is not None:
                self._redraw(snap, v, wall)
        if v is not None or posted:
            self.client.flush()  # send now, not at the next 1/60 s message window

    def _redraw(self, snap: Snapshot, v: WorldView, wall: float) -> None:
        self.context.view = v
        ws = self.workspace
        shown = self.echo.shown("world")
        if self.echo.changed("world", v.key):
            self._show_world(v, first=shown is None)
        self._fit_screen()
        ws.apply_camera()
        self._sync_panel(v)
        self.results_panel.collect(v)
        full = not v.hidden  # a protocol shows only the paper's screen
        if self._draw_due.due(wall):
            self.frame_rate.frame(wall)
            view = self.view
            ws.draw_state(snap, v, forces=full and view.gui_forces.value,
                          trail=full and view.gui_trail.value, e_gain=view.e_gain(v),
                          wall=wall)  # fmt: skip
        if ws.draw_compare(v.compare, wall) and v.compare is not None:
            self.compare_panel.plot.draw(v.compare, v.compare.rate)
        self.status.draw(snap, v, wall, self.frame_rate.fps)
        if full:  # the arm's effort and stiffness imply the guidance felt
            self.arm_panel.draw_now(v, wall)
        ws.show_countdown(self.sounds.countdown(v.phase, v.trial_time, wall))
        if full and self.view.gui_sound.value:
            self.sounds.force(snap.sample, self.guidance.shown, wall)
        for field in self.context.number_fields:
            field.settle()  # typing that stopped a while ago counts as Enter
        if (
            full
            and not (ws.still and self._plots_still)
            and self._plot_due.due(wall, IDLE_PLOT_PERIOD if ws.still else PLOT_PERIOD)
        ):
            self.plots.draw(snap, self.guidance.shown)
            self._plots_still = ws.still  # drawn still once: nothing new to plot

    def resync(self) -> None:
        """A refresh was cut short: the next one shows every part of the panel and the
        workspace's moving parts again (the world itself stays drawn)."""
        panel = [k for k in self.echo.shown_keys() if k != "world"]
        if panel:  # (no keys would forget the world too)
            self.echo.forget(*panel)
        self.workspace.redraw()
        self._draw_due.reset()

    def wants_history(self, wall: float) -> bool:
        """Whether a refresh at `wall` may draw the plots or the trail: the snapshot then
        needs the session's history (a copy of seconds of samples, most of its cost)."""
        ws = self.workspace
        plot_period = IDLE_PLOT_PERIOD if ws.still else PLOT_PERIOD
        plot = not (ws.still and self._plots_still) and self._plot_due.ready(wall, plot_period)
        return plot or (self._draw_due.ready(wall) and ws.wants_history(wall))

    def _fit_screen(self) -> None:
        """The first time the canvas beside the docked panel is narrow (a portrait or
        narrow screen), the panel is minimized, beside the workspace, not over it (a tap
        opens it again; the workspace then re-fits). A phone's sheet is folded by the
        page itself (app/web/server/page_html.py)."""
        if self.panel_folded:
            return
        aspect = canvas_aspect(self.client.camera)
        if aspect is not None and aspect < NARROW_ASPECT:
            self.panel_folded = True
            self.client.gui.main_panel.minimize()

    def _show_world(self, v: WorldView, first: bool) -> None:
        """A new world (or one to show again): its menus, geometry, a fresh countdown;
        `first`: the server's initial camera already shows it."""
        self.trial.show_world(v)
        self.workspace.draw_geometry(v, first)
        self.sounds.new_world()
        self._draw_due.reset()  # draw its state now
        self._plots_still = False

    def _sync_panel(self, v: WorldView) -> None:
        """Copy the session's state into the widgets, each part once per change. While a
        protocol runs (`v.hidden`) the setting and the arm are not sent at all (the hidden
        folders keep what they showed before: a tab's websocket is readable by its
        student); they are shown once the run ends."""
        echo = self.echo
        if not v.hidden and echo.changed("setting", v.setting):
            self.guidance.show(v.setting)
            self._plots_still = False  # the limits plotted change
            self.workspace.redraw()  # the proxy shown or not, ...
        if echo.changed("autopilot", v.autopilot):
            self.trial.show_autopilot(v.autopilot)
        if not v.hidden and echo.changed("arm", v.arm_params):
            self.arm_panel.show(v.arm_params)
        if echo.changed("joints", v.has_joints):
            self.view.show_joints(v.has_joints)
        if echo.changed("compare", table_key(v.compare)):
            self.compare_panel.show_table(v.compare)
        if echo.changed("protocol", protocol_key(v.protocol)):
            self.take_part.show(v.protocol)
            if echo.changed("hidden", v.hidden):
                for folder in self.folders:
                    folder.visible = not v.hidden
                self.messages.hold_link(v.hidden)
                if v.hidden and self.panel_folded:
                    self.client.gui.main_panel.minimize()  # a narrow screen: the workspace
        if echo.changed("law_error", v.law_error) and v.law_error:
            self.messages.law_error(v.law_error)  # a law failed mid-run
