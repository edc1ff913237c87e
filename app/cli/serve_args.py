"""The arguments of `haptic-guide serve`: their groups, their types and their checks.

Every value is checked here, at the boundary: a bad one is one line on
stderr naming what is allowed, and exit status 2 (argparse's).
"""

from __future__ import annotations

import argparse
import os

from app.cli.paths import add_law_arg, recordings_dir, rrd_output, typed_number
from app.lab.trial_row import NAMES
from app.telemetry.schema import DEFAULT_MAX_BYTES
from app.web.server.capacity import (
    DEFAULT_IDLE_FREE_S,
    DEFAULT_IDLE_PAUSE_S,
    DEFAULT_MAX_PER_ADDRESS,
    DEFAULT_MAX_SESSIONS,
    SESSIONS_PER_WORKER,
    default_max_sessions,
)
from app.web.server.demo import DEFAULT_RECORDINGS, DEFAULT_SCENE, SCENES
from app.web.server.tab_record import DEFAULT_BUDGET_BYTES

MB = 1_000_000  # bytes per MB of the recording flags


def serve_parser(subparsers) -> argparse.ArgumentParser:
    """Add `serve` and its arguments to an argparse subparsers object (no `func`)."""
    p = subparsers.add_parser(
        "serve",
        help="open the interactive guidance demonstrator in the browser",
        description="Serve the web demonstrator: drag the guided tool, feel PSMC.",
    )
    _add_network_args(p)
    _add_limit_args(p)
    _add_scene_args(p)
    _add_recording_args(p)
    add_law_arg(p)
    return p


def _add_network_args(p: argparse.ArgumentParser) -> None:
    """--host, --port, --token, --workers."""
    p.add_argument(
        "--host",
        default="127.0.0.1",
        help="bind address (default 127.0.0.1). Anything but loopback (e.g. 0.0.0.0 for a "
        "classroom) also needs the join token, printed in the URL",
    )
    p.add_argument(
        "--port",
        type=_port,
        default=8080,
        help="port 1-65535 (default 8080; taken: an error); 0: a free port picked by the "
        "system; auto: the first free port from 8080 up. With --workers N > 1 the workers "
        "listen on the next N ports (or free ones for 0 and auto)",
    )
    p.add_argument(
        "--token",
        default=None,
        help="join token (default: none on loopback, a random one otherwise); "
        "given, it is needed on loopback too",
    )
    n = cores()
    p.add_argument("--workers", type=_workers, default=None, metavar="N",
                   help=f"server processes behind the one URL, each with its share of the tabs "
                   f"(default: one per core, {n} here, but not more than --max-sessions; "
                   f"at most {n}); 1: one process on --port, no front")  # fmt: skip


def _add_limit_args(p: argparse.ArgumentParser) -> None:
    """Sessions in all, per address, idle pause and free (for the whole server)."""
    here = default_max_sessions(cores())
    p.add_argument("--max-sessions", type=_count, default=None, metavar="N",
                   help=f"sessions at once, over all workers (default {SESSIONS_PER_WORKER} per "
                   f"worker, at least {DEFAULT_MAX_SESSIONS}: {here} here with one worker per "
                   "core; from benchmarks/serve_sessions.py, see docs/serving.md)")  # fmt: skip
    p.add_argument("--max-sessions-per-address", type=_count, default=DEFAULT_MAX_PER_ADDRESS,
                   metavar="N", help="sessions from one client address, over all workers "
                   f"(default {DEFAULT_MAX_PER_ADDRESS})")  # fmt: skip
    p.add_argument("--idle-pause", type=_seconds, default=DEFAULT_IDLE_PAUSE_S, metavar="S",
                   help="pause a session after S s without input "
                   f"(default {DEFAULT_IDLE_PAUSE_S:g}; 0: never)")  # fmt: skip
    p.add_argument("--idle-timeout", type=_seconds, default=DEFAULT_IDLE_FREE_S, metavar="S",
                   help="free a session after S s without input "
                   f"(default {DEFAULT_IDLE_FREE_S:g}; 0: never)")  # fmt: skip


def _add_scene_args(p: argparse.ArgumentParser) -> None:
    """--scene, --setting: what every new tab starts with."""
    p.add_argument(
        "--scene",
        default=DEFAULT_SCENE,
        choices=tuple(SCENES),
        help="starting task: positioning (Exp. III), tracking (Exp. IV), free; "
        "or an experiment I-IV (default positioning)",
    )
    p.add_argument("--setting", default="C2", help="starting setting C0-C5 or PD (default C2)")


def _add_recording_args(p: argparse.ArgumentParser) -> None:
    """--record, --recordings and their caps, --class, --class-experiment, --rerun."""
    p.add_argument(
        "--record", type=rrd_output, default=None, metavar="PATH.rrd",
        help="record every tab: the first to PATH.rrd, later ones to PATH-2.rrd, ...; with "
        "--workers N > 1 those are worker 1's, worker k writes PATH-wk.rrd, PATH-wk-2.rrd, ...",
    )  # fmt: skip
    p.add_argument(
        "--recordings",
        type=recordings_dir,
        default=None,  # DEFAULT_RECORDINGS, checked on first use (serving needs no writable cwd)
        metavar="DIR",
        help="folder for the page's Record toggle, one timestamped .rrd per recording "
        f"(default {DEFAULT_RECORDINGS}/ in the current folder, created on first use; "
        "tabN-... files, wK-tabN-... from worker K >= 2)",
    )
    p.add_argument("--max-recording-mb", type=_megabytes, default=DEFAULT_MAX_BYTES / MB,
                   metavar="MB", help="size cap of one Record-toggle recording "
                   f"(default {DEFAULT_MAX_BYTES / MB:g} MB)")  # fmt: skip
    p.add_argument("--recordings-budget-mb", type=_megabytes, default=DEFAULT_BUDGET_BYTES / MB,
                   metavar="MB", help="all .rrd files in the recordings folder together "
                   f"(default {DEFAULT_BUDGET_BYTES / MB:g} MB)")  # fmt: skip
    p.add_argument(
        "--class", dest="class_dir", default=None, metavar="DIR",
        help="run the paper's protocol on your class: each participant who finishes is added "
        "to DIR (an existing folder: trials.csv, summary.json, tables.txt, plots, one .rrd "
        "each within --max-recording-mb); the class view is /class",
    )  # fmt: skip
    p.add_argument(
        "--teacher-token", default=None, metavar="T",
        help="the class view's own token (letters, digits, - and _; not --token): with a "
        "join token, /class needs it (default: a random one, printed in the class view's "
        "link); without one, /class is for this machine",
    )  # fmt: skip
    p.add_argument(
        "--class-experiment", choices=NAMES, default=None,
        help="the class's experiment (default: the one in DIR/trials.csv, else III)",
    )  # fmt: skip
    p.add_argument(
        "--rerun",
        default="web",
        choices=("web", "spawn", "off"),
        help="live rerun plots: web viewer on 127.0.0.1 linked from the page (default), "
        "native viewer (spawn), or off",
    )


def cores() -> int:
    """The cores of this machine (the most --workers)."""
    return os.cpu_count() or 1


def _workers(text: str) -> int:
    """argparse type: a number of worker processes, 1 to the number of cores."""
    most = cores()
    n = _count(text)
    if n > most:
        raise argparse.ArgumentTypeError(f"at most the number of cores ({most}), got {text!r}")
    return n


def _port(text: str) -> int | str:
    """argparse type: a TCP port number 1-65535, 0 (the system picks) or "auto"."""
    if text.strip().lower() == "auto":
        return "auto"
    try:
        port = int(text)
    except ValueError:
        port = -1
    if not 0 <= port <= 65535:
        raise argparse.ArgumentTypeError(f"must be a whole number 0-65535 or auto, got {text!r}")
    return port


def _count(text: str) -> int:
    """argparse type: a whole number >= 1."""
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be a whole number >= 1, got {text!r}")
    return n


def _seconds(text: str) -> float:
    """argparse type: seconds >= 0 (0: off), as typed (6e2, 1/2 too)."""
    return typed_number(text, "the time", "s", 0.0, 1e7)


def _megabytes(text: str) -> float:
    """argparse type: a size in MB > 0."""
    mb = typed_number(text, "the size", "MB", 0.0, 1e9)
    if mb * MB < 1:
        raise argparse.ArgumentTypeError(f"the size must be > 0 MB, got {text!r}")
    return mb
