"""Where the tasks happen: the positioning triangle and the tracking Lissajous, as data.

Each experiment of `scenes.presets` carries one; the tasks of `scenes.tasks` run them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class PositioningGeometry:
    """Experiments I and III. Lengths in m, times in s."""

    centre: tuple[float, float]
    radius: float  # distance from centre to each target
    target_diameter: float
    tool_diameter: float
    tolerance: float  # reach when |p - target| <= tolerance
    dwell: float = 0.5  # must stay within tolerance this long
    countdown: float = 3.0  # countdown before the start beep
    gap: float = 3.0  # trials are this far apart

    @property
    def targets(self) -> tuple[tuple[float, float], ...]:
        """Vertices of the equilateral triangle, first one straight up (+y)."""
        cx, cy = self.centre
        return tuple(
            (cx + self.radius * math.cos(a), cy + self.radius * math.sin(a))
            for a in (math.pi / 2 + 2 * math.pi * i / 3 for i in range(3))
        )


@dataclass(frozen=True)
class TrackingGeometry:
    """Experiments II and IV: p_d(t) = [A_x sin(W t), A_y sin(2 W t) + B_y]."""

    A_x: float  # m
    A_y: float  # m
    B_y: float  # m
    W: float  # rad/s
    dot_diameter: float  # m
    tool_diameter: float  # m
    t0: float  # start of the L window, s
    t1: float  # end of the L window, s
    laps: int = 2
    countdown: float = 3.0  # s

    @property
    def duration(self) -> float:
        """Trial length, s (two laps)."""
        return self.laps * 2 * math.pi / self.W

    @property
    def start(self) -> tuple[float, float]:
        return (0.0, self.B_y)

    def desired(self, t: float) -> tuple[float, float]:
        """p_d at time t after the start beep (clamped to the start/end of the trial)."""
        t = min(max(t, 0.0), self.duration)
        return (self.A_x * math.sin(self.W * t), self.A_y * math.sin(2 * self.W * t) + self.B_y)
