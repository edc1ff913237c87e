"""A student's own guidance law: a plain spring toward p_d with a force cap.

    f(k) = F sat(K (p_d(k) - p(k)) / F)        (no proxy, no damping)

Run it: haptic-guide serve --law examples/spring_law.py:LAW
"""

from dataclasses import dataclass

from controllers import Law, check_params, clip_norm, param


@dataclass(frozen=True)
class SpringParams:
    K: float = param("N/m", 1e-3, 1e4, positive=True, default=200.0)  # stiffness
    F: float = param("N", 0.0, 100.0, default=1.0)  # force cap
    T: float = param("s", 1e-4, 1e-2, positive=True, default=1 / 1600)  # sample interval

    def __post_init__(self) -> None:
        check_params(self)  # finite, K > 0, F >= 0, T > 0; ValueError naming the field


def spring_step(p, s, pdx, pdy, px, py, J):
    fx, fy, saturated = clip_norm(p.K * (pdx - px), p.K * (pdy - py), p.F)
    return s, fx, fy, saturated, float("nan"), float("nan")  # state unchanged: e = 0


LAW = Law("spring", "spring with a force cap", SpringParams, spring_step, limit="F")
