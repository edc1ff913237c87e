"""Saturated PD (eq. 15 of Kikuuwe, Yamamoto & Fujimoto 2008), the baseline:

    f*(k) = K (p_d(k) - p(k) + H (grad p_d(k) - grad p(k)) / T)
    f(k)  = F sat(f*(k) / F)

Derivative gain K H on a backward-difference velocity. Inputs p_d, p in m;
output f in N. State: p(k-1), p_d(k-1) (e stays 0: there is no proxy).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._common import as_xy, check_params, clip_norm, param
from .psmc import ProxyState, error_difference


@dataclass(frozen=True)
class PDParams:
    K: float = param("N/m", 1e-3, 1e6, positive=True)  # stiffness (> 0)
    H: float = param("s", 0.0, 10.0)  # time constant (>= 0); derivative gain is K H
    F: float = param("N", 0.0, 100.0)  # force limit (>= 0)
    T: float = param("s", 1e-4, 1e-2, positive=True)  # sample interval (> 0)

    def __post_init__(self) -> None:
        check_params(self)


def pd_step(
    p: PDParams, s: ProxyState, pdx: float, pdy: float, px: float, py: float
) -> tuple[ProxyState, float, float, bool]:
    """One sample of eq. 15. Returns (state, f_x, f_y, saturated)."""
    gx, gy = error_difference(s, pdx, pdy, px, py)
    k = p.K
    c = p.H / p.T
    fx, fy, sat = clip_norm(k * ((pdx - px) + c * gx), k * ((pdy - py) + c * gy), p.F)
    return ProxyState(0.0, 0.0, px, py, pdx, pdy, True), fx, fy, sat


class SaturatedPD:
    """Stateful shell over `pd_step` (Contract 1)."""

    def __init__(self, *, K: float, H: float, F: float, T: float) -> None:
        self.params = PDParams(K=K, H=H, F=F, T=T)
        self.state = ProxyState()
        self.saturated = False

    def step(self, p_d, p) -> np.ndarray:
        pdx, pdy = as_xy(p_d)
        px, py = as_xy(p)
        self.state, fx, fy, self.saturated = pd_step(self.params, self.state, pdx, pdy, px, py)
        return np.array((fx, fy))

    @property
    def e(self) -> np.ndarray:
        return np.zeros(2)

    def reset(self) -> None:
        self.state = ProxyState()
        self.saturated = False
