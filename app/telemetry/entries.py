"""How settings and trial marks become rerun values: plain scalars, text, a table."""

from __future__ import annotations

import json
from collections.abc import Mapping

import numpy as np


def infer_has_tau(settings: Mapping[str, object]) -> bool | None:
    """Linkage devices (device "A", torque-limited PSMC) log joint torques."""
    if settings.get("controller") == "tl_psmc" or settings.get("device") == "A":
        return True
    if settings.get("device") == "B":
        return False
    return None


def any_values(values: Mapping[str, object]) -> dict[str, object]:
    """Scalars and strings as they are; anything else as JSON text; None dropped."""
    out: dict[str, object] = {}
    for k, v in values.items():
        if v is None:
            continue
        if isinstance(v, bool | int | float | str):
            out[k] = v
        elif isinstance(v, np.generic):
            out[k] = v.item()
        else:
            out[k] = json.dumps(v, default=str)
    return out


def fmt(v: object) -> str:
    return f"{v:.6g}" if isinstance(v, float) else str(v)


def settings_markdown(settings: Mapping[str, object]) -> str:
    rows = "\n".join(f"| {k} | {fmt(v)} |" for k, v in settings.items())
    return f"### Session settings\n\n| setting | value |\n|---|---|\n{rows}\n"
