"""The paper's discrete-time guidance laws (numpy only, no I/O).

Contract 1: `PSMC`, `SaturatedPD`, `TorqueLimitedPSMC`, `NoGuidance` with
`step`, `e`, `reset`; under them pure functions `step(params, state, ...)`.
The table of laws (`controllers.laws`): `LAWS`, `get_law`, `load_law`,
`law_fields`, each `Law` with one step signature for all.
"""

from ._common import check_params, clip_norm, param
from .laws import (
    LAWS,
    Law,
    LawError,
    get_law,
    law_fields,
    law_params,
    register_law,
)
from .none import NoGuidance, NoGuidanceParams, none_step
from .pd import PDParams, SaturatedPD, pd_step
from .plugins import PLUGIN_SPECS, load_law, load_laws
from .psmc import PSMC, ProxyState, PSMCParams, psmc_step
from .torque_limited import TorqueLimitedParams, TorqueLimitedPSMC, torque_limited_step

__all__ = [
    "LAWS",
    "PLUGIN_SPECS",
    "Law",
    "LawError",
    "check_params",
    "clip_norm",
    "get_law",
    "law_fields",
    "law_params",
    "load_law",
    "load_laws",
    "param",
    "register_law",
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
