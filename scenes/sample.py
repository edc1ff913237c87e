"""One immutable record of the world per sample interval T."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

# Column order of `Sample`, also the column order of `samples_to_array`.
FIELDS = (
    "t",
    "px",
    "py",
    "pdx",
    "pdy",
    "psx",
    "psy",
    "ex",
    "ey",
    "fx",
    "fy",
    "hx",
    "hy",
    "tau1",
    "tau2",
    "saturated",
)


class Sample(NamedTuple):
    """The world after one step, SI units (s, m, N, N m).

    p: measured tool position (what the controller saw), p_d: desired,
    p_s: proxy, e = p_s - p, f: robot force at the tool, h: human force,
    tau: joint torques (NaN on devices without joints), saturated: 1.0 when
    the robot force (or a joint torque) sits at its limit, else 0.0.
    Flat floats so that a list of samples is one cheap `np.array`.
    """

    t: float
    px: float
    py: float
    pdx: float
    pdy: float
    psx: float
    psy: float
    ex: float
    ey: float
    fx: float
    fy: float
    hx: float
    hy: float
    tau1: float
    tau2: float
    saturated: float

    @property
    def p(self) -> tuple[float, float]:
        return (self.px, self.py)

    @property
    def p_d(self) -> tuple[float, float]:
        return (self.pdx, self.pdy)

    @property
    def p_s(self) -> tuple[float, float]:
        return (self.psx, self.psy)

    @property
    def e(self) -> tuple[float, float]:
        return (self.ex, self.ey)

    @property
    def f(self) -> tuple[float, float]:
        return (self.fx, self.fy)

    @property
    def h(self) -> tuple[float, float]:
        return (self.hx, self.hy)

    @property
    def tau(self) -> tuple[float, float] | None:
        if self.tau1 != self.tau1:  # NaN: no joints
            return None
        return (self.tau1, self.tau2)


def samples_to_array(samples: list[Sample]) -> np.ndarray:
    """Stack samples (or an array of them) into an (n, len(FIELDS)) float64 array,
    columns as FIELDS."""
    if len(samples) == 0:
        return np.empty((0, len(FIELDS)))
    return np.asarray(samples, dtype=np.float64)
