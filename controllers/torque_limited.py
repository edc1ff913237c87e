"""Torque-limited PSMC for a non-redundant 2-DOF linkage (eq. 16 of Kikuuwe,
Yamamoto & Fujimoto 2008):

    s(k), f*(k)  as in PSMC (eq. 11)
    tau*(k) = J(k)^T f*(k)
    tau(k)  = tau*(k)                              if max_i |tau*_i| <= F_tau
            = F_tau tau*(k) / max_i |tau*_i(k)|    otherwise   (L-infinity norm)
    f(k)    = J(k)^-T tau(k)
    e(k)    = (B e(k-1) + T f(k)) / (B + K T)

J: 2x2 actuated-joint Jacobian (tool velocity = J joint velocity), m/rad.
Inputs p_d, p in m; outputs tau in N m (what the actuators apply) and the
equivalent tool force f in N. A singular J raises ValueError.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._common import as_xy, check_params, param
from .psmc import ProxyState, proxy_update, sliding_force

# |det J| below this fraction of |J|_F^2 / 2 counts as singular (then J^-T
# amplifies rounding by more than 1e9).
SINGULAR_RTOL = 1e-9


@dataclass(frozen=True)
class TorqueLimitedParams:
    K: float = param("N/m", 1e-3, 1e6, positive=True)  # virtual coupling stiffness (> 0)
    B: float = param("N s/m", 0.0, 1e5)  # virtual coupling damping (>= 0)
    H: float = param("s", 0.0, 10.0)  # sliding-mode time constant (>= 0)
    F_tau: float = param("N m", 0.0, 100.0)  # joint torque limit, per joint (>= 0)
    T: float = param("s", 1e-4, 1e-2, positive=True)  # sample interval (> 0)

    def __post_init__(self) -> None:
        check_params(self)


def torque_limited_step(
    p: TorqueLimitedParams, s: ProxyState, pdx: float, pdy: float, px: float, py: float, J
) -> tuple[ProxyState, float, float, bool, float, float]:
    """One sample of eq. 16. Returns (state, f_x, f_y, saturated, tau_1, tau_2)."""
    (a, b), (c, d) = J
    det = a * d - b * c
    scale = a * a + b * b + c * c + d * d
    if not (abs(det) > SINGULAR_RTOL * 0.5 * scale):  # also catches NaN
        raise ValueError(
            f"J is singular (det = {det!r}); torque-limited PSMC needs an invertible J"
        )
    K, B, T = p.K, p.B, p.T
    fsx, fsy = sliding_force(K, B, p.H, T, s, pdx, pdy, px, py)
    t1 = a * fsx + c * fsy  # tau* = J^T f*
    t2 = b * fsx + d * fsy
    m = max(abs(t1), abs(t2))
    sat = m > p.F_tau
    if sat:
        k = p.F_tau / m
        t1 *= k
        t2 *= k
    # f = J^-T tau, with J^T = [[a, c], [b, d]]
    fx = (d * t1 - c * t2) / det
    fy = (-b * t1 + a * t2) / det
    return proxy_update(K, B, T, s, fx, fy, pdx, pdy, px, py), fx, fy, sat, t1, t2


class TorqueLimitedPSMC:
    """Stateful shell over `torque_limited_step` (Contract 1)."""

    def __init__(self, *, K: float, B: float, H: float, F_tau: float, T: float) -> None:
        self.params = TorqueLimitedParams(K=K, B=B, H=H, F_tau=F_tau, T=T)
        self.state = ProxyState()
        self.saturated = False
        self.tau = np.zeros(2)

    def step(self, p_d, p, J) -> np.ndarray:
        pdx, pdy = as_xy(p_d)
        px, py = as_xy(p)
        Jt = tuple(as_xy(row) for row in np.asarray(J, dtype=float))
        if len(Jt) != 2:
            raise ValueError(f"J must be 2x2, got shape {np.shape(J)}")
        self.state, fx, fy, self.saturated, t1, t2 = torque_limited_step(
            self.params, self.state, pdx, pdy, px, py, Jt
        )
        self.tau = np.array((t1, t2))
        return np.array((fx, fy))

    @property
    def e(self) -> np.ndarray:
        return np.array((self.state.ex, self.state.ey))

    def reset(self) -> None:
        self.state = ProxyState()
        self.saturated = False
        self.tau = np.zeros(2)
