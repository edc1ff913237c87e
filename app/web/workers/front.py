"""The one URL of `serve --workers N`: the parent's front server.

Every page request (GET / or any path) gets `303 See Other` to the same path
on the least-loaded worker (`WorkerPool.choose`), at the host
name the browser used (a classroom's host name or IP works) and with the join
token in the query when one is needed, plus a cookie `worker_cookie(port)` that
says which start of that worker it was sent to (a restarted worker tells
reconnecting tabs that their session is new). A full server, or no worker
ready, gets `503` with one line saying so (and the log a line, at most one a
second). `/stats.json[?last=S]` is every worker's load as of now
(`WorkerPool.stats`; lag p99 over the last S s), for loopback clients or with
the token (app/web/server/routes.py `stats_route`, as one server answers it).

The front door is the workers' own (`FrontDoor`: Host,
Origin, token, the token cookie), run on websockets' threaded server, which
answers plain HTTP through `process_request`. The socket is bound first (a
taken `--port` fails before any worker starts) and listens only once
`serve(pool)` is called, when every worker is ready.
"""

from __future__ import annotations

import http
import logging
import socket
import threading
import urllib.parse

from app.telemetry.viewer import url_host
from app.web.server.gate import FrontDoor, PortInUse, host_of, peer_of, urls
from app.web.server.quiet_log import log_refusal, quiet_bad_messages
from app.web.server.routes import STATS_PATH, plain, stats_route
from app.web.workers.worker import worker_cookie

log = logging.getLogger(__name__)

BACKLOG = 128  # pending connections of the front's socket
_http_log = logging.getLogger(__name__ + ".http")  # websockets' one line per answer: quiet
_http_log.setLevel(logging.WARNING)


def bind(host: str, port: int, next_free_port: bool = False) -> socket.socket:
    """A TCP socket bound (not yet listening) to host:port; port 0: the system picks.
    A taken port raises PortInUse, unless next_free_port (then the next free one up)."""
    while True:
        family, _, _, _, address = socket.getaddrinfo(
            host, port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE
        )[0]
        sock = socket.socket(family, socket.SOCK_STREAM)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            sock.bind(address)
            return sock
        except OSError:
            sock.close()
            if not next_free_port or port == 0 or port >= 65535:
                raise PortInUse(
                    f"port {port} on {host} is in use (--port 0 or auto: a free one)"
                ) from None
            port += 1


def with_token(target: str, token: str | None) -> str:
    """A request target (path?query) with `token=` first in its query (when one is needed)."""
    parts = urllib.parse.urlsplit(target)
    if token is None:
        return target
    pairs = [kv for kv in urllib.parse.parse_qsl(parts.query, keep_blank_values=True)
             if kv[0] != "token"]  # fmt: skip
    query = urllib.parse.urlencode([("token", token), *pairs])
    return urllib.parse.urlunsplit(("", "", parts.path or "/", query, ""))


class FrontServer:
    """The front: bound at construction, serving from `serve(pool)` until `stop()`."""

    def __init__(self, host: str, port: int, token: str | None, *, next_free_port=False,
                 teacher_token: str | None = None) -> None:  # fmt: skip
        self.door = FrontDoor(host, token, teacher_token)
        self._sock = bind(host, port, next_free_port)
        self.door.port = int(self._sock.getsockname()[1])
        self.pool = None
        self._server = None
        self._thread: threading.Thread | None = None

    @property
    def port(self) -> int:
        return int(self.door.port)

    @property
    def url(self) -> str:
        return urls(self.door.host, self.port, self.door.token)[0]

    @property
    def local_url(self) -> str:
        return urls(self.door.host, self.port, self.door.token)[1]

    def serve(self, pool) -> None:
        """Start answering (in a thread), new tabs going to `pool.choose(address)`."""
        import websockets.sync.server as ws_server

        self.pool = pool
        self.door.routes[STATS_PATH] = stats_route(self.door, pool.stats)
        try:
            self._sock.listen(BACKLOG)
        except OSError:  # another server bound it meanwhile, and listens first
            raise PortInUse(f"port {self.port} on {self.door.host} is in use") from None
        quiet_bad_messages(_http_log.name)
        self._server = ws_server.serve(
            _no_websocket,
            sock=self._sock,
            process_request=self.door.wrap(self._answer),
            create_connection=self.door.connections(ws_server.ServerConnection),
            logger=_http_log,
        )
        self._thread = threading.Thread(
            target=self._server.serve_forever, name="front", daemon=True
        )
        self._thread.start()

    def stop(self) -> None:
        if self._server is not None:
            self._server.shutdown()
            if self._thread is not None:
                self._thread.join(5.0)
        self._sock.close()

    def _answer(self, connection, request):
        """websockets' process_request, after the front door let the request in."""
        target = request.path
        peer = peer_of(connection)
        choice, reason = self.pool.choose(host_of(connection))
        if choice is None:
            log_refusal(log, peer, reason, "full")
            text = (
                f"haptic-guide: {reason[0].upper()}{reason[1:]}. This tab gets no session; "
                "close another tab or try again later (reload the page).\n"
            )
            return plain(connection, http.HTTPStatus.SERVICE_UNAVAILABLE, text)
        number, port, generation = choice
        host = urllib.parse.urlsplit("//" + request.headers["Host"]).hostname or ""
        location = f"http://{url_host(host)}:{port}{with_token(target, self.door.token)}"
        text = f"haptic-guide: worker {number}: {location}\n"
        response = plain(connection, http.HTTPStatus.SEE_OTHER, text)
        response.headers["Location"] = location
        response.headers["Set-Cookie"] = (
            f"{worker_cookie(port)}={generation}; Path=/; HttpOnly; SameSite=Strict"
        )
        log.debug("a tab from %s to worker %s (port %s)", peer, number, port)
        return response


def _no_websocket(connection) -> None:
    """Never reached: every request gets its answer from `_answer`."""
    connection.close()
