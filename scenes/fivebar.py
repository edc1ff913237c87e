"""Device A, the five-bar parallel linkage: one import for the world and the app.

`FiveBar(T=0.001)` is the pymunk plant (`scenes.device.Device`, name "A");
`FiveBarConfig` holds every number of it; `FiveBarKinematics` the pinocchio
model (forward / inverse kinematics, Jacobian, tool inertia).
"""

from __future__ import annotations

from .fivebar_config import FiveBarConfig
from .fivebar_device import FiveBarDevice
from .fivebar_kinematics import FiveBarKinematics

FiveBar = FiveBarDevice

__all__ = ["FiveBar", "FiveBarConfig", "FiveBarDevice", "FiveBarKinematics"]
