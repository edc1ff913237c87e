"""A scripted hand for headless trials: a minimum-jerk reach held by the grip.

Positioning: the hand grips the tool at home; `reaction` s after the start
beep its pointer target moves from the home to the target along a
minimum-jerk path of `duration` s,

    r(t) = r0 + (r1 - r0) (10 u^3 - 15 u^4 + 6 u^5),  u = (t - t_r) / duration,

then stays on the target. Tracking: the pointer follows the red dot `lag` s
late (a pure pursuit). Between trials it holds the tool at home.
The hand model (scenes/hand.py) turns the pointer into the human force.
"""

from __future__ import annotations

from dataclasses import dataclass

from .tasks import Positioning, Tracking


def min_jerk(u: float) -> float:
    """Normalized minimum-jerk position, 0 at u <= 0, 1 at u >= 1."""
    if u <= 0.0:
        return 0.0
    if u >= 1.0:
        return 1.0
    return u * u * u * (10.0 + u * (-15.0 + 6.0 * u))


@dataclass(frozen=True)
class ScriptedHand:
    reaction: float = 0.2  # delay after the start beep, s
    duration: float = 0.6  # reach duration, s
    lag: float = 0.1  # pursuit lag when tracking, s

    def __call__(self, world) -> None:
        hand, task = world.hand, world.task
        if not hand.gripping:
            hand.grab(task.home)
        t = world.t
        if task.phase == "reach" and isinstance(task, Positioning):
            (x0, y0), (x1, y1) = task.home, task.targets[task.target]
            a = min_jerk((task.trial_time(t) - self.reaction) / self.duration)
            hand.set_target(x0 + a * (x1 - x0), y0 + a * (y1 - y0))
        elif task.phase == "track" and isinstance(task, Tracking):
            hand.set_target(*task.geometry.desired(task.trial_time(t) - self.lag))
        else:
            hand.set_target(*task.home)


def run_trial(world, target: int | None = None, timeout: float = 30.0) -> tuple:
    """Start one trial, step until it ends; returns (result, samples).

    Raises RuntimeError if it has not ended after `timeout` s of sim time
    past the countdown.
    """
    n_before = len(world.results)
    world.start_trial(target)
    limit = int((world.task.countdown + timeout) / world.T)
    samples = []
    for _ in range(limit):
        samples.append(world.step())
        if len(world.results) > n_before:
            return world.results[-1], samples
    raise RuntimeError(f"trial did not end within {timeout} s of simulated time")
