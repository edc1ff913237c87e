"""No guidance (setting C0): f = 0 whatever the inputs."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._common import check_params, param
from .psmc import ProxyState


@dataclass(frozen=True)
class NoGuidanceParams:
    T: float = param("s", 1e-4, 1e-2, positive=True)  # sample interval (> 0)

    def __post_init__(self) -> None:
        check_params(self)


def none_step(
    p: NoGuidanceParams, s: ProxyState, pdx: float, pdy: float, px: float, py: float
) -> tuple[ProxyState, float, float, bool]:
    return ProxyState(0.0, 0.0, px, py, pdx, pdy, True), 0.0, 0.0, False


class NoGuidance:
    """C0: the robot applies no force (Contract 1 shape)."""

    def __init__(self, *, T: float = 1e-3) -> None:
        self.params = NoGuidanceParams(T=T)
        self.state = ProxyState()
        self.saturated = False

    def step(self, p_d, p) -> np.ndarray:
        return np.zeros(2)

    @property
    def e(self) -> np.ndarray:
        return np.zeros(2)

    def reset(self) -> None:
        self.state = ProxyState()
