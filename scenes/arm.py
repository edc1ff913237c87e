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

    m_a x'' = k_a (r - x) + b_a (r' - x') [+ m_a r''] - h
    h       = h_max sat( (k_g (x - p) + b_g (x' - p')) / h_max )

h is the human force on the tool; -h acts back on the hand, so the robot's
force reaches the hand through the tool. The bracketed term is the optional
feed-forward internal model (`feedforward=True`): the arm adds the force
that its own mass needs to follow r, so with no load the hand follows r
exactly and only external forces deflect it.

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
from dataclasses import dataclass, replace
from typing import NamedTuple

from controllers._common import check_fields, clip_norm


@dataclass(frozen=True)
class ArmParams:
    """One arm and grip. Ranges and sources: `ARM_RANGES` and the README."""

    mass: float = 1.5  # endpoint inertia m_a, kg
    stiffness: float = 400.0  # endpoint stiffness k_a, N/m
    damping: float = 10.0  # endpoint damping b_a, N s/m
    grip_stiffness: float = 300.0  # grip spring k_g, N/m
    grip_damping: float = 10.0  # grip damper b_g, N s/m
    force_cap: float = 10.0  # grip force limit h_max, N: far above the robot's 1 N
    smoothing: float = 0.03  # neuromuscular lag tau_s of the equilibrium point, s
    feedforward: bool = False  # internal model: add m_a r'' (cancels the arm's own dynamics)
    rigid: bool = False  # the limiting case k_a -> inf: the hand is r (kinematic)

    def __post_init__(self) -> None:
        check_fields(
            self,
            (
                ("mass", "kg", True),
                ("stiffness", "N/m", True),
                ("damping", "N s/m", False),
                ("grip_stiffness", "N/m", False),
                ("grip_damping", "N s/m", False),
                ("force_cap", "N", False),
                ("smoothing", "s", True),
            ),
        )
        for name in ("feedforward", "rigid"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"{name} must be True or False, got {getattr(self, name)!r}")

    @property
    def natural_frequency(self) -> float:
        """sqrt(k_a / m_a) of the free arm, rad/s."""
        return math.sqrt(self.stiffness / self.mass)

    @property
    def damping_ratio(self) -> float:
        """b_a / (2 sqrt(k_a m_a)) of the free arm."""
        return self.damping / (2.0 * math.sqrt(self.stiffness * self.mass))


# name -> (low, high, unit, source) of the arm's endpoint parameters in the
# horizontal plane (the spec's cited measurements): the presets span them
# and the virtual participant draws within them.
ARM_RANGES: dict[str, tuple[float, float, str, str]] = {
    "mass": (1.0, 2.0, "kg", "endpoint inertia (Tsuji et al. 1995; Dolan et al. 1993)"),
    "stiffness": (
        200.0,
        800.0,
        "N/m",
        "endpoint stiffness at rest (Mussa-Ivaldi, Hogan & Bizzi 1985)",
    ),
    "damping": (5.0, 20.0, "N s/m", "endpoint damping (Tsuji et al. 1995; Dolan et al. 1993)"),
}

# The grip per device (the limiting case `rigid` keeps exactly these). Device
# B: a stylus held in the fingers. Device A needs > 22 N at the tool to break
# its joint friction and has ~3 kg there, so its handle is gripped harder.
GRIPS: dict[str, dict[str, float]] = {
    "B": {"grip_stiffness": 300.0, "grip_damping": 10.0, "force_cap": 10.0},
    "A": {"grip_stiffness": 3000.0, "grip_damping": 150.0, "force_cap": 60.0},
}

# Co-contraction level c in [0, 1] sets stiffness and damping together, both
# log-uniformly across the cited ranges (they rise with co-contraction and
# grip force: Hasser & Cutkosky 2002; Gomi & Kawato 1996 measured them lower
# during movement than at rest). The inertia does not change with it.
COCONTRACTION = {"relaxed": 0.0, "normal": 0.5, "stiff": 1.0}
ARM_PRESETS = ("relaxed", "normal", "stiff", "rigid")
# The default model of a person: whether the arm has the feed-forward internal
# model. Chosen by how each candidate reaches (README, "The arm").
DEFAULT_FEEDFORWARD = True
PAGE_DEFAULT_ARM = "normal"  # see the README: a comfortable drag, a visible 1 N push
DEFAULT_MASS = 1.5  # kg, the middle of ARM_RANGES["mass"]


def cocontracted(c: float) -> tuple[float, float]:
    """(k_a N/m, b_a N s/m) at co-contraction level c in [0, 1]."""
    if not (0.0 <= c <= 1.0):
        raise ValueError(f"co-contraction must be in [0, 1], got {c!r}")
    (k0, k1, *_), (b0, b1, *_) = ARM_RANGES["stiffness"], ARM_RANGES["damping"]
    return k0 * (k1 / k0) ** c, b0 * (b1 / b0) ** c


def arm_preset(name: str, device: str = "B", **changes) -> ArmParams:
    """Preset `name` (one of `ARM_PRESETS`) with the grip of `device` ("A" or "B")."""
    if name not in ARM_PRESETS:
        raise ValueError(f"arm must be one of {ARM_PRESETS}, got {name!r}")
    if device not in GRIPS:
        raise ValueError(f"device must be one of {tuple(GRIPS)}, got {device!r}")
    k, b = cocontracted(COCONTRACTION.get(name, 0.5))
    base = ArmParams(
        mass=DEFAULT_MASS,
        stiffness=k,
        damping=b,
        feedforward=DEFAULT_FEEDFORWARD,
        rigid=name == "rigid",
    )
    return replace(base, **{**GRIPS[device], **changes})


def preset_of(params: ArmParams) -> str | None:
    """The preset name `params` equals on some device (grip included), else None."""
    for device in GRIPS:
        for name in ARM_PRESETS:
            p = arm_preset(name, device)
            if params == replace(p, feedforward=params.feedforward, smoothing=params.smoothing):
                return name
    return None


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


def arm_step(
    p: ArmParams, s: ArmState, T: float, px: float, py: float, vx: float, vy: float
) -> tuple[ArmState, float, float]:
    """Advance the arm one sample T against the tool at (px, py) moving at (vx, vy).

    Returns (state, h_x, h_y): the grip force on the tool, N.
    """
    if not s.gripping:
        return ArmState(False, px, py, vx, vy, px, py, vx, vy, s.ux, s.uy), 0.0, 0.0
    _, x, y, hvx, hvy, rx, ry, rvx, rvy, ux, uy = s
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
        x, y, hvx, hvy = rx, ry, rvx, rvy
        hx, hy, _ = clip_norm(
            kg * (x - px) + bg * (hvx - vx), kg * (y - py) + bg * (hvy - vy), p.force_cap
        )
        return ArmState(True, x, y, hvx, hvy, rx, ry, rvx, rvy, ux, uy), hx, hy
    m, k, b = p.mass, p.stiffness, p.damping
    ffx, ffy = (m * rax, m * ray) if p.feedforward else (0.0, 0.0)
    # Muscle force at the start of the step, less the implicit parts.
    mx = m * hvx + T * (k * (rx - x) + b * rvx + ffx)
    my = m * hvy + T * (k * (ry - y) + b * rvy + ffy)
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
    return ArmState(True, nx, ny, nvx, nvy, rx, ry, rvx, rvy, ux, uy), hx, hy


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

    def set_target(self, x: float, y: float) -> None:
        """Pointer position (m). Non-finite values raise ValueError, nothing changes."""
        ux, uy = _finite_xy((x, y))
        self.state = self.state._replace(ux=ux, uy=uy)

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
        raise ValueError(f"hand target must be finite (m), got ({v[0]!r}, {v[1]!r})")
    return x, y
