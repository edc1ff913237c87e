"""One browser tab of the demonstrator: its session, its page, its refresh.

`TabApp` builds the tab's world and `Session` (app/realtime/session.py: it
steps on the process's one physics loop), its `Page` (app/web/page/page.py)
and, with a recordings folder, its Record toggle's `TabRecorder`. The pages
of all tabs are redrawn from their sessions' snapshots at `REFRESH_HZ` by the
same loop, on the same thread, between the sessions' batches (a periodic job
of app/realtime/loop.py): the stepping and the drawing never wait for each
other's lock or GIL, and a redraw is at most one batch late. An error in the
page is logged and counted, never fatal. `idle_check` pauses the session after
the server's idle limit.

Who owns what of a tab, by thread:

    the physics loop (one per process)  the world (only through the session's
        commands and batches; a command's result posts to the inbox), and, in
        its refresh job, the page: every widget, its echo guard, its results
        table, `idle_paused`; the refresh empties the page's inbox first, then
        steps a quiet session (`Session.catch_up`) and redraws
    viser's threads (callbacks, drags)  nothing of the page: they submit commands
        to the session and post to the inbox; `Page.last_input` is theirs
    the housekeeping loop               the idle checks: they read `last_input`
        and post the pause to the inbox; a freed tab's GUI (the page is closed)
    the recorder's worker, the class folder's writer, the rerun link's waiter
                                        their own files and sockets; they post
                                        what the page shows to the inbox
"""

from __future__ import annotations

import logging
import os
import threading
import time
import traceback
from collections.abc import Callable
from typing import TYPE_CHECKING

from app.lab.class_progress import ProgressFile, progress_of
from app.telemetry.schema import DEFAULT_MAX_BYTES
from app.telemetry.viewer import TabLinks
from app.web.server.capacity import Limits, minutes
from app.web.server.tab_record import DEFAULT_BUDGET_BYTES

if TYPE_CHECKING:  # viser is imported when serving, not when the CLI parses arguments
    import viser

    from app.lab.class_dir import ClassDir
    from app.realtime.protocol import Protocol

log = logging.getLogger(__name__)

REFRESH_HZ = 30.0  # page redraws per second
QUIET_AFTER = 1.0  # s without input after which the page refresh steps the session
DEFAULT_RECORDINGS = "recordings"  # the Record toggle's folder, under the current directory


class TabApp:
    """One browser tab: session + page + its refresh on the shared physics loop."""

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
        class_dir: ClassDir | None = None,
    ) -> None:
        from app.realtime.loop import PHYSICS, shared
        from app.realtime.session import BATCH_PERIOD, Session
        from app.realtime.world_view import build_world, view_of
        from app.web.page.page import Page
        from app.web.server.tab_record import TabRecorder

        self.client = client
        self.session = Session(
            build_world(device, task, setting, seed),
            view=view_of,
            name=f"session-{client.client_id}",
            quiet_after=QUIET_AFTER,
        )
        self.class_dir = class_dir  # the class's folder: finished Take part runs go there
        self.progress = None  # this tab's run in progress, for the class view (no setting)
        if class_dir is not None:
            self.progress = ProgressFile(class_dir.path)
        self.page = Page(client, self.session, class_dir.experiment if class_dir else None,
                         self._finished, class_dir.next_virtual if class_dir else None,
                         class_dir.path if class_dir else None)  # fmt: skip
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
            self.page.trial.on_record = self.recorder.want
        self._refresher = shared(PHYSICS, BATCH_PERIOD)  # the sessions' loop: one thread
        self.refresh_errors = 0  # written by the refresh only, like the page
        self.refresh_races = 0  # refreshes cut short by viser's wake-up race (viser_wakeup_race)
        self.on_error: Callable[[str], None] | None = None  # called with each traceback
        self.idle_paused = False  # paused by the idle timeout (not by the Pause box)
        self.links = TabLinks()  # the live viewer's link or why there is none (`take`)
        self.page.on_input = lambda: self.page.inbox.post(self._wake)  # input: viser's threads

    def take(self, links: TabLinks | None) -> None:
        """What a session hook gives this tab to show (None: nothing)."""
        if links is not None:
            self.links = links

    def start(self) -> TabApp:
        url, ready, note = self.links.url, self.links.ready, self.links.note
        if url and ready is not None:
            threading.Thread(target=self._link_when_ready, args=(url, ready), daemon=True).start()
        elif url:
            self.page.show_link("Live plots in rerun", url)
        elif note:
            self.page.show_note(note)
        self.session.start()
        self._refresher.add(("refresh", id(self)), self._refresh, every=1.0 / REFRESH_HZ)
        return self

    def _link_when_ready(self, url: str, ready: Callable[[], str | None]) -> None:
        """Show the rerun link once the viewer answers, else one line why not (its own
        thread: the page shows it at its next refresh)."""
        why = ready()
        if why is None:
            self.page.show_link("Live plots in rerun", url)
        else:
            self.page.show_note(f"Live plots in rerun: not available ({why})")

    def idle_check(self, now: float, limits: Limits) -> str:
        """Pause after `limits.idle_pause_s` without input (on the housekeeping thread:
        the pause itself is the refresh's, `_idle_pause`); returns the idle state
        ("active", "paused" or "free": the server then frees the tab)."""
        state = limits.idle_state(now - self.page.last_input)
        if state == "paused":
            self.page.inbox.post(self._idle_pause, limits)
        return state

    def _idle_pause(self, limits: Limits) -> None:
        """(The refresh thread.) Pause the session and say why, once per idle spell."""
        if self.idle_paused:
            return
        self.page.messages.note(
            f"**Paused:** no input for {minutes(limits.idle_pause_s)}. Any input resumes"
            + (f"; after {minutes(limits.idle_free_s)} the session is freed." if
               limits.idle_free_s else ".")
        )  # fmt: skip
        self.session.pause(True)
        self.idle_paused = True

    def _wake(self) -> None:
        """(The refresh thread.) Input arrived: undo an idle pause (the Pause box keeps
        its own say)."""
        if self.idle_paused:
            self.idle_paused = False
            self.session.pause(bool(self.page.trial.gui_pause.value))
            self.page.messages.note("Resumed.")

    def _finished(self, run: Protocol) -> None:
        """A Take part run finished (on the physics loop): its trials to the class's
        folder, written on the folder's own thread; the page says where they went (at
        its next refresh)."""

        def show(serial: int, text: str) -> None:
            self.page.inbox.post(self.page.take_part.show_pooled, serial, text)

        if self.class_dir is None:
            show(run.serial, "Not pooled: this server has no class folder (serve --class DIR).")
            return
        from app.lab.class_dir import FinishedRun

        done = FinishedRun(run.experiment, run.kind, tuple(run.rows), tuple(run.recorded))
        run.recorded = []  # the views of the samples go with the run, not with the tab

        def said(fut) -> None:
            exc = fut.exception()
            if exc is not None:
                log.error("tab %s: the class folder refused a run: %s", self.client.client_id, exc)
                show(run.serial, f"**Not pooled:** {exc}")
            else:
                show(run.serial, f"Pooled in the class as participant `{fut.result()}` "
                                 f"({run.kind}).")  # fmt: skip

        self.class_dir.submit(done).add_done_callback(said)

    def _scene(self) -> str:
        """The scene logged with a recording: the tab's device/task as of now."""
        v = self.session.snapshot().view
        return f"{v.device}/{v.task}" if v is not None else ""

    def close(self) -> None:
        self._refresher.remove(("refresh", id(self)))
        if self.recorder is not None:
            self.recorder.close()  # the file is complete before the session stops
        self.page.close()
        self.session.stop()
        if self.progress is not None:
            self.progress.close()

    def _refresh(self) -> None:
        """One redraw of the page (a periodic job of the physics loop: the page's one
        writer)."""
        try:
            self.session.catch_up()  # a quiet session is stepped here, not by the loop
            wall = time.perf_counter()
            snap = self.session.snapshot(history=self.page.wants_history(wall))
            self.page.refresh(snap, wall)
            if self.progress is not None:  # the run's trial for the class view, no setting
                self.progress.show(progress_of(snap.view.protocol if snap.view else None))
        except Exception as exc:  # one tab's page error never stops the others
            if isinstance(exc, RuntimeError) and viser_wakeup_race(exc):
                self.refresh_races += 1
                self.page.resync()  # what the cut-short refresh did not get to: next time
                return
            self.refresh_errors += 1
            if self.on_error is not None:
                self.on_error(traceback.format_exc())
            if self.refresh_errors <= 3:
                log.exception("tab %s: refresh failed", self.client.client_id)


def viser_wakeup_race(exc: RuntimeError) -> bool:
    """Whether `exc` is viser 1.1.1's wake-up race, not an error of the page.

    viser's message buffer (`AsyncMessageBuffer.push`) sets its `asyncio.Event` from
    the thread that queues a message (our refresh thread) while the event loop's
    thread may be adding or removing a waiter of that event: `Event.set` then
    raises "deque mutated during iteration". The message was queued before that
    (it goes out with the next one), so the refresh is only cut short: the next
    one, 1/30 s later, shows the panel and the workspace again (`Page.resync`).
    Seen once in about 10 tab-minutes (four tabs taking the protocol).
    """
    if str(exc) != "deque mutated during iteration":
        return False
    tb = exc.__traceback__
    while tb is not None and tb.tb_next is not None:
        tb = tb.tb_next
    return tb is not None and tb.tb_frame.f_code.co_filename.endswith("asyncio/locks.py")
