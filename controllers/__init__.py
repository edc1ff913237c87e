"""The paper's discrete-time guidance laws (numpy only, no I/O).

Contract 1: `PSMC`, `SaturatedPD`, `TorqueLimitedPSMC`, `NoGuidance` with
`step`, `e`, `reset`; under them pure functions `step(params, state, ...)`.
"""

from .none import NoGuidance, NoGuidanceParams, none_step
from .pd import PDParams, SaturatedPD, pd_step
from .psmc import PSMC, ProxyState, PSMCParams, psmc_step
from .torque_limited import TorqueLimitedParams, TorqueLimitedPSMC, torque_limited_step

__all__ = [
    "PSMC",
    "PDParams",
    "PSMCParams",
    "ProxyState",
    "NoGuidance",
    "NoGuidanceParams",
    "SaturatedPD",
    "TorqueLimitedPSMC",
    "TorqueLimitedParams",
    "none_step",
    "pd_step",
    "psmc_step",
    "torque_limited_step",
]
