"""pymunk's own cffi bindings (the calls behind its property setters), if present.

A pymunk property read or write costs ~0.5 us in Python; the cffi call under
it ~0.1 us. Devices use `lowlevel(names)` to take that path in their hot
step and fall back to the public API when this pymunk is laid out otherwise.
Tests check both paths give bit-identical trajectories.
"""

from __future__ import annotations

try:
    from pymunk._chipmunk import lib
except ImportError:  # pragma: no cover - another pymunk layout: public API only
    lib = None


def lowlevel(*names: str):
    """The cffi lib if it has every function in `names`, else None."""
    if lib is not None and all(hasattr(lib, n) for n in names):
        return lib
    return None
