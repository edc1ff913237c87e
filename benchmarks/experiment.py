"""Wall time of the paper's experiments with their full cohorts of virtual participants.

    python benchmarks/experiment.py [--experiments I II III IV] [--workers 2] [--json]

Runs each experiment alone as `haptic-guide experiment X` does (practice +
measured trials, the paper's cohorts: 8, 8, 14, 19 participants), without
writing files, then all of them together in one pool as `experiment all`
does. Prints per experiment: wall time (s), simulated time (s), simulated
seconds per wall second, the CPU time of the simulations (s, summed over
the workers), us of CPU per simulated step, and the wall time that CPU time
projects to on idle cores (cpu / workers). The target is <= 60 s wall for
all four on 2 cores. Figures, not thresholds: these machines are shared and
noisy (when other jobs load the cores, read the CPU figures).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from app.lab.executors import default_workers  # noqa: E402
from app.lab.experiment import (  # noqa: E402
    device_unavailable,
    run_experiment,
    run_experiments,
)
from scenes.presets import get_experiment  # noqa: E402


def _one_by_one(names: list[str], seed: int, workers: int) -> dict[str, dict]:
    """Each experiment alone: its figures, and the totals as "one_by_one"."""
    out: dict[str, dict] = {}
    total_wall = total_sim = total_cpu = 0.0
    for name in names:
        t0 = time.perf_counter()
        r = run_experiment(name, seed=seed, workers=workers)["run"]
        wall = time.perf_counter() - t0
        T = get_experiment(name).T
        sim, cpu = r["sim_time_s"], r["cpu_s"]
        out[name] = {
            "participants": r["participants"],
            "trials": r["trials"],
            "timeouts": r["timeouts"],
            "wall_s": round(wall, 2),
            "sim_s": round(sim, 1),
            "sim_s_per_wall_s": round(sim / wall, 1),
            "cpu_s": round(cpu, 2),
            "cpu_us_per_step": round(cpu / (sim / T) * 1e6, 2),
            "idle_wall_s": round(cpu / workers, 2),
        }
        total_wall += wall
        total_sim += sim
        total_cpu += cpu
    out["one_by_one"] = {
        "workers": workers,
        "wall_s": round(total_wall, 2),
        "sim_s": round(total_sim, 1),
        "sim_s_per_wall_s": round(total_sim / total_wall, 1) if total_wall else None,
        "cpu_s": round(total_cpu, 2),
        "idle_wall_s": round(total_cpu / workers, 2),
    }
    return out


def _together(names: list[str], seed: int, workers: int) -> dict:
    """All the experiments in one pool."""
    t0 = time.perf_counter()
    rs = run_experiments(names, seed=seed, workers=workers)
    wall = time.perf_counter() - t0
    sim = sum(r["run"]["sim_time_s"] for r in rs.values())
    return {
        "experiments": "+".join(names),
        "wall_s": round(wall, 2),
        "sim_s": round(sim, 1),
        "sim_s_per_wall_s": round(sim / wall, 1),
        "cpu_s": round(sum(r["run"]["cpu_s"] for r in rs.values()), 2),
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--experiments", nargs="+", default=["I", "II", "III", "IV"])
    p.add_argument("--workers", type=int, default=None, help="default: the cores")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--no-together", action="store_true", help="skip the run of all in one pool")
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)
    workers = args.workers or default_workers()
    blocked = {name: device_unavailable(name) for name in args.experiments}
    ready = [name for name in args.experiments if not blocked[name]]
    out: dict[str, dict] = {name: {"blocked": why} for name, why in blocked.items() if why}
    out.update(_one_by_one(ready, args.seed, workers))
    if ready and not args.no_together:
        out["together"] = _together(ready, args.seed, workers)
    out["load_1min"] = {"after": round(os.getloadavg()[0], 2)}
    if args.json:
        print(json.dumps(out))
    else:
        for name, r in out.items():
            print(f"{name:>10}: " + ", ".join(f"{k} {v}" for k, v in r.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
