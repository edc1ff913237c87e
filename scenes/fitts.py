"""Fitts' law for a stylus: the time a person takes to point at a target, the yardstick
of the virtual participant's unguided reaches on device B (docs/person.md, "The last millimetre").

    MT = a + b ID,   ID = log2(A / W + 1)   (the Shannon form, MacKenzie 1992)

with a = -55 ms and b = 204 ms/bit, the stylus's pointing model of MacKenzie, Sellen &
Buxton (1991). A positioning trial of the spec ends after the reaction time, the
movement and a 0.5 s hold within the tolerance, so its time is t_r + MT + 0.5 s with
W twice the tolerance (the region that ends the trial).
"""

from __future__ import annotations

import math

STYLUS_A = -0.055  # s, intercept a (MacKenzie, Sellen & Buxton 1991, stylus pointing)
STYLUS_B = 0.204  # s/bit, slope b (the same)
BAND = 0.2  # the share of the prediction within which a cohort's mean T is "in line"


def index_of_difficulty(amplitude: float, width: float) -> float:
    """ID = log2(A / W + 1), bits (A, W in m)."""
    if not (amplitude >= 0.0 and width > 0.0):
        raise ValueError(f"need amplitude >= 0 and width > 0 (m), got {amplitude!r}, {width!r}")
    return math.log2(amplitude / width + 1.0)


def trial_time(geometry, reaction: float) -> float:
    """The time (s) of a positioning trial of `geometry` by Fitts' law: t_r + MT + hold,
    A the distance from home to the targets, W twice the tolerance."""
    (hx, hy), (gx, gy) = geometry.centre, geometry.targets[0]
    index = index_of_difficulty(math.hypot(gx - hx, gy - hy), 2.0 * geometry.tolerance)
    return reaction + STYLUS_A + STYLUS_B * index + geometry.dwell
