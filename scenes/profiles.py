"""Movement profiles shared by the scripted hand and the virtual participant."""

from __future__ import annotations


def min_jerk(u: float) -> tuple[float, float]:
    """Minimum-jerk position s(u) = 10 u^3 - 15 u^4 + 6 u^5 and ds/du (Flash & Hogan
    1985), u the normalized time, clamped to [0, 1] (s = 0 before, 1 after)."""
    if u <= 0.0:
        return 0.0, 0.0
    if u >= 1.0:
        return 1.0, 0.0
    w = 1.0 - u
    return u * u * u * (10.0 + u * (-15.0 + 6.0 * u)), 30.0 * u * u * w * w
