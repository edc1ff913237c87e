"""What the page needs of a world: `WorldView` (a copy taken under the session
lock) and `build_world` (a world for a device and task choice).

No viser here: `view_of(world)` runs on the session thread inside
`Session.snapshot()`, and the copy it returns is all the page reads.
"""

from __future__ import annotations

import itertools
import math
import weakref
from dataclasses import dataclass

import numpy as np

from app.realtime import compare
from app.realtime.autopilot import engaged, own_arm
from scenes.presets import experiment_for


@dataclass(frozen=True)
class WorldView:
    """What the page needs from a world, copied under the session lock."""

    key: int  # the world's serial number: changes when the world is replaced
    experiment: str
    device: str
    task: str  # "positioning", "tracking", "free"
    phase: str
    trial_time: float  # s since the start beep (negative in the countdown)
    countdown: float  # s
    setting: object  # scenes.presets.Setting
    hand: object  # scenes.arm.ArmState (x, y the hand; ux, uy the pointer)
    hand_params: object  # scenes.arm.ArmParams of the hand now
    arm_params: object  # scenes.arm.ArmParams, the person's own (app.realtime.autopilot.own_arm)
    centre: tuple[float, float]
    targets: tuple[tuple[float, float], ...]
    target: int | None
    tolerance: float
    target_diameter: float
    tool_diameter: float
    curve: np.ndarray | None  # (n, 2) Lissajous points (tracking)
    segments: tuple  # device links to draw
    results: tuple  # TrialResult, all of this world
    autopilot: bool = False  # a virtual participant drives the hand (app/realtime/autopilot.py)
    compare: object = None  # app.realtime.compare.CompareView of the last Compare H, or None
    has_joints: bool = False  # the device has actuated joints (a linkage: Jacobian, tau)
    law_error: str | None = None  # why the world left a law mid-run (scenes.world.World)


def view_of(world) -> WorldView:
    """Extract a `WorldView` (called by `Session.snapshot()` under its lock)."""
    task = world.task
    kind = getattr(task, "kind", "free")
    geo = getattr(task, "geometry", None)
    if kind == "tracking":
        target_d = geo.dot_diameter
        curve = _CURVES.get(task)
        if curve is None:
            curve = _CURVES[task] = task.curve(400)
    else:
        target_d = getattr(geo, "target_diameter", 0.005)
        curve = None
    t_beep = getattr(task, "t_beep", math.inf)
    return WorldView(
        key=getattr(world, "serial", id(world)),
        experiment=getattr(world, "experiment", "III"),
        device=world.device.name,
        task=kind,
        phase=task.phase,
        trial_time=world.t - t_beep if math.isfinite(t_beep) else -math.inf,
        countdown=getattr(task, "countdown", 0.0),
        setting=world.setting,
        hand=world.hand.state,
        hand_params=world.hand.params,
        arm_params=own_arm(world),
        centre=tuple(task.centre),
        targets=tuple(getattr(task, "targets", ())),
        target=getattr(task, "target", None),
        tolerance=getattr(task, "tolerance", 0.0),
        target_diameter=target_d,
        tool_diameter=getattr(geo, "tool_diameter", 0.004),
        curve=curve,
        segments=tuple(world.device.segments()),
        results=tuple(world.results),
        autopilot=engaged(world),
        compare=compare.view(world),
        has_joints=world.device.has_joints,
        law_error=getattr(world, "law_error", None),
    )


_CURVES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()  # task -> its Lissajous


def build_world(device: str, task: str, setting: str | object = "C2", seed: int = 0):
    """A world for the page: the experiment of (device, task), its table's setting."""
    from scenes.world import make_world

    world = make_world(experiment_for(device, task), setting, task, seed)
    world.serial = next(_SERIAL)  # unlike id(), never reused: the page redraws on a change
    return world


_SERIAL = itertools.count(1)
