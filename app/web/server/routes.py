"""The answers of a server's front door besides the page: /stats.json and the class's.

`FrontDoor.routes` maps a path to one of these (`stats_route`; `serve_class` adds
`class_route`, `trials_route`, `ask_new_class_route` and, to `FrontDoor.post_routes`,
`new_class_route`);
the door has checked Host, Origin and the token before. /stats.json is for this
machine (a loopback client) or, once a token is set, for whoever has it; the
class's are the teacher's (`FrontDoor.is_teacher`: never with the students' token).
One server (`serve`) and the front of `serve --workers N` (app/web/workers/front.py)
answer them alike.
"""

from __future__ import annotations

import http
import json
import re
import urllib.parse
from collections.abc import Callable

from app.web.server.gate import FrontDoor, host_of, is_loopback
from app.web.server.load_report import LAG_HISTORY_S

STATS_PATH = "/stats.json"
CLASS_PATH = "/class"  # the class's statistics (serve --class DIR)
TRIALS_PATH = "/class/trials.csv"  # its trials.csv, to download
NEW_CLASS_PATH = "/class/new"  # POST: a new class (the files into a dated sub-folder)
ARCHIVED = re.compile(r"class-\d{8}-\d{6}(-\d+)?")  # the name of an earlier class's folder
NOT_THE_TEACHER = (
    "haptic-guide: the class view is the teacher's: open the /class address that "
    "`haptic-guide serve` printed (this machine, or the teacher's token)\n"
)


def stats_route(door: FrontDoor, get_stats: Callable[[float | None], dict]):
    """A `FrontDoor.routes` entry for /stats.json[?last=S]: `get_stats(last)` as JSON,
    for loopback clients or with the token (the door has checked it, if one is set)."""

    def route(connection, request):
        if not _for_this_machine(door, connection):
            text = "haptic-guide: /stats.json is for this machine or with the token\n"
            return plain(connection, http.HTTPStatus.FORBIDDEN, text)
        query = urllib.parse.parse_qs(urllib.parse.urlsplit(request.path).query)
        last = None
        if "last" in query:
            try:
                last = float(query["last"][-1])
            except ValueError:
                last = -1.0
            if not 0 < last <= LAG_HISTORY_S:
                text = f"haptic-guide: last must be > 0 and <= {LAG_HISTORY_S:g} s\n"
                return plain(connection, http.HTTPStatus.BAD_REQUEST, text)
        response = plain(connection, http.HTTPStatus.OK, json.dumps(get_stats(last)))
        del response.headers["Content-Type"]
        response.headers["Content-Type"] = "application/json"
        return response

    return route


def serve_class(door: FrontDoor, class_dir, join_url: str | None = None) -> None:
    """The class view and the teacher's controls on `door`, for `class_dir` (an
    `app.lab.class_dir.ClassDir`): GET /class, GET /class/trials.csv, GET /class/new (the
    page that asks), POST /class/new (does it);
    `join_url`: the students' link the view shows (text and QR code)."""
    door.routes[CLASS_PATH] = class_route(door, class_dir, join_url)
    door.routes[TRIALS_PATH] = trials_route(door, class_dir)
    door.post_routes[NEW_CLASS_PATH] = new_class_route(door, class_dir)
    door.routes[NEW_CLASS_PATH] = ask_new_class_route(door, class_dir)


def class_route(door: FrontDoor, class_dir, join_url: str | None = None):
    """A `FrontDoor.routes` entry for /class[?virtual=1]: the class view
    (`app.web.server.class_view.class_html`) of `class_dir` as it is now, virtual
    participants included with ?virtual=1, its runs in progress and `join_url`; for the
    teacher only (`FrontDoor.is_teacher`: loopback, or the teacher's token once a join
    token is set). A trials.csv that cannot be read (changed on disk: another header, a
    cell too long, a FIFO) is a 409 with the one line that says what is wrong."""
    from app.lab.paper import PAPER_TESTS
    from app.web.server.class_view import Join, class_html

    join = None if join_url is None else Join(join_url, is_loopback(host_of_url(join_url)))

    def route(connection, request):
        if not door.is_teacher(connection, request):
            return plain(connection, http.HTTPStatus.FORBIDDEN, NOT_THE_TEACHER)
        query = urllib.parse.parse_qs(urllib.parse.urlsplit(request.path).query)
        include_virtual = query.get("virtual", ["0"])[-1] == "1"
        moved = query.get("moved", [""])[-1]
        try:
            summary, counts = class_dir.summary(include_virtual), class_dir.counts()
            running = class_dir.running()
        except (OSError, ValueError) as exc:  # ClassDirError: a bad file on disk, not a fault
            text = f"haptic-guide: the class folder cannot be read: {exc}\n"  # here: 409
            return plain(connection, http.HTTPStatus.CONFLICT, text)
        experiment = class_dir.experiment
        page = class_html(
            summary, counts, experiment, PAPER_TESTS.get(experiment, {}), include_virtual,
            running=running, join=join, moved=moved if ARCHIVED.fullmatch(moved) else "",
        )  # fmt: skip
        return typed(plain(connection, http.HTTPStatus.OK, page), "text/html; charset=utf-8")

    return route


def trials_route(door: FrontDoor, class_dir):
    """GET /class/trials.csv: the class's trials.csv as it is on disk, to download (the
    teacher only, as /class); 404 before the first participant."""
    from app.lab.class_files import TRIALS

    def route(connection, request):
        if not door.is_teacher(connection, request):
            return plain(connection, http.HTTPStatus.FORBIDDEN, NOT_THE_TEACHER)
        try:
            body = (class_dir.path / TRIALS).read_bytes()
        except FileNotFoundError:
            return plain(connection, http.HTTPStatus.NOT_FOUND,
                         "haptic-guide: no trials.csv yet: nobody has finished\n")  # fmt: skip
        except OSError as exc:
            text = f"haptic-guide: the class folder cannot be read: {exc}\n"
            return plain(connection, http.HTTPStatus.CONFLICT, text)
        response = typed(plain(connection, http.HTTPStatus.OK, ""), "text/csv; charset=utf-8")
        response.body = body
        del response.headers["Content-Length"]
        response.headers["Content-Length"] = str(len(body))
        name = f"class-{class_dir.experiment}-trials.csv"
        response.headers["Content-Disposition"] = f'attachment; filename="{name}"'
        return response

    return route


def ask_new_class_route(door: FrontDoor, class_dir):
    """GET /class/new: the page that asks before a new class (its button POSTs); the
    teacher only. A GET changes nothing."""
    from app.web.server.class_view import new_class_html

    def route(connection, request):
        if not door.is_teacher(connection, request):
            return plain(connection, http.HTTPStatus.FORBIDDEN, NOT_THE_TEACHER)
        try:
            counts, running = class_dir.counts(), len(class_dir.running())
        except (OSError, ValueError) as exc:
            text = f"haptic-guide: the class folder cannot be read: {exc}\n"
            return plain(connection, http.HTTPStatus.CONFLICT, text)
        page = new_class_html(class_dir.experiment, counts, running)
        return typed(plain(connection, http.HTTPStatus.OK, page), "text/html; charset=utf-8")

    return route


def new_class_route(door: FrontDoor, class_dir):
    """POST /class/new: a new class (`ClassDir.new_class`: the files move into a dated
    sub-folder), then 303 to /class?moved=NAME; the teacher only; 409 with one line
    while participants are taking part (nothing moves)."""
    from app.lab.class_dir import ClassBusy

    def route(connection, request):
        if not door.is_teacher(connection, request):
            return plain(connection, http.HTTPStatus.FORBIDDEN, NOT_THE_TEACHER)
        try:
            name = class_dir.new_class()
        except ClassBusy as exc:
            return plain(connection, http.HTTPStatus.CONFLICT, f"haptic-guide: {exc}\n")
        except OSError as exc:
            text = f"haptic-guide: no new class: {exc}\n"
            return plain(connection, http.HTTPStatus.CONFLICT, text)
        location = f"{CLASS_PATH}?moved={urllib.parse.quote(name)}"
        response = plain(connection, http.HTTPStatus.SEE_OTHER, f"haptic-guide: {location}\n")
        response.headers["Location"] = location
        return response

    return route


def host_of_url(url: str) -> str:
    return urllib.parse.urlsplit(url).hostname or ""


def typed(response, content_type: str):
    """`response` with its Content-Type replaced."""
    del response.headers["Content-Type"]
    response.headers["Content-Type"] = content_type
    return response


def _for_this_machine(door: FrontDoor, connection) -> bool:
    """A client on loopback, or any once a token is set (the door has checked it)."""
    host = host_of(connection)
    return door.token is not None or bool(host and is_loopback(host))


def plain(connection, status: http.HTTPStatus, text: str):
    """A plain-text answer that no cache keeps."""
    response = connection.respond(status, text)
    response.headers["Cache-Control"] = "no-store"
    return response
