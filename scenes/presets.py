"""The paper's parameter settings and experiments, as data.

Settings C0-C5 of both devices (Kikuuwe, Yamamoto & Fujimoto 2008, tables of
Experiments I-IV) plus the plain-PD setting "PD" (B = K H, which the paper
ran on device A and which chattered near the target). Device A is the
five-bar linkage under torque-limited PSMC (limit F_tau per joint, T = 1 ms),
device B the lightweight stylus under Cartesian PSMC (limit F, T = 1/1600 s).

The tables and their lookups; a setting is a `scenes.setting.Setting`, a
task's geometry is `scenes.task_geometry`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .setting import Setting
from .task_geometry import PositioningGeometry, TrackingGeometry

SETTING_NAMES = ("C0", "C1", "C2", "C3", "C4", "C5", "PD")
# The order of the paper's bar plots: each bar next to the ones it is compared with.
FIGURE_ORDER = ("C3", "C2", "C1", "C0", "C5", "C4", "C2")
# The paired comparisons of the paper, (a, b).
COMPARISONS = (("C3", "C2"), ("C2", "C1"), ("C1", "C0"), ("C0", "C5"), ("C5", "C4"), ("C4", "C2"))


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
class Experiment:
    """One of the paper's experiments: its device, task, geometry and table of settings."""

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
