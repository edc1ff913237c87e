"""Shared helpers of the control laws: parameters, their checks and 2-D saturation."""

from __future__ import annotations

import dataclasses
import math
from typing import Any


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


def param(
    unit: str,
    low: float,
    high: float,
    *,
    positive: bool = False,
    default: Any = dataclasses.MISSING,
) -> Any:
    """A field of a law's frozen parameter dataclass, with its unit and range.

    unit: SI unit shown beside the value ("N/m"); low, high: the range a user
    may set (the page's inputs and the CLI accept values in [low, high]);
    positive: the law needs the value > 0 (else >= 0 when low >= 0, any finite
    number when low < 0), which `check_params` enforces. `default` as in
    `dataclasses.field`.
    """
    meta = {"unit": unit, "low": float(low), "high": float(high), "positive": positive}
    return dataclasses.field(default=default, metadata=meta)


def check_params(obj) -> None:
    """Validate (and coerce to float) every `param` field of a frozen dataclass.

    Call it from `__post_init__`. Raises ValueError naming the parameter, its
    unit and the allowed range, e.g. "K must be a finite number > 0 N/m, got -1".
    """
    for f in dataclasses.fields(obj):
        meta = f.metadata
        if "unit" not in meta:
            continue
        value = getattr(obj, f.name)
        if meta["low"] < 0.0 and not meta["positive"]:
            v = check_finite(f.name, value, meta["unit"])
        else:
            v = check(f.name, value, meta["unit"], positive=meta["positive"])
        object.__setattr__(obj, f.name, v)


def check_finite(name: str, value: float, unit: str) -> float:
    """Return `value` as float if it is finite (any sign); else ValueError naming it."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        v = math.nan
    if not math.isfinite(v):
        raise ValueError(f"{name} must be a finite number {unit}, got {value!r}")
    return v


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
