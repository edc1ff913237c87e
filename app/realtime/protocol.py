"""Take part: a tab runs the paper's protocol of one experiment on the person at the page.

The page's "Take part" makes a `Protocol` the world's `Driver` (app/realtime/drivers.py
hands the world over). It runs the
trials of `app.lab.protocol.trial_plan` (practice, then every setting x
target once, each block in its own random order per participant) exactly as
`haptic-guide experiment` runs a virtual participant's (`run_participant`),
from the same code: per trial the setting is switched, the world reset (the
tool home at rest), the trial started with its target; it ends as the task
says, or is a timeout `EXPERIMENT_TIMEOUT_S` s after its start; its row is
`app.lab.trial_row.new_row` / `measure_row` (T, D, L, overshoot). A person
gets the geometry's countdown with its beeps (the paper's 3 s); a virtual
participant the experiment's `COUNTDOWN`, so its trials are the ones
`experiment` computes for the same participant (same seed, index and plan).

A trial's samples go to disk as they come (`app.lab.spool.Spool`, the world's tap: a
hidden temp file in `spool_dir`, the class's folder), so a running tab holds only a
few hundred samples; at the end the measured trials are handed on as read-only
views of that file, which is removed (the views stay readable until dropped).

The setting is hidden while it runs: each trial's result is labelled `HIDDEN`,
and the page shows only the paper's screen. Stop (`abandon`), any other
choice on the page, or closing the tab abandons the run: nothing of an
abandoned run is handed on. A finished run calls `on_finish(protocol)` once,
in the batch that ends it (the tab hands its rows to the class's folder there).

`start(world, ...)` is a session command, and `drivers.stop(world, note)` abandons a
run; the last run of a world stays readable as `world.protocol` (a `ProtocolView`
from `view`).
"""

from __future__ import annotations

import itertools
import logging
import math
import secrets
from collections.abc import Callable
from dataclasses import dataclass, replace

from app.lab.experiment import COUNTDOWN, EXPERIMENT_TIMEOUT_S
from app.lab.protocol import trial_plan
from app.lab.spool import Spool
from app.lab.trial_row import KINDS, MEASURES, measure_row, new_row
from app.realtime import drivers
from scenes.metrics import mean_sd
from scenes.participant import VirtualParticipant
from scenes.presets import get_experiment

log = logging.getLogger(__name__)

HIDDEN = "setting hidden"  # the task's label of a protocol trial (no setting on show)
_SERIAL = itertools.count(1)
_VIRTUAL = itertools.count(0)  # the next virtual participant's index in cohort 0


@dataclass(frozen=True)
class ProtocolView:
    """What the page reads of a run (copied under the session lock)."""

    serial: int  # a new run, a new number
    status: str  # "running", "done", "abandoned"
    kind: str  # "human" or "virtual"
    experiment: str
    trial: int  # 1-based trial running now (at the end: trials done)
    trials: int  # in the whole plan, practice included
    block: str  # "practice" or "main" of the trial now
    note: str = ""  # why it was abandoned
    means: tuple = ()  # at the end: (setting, measure, mean, sd, n) of this participant

    @property
    def key(self) -> tuple:
        """What changes when the Take part lines must change."""
        return (self.serial, self.status, self.trial)


@dataclass(frozen=True)
class Step:
    """Where a run is: trial `index` of the plan, `stage` "start" (set up and start it
    now), "trial" (running since step `since` of the world), "finish" or "over";
    `results`: the task's result count when the trial started."""

    index: int = 0
    stage: str = "start"
    since: int = 0
    results: int = 0


def next_action(step: Step, k: int, phase: str, results: int, n: int, limit: int) -> tuple:
    """(step, action) at world step `k`, given the task's phase and result count; `n`
    trials in the plan, `limit` steps for a trial from its start. Actions: "start",
    "record" (the trial ended), "timeout" (it ran `limit` steps), "stopped" (it was
    aborted from outside), "finish", or None (carry on)."""
    if step.stage == "start":
        return replace(step, stage="trial", since=k, results=results), "start"
    if step.stage == "trial":
        if results > step.results:
            action = "record"
        elif k - step.since >= limit:
            action = "timeout"
        elif phase == "idle":
            action = "stopped"
        else:
            return step, None
        index = step.index + 1
        return replace(step, index=index, stage="start" if index < n else "finish"), action
    if step.stage == "finish":
        return replace(step, stage="over"), "finish"
    return step, None


class Protocol:
    """A world `Driver`: the protocol of the world's experiment for one participant.

    kind "human": the person at the page drags the handle (the driver holds no
    grip: `hand_params` None). kind "virtual": virtual participant `index` of
    cohort `seed` grips it with its own arm (the person's is restored at the
    end). seed: of the trial order (default: a random one for a person; 0 for a
    virtual participant); index: the participant's in that cohort (`start` gives
    virtual participants without one the process's next: 0, 1, 2, ...; a class's
    tab gives its folder's, `ClassDir.next_virtual`). spool_dir: where the trials'
    samples are spooled (the class's folder; None: the system's temp folder).
    """

    def __init__(
        self,
        world,
        *,
        kind: str = "human",
        seed: int | None = None,
        index: int | None = None,
        practice: bool = True,
        timeout: float = EXPERIMENT_TIMEOUT_S,
        on_finish: Callable[[Protocol], None] | None = None,
        spool_dir=None,
    ) -> None:
        if kind not in KINDS:
            raise ValueError(f"kind must be one of {', '.join(KINDS)}, got {kind!r}")
        task = world.task
        if task.kind not in ("positioning", "tracking") or world.experiment is None:
            raise ValueError("the protocol runs an experiment; choose positioning or tracking")
        exp = get_experiment(world.experiment)
        if exp.task != task.kind or exp.device != world.device.name:
            raise ValueError(
                f"this world is not Experiment {exp.name}'s (device {exp.device}, {exp.task})"
            )
        if not (timeout > 0.0 and math.isfinite(timeout)):
            raise ValueError(f"timeout must be a finite number > 0 s, got {timeout!r}")
        virtual = kind == "virtual"
        index = 0 if index is None else index
        if seed is None:
            seed = 0 if virtual else secrets.randbits(31)
        self.kind, self.experiment, self.task = kind, exp.name, exp.task
        self.seed, self.index = int(seed), int(index)
        self.table = exp.settings
        self.plan = tuple(trial_plan(exp.name, self.seed, self.index, practice))
        self.countdown = COUNTDOWN if virtual else task.countdown
        self.participant = VirtualParticipant.from_seed(self.seed, self.index) if virtual else None
        self.hand_params = world.hand.params if virtual else None
        self.setting_before = world.setting
        self.on_finish = on_finish
        self.serial = next(_SERIAL)
        self.status, self.note = "running", ""
        self.rows: list[dict] = []  # trials.csv rows (keys CSV_FIELDS), practice included
        # measured trials: (setting, t0, t1, metrics, samples); the samples are the spool's
        # rows (start, stop) while it runs, a read-only array of them once it is done
        self.recorded: list[tuple] = []
        self.spool_dir = spool_dir
        self._spool: Spool | None = None  # opened at the first trial (see the docstring)
        self._mark = 0  # the spool's rows when the trial now began
        self._limit = math.floor((self.countdown + timeout) / world.T)
        self._means: tuple = ()  # the participant's means, once the run is done
        self._step = Step()

    def __call__(self, world) -> None:
        task = world.task
        n = len(self.plan)
        self._step, action = next_action(
            self._step, world.k, task.phase, len(task.results), n, self._limit
        )
        if action in ("record", "timeout"):
            self._add_row(world, action == "record")
            if self._step.stage == "start":  # the next trial starts at once, as in experiment
                self._step, action = next_action(
                    self._step, world.k, task.phase, len(task.results), n, self._limit
                )
        elif action == "stopped":
            self._end(world, "abandoned", "the trial was stopped")
            drivers.release(world, self)
            return
        if action == "start":
            self._start(world)
        elif action == "finish":
            self._end(world, "done")
            drivers.release(world, self)
            world.reset()  # the tool rests at home
            if self.on_finish is not None:
                self.on_finish(self)
            return
        if self.participant is not None:
            self.participant(world)

    def _start(self, world) -> None:
        block, setting, target = self.plan[self._step.index]
        world.set_setting(self.table[setting])
        world.reset()
        world.task.start_trial(world.t, target, label=HIDDEN, countdown=self.countdown)
        if self._spool is None:
            self._spool = _open_spool(self.spool_dir)
        self._mark = self._spool.rows
        world.tap = self._spool
        self._step = replace(self._step, since=world.k, results=len(world.task.results))

    def _add_row(self, world, ended: bool) -> None:
        block, setting, target = self.plan[len(self.rows)]
        row = new_row(self.experiment, self.index, block, len(self.rows), setting, target)
        world.tap = None
        spool, start = self._spool, self._mark
        if ended:
            result = world.task.results[-1]
            measure_row(row, result, spool.view(start, spool.rows), world.task)
            if block == "main":
                self.recorded.append((setting, result.t_start, result.t_end, result.metrics(),
                                      (start, spool.rows)))  # fmt: skip
        else:
            world.task.abort()
            row["timeout"] = True
        if not (ended and block == "main"):
            spool.truncate(start)  # only the measured trials are kept
        if self.participant is not None:
            row["submovements"] = self.participant.submovements
        self.rows.append(row)

    def stopped(self, world, note: str) -> None:
        """Abandoned from outside (`drivers.stop`): the trial is aborted, nothing is
        handed on."""
        world.task.abort()
        self._end(world, "abandoned", note)

    def _end(self, world, status: str, note: str = "") -> None:
        """Over ("done" or "abandoned", and why); `drivers.release` restores the rest."""
        self.status, self.note = status, note
        self._means = self.means() if status == "done" else ()  # the view's, once
        self._step = replace(self._step, stage="over")
        world.tap = None
        spool, self._spool = self._spool, None
        if spool is not None:
            if status == "done":
                self.recorded = [(*r[:4], spool.view(*r[4])) for r in self.recorded]
            else:
                self.recorded = []
            spool.close()

    def means(self) -> tuple:
        """(setting, measure, mean, sd, n) of this participant's measured trials."""
        out = []
        main = [r for r in self.rows if r["block"] == "main"]
        for setting in sorted({r["setting"] for r in main}):
            for m in MEASURES[self.task]:
                vals = [r[m] for r in main if r["setting"] == setting and r[m] is not None]
                if vals:
                    out.append((setting, m, *mean_sd(vals), len(vals)))
        return tuple(out)

    def view(self) -> ProtocolView:
        """A copy for the page."""
        i = min(len(self.rows), len(self.plan) - 1)
        running = self.status == "running"
        return ProtocolView(
            serial=self.serial,
            status=self.status,
            kind=self.kind,
            experiment=self.experiment,
            trial=i + 1 if running else len(self.rows),
            trials=len(self.plan),
            block=self.plan[i][0],
            note=self.note,
            means=self._means,
        )


def _open_spool(folder) -> Spool:
    """A spool in `folder`, or in the system's temp folder if it cannot be made there."""
    try:
        return Spool(folder)
    except OSError as exc:
        log.warning("the run's samples go to the system's temp folder, not %s: %s", folder, exc)
        return Spool(None)


# ----------------------------------------------------------------- commands


def start(world, **options) -> Protocol:
    """Run the protocol on `world` (a session command); `options` as for `Protocol`.
    The driver holding the world (a comparison, the autopilot, a run) lets go first."""
    if options.get("kind") == "virtual" and options.get("index") is None:
        options["index"] = next(_VIRTUAL)
    Protocol(world, **options)  # bad options raise before anything changes
    world.protocol = drivers.take(world, lambda w: Protocol(w, **options), "Take part")
    return world.protocol


def is_protocol_trial(result) -> bool:
    """Whether a `TrialResult` is a protocol's (the page keeps it out of its Results)."""
    return result.setting == HIDDEN


def view(world) -> ProtocolView | None:
    """The last run of `world`, if any (called under the session lock)."""
    protocol = world.protocol
    return protocol.view() if protocol is not None else None
