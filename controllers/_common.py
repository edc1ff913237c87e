"""Shared helpers of the control laws: parameter checks and 2-D saturation."""

from __future__ import annotations

import math


def check(name: str, value: float, unit: str, *, positive: bool = False) -> float:
    """Return `value` as float if it is finite and >= 0 (> 0 if `positive`).

    Raises ValueError naming the parameter, its unit and the allowed range.
    """
    allowed = "> 0" if positive else ">= 0"
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(
            f"{name} must be a finite number {allowed} {unit}, got {value!r}"
        ) from None
    if not math.isfinite(v) or v < 0.0 or (positive and v == 0.0):
        raise ValueError(f"{name} must be a finite number {allowed} {unit}, got {value!r}")
    return v


def check_fields(obj, spec: tuple[tuple[str, str, bool], ...]) -> None:
    """Validate (and coerce to float) fields of a frozen dataclass in __post_init__.

    spec: (field name, unit, must be > 0) for each field.
    """
    for name, unit, positive in spec:
        object.__setattr__(obj, name, check(name, getattr(obj, name), unit, positive=positive))


def clip_norm(x: float, y: float, limit: float) -> tuple[float, float, bool]:
    """limit * sat((x, y) / limit): clip to Euclidean length `limit`, keep direction.

    Returns (x, y, saturated). A zero limit gives zero (no division by it).
    """
    n2 = x * x + y * y
    if n2 <= limit * limit:
        return x, y, False
    k = limit / math.sqrt(n2)
    return x * k, y * k, True


def as_xy(v) -> tuple[float, float]:
    """A length-2 array-like as two floats."""
    x, y = v
    return float(x), float(y)
