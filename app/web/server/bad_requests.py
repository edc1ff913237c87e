"""A connection of websockets' HTTP that answers a request it cannot parse with a 400.

websockets closes a connection whose request it cannot parse without an answer (and
logs two tracebacks); `answering` makes each connection queue the 400 (`BAD_REQUEST`,
one line) before that close, and lets its parser take the teacher's POSTs
(app/web/server/posts.py). The front door (app/web/server/gate.py) gives it to both
servers (viser's and the front's) as their `create_connection`.
"""

from __future__ import annotations

import contextlib
import http
import socket
from collections.abc import Callable

from app.web.server.posts import accept_posts

BAD_REQUEST = (
    "haptic-guide: bad request: this server answers HTTP/1.1 GET requests "
    "(and the class view's POST) only.\n"
)
REASON_CHARS = 120  # of the parser's reason in the log line, at most


def answering(connection_class: type, refuse: Callable[[object, str], None]) -> Callable:
    """A factory of `connection_class` whose connections answer a request that cannot be
    parsed with a 400 (and call `refuse(peer address or None, reason)`)."""
    from websockets.exceptions import InvalidMessage
    from websockets.protocol import State
    from websockets.server import ServerProtocol

    def create(*args, **kwargs):
        # The protocol is patched before the connection exists: the threaded server's
        # connection starts reading in its constructor.
        protocol = next(a for a in args if isinstance(a, ServerProtocol))
        accept_posts(protocol)  # POST to the teacher's controls (app/web/server/posts.py)
        sock = next((a for a in args if isinstance(a, socket.socket)), None)  # threaded
        made: list = []
        send_eof = protocol.send_eof

        def peer() -> object:
            with contextlib.suppress(OSError):
                return made[0].remote_address if made else sock.getpeername()
            return None

        def answer_then_eof() -> None:
            # The parser calls send_eof when the request cannot be parsed (InvalidMessage).
            failed = protocol.handshake_exc
            if protocol.state is State.CONNECTING and isinstance(failed, InvalidMessage):
                cause = failed.__cause__
                if not isinstance(cause, EOFError):  # a whole request came, and it is bad
                    response = protocol.reject(http.HTTPStatus.BAD_REQUEST, BAD_REQUEST)
                    protocol.writes.append(response.serialize())
                    refuse(peer(), f"malformed HTTP ({str(cause)[:REASON_CHARS]!r})")
            send_eof()

        protocol.send_eof = answer_then_eof
        made.append(connection_class(*args, **kwargs))
        return made[0]

    return create
