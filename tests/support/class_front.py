"""A front server (`FrontServer`) serving a class's view, with no workers behind it."""

from __future__ import annotations

from collections.abc import Callable, Iterator

from app.web.server.routes import serve_class
from app.web.workers.front import FrontServer


class IdlePool:
    """What the front asks of its pool (the /class routes ask nothing of it)."""

    def choose(self, address):
        return (1, 1, 1), None

    def stats(self, last=None):
        return {}


def fronts() -> Iterator[Callable[..., FrontServer]]:
    """Yields start(class_dir, token=None, teacher_token=None) -> a serving front; all
    are stopped at the end (the body of the `front` fixture)."""
    servers: list[FrontServer] = []

    def start(class_dir, token=None, teacher_token=None):
        server = FrontServer("127.0.0.1", 0, token, teacher_token=teacher_token)
        serve_class(server.door, class_dir)
        server.serve(IdlePool())
        servers.append(server)
        return server

    yield start
    for server in servers:
        server.stop()
