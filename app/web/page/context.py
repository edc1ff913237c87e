"""What a panel of the page knows of it: one small context per tab.

A panel (Take part, Trial, Guidance, Arm, Compare H, Results, the drags on the
workspace) adds its widgets to the tab's GUI and acts only through a
`PageContext`: it submits a command to the tab's session (`submit_on`: on a
world of another task, the person's arm carried over; `stop`: end the world's
driver), refuses a value no control can send, shows an error, makes a typed number
field, and reads the world as the page last drew it. It never sees the page, so
what the page shows and when it redraws stay the page's own.

Panels' callbacks run on the page-input worker (app/web/page/inputs.py: the value
as the person sent it) and a command's result on the physics loop:
what they show goes through the tab's inbox (app/web/page/inbox.py, `post`), and the
page's refresh shows it. Only the refresh writes the page.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterable
from concurrent.futures import Future
from typing import TYPE_CHECKING

from app.realtime import drivers
from app.web.page.numbers import NumberField
from controllers.laws import LawError

if TYPE_CHECKING:
    import viser

    from app.realtime.session import Session
    from app.realtime.world_view import WorldView
    from app.web.page.echo import EchoGuard
    from app.web.page.inbox import Inbox
    from app.web.page.messages import Messages

log = logging.getLogger(__name__)


class PageContext:
    """The tab's client and session, and what a panel may do with the page: submit a
    command (on the world shown or on one of another task), stop the world's driver,
    refuse a value, show or clear an error, make a number field, read the world shown
    (`view`), and `post` a change of its own widgets to the page's refresh."""

    def __init__(self, client: viser.ClientHandle, session: Session, messages: Messages,
                 echo: EchoGuard, touch: Callable[[], None], inbox: Inbox) -> None:  # fmt: skip
        self.client = client  # the tab: its GUI, notifications, downloads
        self.gui = client.gui
        self.session = session  # snapshots, pause, a world handed over whole
        self.touch = touch  # input from this tab: it is not idle
        self.view: WorldView | None = None  # the world as the page last drew it
        self.number_fields: list[NumberField] = []  # every field made (the page settles them)
        self._messages = messages
        self._echo = echo
        self.post = inbox.post  # post(fn, *args): fn(*args) on the refresh thread, next refresh

    def submit(self, fn: Callable, what: str = "", *, keep_message: bool = False) -> Future:
        """Queue fn(world) on the session, clearing the error line first (unless
        `keep_message`); its error, if any, is shown prefixed by `what`. A choice made
        on the page first ends a driver that holds the setting (a running Compare H or
        Take part run: `drivers.stop`; the autopilot stays on)."""
        choice = what.rstrip(": ") or "another choice"

        def cmd(w):
            drivers.stop(w, choice, holding="setting")
            return fn(w)

        return self._send(cmd, what, keep_message)

    def stop(self, what: str = "stop: ") -> Future:
        """Queue the end of the world's driver (`drivers.stop`), why: `what`."""
        return self._send(lambda w: drivers.stop(w, what.rstrip(": ")), what, False)

    def _send(self, cmd: Callable, what: str, keep_message: bool) -> Future:
        self.touch()
        if not keep_message:
            self.clear_error()
        fut = self.session.submit(cmd)
        fut.add_done_callback(lambda f: self._report(f, what))
        return fut

    def submit_on(self, device: str | None, task: str, fn: Callable, what: str,
                  setting: str = "C2") -> None:  # fmt: skip
        """Queue fn(world) on a world of `device` (None: the one shown) and `task`: the
        tab's own if it shows them, else a new one (at `setting`) built here and handed
        over whole, with the person's arm (the driver of the old world lets go first)."""
        from app.realtime.world_view import build_world

        v = self.view
        world = None
        if v is not None and (device or v.device, task) != (v.device, v.task):
            try:
                world = build_world(device or v.device, task, setting)
            except Exception as exc:
                self.show_error(f"{what}{exc}")
                return
        session = self.session

        def go(w):
            if world is not None:
                drivers.carry_arm(w, world)
                drivers.stop(w, what.rstrip(": "))
                session.replace_world(world)
                w = world
            return fn(w)

        self.submit(go, what)

    def _report(self, fut: Future, what: str) -> None:
        """A command is done (on the physics loop): its error, if any, to the inbox."""
        exc = fut.exception() if not fut.cancelled() else None
        if exc is not None:
            self.post(self._failed, exc, what)

    def _failed(self, exc: BaseException, what: str) -> None:
        message = f"{what}{exc}" if what else str(exc)
        v = self.view
        if isinstance(exc, LawError) and v is not None:  # the world kept its law
            message += f"; still on {v.setting.name} ({v.setting.law.label})"
        self._messages.error(message)
        self._echo.forget("setting", "arm")  # show the values in use again

    def refuse(self, control: str, value: object, choices: Iterable[str]) -> None:
        """A value no control of this page can send (a crafted client): say so in
        this tab only, log one line, and show the values in use again."""
        shown = repr(value) if len(repr(value)) <= 40 else repr(value)[:40] + "..."
        log.warning("tab %s: unexpected %s value %s", self.client.client_id, control, shown)
        self.show_error(f"unexpected {control} {shown}; choose one of {', '.join(choices)}")
        self.post(self._echo.forget, "world", "setting")  # the refresh shows the values in use

    def show_error(self, message: str) -> None:
        """A visible message that changes nothing else (at the next refresh)."""
        self.post(self._messages.error, message)

    def clear_error(self) -> None:
        """Hide the error line (an input that was applied; at the next refresh)."""
        self.post(self._messages.clear)

    def number_field(self, label: str, name: str, unit: str, lo: float, hi: float,
                     on_value: Callable[[float], None]) -> NumberField:  # fmt: skip
        """A numeric field parsed as typed (app/web/page/numbers.py): one call per field."""
        field = NumberField(self.gui, f"{label} ({unit})", name=name, unit=unit,
                            lo=lo, hi=hi, on_value=on_value)  # fmt: skip
        field.handle.on_update(lambda e: self.touch() if e.client is not None else None)
        self.number_fields.append(field)
        return field
