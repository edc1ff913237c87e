"""The page's one echo guard: which state of the session the panel shows.

The session is the truth; the page copies its state into the widgets (the
world's task and device into the Trial menus, its setting into Guidance, the
arm into Arm, the autopilot into its checkbox, ...) once per change, through
one `EchoGuard` (app/web/page/page.py, `Page._sync_panel`). `changed(key, value)`
is True the first time a key is shown and whenever its value differs from
the one shown last. A widget set from the session fires its own callback
with no client, and the page's inputs ignore those (app/web/page/inputs.py):
showing a value never sends it back. After an input was refused,
`forget(key)` shows the value in use again at the next refresh.

Only the page's refresh uses the guard (other threads post their `forget` to the
tab's inbox, app/web/page/inbox.py): one thread, so checking and setting need no lock.
"""

from __future__ import annotations

from collections.abc import Hashable

_UNSHOWN = object()  # a key not shown yet


class EchoGuard:
    """The value of each part of the session last shown in the widgets, by key."""

    def __init__(self) -> None:
        self._shown: dict[Hashable, object] = {}

    def changed(self, key: Hashable, value: object) -> bool:
        """True (and remember `value` as shown) if `key` shows something else now."""
        if self._shown.get(key, _UNSHOWN) == value:
            return False
        self._shown[key] = value
        return True

    def shown(self, key: Hashable, default: object = None) -> object:
        """The value last shown for `key` (default: never shown, or forgotten)."""
        return self._shown.get(key, default)

    def shown_keys(self) -> list:
        """The keys shown so far."""
        return list(self._shown)

    def forget(self, *keys: Hashable) -> None:
        """Show these keys (no keys: all) again at the next `changed`."""
        for key in keys or list(self._shown):
            self._shown.pop(key, None)
