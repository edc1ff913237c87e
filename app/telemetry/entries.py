"""How settings and trial marks become rerun values: plain scalars, text, a table."""

from __future__ import annotations

import json
from collections.abc import Mapping

import numpy as np
import rerun as rr


def infer_has_tau(settings: Mapping[str, object]) -> bool | None:
    """Whether joint torques are logged: yes under a law that needs joints, and as the
    settings' `joints` say; None when unknown (then the first samples tell)."""
    from controllers import LAWS

    law = LAWS.get(str(settings.get("controller")))
    if law is not None and law.needs_jacobian:
        return True
    joints = settings.get("joints")
    return None if joints is None else bool(joints)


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


def settings_changes(
    old: Mapping[str, object] | None, new: Mapping[str, object]
) -> dict[str, object]:
    """What differs from old to new (keys gone map to None); every key when old is None."""
    changed = {k: v for k, v in new.items() if old is None or old.get(k) != v}
    changed.update({k: None for k in (old or {}) if k not in new})
    return changed


def changes_text(old: Mapping[str, object], changed: Mapping[str, object]) -> str:
    """One line for the text log: `settings: K 200 -> 300, ...`."""
    return "settings: " + ", ".join(
        f"{k} {fmt(old.get(k))} -> {fmt(v)}" for k, v in changed.items()
    )


def settings_entry(
    old: Mapping[str, object] | None, settings: Mapping[str, object], changed: Mapping[str, object]
) -> tuple[str, tuple]:
    """The (path, parts) logging `settings`: `session` the first time (old None), else
    `session/changes` with what changed."""
    values = any_values(settings)
    doc = rr.TextDocument(settings_markdown(settings), media_type="text/markdown")
    if old is None:
        return "session", (rr.AnyValues(**values), doc)
    return "session/changes", (
        rr.AnyValues(**values, changed=",".join(sorted(changed))),
        rr.TextLog(changes_text(old, changed), level="INFO"),
        doc,
    )
