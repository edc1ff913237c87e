"""The page without a browser: what it sends a tab, how often, and how it copies
the session into its widgets.

A real viser server and one raw websocket client stand in for the tab; the
messages queued for it are counted. Time is the `wall` the caller passes in,
never the clock.
"""

from __future__ import annotations

import dataclasses
import threading

import numpy as np
import pytest
import viser

from app.realtime.session import Session
from app.realtime.world_view import build_world, view_of
from app.web.draw.sending import SEND_TOL, Every, Sent
from app.web.page.echo import EchoGuard
from tests.support.raw_client import become_a_tab, connect
from tests.support.waiting import until

# ----------------------------------------------------------------- pure parts


def test_sent_skips_what_moved_less_than_its_tolerance():
    node = type("Node", (), {"name": "/n"})()
    sent = Sent()
    assert sent.set(node, "position", (0.0, 0.0, 0.0))
    assert not sent.set(node, "position", (0.5 * SEND_TOL, 0.0, 0.0))  # below: skipped
    assert node.position == (0.0, 0.0, 0.0)
    assert sent.set(node, "position", (2 * SEND_TOL, 0.0, 0.0))  # above: sent
    assert node.position == (2 * SEND_TOL, 0.0, 0.0)
    assert sent.set(node, "points", np.zeros((2, 2, 3)))  # another attribute, another shape
    assert (sent.sent, sent.skipped) == (3, 1)
    sent.forget()
    assert sent.set(node, "position", (2 * SEND_TOL, 0.0, 0.0))  # sent again after forget


def test_sent_compares_tuples_and_arrays_by_their_numbers():
    node = type("Node", (), {"name": "/n"})()
    sent = Sent()
    assert sent.set(node, "position", np.zeros(3))
    assert not sent.set(node, "position", (0.0, 0.0, 0.0))  # a tuple after an array
    assert sent.set(node, "position", (0.0, 2 * SEND_TOL, 0.0))
    assert not sent.set(node, "position", (0.0, 2.5 * SEND_TOL, 0.0))  # tuple after tuple
    assert sent.set(node, "position", (0.0, 0.0))  # another length: sent
    assert sent.set(node, "position", (0.0, float("nan"), 0.0))  # NaN is never the same
    assert sent.set(node, "position", np.zeros(3))  # an array after a tuple


def test_sent_exact_sends_a_flag_or_text_once_until_it_changes_or_is_forgotten():
    node = type("Node", (), {"name": "/n"})()
    sent = Sent()
    assert sent.exact(node, "visible", True) and node.visible is True
    assert not sent.exact(node, "visible", True)  # unchanged: not set again
    node.visible = "touched"
    assert not sent.exact(node, "visible", True) and node.visible == "touched"
    assert sent.exact(node, "visible", False) and node.visible is False
    assert sent.exact(node, "text", "e x10") and not sent.exact(node, "text", "e x10")
    sent.forget()
    assert sent.exact(node, "visible", False)  # sent again after forget


def test_every_lets_a_call_through_once_a_period_of_the_wall_time_given():
    every = Every(0.1)
    walls = [0.0, 0.03, 0.06, 0.095, 0.12, 0.2, 0.21]
    assert [every.due(w) for w in walls] == [True, False, False, True, False, True, False]
    assert every.due(0.22, period=0.01)  # a shorter period this once
    every.reset()
    assert every.due(0.23)


def test_the_echo_guard_shows_each_value_once_until_forgotten():
    echo = EchoGuard()
    assert echo.changed("setting", "C2") and not echo.changed("setting", "C2")
    assert echo.changed("setting", "C3") and echo.shown("setting") == "C3"
    assert echo.changed("arm", None) and not echo.changed("arm", None)
    echo.forget("setting")
    assert echo.shown("setting") is None and echo.changed("setting", "C3")
    echo.forget()
    assert echo.changed("arm", None)


# ----------------------------------------------------------------- on a real viser server


def _read_all(ws) -> None:
    """Receive what the server sends, as a live tab would, until the socket closes."""
    try:
        while True:
            ws.recv()
    except Exception:
        return


@pytest.fixture(scope="module")
def client():
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    ws = connect(server.get_port())
    threading.Thread(target=_read_all, args=(ws,), daemon=True).start()
    try:
        become_a_tab(ws)
        yield until(lambda: next(iter(server.get_clients().values()), None), what="a client")
    finally:
        ws.close()
        server.stop()


@pytest.fixture
def sent_messages(client):
    """The scene-node messages queued for the client while the test runs."""
    conn = client.scene._websock_interface
    log: list = []
    queue = conn.queue_message

    def counting(message):
        if str(getattr(message, "name", "")).startswith("/ws"):
            log.append(message)
        queue(message)

    conn.queue_message = counting
    yield log
    del conn.queue_message  # the class's method again


def _session(task: str = "positioning") -> Session:
    session = Session(build_world("B", task), view=view_of)
    session.advance(0.0)
    session.advance(0.05)
    return session


def _moved(snap, dx: float):
    """The same snapshot with the tool dx (m) to the right."""
    return dataclasses.replace(snap, sample=snap.sample._replace(px=snap.sample.px + dx))


def test_an_unchanged_snapshot_sends_nothing_and_a_tiny_move_is_skipped(client, sent_messages):
    from app.web.draw.workspace import Workspace

    ws = Workspace(client)
    snap = _session().snapshot()
    ws.draw_geometry(snap.view, first=True)
    ws.draw_state(snap, snap.view, forces=True, trail=True)
    assert sent_messages  # the first draw sends the state
    sent_messages.clear()
    ws.draw_state(snap, snap.view, forces=True, trail=True)
    assert ws.still and sent_messages == []  # unchanged: no messages at all
    ws.draw_state(_moved(snap, 0.5 * SEND_TOL), snap.view, forces=True, trail=True)
    assert not ws.still and sent_messages == []  # moved, by less than the tolerance
    ws.draw_state(_moved(snap, 3 * SEND_TOL), snap.view, forces=True, trail=True)
    moved = {(type(m).__name__, m.name) for m in sent_messages}
    assert ("SetPositionMessage", "/ws/tool") in moved
    assert all(m.name != "/ws/tool/grab" for m in sent_messages)  # its pad: a child, no message
    assert all(m.name != "/ws/p_d" for m in sent_messages)  # what did not move stays
    sent_messages.clear()
    ws.draw_state(_moved(snap, 6 * SEND_TOL), snap.view, forces=True, trail=True)
    assert not any(type(m).__name__ == "SetSceneNodeVisibilityMessage" for m in sent_messages)


def test_the_workspace_updates_its_nodes_never_re_creates_them(client, sent_messages):
    from app.web.draw.workspace import Workspace

    ws = Workspace(client)
    session = _session()
    ws.draw_geometry(session.snapshot().view, first=True)
    sent_messages.clear()
    session.submit(lambda w: w.hand.grab((0.0, 0.0)))
    for k in range(10):  # a drag: the hand pulls, the world moves, the page redraws
        session.submit(lambda w, k=k: w.hand.set_target(0.002 * k, 0.001 * k))
        session.advance(0.05 + 0.034 * (k + 1))
        snap = session.snapshot()
        ws.draw_state(snap, snap.view, forces=True, trail=True)
    kinds = {type(m).__name__ for m in sent_messages}
    assert kinds <= {
        "SetPositionMessage",
        "SceneNodeUpdateMessage",
        "SetSceneNodeVisibilityMessage",
    }
    per_draw = len(sent_messages) / 10
    assert per_draw <= 9.5, f"{per_draw} messages per redraw"  # 13 before nodes were merged, 10
    # before the tool's pad became its child


def test_the_trail_is_redrawn_at_its_own_rate_of_the_wall_time(client, sent_messages):
    from app.web.draw.workspace import TRAIL_PERIOD, Workspace

    ws = Workspace(client)
    session = _session()
    ws.draw_geometry(session.snapshot().view, first=True)
    session.submit(lambda w: w.hand.grab((0.0, 0.0)))
    sent_messages.clear()
    tool, trail = [], []
    for k in range(30):  # a second of a drag, drawn 30 times
        wall = k / 30
        session.submit(lambda w, k=k: w.hand.set_target(0.002 * k, 0.0))
        session.advance(0.05 + wall)
        snap = session.snapshot()
        n = len(sent_messages)
        ws.draw_state(snap, snap.view, forces=True, trail=True, wall=wall)
        names = {m.name for m in sent_messages[n:]}
        tool.append("/ws/tool" in names)
        trail.append("/ws/trail" in names)
    assert sum(tool) >= 28  # the tool follows every draw
    assert abs(sum(trail) - 1.0 / TRAIL_PERIOD) <= 1  # the trail at its own rate


def test_the_page_redraws_each_part_at_its_own_rate_of_the_wall_time(client, monkeypatch):
    from app.web.page import page as page_module

    session = _session()
    page = page_module.Page(client, session)
    calls = {"workspace": [], "plots": [], "status": []}
    for part, obj, name in (("workspace", page.workspace, "draw_state"),
                            ("plots", page.plots, "draw")):  # fmt: skip
        inner = getattr(obj, name)

        def spy(*a, _inner=inner, _part=part, **k):
            calls[_part].append(wall)
            return _inner(*a, **k)

        monkeypatch.setattr(obj, name, spy)
    status = page.status.gui_status
    session.submit(lambda w: w.hand.grab((0.0, 0.0)))
    wall = 0.0
    for i in range(60):  # a second of a drag, refreshed at 60 Hz (the caller's rate)
        wall = i / 60
        session.submit(lambda w, i=i: w.hand.set_target(0.0005 * i, 0.0))
        session.advance(0.05 + wall)
        before = status.content
        page.refresh(session.snapshot(), wall)
        if status.content != before:
            calls["status"].append(wall)
    n = {part: len(walls) for part, walls in calls.items()}
    assert n["workspace"] == 30  # 30 Hz: every other refresh
    assert n["plots"] == 10  # 10 Hz while it moves
    assert 4 <= n["status"] <= 5  # ~4 Hz text (a tenth of slack for the caller's jitter)
    gaps = np.diff(calls["workspace"])
    assert np.all(gaps >= 0.9 / 30)


def test_the_frame_rate_counts_frames_over_a_window_of_wall_time():
    from app.web.page.status_line import FrameRate

    rate = FrameRate(window=1.0)
    for i in range(31):  # a second at 30 frames a second
        rate.frame(i / 30)
    assert rate.fps == pytest.approx(30.0)
    for i in range(1, 16):  # the next second at 15
        rate.frame(1.0 + i / 15)
    assert rate.fps == pytest.approx(15.0)
    assert FrameRate().fps == 0.0  # nothing counted yet


def test_the_status_line_shows_the_pages_frames_a_second(client):
    from app.web.page.page import Page

    session = _session()
    page = Page(client, session)
    session.submit(lambda w: w.hand.grab((0.0, 0.0)))
    for i in range(121):  # two seconds refreshed at 60 Hz: the workspace at 30
        wall = i / 60
        session.submit(lambda w, i=i: w.hand.set_target(0.0003 * i, 0.0))
        session.advance(0.05 + wall)
        page.refresh(session.snapshot(), wall)
    assert page.frame_rate.fps == pytest.approx(30.0, abs=1.0)
    assert "· 30 fps" in page.status.gui_status.content


def test_the_panel_shows_the_sessions_setting_once_per_change(client, monkeypatch):
    from app.web.page.page import Page
    from scenes.presets import get_setting

    session = _session()
    page = Page(client, session)
    shown = []
    show = page.guidance.show
    monkeypatch.setattr(page.guidance, "show", lambda s: (shown.append(s.name), show(s)))
    for wall in (0.0, 0.1, 0.2):
        page.refresh(session.snapshot(), wall)
    assert shown == ["C2"]  # once, however many refreshes
    session.submit(lambda w: w.set_setting(get_setting("B", "C3")))
    session.advance(1.0)
    page.refresh(session.snapshot(), 0.3)
    page.refresh(session.snapshot(), 0.4)
    assert shown == ["C2", "C3"] and page.guidance.shown.name == "C3"
    page.echo.forget("setting")  # e.g. an input was refused: show the value in use again
    page.refresh(session.snapshot(), 0.5)
    assert shown == ["C2", "C3", "C3"]


def test_what_other_threads_show_goes_through_the_inbox_and_the_refresh_shows_it(client):
    """The page has one writer: a note, an error and a command's failure posted from
    other threads change no widget until the refresh empties the inbox, on its thread."""
    from app.web.page.page import Page

    session = _session()
    page = Page(client, session)
    page.refresh(session.snapshot(), 0.0)
    note, message = page.messages.gui_note, page.messages.gui_message
    writers: list[threading.Thread] = []
    original = page.messages.note

    def note_here(markdown: str) -> None:
        writers.append(threading.current_thread())
        original(markdown)

    page.messages.note = note_here
    others = [
        threading.Thread(target=page.show_note, args=("**Paused:** from the idle check",)),
        threading.Thread(target=page.show_error, args=("from the recorder",)),
    ]
    for t in others:
        t.start()
        t.join()
    failed = page.context.submit(lambda w: 1 / 0, "K: ")  # fails on the batch's thread
    session.advance(0.1)
    assert isinstance(failed.exception(), ZeroDivisionError)
    assert not note.visible and not message.visible and writers == []  # nothing written yet
    page.refresh(session.snapshot(), 0.2)
    assert writers == [threading.current_thread()]  # the refresh wrote it
    assert note.visible and note.content == "**Paused:** from the idle check"
    assert message.visible and "K: division by zero" in message.content
    page.close()
    page.show_note("after the tab went away")
    page.refresh(session.snapshot(), 0.3)
    assert note.content == "**Paused:** from the idle check"  # a closed page: dropped
