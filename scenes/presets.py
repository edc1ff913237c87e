"""The paper's parameter settings and experiments, as data.

Settings C0-C5 of both devices (Kikuuwe, Yamamoto & Fujimoto 2008, tables of
Experiments I-IV) plus the plain-PD setting "PD" (B = K H, which the paper
ran on device A and which chattered near the target). Device A is the
five-bar linkage under torque-limited PSMC (limit F_tau per joint, T = 1 ms),
device B the lightweight stylus under Cartesian PSMC (limit F, T = 1/1600 s).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, fields, replace
from typing import Any

from controllers._common import check_fields
from controllers.laws import STANDARD_PARAMS, Law, extra_fields, get_law, law_params

SETTING_NAMES = ("C0", "C1", "C2", "C3", "C4", "C5", "PD")
# The order of the paper's bar plots: each bar next to the ones it is compared with.
FIGURE_ORDER = ("C3", "C2", "C1", "C0", "C5", "C4", "C2")
# The paired comparisons of the paper, (a, b).
COMPARISONS = (("C3", "C2"), ("C2", "C1"), ("C1", "C0"), ("C0", "C5"), ("C5", "C4"), ("C4", "C2"))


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


def _device_a(name: str, H: float, K: float, B: float = 210.0) -> Setting:
    return Setting(name, "tl_psmc", K=K, B=B, H=H, F=0.0, F_tau=7.0, T=1e-3)


def _device_b(name: str, H: float, K: float, B: float = 0.0) -> Setting:
    return Setting(name, "psmc", K=K, B=B, H=H, F=1.0, T=1.0 / 1600.0)


def _table_a() -> dict[str, Setting]:
    return {
        "C0": Setting("C0", "none", K=60000.0, B=210.0, H=0.1, F=0.0, F_tau=0.0, T=1e-3),
        "C1": _device_a("C1", 0.5, 60000.0),
        "C2": _device_a("C2", 0.1, 60000.0),
        "C3": _device_a("C3", 0.01, 60000.0),
        "C4": _device_a("C4", 0.1, 6000.0),
        "C5": _device_a("C5", 0.1, 600.0),
        "PD": _device_a("PD", 0.1, 60000.0, B=6000.0),
    }


def _table_b(K_stiff: float) -> dict[str, Setting]:
    return {
        "C0": Setting("C0", "none", K=K_stiff, H=0.1, F=0.0, T=1.0 / 1600.0),
        "C1": _device_b("C1", 0.5, K_stiff),
        "C2": _device_b("C2", 0.1, K_stiff),
        "C3": _device_b("C3", 0.01, K_stiff),
        "C4": _device_b("C4", 0.1, 80.0),
        "C5": _device_b("C5", 0.1, 8.0),
        "PD": _device_b("PD", 0.1, K_stiff, B=K_stiff * 0.1),
    }


@dataclass(frozen=True)
class PositioningGeometry:
    """Experiments I and III. Lengths in m, times in s."""

    centre: tuple[float, float]
    radius: float  # distance from centre to each target
    target_diameter: float
    tool_diameter: float
    tolerance: float  # reach when |p - target| <= tolerance
    dwell: float = 0.5  # must stay within tolerance this long
    countdown: float = 3.0  # countdown before the start beep
    gap: float = 3.0  # trials are this far apart

    @property
    def targets(self) -> tuple[tuple[float, float], ...]:
        """Vertices of the equilateral triangle, first one straight up (+y)."""
        cx, cy = self.centre
        return tuple(
            (cx + self.radius * math.cos(a), cy + self.radius * math.sin(a))
            for a in (math.pi / 2 + 2 * math.pi * i / 3 for i in range(3))
        )


@dataclass(frozen=True)
class TrackingGeometry:
    """Experiments II and IV: p_d(t) = [A_x sin(W t), A_y sin(2 W t) + B_y]."""

    A_x: float  # m
    A_y: float  # m
    B_y: float  # m
    W: float  # rad/s
    dot_diameter: float  # m
    tool_diameter: float  # m
    t0: float  # start of the L window, s
    t1: float  # end of the L window, s
    laps: int = 2
    countdown: float = 3.0  # s

    @property
    def duration(self) -> float:
        """Trial length, s (two laps)."""
        return self.laps * 2 * math.pi / self.W

    @property
    def start(self) -> tuple[float, float]:
        return (0.0, self.B_y)

    def desired(self, t: float) -> tuple[float, float]:
        """p_d at time t after the start beep (clamped to the start/end of the trial)."""
        t = min(max(t, 0.0), self.duration)
        return (self.A_x * math.sin(self.W * t), self.A_y * math.sin(2 * self.W * t) + self.B_y)


@dataclass(frozen=True)
class Experiment:
    name: str
    device: str  # "A" five-bar, "B" point tool
    task: str  # "positioning" or "tracking"
    geometry: PositioningGeometry | TrackingGeometry
    settings: dict[str, Setting]
    participants: int  # the paper's cohort size

    @property
    def T(self) -> float:
        return self.settings["C2"].T


EXPERIMENTS: dict[str, Experiment] = {
    "I": Experiment(
        "I",
        "A",
        "positioning",
        PositioningGeometry((0.0, -0.05), 0.15, 0.009, 0.008, 0.0005),
        _table_a(),
        8,
    ),
    "II": Experiment(
        "II",
        "A",
        "tracking",
        TrackingGeometry(0.25, 0.15, -0.06, 0.5 * math.pi, 0.012, 0.008, 0.2, 7.8),
        _table_a(),
        8,
    ),
    "III": Experiment(
        "III",
        "B",
        "positioning",
        PositioningGeometry((0.0, 0.0), 0.10, 0.005, 0.004, 0.001),
        _table_b(800.0),
        14,
    ),
    "IV": Experiment(
        "IV",
        "B",
        "tracking",
        TrackingGeometry(0.085, 0.051, 0.0, 1.25 * math.pi, 0.005, 0.004, 0.08, 3.12),
        _table_b(400.0),
        19,
    ),
}

# The experiment whose geometry and table a (device, task) uses; free play
# takes the positioning one's.
EXPERIMENT_FOR = {
    ("A", "positioning"): "I",
    ("A", "tracking"): "II",
    ("B", "positioning"): "III",
    ("B", "tracking"): "IV",
}
# The experiment whose table is a device's default (device B: Exp. III, K = 800).
DEFAULT_EXPERIMENT = {
    dev: exp for (dev, task), exp in EXPERIMENT_FOR.items() if task == "positioning"
}


def experiment_for(device: str, task: str) -> str:
    """The experiment of `device` ("A"/"B") and `task` (positioning, tracking, free)."""
    key = (device, "positioning" if task == "free" else task)
    if key not in EXPERIMENT_FOR:
        raise ValueError(
            f"no experiment for device {device!r} and task {task!r}; devices are 'A', 'B', "
            "tasks 'positioning', 'tracking', 'free'"
        )
    return EXPERIMENT_FOR[key]


def get_setting(device: str, name: str, experiment: str | None = None) -> Setting:
    """Setting `name` (C0-C5 or PD) of `device` ("A" or "B"), as in `experiment`."""
    exp_name = experiment or DEFAULT_EXPERIMENT.get(device)
    if exp_name not in EXPERIMENTS:
        raise ValueError(
            f"unknown device {device!r} / experiment {experiment!r}; "
            f"devices are 'A', 'B', experiments {tuple(EXPERIMENTS)}"
        )
    exp = EXPERIMENTS[exp_name]
    if exp.device != device:
        raise ValueError(f"experiment {exp_name} uses device {exp.device}, not {device!r}")
    if name not in exp.settings:
        raise ValueError(f"unknown setting {name!r}; choose one of {SETTING_NAMES}")
    return exp.settings[name]


def get_experiment(name: str) -> Experiment:
    if name not in EXPERIMENTS:
        raise ValueError(f"unknown experiment {name!r}; choose one of {tuple(EXPERIMENTS)}")
    return EXPERIMENTS[name]
