"""Headless trials with the scripted hand (`haptic-guide simulate`, `app.cli.simulate`)."""

from __future__ import annotations

from collections.abc import Iterator

from scenes.arm import arm_preset
from scenes.scripted import ScriptedHand, run_trial
from scenes.world import World, make_world


def scripted_world(experiment: str, setting: str, seed: int, arm: str, feedforward: bool) -> World:
    """A world of `experiment` at `setting` held by the scripted hand on preset `arm`."""
    world = make_world(experiment, setting, seed=seed, driver=ScriptedHand())
    world.hand.params = arm_preset(arm, world.device.name, feedforward=feedforward)
    return world


def run_trials(world: World, trials: int, target: int | None, recorder=None) -> Iterator:
    """`trials` trials one after the other; yields each `TrialResult`, logging the
    samples and the trial to `recorder` (an `app.telemetry.recorder.Telemetry`) if given."""
    if trials < 1:
        raise ValueError(f"--trials must be >= 1, got {trials}")
    for _ in range(trials):
        result, samples = run_trial(world, target)
        if recorder is not None:
            recorder.extend(samples)
            recorder.trials.log(result)
        yield result
