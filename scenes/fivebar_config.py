"""Every number of device A, the five-bar linkage (`FiveBarConfig`), SI units.

The frame and the joint angles are those of `scenes.fivebar_kinematics`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

Vec2 = tuple[float, float]
Mat2 = tuple[tuple[float, float], tuple[float, float]]

_DEG = math.pi / 180.0


@dataclass(frozen=True)
class FiveBarConfig:
    """Every number of device A. SI units; angles in rad.

    Geometry: the rectangle x in [-0.27, 0.27], y in [-0.23, 0.12] m (the
    Experiment II Lissajous and both orientations of the Experiment I
    triangle plus 2 cm) lies inside the end stops, which add 3 deg per
    joint. Everywhere inside the stops each elbow is at least 19 deg from
    folded or stretched (type-1 singularity) and the two distal links at
    least 57 deg from collinear (type-2). The link lengths also set the
    anisotropy of the tool inertia at the origin (motor inertia alone would
    give 2.7 : 1 in x : y; the links bring it to 3.0 : 1.3).
    """

    proximal_length: float = 0.625  # L1, base joint to elbow, m
    distal_length: float = 0.80  # L2, elbow to tool, m
    base_spacing: float = 0.15  # d, distance between the two base joints, m
    base_y: float = -0.55  # y_b, y of both base joints (behind the workspace), m

    # Mass properties. Links are uniform rods; the grip is a point mass at
    # the tool on the left distal link. `motor_inertia` is the reflected
    # rotor + harmonic-drive inertia on each base joint (I_rotor * ratio^2).
    proximal_mass: float = 0.8  # kg, each proximal link
    distal_mass: float = 0.17  # kg, each distal link
    tool_mass: float = 0.1  # kg, grip at the tool
    motor_inertia: float = 0.225  # kg m^2, reflected, each actuated joint

    # Static (Coulomb) friction torque of base joint i as a function of its
    # angle: mean_i + ripple_i * cos(2 pi (q_i - q_i0) / period), where q_i0
    # is the joint angle with the tool at the origin. Values at the origin
    # give ~16 N at the tool to turn one joint and ~22 N for both; the torque
    # stays above the 7 N m limit of the presets everywhere.
    friction_mean: Vec2 = (8.4, 9.3)  # N m
    friction_ripple: Vec2 = (-0.6, 0.8)  # N m (amplitude, signed)
    friction_period: float = 40.0 * _DEG  # rad of joint angle

    # End stops (physical, pymunk RotaryLimitJoint): base joint absolute
    # angles and elbow relative angles, (min, max) in rad.
    q1_limits: Vec2 = (130.0 * _DEG, 228.0 * _DEG)
    q2_limits: Vec2 = (-48.0 * _DEG, 50.0 * _DEG)
    q3_limits: Vec2 = (-161.0 * _DEG, -114.0 * _DEG)
    q4_limits: Vec2 = (114.0 * _DEG, 161.0 * _DEG)

    # Encoder quantization of the base joints (motor encoder 1000 lines x4
    # behind a 100:1 harmonic drive); 0 turns quantization off.
    encoder_resolution: float = 2.0 * math.pi / 400_000.0  # rad per count

    # Pivot-joint error correction of the pymunk loop: tiny, so the closure
    # neither drifts nor gets pulled with a spring (see design.md).
    error_bias: float = 1e-60  # fraction of error left after 1 s
    solver_iterations: int = 10  # pymunk Space.iterations

    T: float = 0.001  # sample interval, s

    def __post_init__(self) -> None:
        for name in (
            "proximal_length",
            "distal_length",
            "base_spacing",
            "proximal_mass",
            "distal_mass",
            "T",
            "friction_period",
        ):
            v = getattr(self, name)
            if not (v > 0.0 and math.isfinite(v)):
                raise ValueError(f"{name} must be finite and > 0, got {v!r}")
        for name in ("tool_mass", "motor_inertia", "encoder_resolution"):
            v = getattr(self, name)
            if not (v >= 0.0 and math.isfinite(v)):
                raise ValueError(f"{name} must be finite and >= 0, got {v!r}")
        for name in ("q1_limits", "q2_limits", "q3_limits", "q4_limits"):
            lo, hi = getattr(self, name)
            if not lo < hi:
                raise ValueError(f"{name} must be (min, max) with min < max, got {(lo, hi)!r}")
