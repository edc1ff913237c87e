"""One guidance setting (`Setting`): a law of `controllers.laws` and its parameters.

The paper's settings C0-C5 and PD of both devices are tables of these in
`scenes.presets`.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, fields, replace
from typing import Any

from controllers._common import check_fields
from controllers.laws import STANDARD_PARAMS, Law, extra_fields, get_law, law_params


@dataclass(frozen=True)
class Setting:
    """One guidance setting. Units: K N/m, B N s/m, H s, F N, F_tau N m, T s.

    `controller` names a law of `controllers.laws.LAWS`: "psmc" (eq. 11),
    "pd" (eq. 15), "tl_psmc" (eq. 16), "none" (C0) or a registered plug-in.
    F applies to psmc/pd, F_tau to tl_psmc; each law takes the fields it
    has. `extra`: (name, value) of a plug-in law's parameters beyond these
    six, in its dataclass order, missing ones filled with its defaults (a
    mapping is accepted too); the law's dataclass validates every value.
    """

    name: str
    controller: str
    K: float = 800.0
    B: float = 0.0
    H: float = 0.1
    F: float = 1.0
    F_tau: float = 0.0
    T: float = 1.0 / 1600.0
    extra: tuple[tuple[str, float], ...] = ()

    def __post_init__(self) -> None:
        law = get_law(self.controller)
        check_fields(
            self,
            (
                ("K", "N/m", True),
                ("B", "N s/m", False),
                ("H", "s", False),
                ("F", "N", False),
                ("F_tau", "N m", False),
                ("T", "s", True),
            ),
        )
        object.__setattr__(self, "extra", _extras(law, self.extra))
        if self.extra:  # store the values as the law's dataclass coerced them
            p = self.law_params()
            object.__setattr__(self, "extra", tuple((k, getattr(p, k)) for k, _ in self.extra))
        else:
            self.law_params()  # validates: raises ValueError naming the field

    @property
    def law(self) -> Law:
        """The entry of `controllers.laws.LAWS` this setting runs."""
        return get_law(self.controller)

    def law_params(self) -> Any:
        """The law's frozen parameters, from this setting's fields and extras."""
        values = {k: getattr(self, k) for k in STANDARD_PARAMS}
        values.update(self.extra)
        return law_params(self.law, values)

    def with_(self, **changes) -> Setting:
        """A validated copy with some fields changed (name becomes 'custom' unless given).

        Names that are not fields of Setting set the law's extra parameters;
        on a change of controller, extras the new law lacks are dropped.
        """
        changes.setdefault("name", "custom")
        own = {k: changes.pop(k) for k in list(changes) if k in _FIELDS}
        if changes or "controller" in own:
            law = get_law(own.get("controller", self.controller))
            names = [k for k, _ in extra_fields(law)]
            unknown = [k for k in changes if k not in names]
            if unknown:
                raise ValueError(
                    f"controller {law.name!r} has no parameter {', '.join(map(repr, unknown))}; "
                    f"its parameters are {tuple(STANDARD_PARAMS + tuple(names))}"
                )
            extra = {k: v for k, v in dict(own.get("extra", self.extra)).items() if k in names}
            extra.update(changes)
            own["extra"] = tuple(extra.items())
        return replace(self, **own)

    def as_dict(self) -> dict[str, float | str]:
        """name, controller, K, B, H, F, F_tau, T, then the extras by name."""
        d: dict[str, float | str] = {
            k: getattr(self, k) for k in ("name", "controller", *STANDARD_PARAMS)
        }
        d.update(self.extra)
        return d


_FIELDS = frozenset(f.name for f in fields(Setting))


def _extras(
    law: Law, given: Iterable[tuple[str, float]] | Mapping[str, float]
) -> tuple[tuple[str, float], ...]:
    """The extras of `law` in dataclass order: given values, else the defaults."""
    try:
        given = dict(given.items() if isinstance(given, Mapping) else given)
    except (TypeError, ValueError):
        raise ValueError(f"extra must be (name, value) pairs, got {given!r}") from None
    names = extra_fields(law)
    unknown = [k for k in given if k not in dict(names)]
    if unknown:
        raise ValueError(
            f"controller {law.name!r} has no parameter {', '.join(map(repr, unknown))}; "
            f"its extra parameters are {tuple(k for k, _ in names)}"
        )
    return tuple((k, given.get(k, default)) for k, default in names)
