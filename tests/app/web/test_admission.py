"""`serve --workers 2` probed as a hostile or unlucky user would, with raw sockets against
the real processes: page requests that never connect (a link previewer, a jam) hold no
seat, every limit counts sessions with the same numbers at the front and the workers,
and malformed HTTP gets a 400 while the log says one line a second per kind. A worker's
seats over a real pipe: the front's answer, or a refusal when it does not answer."""

from __future__ import annotations

import multiprocessing
import socket
import threading
import time
import urllib.parse

from app.web.server.capacity import Limits
from app.web.server.gate import BAD_REQUEST
from app.web.workers.balance import Balancer
from app.web.workers.worker import ParentPipe, SharedSeats
from tests.support.raw_client import become_a_tab, connect_from, drain, raw_http
from tests.support.serving import serving
from tests.support.waiting import until
from tests.support.workers import collect_output, front_port, get, stats, worker

WORKERS = ("--workers", "2", "--port", "0", "--rerun", "off")
BURST = 50  # requests of each malformed kind
MALFORMED = (
    b"GARBAGE\r\n\r\n",  # not HTTP
    b"POST / HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n",  # not GET
    b"GET / HTTP/1.0\r\n\r\n",  # not HTTP/1.1
)


def _tab(port: int, source: str):
    """What a browser does from `source`: follow the redirect, open the websocket, send
    a camera. (worker port, websocket)."""
    r = get(port, "/", source=source)
    assert r.status == 303, r.body
    worker_port = urllib.parse.urlsplit(r.getheader("Location")).port
    ws = connect_from(source, worker_port, cookie=r.getheader("Set-Cookie").split(";")[0])
    become_a_tab(ws)
    return worker_port, ws


def _sessions(port: int, tabs) -> dict[int, int]:
    """Seats taken per worker port (the tabs are read meanwhile, as live tabs are)."""
    for _, ws in tabs:
        drain(ws, 0.02)
    return {w["port"]: w["n_sessions"] for w in stats(port)["workers"]}


def test_page_requests_that_never_connect_hold_no_seat_and_every_limit_counts_sessions():
    args = (*WORKERS, "--max-sessions", "4", "--max-sessions-per-address", "3")
    with serving(*args, timeout=120) as (proc, line):
        lines = collect_output(proc)
        port = front_port(line)
        # The jam: 4 bare GETs from 4 addresses, 5 from one, within a second or so.
        jam = [get(port, "/", source=f"127.0.0.{k}") for k in (2, 3, 4, 5)]
        jam += [get(port, "/", source="127.0.0.1") for _ in range(5)]
        assert [r.status for r in jam] == [303] * 9 and stats(port)["n_sessions"] == 0
        tabs = []
        try:
            tabs += [_tab(port, "127.0.0.1") for _ in range(3)]  # up to its 3 per address
            until(lambda: sum(_sessions(port, tabs).values()) == 3, 30, "3 sessions")
            r = get(port, "/", source="127.0.0.1")
            assert r.status == 503 and b"Server full (3 sessions per address, 127.0.0.1)" in r.body
            tabs.append(_tab(port, "127.0.0.6"))
            until(lambda: sum(_sessions(port, tabs).values()) == 4, 30, "4 sessions")
            assert sorted(_sessions(port, tabs).values()) == [2, 2]  # spread over both
            r = get(port, "/", source="127.0.0.7")
            assert r.status == 503 and b"Server full (4 sessions)." in r.body
            # A tab that opens a worker's own port: the same limit, the same number.
            direct = [connect_from("127.0.0.7", w["port"]) for w in stats(port)["workers"]]
            for ws in direct:
                become_a_tab(ws)
            for k in (1, 2):
                until(lambda k=k: any(f"worker {k} " in x and "server full (4 sessions)" in x
                                      for x in lines), 30, f"worker {k} refusing")  # fmt: skip
            assert sum(_sessions(port, tabs).values()) == 4
            tabs.pop(0)[1].close()  # a tab closes: its seat is free at once
            until(lambda: get(port, "/", source="127.0.0.7").status == 303, 30, "a free seat")
        finally:
            for _, ws in tabs:
                ws.close()
        assert not [x for x in lines if "Traceback" in x], lines


def test_malformed_http_gets_a_400_and_the_log_one_line_a_second_per_kind():
    with serving(*WORKERS, timeout=120) as (proc, line):
        lines = collect_output(proc)
        port = front_port(line)
        for target, who in ((port, "haptic-guide"), (worker(port, 2)["port"], "worker 2")):
            start, t0 = len(lines), time.monotonic()
            for _ in range(BURST):
                for request in MALFORMED:
                    head, _, body = raw_http(target, request).partition(b"\r\n\r\n")
                    assert head.startswith(b"HTTP/1.1 400 Bad Request"), (request, head)
                    assert body == BAD_REQUEST.encode()  # one short line
                socket.create_connection(("127.0.0.1", target)).close()  # a probe: no line
            seconds = time.monotonic() - t0
            # A refusal of another kind last: once its line is out, the burst's are too.
            assert get(target, "/", Host=f"elsewhere.example:{target}").status == 403
            until(lambda s=start: any("elsewhere.example" in x for x in lines[s:]), 20, "its line")
            said = lines[start:]
            malformed = [x for x in said if "malformed HTTP" in x]
            assert 1 <= len(malformed) <= 1 + seconds, (who, seconds, said)
            assert len(said) == len(malformed) + 1, (who, said)  # and nothing else
            assert not [x for x in said if "Traceback" in x or "handshake failed" in x], said


def test_a_workers_seats_are_the_fronts_answer_over_a_real_pipe():
    front_end, worker_end = multiprocessing.Pipe()
    done = threading.Event()
    parent = ParentPipe(worker_end)
    threading.Thread(target=parent.serve, args=(done,), daemon=True).start()
    seats = SharedSeats(Limits(max_sessions=2), parent, timeout=0.5)
    balancer = Balancer(Limits(max_sessions=1), [1])
    answering = threading.Event()
    answering.set()

    def front() -> None:  # the parent's side: WorkerPool._message, for worker 1
        while not done.is_set():
            if front_end.poll(0.05):
                msg = front_end.recv()
                if msg["type"] == "take" and answering.is_set():
                    reason = balancer.take(1, msg["tab"], msg["address"])
                    front_end.send({"type": "taken", "id": msg["id"], "reason": reason})
                elif msg["type"] == "free":
                    balancer.free(1, msg["tab"])

    answerer = threading.Thread(target=front, daemon=True)
    answerer.start()
    try:
        assert seats.take(1, "a") is None and seats.addresses() == ["a"]
        # The worker's own limits would admit a second: the front's say no.
        assert seats.take(2, "b") == "server full (1 sessions)" and seats.addresses() == ["a"]
        seats.free(1)
        until(lambda: balancer.n_sessions == 0, 5, "the front to free the seat")
        answering.clear()  # a front that does not answer: refused, and nothing held
        assert seats.take(3, "c") == "the front did not answer in 0.5 s"
        assert seats.addresses() == [] and balancer.n_sessions == 0
    finally:
        done.set()
        answerer.join(5)
        front_end.close()
        worker_end.close()
