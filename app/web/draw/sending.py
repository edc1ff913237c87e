"""Sending a page only what changed, only as often as a person can see it.

`Sent` stands between the workspace and its viser nodes: it remembers the
value last sent to each node's attribute and skips a set that is within
`SEND_TOL` of it (viser itself only skips exact repeats, and a tool at rest
still moves by micrometres). `Every` lets something through at most once
per period of the wall time the caller passes in (the page's `refresh(...,
wall)`), so the rates hold whatever the caller's own rate; a tenth of the
period is slack for a caller's jitter (more for a part drawn at the caller's own
rate, or every n-th call of it, whose calls come a batch early or late:
`FRAME_SLACK`).
"""

from __future__ import annotations

import math

import numpy as np

SEND_TOL = 1e-5  # a change smaller than this is not sent, m (~1/30 px at the default zoom)
SLACK = 0.1  # `Every` lets a call this fraction of a period early through
# The same for a part drawn on every (or every n-th) page refresh: the refreshes come
# every 1/30 s give or take a 5 ms batch, so a tenth would drop a frame now and then.
FRAME_SLACK = 0.4


class Sent:
    """The values last sent to the attributes of some viser nodes.

    `set(node, attr, value)` does `node.attr = value` unless every number of
    value is within `tol` of the last one sent (same shape); `exact` unless
    value equals the last one sent; both count what they sent and skipped
    (`sent`, `skipped`)."""

    def __init__(self, tol: float = SEND_TOL) -> None:
        self.tol = tol
        self._last: dict[tuple[str, str], object] = {}
        self.sent = 0
        self.skipped = 0

    def same(self, node, attr: str, value, tol: float | None = None) -> bool:
        """Whether `value` is within tol (default: self.tol) of the last one sent."""
        old = self._last.get((node.name, attr))
        if old is None:
            return False
        tol = self.tol if tol is None else tol
        if type(value) is tuple and type(old) is tuple:  # a position: plain floats are cheaper
            return len(value) == len(old) and all(
                abs(a - b) <= tol for a, b in zip(value, old, strict=True)
            )
        new = np.asarray(value)
        if not isinstance(old, np.ndarray) or old.shape != new.shape:
            return False
        return new.size == 0 or float(np.max(np.abs(new - old))) <= tol

    def set(self, node, attr: str, value, tol: float | None = None) -> bool:
        """Send node.attr = value if it changed by more than tol; True if sent."""
        if self.same(node, attr, value, tol):
            self.skipped += 1
            return False
        kept = tuple(map(float, value)) if type(value) is tuple else np.array(value, dtype=float)
        self._last[(node.name, attr)] = kept
        setattr(node, attr, value)
        self.sent += 1
        return True

    def exact(self, node, attr: str, value) -> bool:
        """Send node.attr = value (a flag or a text) unless it is the value last sent
        this way; True if sent. Viser skips an unchanged value too, but only after
        casting and checking it (tens of microseconds a call here)."""
        key = (node.name, attr)
        if key in self._last and self._last[key] == value:
            self.skipped += 1
            return False
        self._last[key] = value
        setattr(node, attr, value)
        self.sent += 1
        return True

    def forget(self) -> None:
        """Send every attribute at its next `set` (e.g. after the nodes were redrawn)."""
        self._last.clear()


class Every:
    """`due(wall)` is True at most once every `period` s of wall time."""

    def __init__(self, period: float, slack: float = SLACK) -> None:
        self.period = period
        self.slack = slack  # the fraction of a period a call may come early
        self.last = -math.inf  # wall time it was last due, s

    def due(self, wall: float, period: float | None = None) -> bool:
        """True (and restart) if `period` (default: self.period) has passed since last."""
        if not self.ready(wall, period):
            return False
        self.last = wall
        return True

    def ready(self, wall: float, period: float | None = None) -> bool:
        """Whether `due(wall, period)` would be True (nothing restarts)."""
        p = self.period if period is None else period
        return wall - self.last >= p * (1.0 - self.slack)

    def reset(self) -> None:
        """Due at the next call."""
        self.last = -math.inf
