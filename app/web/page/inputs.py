"""A widget's input as the person sent it, read where viser set it.

viser sets a widget's value on its event loop when the browser's message comes
in, then runs a plain callback later, on its thread pool. By then the page's
refresh (the physics loop's thread) may have shown the world's value in that
widget again (a refresh cut short, or an error, shows every value in use once
more), and a callback that reads `handle.value` acts on the page's value, not on
the person's: a law chosen in the menu was then silently not applied. An async
callback runs on the event loop right after the set, so `on_input` reads the
value there and hands it to one worker thread, in the order the inputs came.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import Any

log = logging.getLogger(__name__)

# One worker for every tab: inputs are applied in arrival order; what they do is queue
# a command on a session (or build a world, a few ms), never wait on the page.
_WORKER = ThreadPoolExecutor(1, thread_name_prefix="page-input")


def on_input(handle, fn: Callable[[Any], None], read: Callable[[], Any] | None = None) -> None:
    """Call fn(value) for each value a client sends to `handle` (never for the page's
    own sets), off viser's loop; value = read() at the moment the message set it
    (default: the handle's value)."""
    read = read or (lambda: handle.value)

    async def on_update(event) -> None:
        if event.client is None:
            return  # the page's own set
        _WORKER.submit(_apply, fn, read())

    handle.on_update(on_update)


def _apply(fn: Callable[[Any], None], value: Any) -> None:
    try:
        fn(value)
    except Exception:  # one input's error never stops the next one
        log.exception("a page input failed")
