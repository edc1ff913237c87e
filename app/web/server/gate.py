"""The front door of `serve`: which HTTP requests and websockets get in.

The model is Jupyter's (a local web app that can be opened to a network):

- **Origin**: a request that carries an Origin header (every websocket a
  browser opens does) must come from the page's own origin, `http://` plus
  the Host it was sent to. Another web page open in the teacher's browser
  cannot open a session.
- **Host** (loopback binds): the Host header must name this server on
  loopback (`127.0.0.1`, `localhost`, `[::1]` or the bound address) and its
  port, which stops DNS rebinding.
- **Token**: required when the bind address is not loopback (random, or
  given with `--token`), and whenever a token was given explicitly. It comes
  in the URL (`?token=...`); the page's first response sets it as a cookie
  (HttpOnly, SameSite=Strict, named per port), so the page's own assets and
  its websocket carry it. Without it: 403 and no session.
- **Teacher's token** (a class, `serve --class DIR`): with a join token set, the
  class view and its controls need a token of their own (`is_teacher`; given, or
  random), never the students'; it too comes in the URL and is kept in a cookie of
  its own. Without a join token (a loopback bind), they are for loopback clients.
- **POST** is taken only by `post_routes` (a new class), read by
  app/web/server/posts.py (websockets parses GET only); a POST elsewhere is a 405.
- **Malformed HTTP** (not an HTTP/1.1 GET or a POST, or a request target with bytes that are
  not ASCII): 400 with one line. websockets closes
  a connection whose request it cannot parse without an answer (and logs two
  tracebacks); `answering` (app/web/server/bad_requests.py) queues the 400 before
  that close. A connection
  closed before it sent a whole request (a port probe, a browser's preconnect)
  gets nothing, and no line. Each kind of refusal is one log line, at most one
  a second (`log_refusal`).

viser 1.1.1 exposes no hook into its websockets server, so `start_viser`
constructs the `viser.ViserServer` while `websockets.asyncio.server.serve` is
wrapped (under a lock, for the construction only): `FrontDoor.process_request`
runs before viser's own HTTP handler on every request, and each websocket's
handler runs with `CONNECTION` set to its `ServerConnection` (the session
layer reads the client's address from it). If the wrapper was not used (a
different viser), `start_viser` refuses to start rather than serve unguarded.
The same wrapper sees viser try the next port when the asked one is taken:
then it stops and raises `PortInUse` (unless `next_free_port`), and gives each
connection the 400 for malformed HTTP (`FrontDoor.connections`).
"""

from __future__ import annotations

import contextvars
import hmac
import http
import ipaddress
import logging
import secrets
import threading
import urllib.parse
from collections.abc import Callable
from dataclasses import dataclass

from app.telemetry.viewer import url_host
from app.web.server.bad_requests import BAD_REQUEST, answering  # noqa: F401  (importable here)
from app.web.server.join import shared_host
from app.web.server.posts import is_post
from app.web.server.quiet_log import log_refusal

log = logging.getLogger(__name__)

# The websocket connection (websockets' ServerConnection) a viser callback runs for, if any.
CONNECTION: contextvars.ContextVar[object | None] = contextvars.ContextVar(
    "haptic_guide_connection", default=None
)
NOT_ASCII = (
    "haptic-guide: bad request: the request target has bytes that are not ASCII "
    "(percent-encode them: %E9).\n"
)
LOOPBACK_NAMES = ("localhost", "127.0.0.1", "::1")
TOKEN_BYTES = 18  # random join token: 24 URL-safe characters


class PortInUse(OSError):
    """The port asked for is taken (serve exits 2)."""


def is_loopback(host: str) -> bool:
    """True for loopback bind addresses (127.0.0.0/8, ::1, localhost)."""
    if host.strip("[]").lower() == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False  # a host name: assume it is reachable from the network


def new_token() -> str:
    return secrets.token_urlsafe(TOKEN_BYTES)


def urls(host: str, port: int, token: str | None) -> tuple[str, str]:
    """(the address to share, the address on this machine) of a server bound to `host`:
    a wildcard bind is shared under the address other devices reach this machine at
    (`join.shared_host`) and opened here on loopback."""
    shared = shared_host(host)
    local = {"0.0.0.0": "127.0.0.1", "::": "::1", "": "127.0.0.1"}.get(host, host)
    query = f"/?token={token}" if token else ""
    return tuple(f"http://{url_host(h)}:{port}{query}" for h in (shared, local))


def peer_of(connection: object) -> tuple | None:
    """The socket address of a websockets connection (None: no connection, or not known)."""
    # websockets' connection (third-party) has no remote_address once its socket is gone
    return getattr(connection, "remote_address", None)


def host_of(connection: object) -> str | None:
    """The client's IP address of a websockets connection, as text, or None."""
    peer = peer_of(connection)
    return str(peer[0]) if peer else None


def _split_host(value: str) -> tuple[str, int | None]:
    """'host:port' / '[v6]:port' / 'host' -> (host lower-case, port or None)."""
    parts = urllib.parse.urlsplit("//" + value.strip())
    try:
        port = parts.port
    except ValueError:
        return "", -1
    return (parts.hostname or "").lower(), port


def cookies(header: str | None) -> dict[str, str]:
    """The name=value pairs of a Cookie header."""
    out: dict[str, str] = {}
    for part in (header or "").split(";"):
        name, sep, value = part.strip().partition("=")
        if sep:
            out[name] = value
    return out


@dataclass(frozen=True)
class Verdict:
    """What the front door says about one request."""

    ok: bool
    reason: str = ""  # why not (one line), or ""
    kind: str = ""  # of refusal ("host", "origin", "token"): one log line a second each
    set_cookie: bool = False  # the token came in the URL: remember it in a cookie
    teacher: bool = False  # it was the teacher's token (its own cookie)


class FrontDoor:
    """The rules for one server: its bind host, its port (set once bound), its token.

    token: None (no token needed; only allowed on a loopback bind) or the join
    token. teacher_token: the class view's own (`is_teacher`: with a join token set,
    the class view needs it, never the students' token). `check(...)` is the pure
    rule; `process_request` is the websockets hook.
    """

    def __init__(self, host: str, token: str | None = None,
                 teacher_token: str | None = None) -> None:  # fmt: skip
        self.host = host
        self.loopback = is_loopback(host)
        if not self.loopback and not token:
            raise ValueError(f"a join token is needed to listen on {host!r} (not loopback)")
        if teacher_token and teacher_token == token:
            raise ValueError("the teacher's token must differ from the students' (--token)")
        self.token = token or None
        self.teacher_token = teacher_token or None
        self.post_routes: dict[str, Callable] = {}  # path -> its route for POST requests
        self.port: int | None = None  # the port actually bound (set by start_viser)
        self.refused = 0  # requests refused so far
        # path -> process_request of its own, answered instead of viser's once let in
        # (`serve`'s /stats.json)
        self.routes: dict[str, Callable] = {}

    @property
    def cookie_name(self) -> str:
        return f"haptic_guide_token_{self.port}"

    @property
    def teacher_cookie_name(self) -> str:
        return f"haptic_guide_teacher_{self.port}"

    def is_teacher(self, connection, request) -> bool:
        """Without a join token: a client on loopback. With one: a request with the
        teacher's token (in the URL or its cookie); the students' token is not it."""
        if self.token is None:
            host = host_of(connection)
            return bool(host and is_loopback(host))
        if self.teacher_token is None:
            return False
        query = urllib.parse.parse_qs(urllib.parse.urlsplit(request.path).query)
        given = query.get("token", [None])[-1]
        cookie = cookies(request.headers.get("Cookie")).get(self.teacher_cookie_name)
        return any(_same(v, self.teacher_token) for v in (given, cookie))

    def check(self, path: str, headers) -> Verdict:
        """The verdict on a request for `path` (with its query) with these headers
        (anything with `.get(name)`)."""
        host_header = headers.get("Host") or ""
        host, port = _split_host(host_header)
        if self.port is None or (port if port is not None else 80) != self.port:
            why = f"Host {host_header!r} is not this server's port {self.port}"
            return Verdict(False, why, "host")
        if self.loopback and host not in (*LOOPBACK_NAMES, self.host.strip("[]").lower()):
            why = f"Host {host_header!r} is not this server (loopback only)"
            return Verdict(False, why, "host")
        origin = headers.get("Origin")
        if origin is not None:
            o = urllib.parse.urlsplit(origin)
            if o.scheme != "http" or o.netloc.lower() != host_header.strip().lower():
                return Verdict(False, f"Origin {origin!r} is not this page's own", "origin")
        if self.token is None:
            return Verdict(True)
        query = urllib.parse.parse_qs(urllib.parse.urlsplit(path).query)
        given = query.get("token", [None])[-1]
        jar = cookies(headers.get("Cookie"))
        if _same(given, self.teacher_token):
            return Verdict(True, set_cookie=True, teacher=True)
        if _same(given, self.token):
            return Verdict(True, set_cookie=True)
        if _same(jar.get(self.teacher_cookie_name), self.teacher_token):
            return Verdict(True, teacher=True)
        if _same(jar.get(self.cookie_name), self.token):
            return Verdict(True)
        return Verdict(False, "the join token is missing or wrong", "token")

    def wrap(self, inner):
        """A websockets `process_request` that checks first, then calls the route of the
        path (`routes`), if any, or `inner` (viser's)."""

        def process_request(connection, request):
            if not request.path.isascii():  # raw bytes > 0x7f (websockets keeps them as-is)
                self.refuse(peer_of(connection), "a request target that is not ASCII",
                            "malformed")  # fmt: skip
                return connection.respond(http.HTTPStatus.BAD_REQUEST, NOT_ASCII)
            verdict = self.check(request.path, request.headers)
            if not verdict.ok:
                self.refuse(peer_of(connection), verdict.reason, verdict.kind)
                return connection.respond(
                    http.HTTPStatus.FORBIDDEN,
                    f"haptic-guide: refused ({verdict.reason}). Open the address that "
                    "`haptic-guide serve` printed.\n",
                )
            path = urllib.parse.urlsplit(request.path).path
            if is_post(request):
                route = self.post_routes.get(path, _not_allowed)
            else:
                route = self.routes.get(path, inner)
            response = route(connection, request) if route is not None else None
            if response is not None and verdict.set_cookie:
                name, value = ((self.teacher_cookie_name, self.teacher_token) if verdict.teacher
                               else (self.cookie_name, self.token))  # fmt: skip
                response.headers["Set-Cookie"] = (
                    f"{name}={value}; Path=/; HttpOnly; SameSite=Strict"
                )
            return response

        return process_request

    def refuse(self, peer: object, reason: str, kind: str) -> None:
        """Count a refusal of a client (its socket address, or None); log it in one line,
        at most one a second of each kind."""
        self.refused += 1
        log_refusal(log, peer, reason, kind)

    def connections(self, connection_class: type) -> Callable:
        """A `create_connection` for websockets' `serve`: malformed HTTP gets a 400."""
        return answering(connection_class, lambda peer, why: self.refuse(peer, why, "malformed"))


def _same(given: str | None, token: str | None) -> bool:
    """`given` is `token` (compared in constant time; None is nobody's)."""
    return (
        given is not None
        and token is not None
        and hmac.compare_digest(given.encode(), token.encode())
    )


def _not_allowed(connection, request):
    """A POST to a path that takes none."""
    return connection.respond(
        http.HTTPStatus.METHOD_NOT_ALLOWED, "haptic-guide: this address takes GET only.\n"
    )


_install_lock = threading.Lock()


def start_viser(door: FrontDoor, port: int, *, next_free_port: bool = False, **kwargs):
    """A `viser.ViserServer` on door.host:port with the front door in front of it.

    port 0: a port the OS picks. A taken port raises `PortInUse` unless
    next_free_port (then the next free one above it, as viser does). Sets
    door.port to the port bound."""
    import viser
    import websockets.asyncio.server as ws_server

    attempts: list[int] = []

    with _install_lock:
        original = ws_server.serve

        def serve(handler, host, port_attempt, *args, process_request=None, **kw):
            attempts.append(port_attempt)
            connections = door.connections(kw.pop("create_connection", None)
                                           or ws_server.ServerConnection)  # fmt: skip

            async def guarded(connection):
                CONNECTION.set(connection)
                await handler(connection)

            return original(guarded, host, port_attempt, *args, create_connection=connections,
                            process_request=door.wrap(process_request), **kw)  # fmt: skip

        ws_server.serve = serve
        try:
            server = viser.ViserServer(host=door.host, port=port, **kwargs)
        finally:
            ws_server.serve = original
    if not attempts:
        server.stop()
        raise RuntimeError("this viser version bypasses the front door: not serving unguarded")
    if len(attempts) > 1 and port != 0 and not next_free_port:
        server.stop()
        raise PortInUse(f"port {port} on {door.host} is in use (--port 0 or auto: a free one)")
    door.port = server.get_port()
    return server
