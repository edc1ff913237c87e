"""`haptic-guide serve`: parse the arguments, start `app.web.server.demo.DemoServer` (Contract 2).

haptic-guide serve [--host 127.0.0.1] [--port 8080|0|auto] [--scene NAME]
                   [--setting C2] [--record PATH.rrd] [--rerun web|spawn|off]
                   [--recordings DIR] [--token TOKEN] [--max-sessions N]
                   [--max-sessions-per-address N] [--idle-pause S] [--idle-timeout S]
                   [--max-recording-mb MB] [--recordings-budget-mb MB]
                   [--law pkg.module:LAW | --law path/file.py:LAW ...] [--workers N]
                   [--class DIR [--class-experiment I|II|III|IV]]

Each `--law` is loaded and checked before the server starts (a bad one: one
line on stderr, exit status 2) and joins the table of laws, so every tab's
controller menu offers it with its parameters.

`--workers N` (default: one per core, at most --max-sessions): with N > 1 this
process is the front on --port (`app.web.workers.front`), each new tab is sent to
the least-loaded of N worker processes (`app.web.workers.pool`), each a DemoServer
on a port of its own (the front admits every worker's tabs under the one
--max-sessions, and sends each worker at most its share). `--workers 1` is one
DemoServer on --port.

`--class DIR` (app/lab/class_dir.py) pools every finished Take part run of
every tab (every worker) in DIR, and `/class` shows the class's statistics
beside the paper's, the students' link and its QR code, who is running now, and the
teacher's controls (download trials.csv, a new class): for this machine without a
join token, else only with the teacher's token (`--teacher-token`, or a random one
printed in the class view's link), never with the students'. The folder is
checked before anything starts: a bad one is one line and exit 2. Beyond loopback,
the students' link names this machine's address on its network (app/web/server/join.py).
"""

from __future__ import annotations

import argparse
import contextlib
import ipaddress
import logging
import re
import signal
import sys
import threading
import urllib.parse
from collections.abc import Callable, Iterator

from app.cli.paths import load_law_args
from app.cli.serve_args import MB, cores, serve_parser
from app.web.server.capacity import Limits, default_max_sessions
from app.web.server.demo import DEFAULT_RECORDINGS, DemoServer
from app.web.server.join import WILDCARDS

TOKEN_CHARS = re.compile(r"[A-Za-z0-9_-]+")  # of --teacher-token (it goes in a URL as it is)


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add `serve` to an argparse subparsers object; returns the parser."""
    p = serve_parser(subparsers)
    p.set_defaults(func=run)
    return p


def attach_telemetry(server: DemoServer, args: argparse.Namespace) -> Callable[[], None] | None:
    """--record / --rerun: one rerun Telemetry per tab (`app.telemetry.feed.attach_to_server`).

    Adds to `server.session_hooks` / `server.close_hooks`; returns a function
    that flushes and closes every recording, or None when neither flag is given.
    """
    if not args.record and args.rerun in (None, "off"):
        return None
    from app.telemetry.feed import attach_to_server  # rerun is imported only when asked for

    return attach_to_server(server, args)


def run(args: argparse.Namespace) -> int:
    """Serve until Ctrl-C or SIGTERM. Returns the exit status."""
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    try:
        load_law_args(args)  # before anything starts: the pages build their menus from the table
        _check_class(args)
        _check_teacher_token(args)
        limits = _limits(args)
        workers = _worker_count(args, limits)
        if workers > 1:
            return _serve_workers(args, limits, workers)
        server = DemoServer(
            args.host,
            8080 if args.port == "auto" else args.port,
            verbose=False,
            next_free_port=args.port == "auto",
            **_server_kwargs(args, limits),
        )
    except (ValueError, OSError) as exc:
        return _error(exc)
    close_telemetry = attach_telemetry(server, args)
    _serve_stats(server, limits)
    if server.class_dir is not None:
        _serve_class(server.door, server.class_dir, server.url)
    with _sigterm() as done:
        _say_open(server.door, server.url, server.local_url, args.class_dir)
        try:
            _wait(done)
        finally:
            server.stop()
            if close_telemetry is not None:
                close_telemetry()
            print("haptic-guide: stopped", flush=True)
    return 0


def _serve_stats(server: DemoServer, limits: Limits) -> None:
    """/stats.json on the one server (as the front of --workers N serves it)."""
    from app.web.server.load_report import one_server_stats
    from app.web.server.routes import STATS_PATH, stats_route

    server.door.routes[STATS_PATH] = stats_route(
        server.door, lambda last: one_server_stats(server, limits.max_sessions, last)
    )


def _check_class(args: argparse.Namespace) -> None:
    """--class DIR: an existing folder that can be written in, whose trials.csv (if any)
    is a class's, of one experiment, the one --class-experiment names (ValueError: exit 2
    with one line; checked here, not as argparse's type, which prints its usage first)."""
    if args.class_dir is not None:
        from app.lab.class_dir import check_class_dir

        folder, args.class_experiment = check_class_dir(args.class_dir, args.class_experiment)
        args.class_dir = str(folder)


def _check_teacher_token(args: argparse.Namespace) -> None:
    """--teacher-token: with --class, URL-safe, not the students' --token (ValueError)."""
    t = args.teacher_token
    if t is None:
        return
    if args.class_dir is None:
        raise ValueError("--teacher-token is the class view's: it needs --class DIR")
    if not TOKEN_CHARS.fullmatch(t):
        raise ValueError(f"--teacher-token must be letters, digits, - and _, got {t!r}")
    if t == args.token:
        raise ValueError("--teacher-token must differ from --token (the students' token)")


def _serve_class(door, class_dir, join_url: str) -> None:
    """/class and the teacher's controls (app/web/server/class_view.py, routes.py)."""
    from app.web.server.routes import serve_class

    serve_class(door, class_dir, join_url)


def _limits(args: argparse.Namespace) -> Limits:
    """The flags' limits; no --max-sessions: the default for --workers (or one per core)."""
    n = args.max_sessions
    if n is None:
        n = default_max_sessions(args.workers or cores())
    return Limits(
        max_sessions=n,
        max_per_address=args.max_sessions_per_address,
        idle_pause_s=args.idle_pause,
        idle_free_s=args.idle_timeout,
    )


def _worker_count(args: argparse.Namespace, limits: Limits) -> int:
    """--workers, or one per core (at most one per session allowed)."""
    n = args.workers
    if n is None:
        return max(1, min(cores(), limits.max_sessions))
    if n > limits.max_sessions:
        raise ValueError(
            f"--workers {n} is more than --max-sessions {limits.max_sessions}: "
            "every worker needs at least one session"
        )
    return n


def _server_kwargs(args: argparse.Namespace, limits: Limits) -> dict:
    """The `DemoServer` keyword arguments of these flags (host and port aside)."""
    return {
        "scene": args.scene,
        "setting": args.setting,
        "recordings": args.recordings or DEFAULT_RECORDINGS,
        "token": args.token or None,
        "limits": limits,
        "max_recording_bytes": round(args.max_recording_mb * MB),
        "recordings_budget_bytes": round(args.recordings_budget_mb * MB),
        "class_dir": args.class_dir,
        "class_experiment": args.class_experiment,
        "teacher_token": args.teacher_token,
    }


def _serve_workers(args: argparse.Namespace, limits: Limits, n: int) -> int:
    """--workers N > 1: N worker processes behind the front (`app.web.workers.system`)."""
    from app.web.workers.pool import WorkerFailed
    from app.web.workers.system import WorkerSystem

    system = WorkerSystem(args.host, args.port, n, limits, _server_kwargs(args, limits),
                          record=args.record, rerun=args.rerun or "off",
                          laws=tuple(args.law or ()))  # fmt: skip
    with _sigterm() as done:
        try:
            system.start()
        except (WorkerFailed, OSError) as exc:
            return _error(exc)
        try:
            print(f"haptic-guide: {n} workers on ports {', '.join(map(str, system.ports))}",
                  flush=True)  # fmt: skip
            _say_open(system.front.door, system.url, system.local_url, args.class_dir)
            status = _wait(done, system.exhausted)
        finally:
            system.stop()
            print("haptic-guide: stopped", flush=True)
    return status


def _error(exc: Exception) -> int:
    print(f"haptic-guide serve: error: {exc}", file=sys.stderr, flush=True)
    return 2


def _say_open(door, url: str, local_url: str, class_dir: str | None = None) -> None:
    print(f"haptic-guide: open {url} in a browser (Ctrl-C to stop)", flush=True)
    if url != local_url:
        print(f"haptic-guide: on this machine: {local_url}", flush=True)
    if not door.loopback:
        print(f"haptic-guide: the students' link: {url}", flush=True)
        host = urllib.parse.urlsplit(url).hostname or ""
        if door.host in WILDCARDS and not _is_address(host):
            print(f"haptic-guide: no network address found: the link names this machine "
                  f"({host}); the students' devices must know that name", flush=True)  # fmt: skip
    if class_dir is not None:  # the teacher's view, not linked from the students' page
        print(f"haptic-guide: the class ({class_dir}): {class_view_url(door, url, local_url)}",
              flush=True)  # fmt: skip


def class_view_url(door, url: str, local_url: str) -> str:
    """The teacher's link to /class: with the teacher's token at the students' address,
    or (no join token) on this machine."""
    from app.web.server.routes import CLASS_PATH

    if door.token is None:
        return local_url.partition("?")[0].rstrip("/") + CLASS_PATH
    base = url.partition("?")[0].rstrip("/")
    return f"{base}{CLASS_PATH}?token={door.teacher_token}"


def _is_address(host: str) -> bool:
    try:
        ipaddress.ip_address(host)
    except ValueError:
        return False
    return True


@contextlib.contextmanager
def _sigterm() -> Iterator[threading.Event]:
    """SIGTERM sets the event (instead of ending the process) inside the block."""
    done = threading.Event()
    previous = signal.signal(signal.SIGTERM, lambda *_: done.set())
    try:
        yield done
    finally:
        signal.signal(signal.SIGTERM, previous)


def _wait(done: threading.Event, failed: threading.Event | None = None) -> int:
    """Until Ctrl-C or `done` (0), or `failed` (1: every worker gone)."""
    try:
        while not done.wait(0.5):
            if failed is not None and failed.is_set():
                print("haptic-guide serve: error: no worker left (see above)",
                      file=sys.stderr, flush=True)  # fmt: skip
                return 1
    except KeyboardInterrupt:
        pass
    return 0


def main(argv: list[str] | None = None) -> int:
    """`python -m app.cli.serve` without the umbrella CLI."""
    parser = argparse.ArgumentParser(prog="haptic-guide")
    sub = parser.add_subparsers(dest="command", required=True)
    add_parser(sub)
    args = parser.parse_args(["serve", *(sys.argv[1:] if argv is None else argv)])
    return args.func(args)


if __name__ == "__main__":
    raise SystemExit(main())
