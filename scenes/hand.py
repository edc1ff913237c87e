"""The hand that holds the tool: a pointer-following hand gripping through a
spring-damper with a force cap.

The pointer (a browser drag at ~20 Hz, or a scripted plan) sets a target r.
The hand x follows it as a critically damped second-order system with time
constant tau_s (so both x and x' are continuous, and the force has no steps
when r jumps every 50 ms):

    x'' = (r - x) / tau_s^2 - 2 x' / tau_s

and grips the tool (position p, velocity p') through a spring-damper whose
force is capped at h_max (a grip that slips beyond it):

    h = h_max sat( (k_g (x - p) + b_g (x' - p')) / h_max )

Released, h = 0 and the hand rides along with the tool (x = p, x' = p'), so
grabbing again starts without a jump. Integration: semi-implicit Euler at T.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import NamedTuple

from controllers._common import check_fields, clip_norm


@dataclass(frozen=True)
class HandParams:
    stiffness: float = 300.0  # grip spring k_g, N/m
    damping: float = 10.0  # grip damper b_g, N s/m
    force_cap: float = 10.0  # h_max, N: far above the robot's 1 N
    smoothing: float = 0.03  # pointer-following time constant tau_s, s

    def __post_init__(self) -> None:
        check_fields(
            self,
            (
                ("stiffness", "N/m", False),
                ("damping", "N s/m", False),
                ("force_cap", "N", False),
                ("smoothing", "s", True),
            ),
        )


# Per device: the five-bar (A) needs > 22 N to break its joint friction and
# has ~3 kg at the tool, so its grip is stiffer and its cap higher.
HAND_DEFAULTS = {
    "B": HandParams(),
    "A": HandParams(stiffness=3000.0, damping=150.0, force_cap=60.0, smoothing=0.03),
}


class HandState(NamedTuple):
    gripping: bool = False
    x: float = 0.0  # hand position, m
    y: float = 0.0
    vx: float = 0.0  # hand velocity, m/s
    vy: float = 0.0
    rx: float = 0.0  # pointer target, m
    ry: float = 0.0


def hand_step(
    p: HandParams, s: HandState, T: float, px: float, py: float, vx: float, vy: float
) -> tuple[HandState, float, float]:
    """Advance the hand one sample T; returns (state, h_x, h_y) in N."""
    if not s.gripping:
        return HandState(False, px, py, vx, vy, s.rx, s.ry), 0.0, 0.0
    _, x, y, hvx, hvy, rx, ry = s
    w = 1.0 / p.smoothing
    ww, w2 = w * w * T, 2.0 * w * T
    hvx += ww * (rx - x) - w2 * hvx
    hvy += ww * (ry - y) - w2 * hvy
    x += hvx * T
    y += hvy * T
    k, b = p.stiffness, p.damping
    hx, hy, _ = clip_norm(k * (x - px) + b * (hvx - vx), k * (y - py) + b * (hvy - vy), p.force_cap)
    return HandState(True, x, y, hvx, hvy, rx, ry), hx, hy


class Hand:
    """Stateful shell: the UI and scripted drivers call grab / set_target / release."""

    def __init__(self, params: HandParams | None = None) -> None:
        self.params = params or HandParams()
        self.state = HandState()

    def set_params(self, **changes) -> None:
        """Change some parameters (validated; on error nothing changes)."""
        self.params = replace(self.params, **changes)

    def grab(self, at: tuple[float, float] | None = None) -> None:
        """Start gripping; the hand starts where it is (riding on the tool)."""
        s = self.state
        rx, ry = (s.x, s.y) if at is None else _finite_xy(at)
        self.state = s._replace(gripping=True, rx=rx, ry=ry)

    def set_target(self, x: float, y: float) -> None:
        """Pointer position (m). Non-finite values raise ValueError, nothing changes."""
        rx, ry = _finite_xy((x, y))
        self.state = self.state._replace(rx=rx, ry=ry)

    def release(self) -> None:
        self.state = self.state._replace(gripping=False)

    @property
    def gripping(self) -> bool:
        return self.state.gripping

    @property
    def position(self) -> tuple[float, float]:
        return self.state.x, self.state.y

    def reset(self, p: tuple[float, float]) -> None:
        self.state = HandState(False, p[0], p[1], 0.0, 0.0, p[0], p[1])


def _finite_xy(v) -> tuple[float, float]:
    x, y = float(v[0]), float(v[1])
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ValueError(f"hand target must be finite (m), got ({v[0]!r}, {v[1]!r})")
    return x, y
