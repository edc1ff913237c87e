"""The paper's measures, as pure functions of sampled arrays (SI units).

Positioning: T_reach (s), the time from the start beep until the tool has
stayed within the tolerance of the target for the dwell time (the dwell is
part of T_reach), and the path length D = integral over [0, T_reach] of
|p'| dt, as the sum of |p(k) - p(k-1)| over the trial's samples.
Tracking: mean log error L = 1/(t1 - t0) integral over [t0, t1] of
log10 |p - p_d| dt (p in m), as the mean over the samples in [t0, t1].
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

# Errors below this are counted as this (m): log10(0) would be -inf, and no
# encoder resolves less.
ERROR_FLOOR = 1e-6


def path_length(p: np.ndarray) -> float:
    """Sum of segment lengths of an (n, 2) path, m."""
    p = np.asarray(p, dtype=float)
    if len(p) < 2:
        return 0.0
    return float(np.hypot(*np.diff(p, axis=0).T).sum())


def dwell_samples(dwell: float, T: float) -> int:
    """The number of sample intervals that make up the dwell time."""
    return int(round(dwell / T))


def mean_log_error(t: np.ndarray, p: np.ndarray, p_d: np.ndarray, t0: float, t1: float) -> float:
    """L over [t0, t1] (t relative to the start of the moving dot)."""
    t = np.asarray(t, float)
    sel = (t >= t0 - 1e-12) & (t <= t1 + 1e-12)
    if not sel.any():
        raise ValueError(f"no samples in [{t0}, {t1}] s")
    err = np.hypot(*(np.asarray(p, float)[sel] - np.asarray(p_d, float)[sel]).T)
    return float(np.log10(np.maximum(err, ERROR_FLOOR)).mean())


def mean_sd(values: Sequence[float]) -> tuple[float, float]:
    """Mean and sample standard deviation (n - 1; NaN for n < 2). Empty: (NaN, NaN)."""
    n = len(values)
    if n == 0:
        return math.nan, math.nan
    m = math.fsum(values) / n
    if n < 2:
        return m, math.nan
    return m, math.sqrt(math.fsum((v - m) ** 2 for v in values) / (n - 1))
