"""Proxy-based sliding mode control, Cartesian (Kikuuwe & Fujimoto 2006; eq. 11 of
Kikuuwe, Yamamoto & Fujimoto 2008).

Each sample k, given the desired position p_d(k) and the measured p(k):

    s(k)   = (p_d(k) - p(k)) + H (grad p_d(k) - grad p(k)) / T
    f*(k)  = ((B + K T) s(k) + (K H - B) e(k-1)) / (H + T)
    f(k)   = F sat(f*(k) / F)                       (Euclidean norm)
    e(k)   = (B e(k-1) + T f(k)) / (B + K T)
    p_s(k) = p(k) + e(k)

grad x(k) = x(k) - x(k-1); on the first sample p(-1) = p(0), p_d(-1) = p_d(0).
Inputs: p_d, p in m. Output: f in N. State: e (m), p(k-1), p_d(k-1).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ._common import as_xy, check_params, clip_norm, param


@dataclass(frozen=True)
class PSMCParams:
    K: float = param("N/m", 1e-3, 1e6, positive=True)  # virtual coupling stiffness (> 0)
    B: float = param("N s/m", 0.0, 1e5)  # virtual coupling damping (>= 0)
    H: float = param("s", 0.0, 10.0)  # sliding-mode time constant (>= 0)
    F: float = param("N", 0.0, 100.0)  # force limit (>= 0)
    T: float = param("s", 1e-4, 1e-2, positive=True)  # sample interval (> 0)

    def __post_init__(self) -> None:
        check_params(self)


class ProxyState(NamedTuple):
    """e(k-1) and the previous sample's p and p_d; `primed` False before the first step."""

    ex: float = 0.0
    ey: float = 0.0
    px: float = 0.0
    py: float = 0.0
    pdx: float = 0.0
    pdy: float = 0.0
    primed: bool = False


def error_difference(
    s: ProxyState, pdx: float, pdy: float, px: float, py: float
) -> tuple[float, float]:
    """grad p_d(k) - grad p(k), m: zero on the first sample (p(-1) = p(0), p_d(-1) = p_d(0))."""
    if s.primed:
        return (pdx - s.pdx) - (px - s.px), (pdy - s.pdy) - (py - s.py)
    return 0.0, 0.0


def sliding_force(
    K: float,
    B: float,
    H: float,
    T: float,
    s: ProxyState,
    pdx: float,
    pdy: float,
    px: float,
    py: float,
) -> tuple[float, float]:
    """f*(k) of eq. 11 (unsaturated), shared by the Cartesian and torque-limited laws."""
    if s.primed:  # `error_difference`, inlined: the world's hot path (bench: 0.25 us a call)
        gx = (pdx - s.pdx) - (px - s.px)
        gy = (pdy - s.pdy) - (py - s.py)
    else:
        gx = gy = 0.0
    sx = (pdx - px) + H * gx / T
    sy = (pdy - py) + H * gy / T
    a = (B + K * T) / (H + T)
    b = (K * H - B) / (H + T)
    return a * sx + b * s.ex, a * sy + b * s.ey


def proxy_update(
    K: float,
    B: float,
    T: float,
    s: ProxyState,
    fx: float,
    fy: float,
    pdx: float,
    pdy: float,
    px: float,
    py: float,
) -> ProxyState:
    """e(k) = (B e(k-1) + T f(k)) / (B + K T), and remember p(k), p_d(k)."""
    d = B + K * T
    return ProxyState((B * s.ex + T * fx) / d, (B * s.ey + T * fy) / d, px, py, pdx, pdy, True)


def psmc_step(
    p: PSMCParams, s: ProxyState, pdx: float, pdy: float, px: float, py: float
) -> tuple[ProxyState, float, float, bool]:
    """One sample of eq. 11. Returns (state, f_x, f_y, saturated)."""
    K, B, T = p.K, p.B, p.T
    fsx, fsy = sliding_force(K, B, p.H, T, s, pdx, pdy, px, py)
    fx, fy, sat = clip_norm(fsx, fsy, p.F)
    return proxy_update(K, B, T, s, fx, fy, pdx, pdy, px, py), fx, fy, sat


class PSMC:
    """Stateful shell over `psmc_step` (Contract 1).

    >>> c = PSMC(K=800.0, B=0.0, H=0.1, F=1.0, T=1 / 1600)
    >>> f = c.step([0.1, 0.0], [0.0, 0.0])   # N, shape (2,)
    """

    def __init__(self, *, K: float, B: float, H: float, F: float, T: float) -> None:
        self.params = PSMCParams(K=K, B=B, H=H, F=F, T=T)
        self.state = ProxyState()
        self.saturated = False

    def step(self, p_d, p) -> np.ndarray:
        pdx, pdy = as_xy(p_d)
        px, py = as_xy(p)
        self.state, fx, fy, self.saturated = psmc_step(self.params, self.state, pdx, pdy, px, py)
        return np.array((fx, fy))

    @property
    def e(self) -> np.ndarray:
        """Proxy displacement e(k) = p_s - p after the last step, m."""
        return np.array((self.state.ex, self.state.ey))

    def reset(self) -> None:
        self.state = ProxyState()
        self.saturated = False
