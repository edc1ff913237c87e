"""The arm's parameters: `ArmParams`, the ranges they are drawn from with their sources,
the grips per device and the presets (co-contraction levels). The dynamics that use
them: `scenes.arm`, which re-exports these names."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from controllers._common import check_fields


@dataclass(frozen=True)
class ArmParams:
    """One arm and grip. Ranges and sources: `ARM_RANGES` and docs/person.md."""

    mass: float = 1.5  # endpoint inertia m_a, kg
    stiffness: float = 400.0  # endpoint stiffness at rest k_0, N/m
    damping: float = 10.0  # endpoint damping at rest b_0, N s/m
    grip_stiffness: float = 300.0  # grip spring k_g, N/m
    grip_damping: float = 10.0  # grip damper b_g, N s/m
    force_cap: float = 10.0  # grip force limit h_max, N: far above the robot's 1 N
    smoothing: float = 0.03  # neuromuscular lag tau_s of the equilibrium point, s
    effort_stiffness: float = 9.0  # kappa: endpoint stiffness added per N of effort, 1/m
    effort_damping: float = 0.05  # beta: damping added per N/m of effort stiffness, s
    learned_friction: float = 1.0  # lambda: share of the handle's friction learned, 0-1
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
                ("effort_stiffness", "1/m", False),
                ("effort_damping", "s", False),
                ("learned_friction", "(a share)", False),
            ),
        )
        if self.learned_friction > 1.0:
            raise ValueError(
                f"learned_friction must be a share in [0, 1], got {self.learned_friction!r}"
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

    def impedance(self, effort: float) -> tuple[float, float]:
        """(k_a N/m, b_a N s/m) while the arm exerts `effort` N."""
        dk = self.effort_stiffness * effort
        return self.stiffness + dk, self.damping + self.effort_damping * dk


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

# name -> (low, high, unit, source) of how the arm's impedance follows its
# effort and what it has learned of the load. The defaults (`ArmParams`) are
# fixed from these before any setting was compared (docs/person.md, "The arm").
EFFORT_RANGES: dict[str, tuple[float, float, str, str]] = {
    "effort_stiffness": (
        5.0,
        13.0,
        "1/m",
        "muscle short-range stiffness 75 N/m per N of muscle force, through the arm's "
        "moment arms and links (Selen, Franklin & Wolpert 2009, Table 1; "
        "benchmarks/arm_effort.py derives 9 along the force)",
    ),
    "effort_damping": (
        0.0,
        0.1,
        "s",
        "damping proportional to stiffness, B = 0.05 s K (Selen et al. 2009, Table 1)",
    ),
    "learned_friction": (
        0.0,
        1.0,
        "",
        "the learned force of the task (Tee et al. 2004; Franklin et al. 2008): "
        "1 after practice, 0 for a handle never felt",
    ),
}
# What the page and the CLI accept for them: name -> (label, unit, low, high).
EFFORT_LIMITS: dict[str, tuple[str, str, float, float]] = {
    "effort_stiffness": ("stiffness per N of effort", "1/m", 0.0, 200.0),
    "effort_damping": ("damping per N/m of effort stiffness", "s", 0.0, 1.0),
    "learned_friction": ("learned share of the handle's friction", "(a share)", 0.0, 1.0),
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
# model. Chosen by how each candidate reaches (docs/person.md, "The arm").
DEFAULT_FEEDFORWARD = True
# The page's arm per device (docs/person.md, "The page's arm"): on B a
# comfortable drag with a visible 1 N push; on A the firm, co-contracted grip
# of a 0.5 mm tolerance on a heavy, sticky handle (Gribble et al. 2003).
PAGE_ARMS: dict[str, str] = {"A": "stiff", "B": "normal"}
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
