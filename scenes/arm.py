"""The person's arm: an endpoint impedance about an equilibrium point, gripping the tool.

The classic model of a reaching arm (equilibrium-point control; Feldman 1986,
Flash 1987): the motor command is the pointer u (the browser drag, or a
virtual participant's plan). It reaches the muscles through the
neuromuscular lag, a critically damped second-order filter of time constant
tau_s, which gives the equilibrium point r with continuous r' and r'' (a
pointer that jumps every 50 ms moves r smoothly):

    r'' = (u - r) / tau_s^2 - 2 r' / tau_s

The hand x is a mass m_a held to r by the arm's stiffness k_a and damping b_a.
It grips the tool (position p, velocity p') through the grip's spring-damper,
whose force is capped at h_max (a grip that slips beyond it):

    m_a x'' = k_a (r - x) + b_a (r' - x') [+ m_a r''] [+ f_L] - h
    h       = h_max sat( (k_g (x - p) + b_g (x' - p')) / h_max )

h is the human force on the tool; -h acts back on the hand, so the robot's
force reaches the hand through the tool. The bracketed terms are the
internal models (Tee, Burdet, Chew & Milner 2004: the CNS learns the force
a task needs; Shadmehr & Mussa-Ivaldi 1994):
- m_a r'' (`feedforward=True`): the force that the arm's own mass needs to
  follow r, so with no load the hand follows r exactly;
- f_L (`learned_friction` lambda in [0, 1]): the learned share of the force
  that the handle's Coulomb friction resists, one learns to push a sticky door
  as hard as it sticks. Along a planned motion (the driver's intent, a unit
  vector) it is in full at any speed, lambda times `device.friction_force(i,
  0)`: an internal model of Coulomb friction needs no speed scale. With no plan
  (the page's drag) it follows the equilibrium point, lambda times
  `device.friction_force(r', LEARNED_SPEED)`. The world supplies it (`arm_step`'s
  lx, ly).

**Stiffness follows effort** (Tee et al. 2004: stiffness linear in the
magnitude of the muscle force; Perreault, Kirsch & Crago 2002 measured the
endpoint stiffness rising with the endpoint force). The arm's effort F is
the grip force's magnitude |h| through the neuromuscular lag tau_s (first
order), and

    k_a = k_0 + kappa F          b_a = b_0 + beta kappa F

k_0, b_0 are the resting values (`stiffness`, `damping`), kappa
(`effort_stiffness`, 1/m) the endpoint stiffness added per newton, beta
(`effort_damping`, s) the damping added per N/m of it. Sources and ranges:
`EFFORT_RANGES` and docs/person.md. A released arm relaxes (F = 0).

`rigid=True` is the limiting case k_a -> infinity (the former kinematic
hand): x = r, x' = r', and only the grip is compliant.

Units: m, m/s, N, kg, N/m, N s/m, s. Integration at T, given the tool's p and
p' at the start of the sample: the filter by semi-implicit Euler; the hand by
backward Euler (implicit in x and x', stable for any stiffness and mass),
with the grip spring-damper in the implicit solve; if the grip force exceeds
h_max the hand is solved again under the capped force. Released, h = 0 and
the hand (and r) ride along with the tool, so grabbing again starts without
a jump.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import NamedTuple

from controllers._common import clip_norm

from .arm_params import (  # noqa: F401  (the arm's names, re-exported)
    ARM_PRESETS,
    ARM_RANGES,
    COCONTRACTION,
    DEFAULT_FEEDFORWARD,
    DEFAULT_MASS,
    EFFORT_LIMITS,
    EFFORT_RANGES,
    GRIPS,
    PAGE_ARMS,
    ArmParams,
    arm_preset,
    cocontracted,
    preset_of,
)

# Equilibrium-point speed at which the learned friction force is in full for a
# pointer with no plan (the page's drag), m/s: the speed below which the virtual
# participant sees the dot at rest (scenes.participant.V_SETTLE); a modelling
# choice (no measured value). A planned motion needs none (`learned_load`).
LEARNED_SPEED = 0.01


class ArmState(NamedTuple):
    gripping: bool = False
    x: float = 0.0  # hand position, m
    y: float = 0.0
    vx: float = 0.0  # hand velocity, m/s
    vy: float = 0.0
    rx: float = 0.0  # equilibrium point r, m
    ry: float = 0.0
    rvx: float = 0.0  # r', m/s
    rvy: float = 0.0
    ux: float = 0.0  # pointer (the intention), m
    uy: float = 0.0
    effort: float = 0.0  # F: the grip force's magnitude through the lag tau_s, N
    ix: float = 0.0  # the intended direction of motion (unit), (0, 0) for none
    iy: float = 0.0


# ArmState(...) without its generated Python __new__ (the same tuple, ~0.3 us less a step)
_new_state = tuple.__new__


def arm_step(
    p: ArmParams,
    s: ArmState,
    T: float,
    px: float,
    py: float,
    vx: float,
    vy: float,
    lx: float = 0.0,
    ly: float = 0.0,
) -> tuple[ArmState, float, float]:
    """Advance the arm one sample T against the tool at (px, py) moving at (vx, vy).

    (lx, ly) is the learned load force f_L (N) the arm adds (the world's
    `learned_load`). Returns (state, h_x, h_y): the grip force on the tool, N.
    The impedance of the step is that of the effort at its start; the effort
    then follows |h|.
    """
    if not s.gripping:
        released = (False, px, py, vx, vy, px, py, vx, vy, s.ux, s.uy, 0.0, s.ix, s.iy)
        return _new_state(ArmState, released), 0.0, 0.0
    _, x, y, hvx, hvy, rx, ry, rvx, rvy, ux, uy, effort, ix, iy = s
    w = 1.0 / p.smoothing
    ww, w2 = w * w, 2.0 * w
    rax = ww * (ux - rx) - w2 * rvx
    ray = ww * (uy - ry) - w2 * rvy
    rvx += rax * T
    rvy += ray * T
    rx += rvx * T
    ry += rvy * T
    kg, bg = p.grip_stiffness, p.grip_damping
    if p.rigid:
        nx, ny, nvx, nvy = rx, ry, rvx, rvy
        hx, hy, _ = clip_norm(
            kg * (nx - px) + bg * (nvx - vx), kg * (ny - py) + bg * (nvy - vy), p.force_cap
        )
    else:
        m = p.mass
        dk = p.effort_stiffness * effort  # k, b = p.impedance(effort), inline: the hot path
        k, b = p.stiffness + dk, p.damping + p.effort_damping * dk
        ffx, ffy = (m * rax, m * ray) if p.feedforward else (0.0, 0.0)
        # Muscle force at the start of the step, less the implicit parts.
        mx = m * hvx + T * (k * (rx - x) + b * rvx + ffx + lx)
        my = m * hvy + T * (k * (ry - y) + b * rvy + ffy + ly)
        # Backward Euler with the grip in the solve: v1 (m + T(b + b_g) + T^2 (k + k_g)) = ...
        d = m + T * (b + bg) + T * T * (k + kg)
        nvx = (mx + T * (bg * vx - kg * (x - px))) / d
        nvy = (my + T * (bg * vy - kg * (y - py))) / d
        nx, ny = x + T * nvx, y + T * nvy
        hx = kg * (nx - px) + bg * (nvx - vx)
        hy = kg * (ny - py) + bg * (nvy - vy)
        hx, hy, slipped = clip_norm(hx, hy, p.force_cap)
        if slipped:  # the grip slips: the hand moves under the capped force
            d = m + T * b + T * T * k
            nvx = (mx - T * hx) / d
            nvy = (my - T * hy) / d
            nx, ny = x + T * nvx, y + T * nvy
    # The effort follows |h| through the lag (first order, implicit: stable at any T).
    effort += (math.hypot(hx, hy) - effort) * T / (p.smoothing + T)
    state = (True, nx, ny, nvx, nvy, rx, ry, rvx, rvy, ux, uy, effort, ix, iy)
    return _new_state(ArmState, state), hx, hy


def learned_load(p: ArmParams, s: ArmState, friction_force) -> tuple[float, float]:
    """f_L (N): `learned_friction` times the device's Coulomb force against the tool.

    Along the intended motion (`ArmState.ix, iy`, set by a driver that plans it) the
    internal model of Coulomb friction predicts its full force at any intended speed:
    `friction_force(ix, iy, 0)`. With no intention given (the page's drag) it follows
    the equilibrium point: `friction_force(r'_x, r'_y, LEARNED_SPEED)`."""
    lam = p.learned_friction
    if lam == 0.0 or not s.gripping or p.rigid:
        return 0.0, 0.0
    if s.ix or s.iy:
        fx, fy = friction_force(s.ix, s.iy, 0.0)
    else:
        fx, fy = friction_force(s.rvx, s.rvy, LEARNED_SPEED)
    return lam * fx, lam * fy


class Arm:
    """Stateful shell: the page and the drivers call grab / set_target / release."""

    def __init__(self, params: ArmParams | None = None) -> None:
        self.params = params or ArmParams()
        self.state = ArmState()

    def set_params(self, **changes) -> None:
        """Change some parameters (validated; on error nothing changes)."""
        self.params = replace(self.params, **changes)

    def grab(self, at: tuple[float, float] | None = None) -> None:
        """Start gripping; the pointer starts at `at` (default: where the hand is)."""
        s = self.state
        ux, uy = (s.x, s.y) if at is None else _finite_xy(at)
        self.state = s._replace(gripping=True, ux=ux, uy=uy)

    def set_target(self, x: float, y: float, intent: tuple[float, float] = (0.0, 0.0)) -> None:
        """Pointer position (m) and the intended direction of motion (`intent`, a unit
        vector, (0, 0) for none: see `learned_load`). Non-finite values raise
        ValueError, nothing changes."""
        ux, uy = _finite_xy((x, y))
        ix, iy = _finite_xy(intent)
        self.state = self.state._replace(ux=ux, uy=uy, ix=ix, iy=iy)

    def release(self) -> None:
        self.state = self.state._replace(gripping=False)

    @property
    def gripping(self) -> bool:
        return self.state.gripping

    @property
    def position(self) -> tuple[float, float]:
        """The hand, m."""
        return self.state.x, self.state.y

    @property
    def impedance(self) -> tuple[float, float]:
        """(k_a N/m, b_a N s/m) now, at the arm's current effort."""
        return self.params.impedance(self.state.effort)

    @property
    def pointer(self) -> tuple[float, float]:
        """The pointer (the intention), m."""
        return self.state.ux, self.state.uy

    def reset(self, p: tuple[float, float]) -> None:
        """At rest at `p`, not gripping."""
        x, y = p
        self.state = ArmState(False, x, y, 0.0, 0.0, x, y, 0.0, 0.0, x, y)


def _finite_xy(v) -> tuple[float, float]:
    x, y = float(v[0]), float(v[1])
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ValueError(f"hand target and intent must be finite, got ({v[0]!r}, {v[1]!r})")
    return x, y
