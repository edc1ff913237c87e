"""`haptic-guide experiment I|II|III|IV|all`: the paper's experiments with virtual participants.

Protocol per participant (Kikuuwe, Yamamoto & Fujimoto 2008, Sec. IV-V):
practice trials first (every setting x target once, random order, not
measured), then every setting C0-C5 x target once in a new random order.
Positioning measures T and D, tracking L. Between trials the tool is put
back home at rest (`world.reset`) and the countdown is shortened to
`COUNTDOWN` s: the virtual participant neither tires nor needs the beeps,
and T is counted from the start beep either way. A trial that has not ended
`--timeout` s after the beep is counted as a timeout (no measure).

Outputs in --out DIR (for `all`, one folder per experiment): summary.json
(Contract 4), trials.csv (one row per trial, practice included), run.json
(participants' parameters, timeouts, simulated and wall time), one PNG per
measure (bars in FIGURE_ORDER), and trials_<participant>.rrd (Contract 3)
of the recorded participants' measured trials.

Every participant has its own seeds (`SeedSequence([seed, index])` for its
body and noise, `[seed, index, 1]` for its trial order): the results are the
same whatever the executor (inline, local processes, a Dask cluster).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

COUNTDOWN = 0.25  # simulated countdown before each start beep, s (the paper: 3 s)
TRIAL_TIMEOUT = 20.0  # a trial not ended this long after its start beep is a timeout, s
NAMES = ("I", "II", "III", "IV")
CSV_FIELDS = (
    "experiment",
    "participant",
    "block",
    "trial",
    "setting",
    "target",
    "T",
    "D",
    "L",
    "overshoot",
    "submovements",
    "timeout",
    "t_start",
)


# -- command line -------------------------------------------------------------------


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "experiment",
        help="replicate the paper's Experiments I-IV with virtual participants",
        description="Run an experiment of the paper with virtual participants; write "
        "summary.json, trials.csv, PNG plots and .rrd recordings to --out.",
    )
    p.add_argument("experiment", choices=(*NAMES, "all"))
    p.add_argument(
        "--participants", type=int, default=None, help="cohort size (default: the paper's)"
    )
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", required=True, metavar="DIR")
    p.add_argument("--workers", type=int, default=None, help="local processes (default: cores)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS", help="run on a Dask cluster")
    p.add_argument(
        "--record",
        type=int,
        default=1,
        metavar="N",
        help="write the trials of the first N participants as .rrd (default 1; 0: none)",
    )
    p.add_argument("--no-practice", action="store_true", help="skip the practice trials")
    p.add_argument("--timeout", type=float, default=TRIAL_TIMEOUT, help="trial timeout, s")
    p.add_argument("--quiet", action="store_true", help="no progress bar, no tables")
    add_arm_args(p)
    return p


def add_arm_args(p: argparse.ArgumentParser) -> None:
    """--arm and --feedforward: which arm the virtual participants have (scenes/arm.py)."""
    from scenes.arm import ARM_PRESETS, DEFAULT_FEEDFORWARD

    p.add_argument(
        "--arm",
        choices=("drawn", *ARM_PRESETS),
        default="drawn",
        help="the participants' arm: drawn per participant from the cited ranges (default), "
        "or one preset for all (rigid: the kinematic hand, the limiting case)",
    )
    p.add_argument(
        "--feedforward",
        choices=("on", "off"),
        default="on" if DEFAULT_FEEDFORWARD else "off",
        help="the arm's internal model that cancels its own dynamics "
        f"(default {'on' if DEFAULT_FEEDFORWARD else 'off'})",
    )


def arm_choice_of(args, **extra) -> dict:
    """The `VirtualParticipant` arm keywords of parsed `add_arm_args` flags."""
    arm = None if args.arm == "drawn" else args.arm
    return {"arm": arm, "feedforward": args.feedforward == "on", **extra}


def run(args) -> int:
    names = NAMES if args.experiment == "all" else (args.experiment,)
    if args.participants is not None and args.participants < 2:
        raise ValueError(f"--participants must be >= 2 (paired tests), got {args.participants}")
    if args.record < 0:
        raise ValueError(f"--record must be >= 0, got {args.record}")
    if not (args.timeout > 0 and math.isfinite(args.timeout)):
        raise ValueError(f"--timeout must be > 0 s, got {args.timeout}")
    out = Path(args.out)
    status = 0
    ready = []
    for name in names:
        blocked = device_unavailable(name)
        if blocked:
            print(f"experiment {name}: blocked: {blocked}", file=sys.stderr)
            status = status if args.experiment == "all" else 1
        else:
            ready.append(name)
    if not ready:
        return status
    # One pool for all of them: the long device-A jobs first, the short ones fill the tail.
    results = run_experiments(
        ready,
        participants=args.participants,
        seed=args.seed,
        practice=not args.no_practice,
        timeout=args.timeout,
        workers=args.workers,
        scheduler=args.scheduler,
        record=args.record,
        progress=None if args.quiet else progress_bar("experiment " + ", ".join(ready)),
        arm_choice=arm_choice_of(args),
    )
    for name, result in results.items():
        folder = out / name if args.experiment == "all" else out
        paths = write_outputs(folder, result)
        if not args.quiet:
            print(report(result))
            print("wrote " + ", ".join(str(p) for p in paths))
    return status


# -- the protocol -------------------------------------------------------------------


def device_unavailable(name: str) -> str | None:
    """Why experiment `name` cannot run here (its device is missing), or None."""
    from scenes.presets import get_experiment
    from scenes.world import make_device

    exp = get_experiment(name)
    try:
        make_device(exp.device, exp.T)
    except (ImportError, AttributeError) as exc:
        return f"device {exp.device} is not available ({exc})"
    return None


def trial_plan(name: str, seed: int, index: int, practice: bool = True) -> list[tuple]:
    """(block, setting, target) of participant `index`: practice, then measured trials."""
    import numpy as np

    from scenes.presets import COMPARISONS, get_experiment

    exp = get_experiment(name)
    settings = sorted({s for pair in COMPARISONS for s in pair})
    targets = range(len(exp.geometry.targets)) if exp.task == "positioning" else (None,)
    combos = [(s, t) for s in settings for t in targets]
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), int(index), 1]))
    plan = []
    for block in ("practice", "main") if practice else ("main",):
        plan += [(block, *combos[i]) for i in rng.permutation(len(combos))]
    return plan


def overshoot(samples, home, target) -> float:
    """Largest distance the tool went past the target along the home -> target line, m."""
    import numpy as np

    from scenes.sample import samples_to_array

    a = samples_to_array(samples)
    u = np.subtract(target, home, dtype=float)
    n = float(np.hypot(*u))
    if n == 0.0 or len(a) == 0:
        return 0.0
    along = ((a[:, 1] - target[0]) * u[0] + (a[:, 2] - target[1]) * u[1]) / n
    return float(max(along.max(), 0.0))


def make_session(name: str, setting, seed: int, index: int, **arm_choice):
    """A world of experiment `name` driven by virtual participant `index` of `seed`;
    `arm_choice` (feedforward, arm, grip) as for `VirtualParticipant`."""
    from dataclasses import replace

    from scenes.participant import VirtualParticipant
    from scenes.presets import get_experiment
    from scenes.tasks import Positioning, Tracking
    from scenes.world import World, make_device

    exp = get_experiment(name)
    geo = replace(exp.geometry, countdown=COUNTDOWN)
    task = (
        Positioning(geo, setting.T, seed) if exp.task == "positioning" else Tracking(geo, setting.T)
    )
    participant = VirtualParticipant.from_seed(seed, index, **arm_choice)
    return World(make_device(exp.device, setting.T), setting, task, driver=participant), participant


def run_participant(
    name: str,
    index: int,
    seed: int,
    practice: bool = True,
    timeout: float = TRIAL_TIMEOUT,
    record: bool = False,
    settings: dict | None = None,
    plan: Sequence[tuple] | None = None,
    arm_choice: dict | None = None,
) -> dict:
    """Every trial of one participant. Returns plain data (picklable):
    rows (dicts with CSV_FIELDS), params, timeouts, sim_time (s), wall and cpu (s), and,
    if `record`, the measured trials as (setting, t_start, t_end, metrics, array).

    `settings` maps setting names to `Setting`s (default: the experiment's table);
    `plan` is a list of (block, setting name, target) (default: `trial_plan`);
    `arm_choice` (feedforward, arm, grip) as for `VirtualParticipant` (default: the model's).
    """
    from scenes.presets import get_experiment
    from scenes.sample import samples_to_array
    from scenes.scripted import run_trial

    t_wall, t_cpu = time.perf_counter(), time.process_time()
    exp = get_experiment(name)
    table = settings or exp.settings
    plan = list(plan) if plan is not None else trial_plan(name, seed, index, practice)
    world, participant = make_session(name, table[plan[0][1]], seed, index, **(arm_choice or {}))
    rows, recorded, timeouts, steps = [], [], 0, 0
    for n, (block, setting, target) in enumerate(plan):
        world.set_setting(table[setting])
        world.reset()
        row = dict.fromkeys(CSV_FIELDS)
        row.update(experiment=name, participant=index, block=block, trial=n)
        row.update(setting=setting, target=target, timeout=False)
        try:
            result, samples = run_trial(world, target, timeout=timeout)
        except RuntimeError:
            steps += int((COUNTDOWN + timeout) / world.T)
            timeouts += block == "main"
            row.update(timeout=True, submovements=participant.submovements)
            world.reset()
            rows.append(row)
            continue
        steps += len(samples)
        row.update(result.metrics(), t_start=result.t_start)
        row["submovements"] = participant.submovements
        if exp.task == "positioning":
            row["overshoot"] = overshoot(samples, world.task.home, world.task.targets[target])
        rows.append(row)
        if record and block == "main":
            recorded.append(
                (setting, result.t_start, result.t_end, result.metrics(), samples_to_array(samples))
            )
    return {
        "experiment": name,
        "participant": index,
        "params": participant.params.as_dict(),
        "rows": rows,
        "timeouts": timeouts,
        "sim_time": steps * world.T,
        "wall": time.perf_counter() - t_wall,
        "cpu": time.process_time() - t_cpu,
        "recorded": recorded,
    }


def run_experiment(
    name: str,
    participants: int | None = None,
    seed: int = 0,
    *,
    practice: bool = True,
    timeout: float = TRIAL_TIMEOUT,
    workers: int | None = None,
    scheduler=None,
    record: int = 0,
    progress: Callable[[int, int], None] | None = None,
    arm_choice: dict | None = None,
) -> dict:
    """Run a whole cohort; returns summary (Contract 4), rows, per-participant info."""
    return run_experiments(
        [name],
        participants,
        seed,
        practice=practice,
        timeout=timeout,
        workers=workers,
        scheduler=scheduler,
        record=record,
        progress=progress,
        arm_choice=arm_choice,
    )[name]


def run_experiments(
    names: Sequence[str],
    participants: int | None = None,
    seed: int = 0,
    *,
    practice: bool = True,
    timeout: float = TRIAL_TIMEOUT,
    workers: int | None = None,
    scheduler=None,
    record: int = 0,
    progress: Callable[[int, int], None] | None = None,
    arm_choice: dict | None = None,
) -> dict[str, dict]:
    """Run the cohorts of several experiments as one set of jobs (one per participant,
    in the order of `names`); returns name -> the result of `run_experiment`.
    `wall_s` in each result is the wall time of the whole set."""
    from scenes.presets import COMPARISONS, get_experiment

    from .stats import summarize

    sizes = {}
    for name in names:
        n = get_experiment(name).participants if participants is None else int(participants)
        if n < 1:
            raise ValueError(f"participants must be >= 1, got {n}")
        sizes[name] = n
    t0 = time.perf_counter()
    jobs = [
        (name, i, seed, practice, timeout, i < record, None, None, arm_choice)
        for name in names
        for i in range(sizes[name])
    ]
    done = map_jobs(run_participant, jobs, workers=workers, scheduler=scheduler, progress=progress)
    wall = time.perf_counter() - t0
    out = {}
    for name in names:
        exp = get_experiment(name)
        results = [r for r in done if r["experiment"] == name]
        n = sizes[name]
        rows = [r for res in results for r in res["rows"]]
        main = [r for r in rows if r["block"] == "main"]
        summary = summarize(name, exp.task, main, n, seed, COMPARISONS)
        sim = sum(res["sim_time"] for res in results)
        out[name] = {
            "summary": summary,
            "task": exp.task,
            "device": exp.device,
            "rows": rows,
            "participants": results,
            "run": {
                "experiment": name,
                "participants": n,
                "seed": seed,
                "practice": practice,
                "countdown_s": COUNTDOWN,
                "timeout_s": timeout,
                "timeouts": sum(res["timeouts"] for res in results),
                "trials": len(main),
                "sim_time_s": sim,
                "wall_s": wall,
                "run_with": list(names),
                "cpu_s": sum(res["cpu"] for res in results),  # CPU time of the simulations
                "executor": "dask" if scheduler is not None else f"processes:{workers or 'auto'}",
                "params": [res["params"] for res in results],
                "arm": arm_choice or {},
            },
        }
    return out


# -- outputs --------------------------------------------------------------------------


def write_outputs(folder: str | Path, result: dict) -> list[Path]:
    """summary.json, run.json, trials.csv, PNG plots, then the .rrd recordings."""
    import csv

    from .figures import bar_plot
    from .stats import MEASURES

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    s = result["summary"]
    paths = [folder / "summary.json", folder / "run.json", folder / "trials.csv"]
    paths[0].write_text(json.dumps(s, indent=2) + "\n")
    paths[1].write_text(json.dumps(result["run"], indent=2) + "\n")
    with paths[2].open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=CSV_FIELDS, lineterminator="\n")
        w.writeheader()
        for r in result["rows"]:
            w.writerow({k: "" if r[k] is None else r[k] for k in CSV_FIELDS})
    for m in MEASURES[result["task"]]:
        paths.append(bar_plot(s, m, folder / f"{m}.png"))
    paths += write_recordings(folder, result)
    return paths


def write_recordings(folder: Path, result: dict) -> list[Path]:
    """One .rrd (Contract 3, via app.telemetry.recorder) per recorded participant: its measured
    trials on one sim_time line, each with its setting and trial marks."""
    todo = [p for p in result["participants"] if p["recorded"]]
    if not todo:
        return []
    try:
        from app.telemetry.recorder import Telemetry
    except ImportError as exc:  # telemetry not there: everything else is written
        print(f"no .rrd written: app.telemetry.recorder is not available ({exc})", file=sys.stderr)
        return []
    from scenes.presets import get_experiment

    exp = get_experiment(result["run"]["experiment"])
    paths = []
    for p in todo:
        path = folder / f"trials_p{p['participant']:02d}.rrd"
        first = exp.settings[p["recorded"][0][0]]
        with Telemetry(
            record=path, settings=_settings(exp, first), has_tau=exp.device == "A"
        ) as tel:
            for k, (setting, t_start, t_end, metrics, array) in enumerate(p["recorded"]):
                if k:
                    tel.log_settings(_settings(exp, exp.settings[setting]), t=float(array[0, 0]))
                tel.trial_start(t_start, trial=k + 1, setting=setting)
                tel.extend_array(array)
                tel.trial_end(t_end, metrics=metrics, trial=k + 1)
        paths.append(path)
    return paths


def _settings(exp, setting) -> dict:
    d = setting.as_dict()
    d.update(device=exp.device, scene=f"experiment {exp.name}", setting=setting.name)
    return d


def report(result: dict) -> str:
    from .stats import format_tables

    r = result["run"]
    head = (
        f"Experiment {r['experiment']} (device {result['device']}, {result['task']}): "
        f"{r['participants']} virtual participants, seed {r['seed']}, {r['trials']} trials, "
        f"{r['timeouts']} timeouts, {r['sim_time_s']:.0f} s simulated"
    )
    if len(r.get("run_with", ())) > 1:
        head += f"; {' + '.join(r['run_with'])} together in {r['wall_s']:.1f} s"
    else:
        head += f" in {r['wall_s']:.1f} s"
    return head + "\n\n" + format_tables(result["summary"], result["task"]) + "\n"


def progress_bar(label: str, stream=None, width: int = 30) -> Callable[[int, int], None]:
    """A text progress bar on stderr: `label [####------] done/total`."""
    stream = stream or sys.stderr
    t0 = time.perf_counter()

    def tick(done: int, total: int) -> None:
        k = int(width * done / max(total, 1))
        el = time.perf_counter() - t0
        stream.write(f"\r{label} [{'#' * k}{'-' * (width - k)}] {done}/{total} ({el:.1f} s)")
        if done >= total:
            stream.write("\n")
        stream.flush()

    return tick


# -- executors ------------------------------------------------------------------------

Progress = Callable[[int, int], None]


def default_workers() -> int:
    """The local cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def map_jobs(
    fn: Callable,
    jobs: Sequence[tuple],
    *,
    workers: int | None = None,
    scheduler=None,
    progress: Progress | None = None,
) -> list:
    """fn(*job) for each job, results in the order of `jobs`: inline (workers = 1),
    on local processes (default: one per core), or on the Dask cluster `scheduler`
    (an address such as tcp://127.0.0.1:8786, a LocalCluster or a Client).
    Each job carries its own seed, so the results do not depend on the executor."""
    total = len(jobs)
    tick = progress or (lambda done, total: None)
    if scheduler is not None:
        return _dask(fn, jobs, scheduler, tick)
    n = default_workers() if workers is None else int(workers)
    if n < 1:
        raise ValueError(f"workers must be >= 1, got {workers!r}")
    if n == 1 or total <= 1:
        out = []
        for i, job in enumerate(jobs):
            out.append(fn(*job))
            tick(i + 1, total)
        return out
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed

    results: dict[int, object] = {}
    ctx = mp.get_context("forkserver" if "forkserver" in mp.get_all_start_methods() else "spawn")
    with ProcessPoolExecutor(max_workers=min(n, total), mp_context=ctx) as pool:
        futures = {pool.submit(fn, *job): i for i, job in enumerate(jobs)}
        for done, fut in enumerate(as_completed(futures), 1):
            results[futures[fut]] = fut.result()
            tick(done, total)
    return [results[i] for i in range(total)]


def _dask(fn: Callable, jobs: Sequence[tuple], scheduler, tick: Progress) -> list:
    from distributed import Client, as_completed

    own = not isinstance(scheduler, Client)
    client = Client(scheduler) if own else scheduler
    try:
        futures = [client.submit(fn, *job, pure=False) for job in jobs]
        index = {f.key: i for i, f in enumerate(futures)}
        results: dict[int, object] = {}
        for done, fut in enumerate(as_completed(futures), 1):
            results[index[fut.key]] = fut.result()
            tick(done, len(jobs))
        return [results[i] for i in range(len(jobs))]
    finally:
        if own:
            client.close()
