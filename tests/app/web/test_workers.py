"""`serve --workers N`: the least-loaded choice, the front's redirect (real HTTP against
the real front server), the file names per worker, and real worker processes (raw
websocket clients, no browser): different workers, /stats.json, a worker killed."""

from __future__ import annotations

import json
import os
import signal
import socket
import urllib.parse

import pytest

from app.web.server.capacity import Limits
from app.web.server.gate import PortInUse
from app.web.workers.balance import PENDING_S, STALE_S, Balancer, shares
from app.web.workers.front import FrontServer, with_token
from app.web.workers.pool import exit_status
from app.web.workers.worker import record_path, toggle_label, worker_cookie
from tests.support.raw_client import become_a_tab, connect, drain
from tests.support.serving import serving
from tests.support.waiting import until
from tests.support.workers import (
    SESSION_KEYS,
    TOP_KEYS,
    WORKER_KEYS,
    collect_output,
    front_port,
    get,
    stats,
    worker,
)


def _ready(balancer: Balancer, now: float = 0.0, **sessions: int) -> Balancer:
    """Every worker reports (w1=2: worker 1 has two sessions from address 'x')."""
    for k, load in balancer.loads.items():
        load.report(now)
        for cid in range(sessions.get(f"w{k}", 0)):
            assert balancer.take(k, cid, "x") is None
    return balancer


# -- the choice --------------------------------------------------------------------


def test_shares_split_the_server_limit_over_the_workers():
    assert shares(8, 2) == [4, 4] and shares(9, 2) == [5, 4] and shares(3, 3) == [1, 1, 1]
    assert sum(shares(41, 6)) == 41
    with pytest.raises(ValueError, match="--max-sessions 1 is less than --workers 2"):
        shares(1, 2)


def test_the_least_loaded_worker_gets_the_tab_ties_to_the_lower_number():
    b = _ready(Balancer(Limits(max_sessions=12, max_per_address=12), [4, 4, 4]), w1=2, w3=1)
    assert b.choose("a", 0.0) == (2, None)  # w2 has none
    assert b.choose("b", 0.0) == (2, None)  # w2 has one pending, w3 one session: tie, w3 > w2
    assert b.choose("c", 0.0) == (3, None)  # w1 2, w2 2 (pending), w3 1
    assert [load.load for load in b.loads.values()] == [2, 2, 2]


def test_two_tabs_right_after_each_other_land_on_different_workers():
    b = _ready(Balancer(Limits(), [4, 4]))
    first, _ = b.choose("127.0.0.1", 0.0)
    second, _ = b.choose("127.0.0.1", 0.1)  # before the first has connected
    assert {first, second} == {1, 2}


def test_a_redirect_settles_when_a_tab_connects_there_or_after_a_while():
    b = _ready(Balancer(Limits(max_sessions=8, max_per_address=8), [4, 4]))
    load = b.loads[1]
    load.pending.extend([(0.0, "a"), (1.0, "b"), (1.2, "c")])
    assert b.take(1, 7, "b") is None  # b's tab connected: its own redirect settles
    assert load.sessions == {7: "b"} and list(load.pending) == [(0.0, "a"), (1.2, "c")]
    assert b.take(1, 8, "z") is None  # a tab from elsewhere (a direct link): the oldest
    assert load.load == 3 and list(load.pending) == [(1.2, "c")]
    load.report(1.2 + PENDING_S + 0.1)  # never connected: forgotten
    assert load.load == 2 and not load.pending
    b.free(1, 7)
    b.free(1, 7)  # twice: nothing more
    assert load.sessions == {8: "z"}


def test_redirects_never_hold_a_seat_a_real_tab_gets_in_below_the_cap():
    # The jam of issue 20: bare page requests (a link previewer) that never connect.
    b = _ready(Balancer(Limits(max_sessions=4, max_per_address=4), [2, 2]))
    for address in ("p1", "p2", "p3", "p4", "x", "x", "x", "x", "x"):
        assert b.choose(address, 0.0)[1] is None  # redirected, never refused
    number, reason = b.choose("x", 1.0)  # a real tab, from the address of 5 bare GETs
    assert reason is None and b.take(number, 1, "x") is None
    assert b.n_sessions == 1
    for cid, address in ((2, "x"), (3, "y")):
        assert b.take(b.choose(address, 1.0)[0], cid, address) is None
    number, _ = b.choose("y", 1.0)  # the last seat: it goes to the worker with room
    assert len(b.loads[number].sessions) < b.loads[number].share
    assert b.take(number, 4, "y") is None
    # Full: the front and the workers say the same.
    assert b.choose("z", 1.0) == (None, "server full (4 sessions)")
    assert b.take(1, 5, "z") == b.take(2, 5, "z") == "server full (4 sessions)"


def test_no_tab_for_a_worker_that_is_not_ready_silent_or_at_its_share():
    b = Balancer(Limits(max_sessions=4, max_per_address=4), [2, 2])
    assert b.choose("a", 0.0) == (None, "no worker is ready (starting or restarting)")
    _ready(b, 0.0, w1=2)
    assert b.choose("a", 0.0) == (2, None)  # w1 is at its share
    assert b.choose("a", STALE_S + 1.0) == (None, "server full (4 sessions)")  # w2 silent
    b.loads[2].reset()  # w2 died: its share is gone until it is back
    assert b.choose("a", 0.0) == (None, "server full (2 sessions)")


def test_the_limits_hold_over_all_workers_sessions_not_redirects():
    b = _ready(Balancer(Limits(max_sessions=4, max_per_address=2), [2, 2]))
    assert b.choose("a", 0.0)[0] == 1 and b.choose("a", 0.0)[0] == 2
    assert b.choose("a", 0.0)[1] is None  # two redirects, no session yet: still open
    assert b.take(1, 1, "a") is None and b.take(2, 1, "a") is None
    why = "server full (2 sessions per address, a)"
    assert b.choose("a", 0.0) == (None, why) and b.take(1, 2, "a") == why
    assert b.take(1, 3, "b") is None and b.take(2, 3, "b") is None
    assert b.choose("c", 0.0) == (None, "server full (4 sessions)")
    b.free(2, 3)
    assert b.choose("c", 0.0)[0] == 2  # the seat freed, on the worker it was freed on


# -- names per worker ----------------------------------------------------------------


def test_recordings_of_each_worker_have_their_own_names():
    assert str(record_path("out/run.rrd", 1)) == "out/run.rrd"  # as one process
    assert str(record_path("out/run.rrd", 2)) == "out/run-w2.rrd"
    assert str(record_path("out/run.rrd", 2, 1)) == "out/run-w2-restart1.rrd"
    assert str(record_path("out/run.rrd", 1, 2)) == "out/run-w1-restart2.rrd"
    assert toggle_label("tab3", 1) == "tab3" and toggle_label("tab3", 2) == "w2-tab3"
    assert exit_status(-9) == "killed by signal 9 (SIGKILL)" and exit_status(2) == "exit code 2"


def test_the_redirect_target_keeps_the_query_and_puts_the_token_first():
    assert with_token("/?fixedDpr=0.5", None) == "/?fixedDpr=0.5"
    assert with_token("/?fixedDpr=0.5&token=old", "T") == "/?token=T&fixedDpr=0.5"
    assert with_token("/", "T") == "/?token=T"


# -- the front server, for real over HTTP, with a pool that is only its choice -------------


class _Pool:
    """What the front asks of a `WorkerPool`: a choice and the stats."""

    def __init__(self, choice=(2, 45678, 1), reason=None) -> None:
        self.choice, self.reason = choice, reason
        self.asked: list[str | None] = []

    def choose(self, address):
        self.asked.append(address)
        return (self.choice, None) if self.reason is None else (None, self.reason)

    def stats(self, last=None):
        self.asked_stats = last
        return {"n_sessions": 1, "workers": [{"worker": 1, "sessions": [{"rtf": 1.0}]}]}


@pytest.fixture
def front():
    servers: list[FrontServer] = []

    def start(pool, token=None, host="127.0.0.1"):
        server = FrontServer(host, 0, token)
        server.serve(pool)
        servers.append(server)
        return server

    yield start
    for server in servers:
        server.stop()


def test_the_front_redirects_to_the_chosen_worker_at_the_host_name_the_browser_used(front):
    pool = _Pool()
    server = front(pool)
    r = get(server.port, "/?fixedDpr=0.5", Host=f"localhost:{server.port}")
    assert r.status == 303 and r.getheader("Cache-Control") == "no-store"
    assert r.getheader("Location") == "http://localhost:45678/?fixedDpr=0.5"
    assert r.getheader("Set-Cookie").startswith(f"{worker_cookie(45678)}=1;")  # start 1
    assert pool.asked == ["127.0.0.1"]  # the client's address, for the per-address limit
    r = get(server.port, "/some/page")
    assert r.getheader("Location") == "http://127.0.0.1:45678/some/page"


def test_the_front_applies_the_front_door_and_keeps_the_token(front):
    pool = _Pool()
    server = front(pool, token="sesame")
    assert get(server.port, "/").status == 403  # no token
    assert get(server.port, "/?token=wrong").status == 403
    assert get(server.port, "/?token=sesame", Host=f"evil.example:{server.port}").status == 403
    assert get(server.port, "/?token=sesame", Origin="http://evil.example").status == 403
    assert pool.asked == []  # refused before any worker is chosen
    r = get(server.port, "/?token=sesame&fixedDpr=0.5")
    assert r.status == 303
    assert r.getheader("Location") == "http://127.0.0.1:45678/?token=sesame&fixedDpr=0.5"
    cookies = r.headers.get_all("Set-Cookie")
    token_cookie = next(c for c in cookies if c.startswith(server.door.cookie_name))
    r = get(server.port, "/", Cookie=token_cookie.split(";")[0])  # the token by cookie
    assert r.status == 303 and r.getheader("Location").endswith("/?token=sesame")


def test_a_full_server_is_503_with_the_reason(front):
    server = front(_Pool(reason="server full (8 sessions)"))
    r = get(server.port, "/")
    assert r.status == 503 and b"Server full (8 sessions). This tab gets no session" in r.body


def test_stats_json_for_this_machine_or_with_the_token(front):
    server = front(_Pool())
    r = get(server.port, "/stats.json")
    assert r.status == 200 and r.getheader("Content-Type") == "application/json"
    assert json.loads(r.body)["workers"][0]["sessions"] == [{"rtf": 1.0}]
    pool = _Pool()
    server = front(pool)
    assert get(server.port, "/stats.json?last=10").status == 200 and pool.asked_stats == 10.0
    for bad in ("0", "-1", "x", "61", "nan"):
        r = get(server.port, f"/stats.json?last={bad}")
        assert r.status == 400 and b"last must be > 0 and <= 60 s" in r.body, bad
    guarded = front(_Pool(), token="sesame")
    assert get(guarded.port, "/stats.json").status == 403
    assert get(guarded.port, "/stats.json?token=sesame").status == 200


def test_a_taken_port_is_an_error_and_auto_takes_the_next():
    with socket.socket() as blocker:
        blocker.bind(("127.0.0.1", 0))
        blocker.listen()
        port = blocker.getsockname()[1]
        with pytest.raises(PortInUse, match=f"port {port} on 127.0.0.1 is in use"):
            FrontServer("127.0.0.1", port, None)
        other = FrontServer("127.0.0.1", port, None, next_free_port=True)
        assert other.port > port
        other.stop()


# -- real workers --------------------------------------------------------------------------


def _tab_on_a_worker(port: int):
    """What a browser does: follow the redirect, open the websocket, send a camera."""
    r = get(port, "/")
    assert r.status == 303, r.body
    worker_port = urllib.parse.urlsplit(r.getheader("Location")).port
    cookie = r.getheader("Set-Cookie").split(";")[0]
    ws = connect(worker_port, cookie=cookie)
    become_a_tab(ws)
    return worker_port, ws


def _sessions(stats: dict) -> dict[int, int]:
    """Per worker port, its started sessions (n_sessions also counts tabs starting)."""
    return {w["port"]: len(w["sessions"]) for w in stats["workers"]}


def test_tabs_land_on_different_workers_and_a_killed_worker_is_reported_and_restarted():
    with serving("--workers", "2", "--port", "0", "--rerun", "off", timeout=120) as (proc, line):
        lines = collect_output(proc)
        port = front_port(line)
        (p1, ws1), (p2, ws2) = _tab_on_a_worker(port), _tab_on_a_worker(port)
        try:
            assert p1 != p2  # the second went elsewhere before the first had connected
            until(lambda: _sessions(stats(port)) == {p1: 1, p2: 1} or drain(ws1, 0.05)
                  or drain(ws2, 0.05), 30, "a session on each worker")  # fmt: skip
            now = stats(port, last=2)
            assert set(now) == TOP_KEYS and now["n_sessions"] == 2 and now["max_sessions"] == 8
            second = worker(port, on_port=p2)
            for w in now["workers"]:
                assert set(w) == WORKER_KEYS and w["fresh"] and w["n_sessions"] == 1
                (s,) = w["sessions"]
                assert set(s) == SESSION_KEYS and s["lag_p99"] is not None and s["error"] is None
            until(
                lambda: (
                    all(s["fps"] for w in stats(port)["workers"] for s in w["sessions"])
                    or drain(ws1, 0.05)
                    or drain(ws2, 0.05)
                ),
                30,
                "each page's frames counted",
            )
            a = worker(port, on_port=p1)["sessions"][0]["sim_time"]
            drain(ws1, 0.3)
            b = worker(port, on_port=p1)["sessions"][0]["sim_time"]
            assert 0.2 < b - a < 1.0  # as of each request, not of the last periodic report
            # Kill the second tab's worker: reported, restarted on its port; the first runs on.
            os.kill(second["pid"], signal.SIGKILL)
            until(lambda: any("killed by signal 9 (SIGKILL)" in x for x in lines), 20, "the log")
            said = next(x for x in lines if "killed by signal 9" in x)
            k = second["worker"]
            assert f"worker {k} (pid {second['pid']}, port {p2}) stopped" in said
            t0 = worker(port, on_port=p1)["sessions"][0]
            back = until(lambda: worker(port, k)["state"] == "ready" and worker(port, k), 120,
                         "the worker restarted")  # fmt: skip
            assert back["port"] == p2 and back["restarts"] == 1 and back["pid"] != second["pid"]
            assert back["last_exit"]["code"] == -9

            def on_first():
                drain(ws1, 0.1)
                s = worker(port, on_port=p1)["sessions"][0]
                return s["sim_time"] > t0["sim_time"] + 1.0 and s

            t1 = until(on_first, 20, "the first tab's session stepping on")
            assert t1["tab"] == t0["tab"] and t1["error"] is None
        finally:
            ws1.close()
            ws2.close()
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=60) == 0


def _block(port: int) -> socket.socket:
    """Take a port (as another program might) before a restarted worker binds it."""
    blocker = socket.socket()
    blocker.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    until(lambda: _try_bind(blocker, port), 10, f"port {port} free", 0.01)
    blocker.listen()
    return blocker


def _try_bind(sock: socket.socket, port: int) -> bool:
    try:
        sock.bind(("127.0.0.1", port))
    except OSError:
        return False
    return True


def test_a_worker_that_cannot_come_back_stays_down_and_without_workers_serve_exits_1():
    with serving("--workers", "2", "--port", "0", "--rerun", "off", timeout=120) as (proc, line):
        lines = collect_output(proc)
        port = front_port(line)
        first, second = worker(port, 1), worker(port, 2)
        blockers = []
        try:
            os.kill(second["pid"], signal.SIGKILL)
            blockers.append(_block(second["port"]))  # every restart finds its port taken
            until(lambda: worker(port, 2)["state"] == "failed", 120, "worker 2 given up")
            assert any("not restarted (already 3 times)" in x for x in lines), lines
            assert sum(f"port {second['port']} on 127.0.0.1 is in use" in x for x in lines) == 3
            assert worker(port, 1)["state"] == "ready"  # the other serves on
            r = get(port, "/")
            assert r.status == 303 and f":{first['port']}/" in r.getheader("Location")
            os.kill(first["pid"], signal.SIGKILL)
            blockers.append(_block(first["port"]))
            assert proc.wait(timeout=120) == 1  # no worker left
        finally:
            for b in blockers:
                b.close()
        until(lambda: any("no worker left" in x for x in lines), 10, "serve saying why")


def test_stats_line_has_the_lag_p99_of_the_last_seconds():
    from app.realtime.loop import Loop
    from app.realtime.session import Session
    from app.web.server.load_report import session_stats
    from scenes.world import make_world

    clock = [0.0]
    s = Session(make_world("III", "C2"), clock=lambda: clock[0], loop=Loop(0.005, run=False))
    assert session_stats(7, s, 1.0)["lag_p99"] is None  # no batch yet
    for k in range(400):  # batches 50 ms apart (lag 50 ms), then 200 on time (5 ms)
        clock[0] += 0.05 if k < 200 else 0.005
        s.advance()
    line = session_stats(7, s, 0.5)  # the last 0.5 s: 100 batches of 5 ms
    assert (
        line["tab"] == 7 and line["batches"] == 399 and line["stalls"] == 0
    )  # the first sets the origin
    assert line["lag_p99"] == pytest.approx(0.005, abs=0.001)
    assert session_stats(7, s, None)["lag_p99"] == pytest.approx(0.05, abs=0.001)
    assert set(line) >= {"sim_time", "lag", "lag_max", "rtf", "paused", "error", "fps"}
    assert line["fps"] is None and session_stats(7, s, 0.5, 29.5)["fps"] == 29.5
