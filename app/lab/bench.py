"""Median cost per call of the hot paths, and the real-time factor (`haptic-guide bench`).

Each figure is the median over `--repeats` blocks of `--number` calls (us per
call). Numbers, not pass/fail: these machines are shared and noisy, so
compare figures taken in one run.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable


def median_us(fn: Callable[[], object], number: int, repeats: int) -> float:
    """Median over `repeats` blocks of the mean cost of one call, us."""
    per_call = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        per_call.append((time.perf_counter() - t0) / number * 1e6)
    return statistics.median(per_call)


def cases() -> dict[str, Callable[[], object]]:
    """name -> a zero-argument call to time."""
    from controllers import (
        PSMC,
        PDParams,
        ProxyState,
        PSMCParams,
        SaturatedPD,
        TorqueLimitedParams,
        TorqueLimitedPSMC,
        pd_step,
        psmc_step,
        torque_limited_step,
    )
    from scenes.scripted import ScriptedHand
    from scenes.world import make_world

    T = 1 / 1600
    s = ProxyState(1e-4, -2e-4, 0.01, 0.02, 0.05, 0.05, True)
    psmc = PSMCParams(K=800.0, B=0.0, H=0.1, F=1.0, T=T)
    pd = PDParams(K=800.0, H=0.1, F=1.0, T=T)
    tl = TorqueLimitedParams(K=60000.0, B=210.0, H=0.1, F_tau=7.0, T=1e-3)
    J = ((0.2, -0.05), (0.1, 0.25))
    c_psmc = PSMC(K=800.0, B=0.0, H=0.1, F=1.0, T=T)
    c_pd = SaturatedPD(K=800.0, H=0.1, F=1.0, T=T)
    c_tl = TorqueLimitedPSMC(K=60000.0, B=210.0, H=0.1, F_tau=7.0, T=1e-3)
    pd_, p_ = [0.05, 0.05], [0.011, 0.021]
    world = make_world("III", "C2")  # as in a browser session: hand gripping, pointer still
    world.hand.grab((0.02, 0.05))
    world.start_trial(0)
    scripted = make_world("III", "C2", driver=ScriptedHand())
    scripted.start_trial(0)
    from scenes.fivebar import FiveBar

    five = FiveBar(T=1e-3, p=(0.0, -0.06))
    a_world = make_world("I", "C2")  # device A, torque-limited PSMC, hand gripping still
    a_world.hand.grab((0.02, -0.05))
    a_world.start_trial(0)
    return {
        "psmc_step_us": lambda: psmc_step(psmc, s, 0.05, 0.05, 0.011, 0.021),
        "pd_step_us": lambda: pd_step(pd, s, 0.05, 0.05, 0.011, 0.021),
        "tl_psmc_step_us": lambda: torque_limited_step(tl, s, 0.05, 0.05, 0.011, 0.021, J),
        "PSMC.step_us": lambda: c_psmc.step(pd_, p_),
        "SaturatedPD.step_us": lambda: c_pd.step(pd_, p_),
        "TorqueLimitedPSMC.step_us": lambda: c_tl.step(pd_, p_, J),
        "world_step_point_tool_psmc_us": world.step,
        "world_step_scripted_hand_us": scripted.step,
        "fivebar_step_us": lambda: five.step(0.0, 0.0, 20.0, 5.0, (1.0, -1.0)),
        "fivebar_measure_us": lambda: five.kinematics.measure(*five.measured_joint_angles()),
        "world_step_fivebar_tl_psmc_us": a_world.step,
    }


def measure(number: int, repeats: int) -> dict[str, float]:
    """name -> median us per call of every case, plus the real-time factors."""
    if number < 1 or repeats < 1:
        raise ValueError("--number and --repeats must be >= 1")
    out = {name: median_us(fn, number, repeats) for name, fn in cases().items()}
    T = 1 / 1600
    out["real_time_factor_point_tool_T_1600Hz"] = T * 1e6 / out["world_step_point_tool_psmc_us"]
    out["real_time_factor_fivebar_T_1ms"] = 1e3 / out["world_step_fivebar_tl_psmc_us"]
    return out
