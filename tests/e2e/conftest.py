"""End-to-end fixtures: a real viser server and a real headless Chromium (helpers:
`tests.support.browser`).

The facts this harness rests on are in `tests.support.browser`'s docstring.
"""

from __future__ import annotations

import shutil
from collections.abc import Callable, Iterator
from typing import TYPE_CHECKING

import pytest

from tests.support.browser import Browser
from tests.support.chromium import CHROMIUM

if TYPE_CHECKING:
    from app.web.server.demo import DemoServer


# Per module, not per session: a Playwright left running keeps its event loop on this
# thread, and a later test that starts its own (tests/e2e/test_telemetry_serve.py)
# would fail with "using Playwright Sync API inside the asyncio loop".
@pytest.fixture(scope="module")
def playwright_instance():
    sync_api = pytest.importorskip("playwright.sync_api")
    if shutil.which(CHROMIUM) is None:
        pytest.skip(f"{CHROMIUM} not installed (Debian package `chromium`)")
    with sync_api.sync_playwright() as pw:
        yield pw


@pytest.fixture
def browser(playwright_instance) -> Iterator[Browser]:
    b = Browser(playwright_instance)
    try:
        yield b
    finally:
        b.close()


@pytest.fixture
def demo_server() -> Iterator[Callable[..., DemoServer]]:
    """Start the demonstrator on a free port: `demo_server(**DemoServer keywords)`.
    Every server started is stopped after the test, and none may have a failed refresh."""
    from app.web.server.demo import DemoServer

    servers: list[DemoServer] = []

    def start(**kwargs) -> DemoServer:
        servers.append(DemoServer(port=0, verbose=False, **kwargs))
        return servers[-1]

    try:
        yield start
    finally:
        for server in servers:
            server.stop()
    for server in servers:
        assert not server.errors, "a page refresh failed:\n" + server.errors[0]


@pytest.fixture
def demo(demo_server) -> DemoServer:
    """The demonstrator on a free port (stopped after the test)."""
    return demo_server()
