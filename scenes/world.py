"""The world step: device + controller + task + the person's arm, advanced one sample T.

Per sample k (t = k T):
    driver (optional scripted or virtual person) sets the arm's pointer (intention)
    task.update(t, p)  -> phase; at the start beep the guidance starts afresh
    p_d = task.desired(t), p = device.measured_position()
    controller(p_d, p [, J]) -> f (and tau on a linkage)
    arm (scenes/arm.py, `world.hand`) -> grip force h, the hand moved by the
    tool's push-back; device applies f (or tau) + h and pymunk steps T
and returns one immutable `Sample`. Everything is deterministic for a seed:
no clocks, no global random state.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from controllers import (
    NoGuidanceParams,
    PDParams,
    ProxyState,
    PSMCParams,
    TorqueLimitedParams,
    none_step,
    pd_step,
    psmc_step,
    torque_limited_step,
)

from .arm import PAGE_DEFAULT_ARM, Arm, arm_preset, arm_step
from .device import Device
from .point_tool import PointTool, PointToolConfig
from .presets import EXPERIMENTS, Setting, experiment_for, get_experiment, get_setting
from .sample import Sample
from .tasks import FreePlay, Positioning, Task, Tracking, TrialResult

NAN = math.nan
TASKS = ("free", "positioning", "tracking")


def controller_for(setting: Setting):
    """(law, params) of a setting; params validate the gains."""
    c = setting
    if c.controller == "psmc":
        return psmc_step, PSMCParams(K=c.K, B=c.B, H=c.H, F=c.F, T=c.T)
    if c.controller == "pd":
        return pd_step, PDParams(K=c.K, H=c.H, F=c.F, T=c.T)
    if c.controller == "tl_psmc":
        return torque_limited_step, TorqueLimitedParams(K=c.K, B=c.B, H=c.H, F_tau=c.F_tau, T=c.T)
    return none_step, NoGuidanceParams(T=c.T)


class World:
    """One owner of one pymunk space. `step()` returns the next `Sample`."""

    def __init__(
        self,
        device: Device,
        setting: Setting,
        task: Task,
        hand: Arm | None = None,
        driver: Callable[[World], None] | None = None,
        experiment: str | None = None,
    ) -> None:
        self.experiment = experiment  # whose geometry and table this world uses, if any
        self.device = device
        self.task = task
        self.hand = hand or Arm(arm_preset(PAGE_DEFAULT_ARM, device.name))
        self.driver = driver
        self.k = 0
        self._t0 = 0.0
        self._k0 = 0
        self.setting = setting
        self._apply_setting(setting)
        self.device.reset(task.home)
        self.hand.reset(task.home)

    # -- settings -----------------------------------------------------------
    def set_setting(self, setting: Setting) -> None:
        """Switch the guidance (validated first; on error nothing changes).

        The proxy starts afresh (e = 0); a change of T re-bases the clock.
        """
        self._check_device(setting)
        controller_for(setting)  # raises before anything changes
        t = self.t
        self._t0, self._k0 = t, self.k
        self.setting = setting
        self._apply_setting(setting)

    def _check_device(self, setting: Setting) -> None:
        if setting.controller == "tl_psmc" and self.device.jacobian() is None:
            raise ValueError("torque-limited PSMC needs a linkage device (device A)")

    def _apply_setting(self, setting: Setting) -> None:
        self._check_device(setting)
        self._law, self._params = controller_for(setting)
        self._tl = setting.controller == "tl_psmc"
        self._linkage = self.device.jacobian() is not None
        self.device.T = self._T = setting.T
        self.state = ProxyState()

    @property
    def T(self) -> float:
        return self._T

    @property
    def t(self) -> float:
        """World time of the next sample, s."""
        return self._t0 + (self.k - self._k0) * self._T

    @property
    def results(self) -> list[TrialResult]:
        return self.task.results

    def start_trial(self, target: int | None = None, countdown: float | None = None) -> None:
        """Start a trial; `countdown` (s) overrides the task's for this trial only."""
        self.task.start_trial(self.t, target, label=self.setting.name, countdown=countdown)

    def reset(self) -> None:
        """Tool and hand home at rest, trial aborted, proxy afresh (clock runs on)."""
        self.task.abort()
        self.device.reset(self.task.home)
        self.hand.reset(self.task.home)
        self.state = ProxyState()

    # -- the step -----------------------------------------------------------
    def step(self) -> Sample:
        t = self._t0 + (self.k - self._k0) * self._T
        dev, task, hand = self.device, self.task, self.hand
        if self.driver is not None:
            self.driver(self)
        px, py = dev.measured_position()
        if task.update(t, (px, py)) == "start":
            self.state = ProxyState()  # guidance turns on at the start beep
        pdx, pdy = task.desired(t)
        tau = None
        if self._tl:
            J = dev.jacobian()
            self.state, fx, fy, sat, t1, t2 = self._law(
                self._params, self.state, pdx, pdy, px, py, J
            )
            tau = (t1, t2)
        else:
            self.state, fx, fy, sat = self._law(self._params, self.state, pdx, pdy, px, py)
            if self._linkage:
                (a, b), (c, d) = dev.jacobian()
                tau = (a * fx + c * fy, b * fx + d * fy)  # tau = J^T f
        tx, ty = dev.position()
        vx, vy = dev.velocity()
        hand.state, hx, hy = arm_step(hand.params, hand.state, self._T, tx, ty, vx, vy)
        dev.step(fx, fy, hx, hy, tau)
        self.k += 1
        s = self.state
        t1, t2 = tau if tau is not None else (NAN, NAN)
        return Sample(
            t,
            px,
            py,
            pdx,
            pdy,
            px + s.ex,
            py + s.ey,
            s.ex,
            s.ey,
            fx,
            fy,
            hx,
            hy,
            t1,
            t2,
            1.0 if sat else 0.0,
        )

    def run(self, n: int) -> list[Sample]:
        step = self.step
        return [step() for _ in range(n)]


def make_device(device: str, T: float) -> Device:
    if device == "B":
        return PointTool(PointToolConfig(T=T))
    if device == "A":
        from .fivebar import FiveBar  # the linkage comes with pinocchio; import on demand

        return FiveBar(T=T)
    raise ValueError(f"device must be 'A' (five-bar) or 'B' (point tool), got {device!r}")


def make_task(kind: str, experiment: str, T: float, seed: int = 0) -> Task:
    """A task of `kind` with the geometry of `experiment` (or its device's sibling)."""
    if kind not in TASKS:
        raise ValueError(f"task must be one of {TASKS}, got {kind!r}")
    geo = EXPERIMENTS[experiment_for(get_experiment(experiment).device, kind)].geometry
    if kind == "free":
        return FreePlay(geo.centre)
    return Positioning(geo, T, seed) if kind == "positioning" else Tracking(geo, T, seed)


def make_world(
    experiment: str = "III",
    setting: str | Setting = "C2",
    task: str | None = None,
    seed: int = 0,
    driver: Callable[[World], None] | None = None,
) -> World:
    """A world set up as in `experiment` ("I".."IV"), with its table's `setting`."""
    exp = get_experiment(experiment)
    s = setting if isinstance(setting, Setting) else get_setting(exp.device, setting, exp.name)
    return World(
        make_device(exp.device, s.T),
        s,
        make_task(task or exp.task, exp.name, s.T, seed),
        driver=driver,
        experiment=exp.name,
    )
