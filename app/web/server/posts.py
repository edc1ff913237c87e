"""POST requests on websockets' HTTP, which parses GET only (the teacher's controls).

websockets 16 answers plain HTTP through `process_request`, but its request parser
(`websockets.http11.Request.parse`) refuses every method but GET. A control that
changes the class's folder (`POST /class/new`) must not be a GET: a link, a
prefetch or a crawler would trigger it. `accept_posts(protocol)` gives one
connection's protocol (`websockets.server.ServerProtocol`, before any data has
come) a parser that reads a POST to one of `POST_PATHS` itself (its headers, then
a body of at most `MAX_BODY` bytes, read and dropped) and hands it on as a `Posted`
request; anything else (a POST elsewhere too: a 400, as before) goes to websockets'
own parser, untouched. The front door (app/web/server/gate.py) routes a `Posted`
request only to its `post_routes`: a server without that route answers 405.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Generator

from websockets.http11 import Request

MAX_BODY = 4096  # bytes of a POST's body (a form's few fields), at most
MAX_LINE = 8192  # bytes of a request line looked at, at most (websockets' own limit)
POST_PATHS = frozenset({"/class/new"})  # the paths a POST may go to (any other: a 400)
_POST = b"POST "


@dataclasses.dataclass
class Posted(Request):
    """A POST request: websockets' `Request` (path with its query, headers) of another
    method (websockets' servers take only a `Request`)."""

    method = "POST"


def is_post(request: object) -> bool:
    return isinstance(request, Posted)


def accept_posts(protocol) -> None:
    """Replace the request parser of a fresh `ServerProtocol` (no data received yet)."""
    protocol.parser = _parse(protocol)
    next(protocol.parser)


def _parse(protocol) -> Generator[None]:
    from websockets.protocol import Protocol
    from websockets.server import ServerProtocol

    reader = protocol.reader
    while b"\n" not in reader.buffer and len(reader.buffer) < MAX_LINE and not reader.eof:
        yield
    if not _is_ours(bytes(reader.buffer[: reader.buffer.find(b"\n") + 1 or MAX_LINE])):
        yield from ServerProtocol.parse(protocol)  # websockets' own: GET, or its 400
        return
    try:
        request = yield from _read_post(reader)
    except Exception as exc:
        from websockets.exceptions import InvalidMessage

        protocol.handshake_exc = InvalidMessage("did not receive a valid HTTP request")
        protocol.handshake_exc.__cause__ = exc
        protocol.send_eof()
        protocol.parser = protocol.discard()
        next(protocol.parser)
        yield
    protocol.events.append(request)
    yield from Protocol.parse(protocol)


def _is_ours(line: bytes) -> bool:
    """A request line `POST <one of POST_PATHS>[?query] ...`."""
    if not line.startswith(_POST):
        return False
    target = line[len(_POST) :].split(b" ", 1)[0]
    return target.split(b"?", 1)[0].decode("ascii", "replace") in POST_PATHS


def _read_post(reader) -> Generator[None, None, Posted]:
    from websockets.http11 import parse_headers, parse_line

    try:
        line = yield from parse_line(reader.read_line)
    except EOFError as exc:
        raise EOFError("connection closed while reading HTTP request line") from exc
    _method, raw_path, protocol = (bytes(line).split(b" ", 2) + [b"", b""])[:3]
    if protocol != b"HTTP/1.1":
        raise ValueError(f"unsupported protocol; expected HTTP/1.1: {line[:80]!r}")
    headers = yield from parse_headers(reader.read_line)
    if "Transfer-Encoding" in headers:
        raise ValueError("transfer codings aren't supported")
    size = int(headers.get("Content-Length", "0"))
    if not 0 <= size <= MAX_BODY:
        raise ValueError(f"a POST body of {size} bytes (at most {MAX_BODY})")
    if size:
        yield from reader.read_exact(size)
    return Posted(raw_path.decode("ascii", "surrogateescape"), headers)
