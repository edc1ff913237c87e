"""Bad client messages in the server's log: one line each, at most one a second."""

from __future__ import annotations

import logging
import time


class _OneLine(logging.Filter):
    """Bad client messages: one line each (no traceback), at most one a second."""

    def __init__(self) -> None:
        super().__init__()
        self._last = 0.0
        self._quiet = 0

    def filter(self, record: logging.LogRecord) -> bool:
        if not record.exc_info:
            return True
        exc = record.exc_info[1]
        now = time.monotonic()
        if now - self._last < 1.0:
            self._quiet += 1
            return False
        more = f" (+{self._quiet} more)" if self._quiet else ""
        self._last, self._quiet = now, 0
        record.msg = f"{record.getMessage()}: {type(exc).__name__}: {exc}"[:300] + more
        record.args = ()
        record.exc_info = record.exc_text = None
        return True


_ONE_LINE = _OneLine()


def quiet_bad_messages() -> None:
    """websockets logs each connection a bad message broke with a traceback:
    make it one rate-limited line (idempotent)."""
    for name in ("websockets.server", "websockets"):
        logger = logging.getLogger(name)
        if _ONE_LINE not in logger.filters:
            logger.addFilter(_ONE_LINE)
