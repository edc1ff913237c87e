"""Plug-in laws for tests of the page and the CLI (each a `controllers.laws.Law`).

GAIN_LAW     a spring with a force cap and an extra parameter G (beyond K B H F F_tau T),
             f = clip(G K (p_d - p), F); K only up to 1e4 N/m (narrower than PSMC's)
RAISES_LAW   its step always raises: `set_setting` refuses it, the world keeps its law
LATER_LAW    a spring whose step raises after FAIL_AFTER samples: it passes the probe and
             fails mid-run, and the world falls back on the previous setting

`registered(*laws)` registers them for a test (a context manager; they leave the table after).
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass

from controllers import Law, check_params, clip_norm, param, register_law
from controllers.plugins import unregister_law

NAN = float("nan")
FAIL_AFTER = 200  # LATER_LAW's samples before its step raises (1/8 s at 1600 Hz)


@dataclass(frozen=True)
class GainParams:
    K: float = param("N/m", 1e-3, 1e4, positive=True, default=200.0)
    F: float = param("N", 0.0, 100.0, default=1.0)
    T: float = param("s", 1e-4, 1e-2, positive=True, default=1 / 1600)
    G: float = param("1", 0.0, 10.0, default=1.0)  # a gain on the spring: the extra one

    def __post_init__(self) -> None:
        check_params(self)


def gain_step(p, s, pdx, pdy, px, py, J):
    fx, fy, sat = clip_norm(p.G * p.K * (pdx - px), p.G * p.K * (pdy - py), p.F)
    return s, fx, fy, sat, NAN, NAN


GAIN_LAW = Law("gain_spring", "spring with a gain G", GainParams, gain_step, limit="F")


def raising_step(p, s, pdx, pdy, px, py, J):
    raise ZeroDivisionError("the student divided by zero")


RAISES_LAW = Law("raises", "a law that raises", GainParams, raising_step, limit="F")


@dataclass(frozen=True)
class CountState:
    ex: float = 0.0
    ey: float = 0.0
    n: int = 0  # samples run


def later_step(p, s, pdx, pdy, px, py, J):
    if s.n >= FAIL_AFTER:
        raise RuntimeError(f"gave up after {FAIL_AFTER} samples")
    fx, fy, sat = clip_norm(p.K * (pdx - px), p.K * (pdy - py), p.F)
    return CountState(0.0, 0.0, s.n + 1), fx, fy, sat, NAN, NAN


LATER_LAW = Law(
    "fails_later", "a law that fails later", GainParams, later_step, "F", initial_state=CountState
)


@contextlib.contextmanager
def registered(*laws: Law):
    """`laws` in the table for the `with` block (built before the pages that show them)."""
    for law in laws:
        register_law(law)
    try:
        yield laws
    finally:
        for law in laws:
            unregister_law(law.name)
