"""The pure parts of Compare H: where a comparison is (`Plan`), what to do next
(`next_action`), and how far a point is past the target (`along_past`).

`app.realtime.compare.Compare` applies the actions to the world.
"""

from __future__ import annotations

import math
from typing import NamedTuple

COUNTDOWN = 0.5  # each trial's countdown, s (the task's own is 3 s)
SETTLE = 0.3  # sim time gripping the tool at rest at home before each countdown, s
COMPARE_TIMEOUT_S = 5.0  # a trial still running this long after its start beep is aborted, s


class Plan(NamedTuple):
    """Where a comparison is: trial `index` of `n`, its `stage` since sim time `since`.

    stage: "setup" (next: reset and switch the setting), "settle" (at rest at
    home), "trial" (countdown and reach), "done" (all rows in: finish),
    "over" (finished or cancelled). `results`: the task's result count when
    the trial started.
    """

    n: int
    index: int = 0
    stage: str = "setup"
    since: float = 0.0
    results: int = 0


def next_action(
    plan: Plan,
    t: float,
    phase: str,
    results: int,
    settle: float = SETTLE,
    limit: float = COUNTDOWN + COMPARE_TIMEOUT_S,
) -> tuple[Plan, str | None]:
    """The next step of a comparison at sim time `t`, given the task's `phase` and
    result count. Returns (plan, action), action one of "setup", "start",
    "record", "abort", "finish" or None (carry on). `limit`: the longest a
    trial may run from its start (countdown included), s."""
    stage = plan.stage
    if stage == "setup":
        return plan._replace(stage="settle", since=t), "setup"
    if stage == "settle":
        if t - plan.since >= settle - 1e-12:
            return plan._replace(stage="trial", since=t, results=results), "start"
        return plan, None
    if stage == "trial":
        if results > plan.results:
            action = "record"
        elif phase == "idle" or t - plan.since > limit:
            action = "abort"  # aborted from outside, or too long: not reached
        else:
            return plan, None
        index = plan.index + 1
        return plan._replace(index=index, stage="setup" if index < plan.n else "done"), action
    if stage == "done":
        return plan._replace(stage="over"), "finish"
    return plan, None


def along_past(x: float, y: float, home, target) -> float:
    """How far (x, y) is past `target` along home -> target, m (negative: short of it)."""
    ux, uy = target[0] - home[0], target[1] - home[1]
    n = math.hypot(ux, uy)
    if n == 0.0:
        return 0.0
    return ((x - target[0]) * ux + (y - target[1]) * uy) / n
