"""`haptic-guide sweep`: the teaching demo of H versus overshoot.

PSMC at the stiff K and the force limit F of the device's C2 setting
(device B: K = 800 N/m for positioning as in Exp. III, 400 N/m for tracking
as in Exp. IV, F = 1 N; device A: K = 60000 N/m, F_tau = 7 N m), with the
time constant H log-spaced from --H-min to --H-max. A cohort of virtual
participants does every H x target once (positioning, in a random order)
and every H once (tracking). Per H: overshoot past the target along the
home -> target line (mm), time T (s), path length D (m), and the tracking
mean log error L. The paper's argument: too small an H overshoots (the
robot keeps pulling while the human decelerates), too large an H brakes
the human (slow), H ~ 0.1 s sits in between.

Writes sweep.csv, sweep.json and sweep.png to --out and prints the table.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

PAIRS = {"A": ("I", "II"), "B": ("III", "IV")}


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "sweep",
        help="teaching demo: sweep H at fixed K and F, overshoot / T / D / L per H",
        description="Sweep the PSMC time constant H (log-spaced) with virtual participants.",
    )
    p.add_argument("--device", choices=tuple(PAIRS), default="B")
    p.add_argument("--H-min", dest="H_min", type=float, default=0.005, help="s (default 0.005)")
    p.add_argument("--H-max", dest="H_max", type=float, default=1.0, help="s (default 1)")
    p.add_argument("--points", type=int, default=9, help="number of H values (default 9)")
    p.add_argument("--participants", type=int, default=6)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", required=True, metavar="DIR")
    p.add_argument("--workers", type=int, default=None)
    p.add_argument("--scheduler", default=None, metavar="ADDRESS")
    p.add_argument(
        "--grip",
        type=float,
        default=1.0,
        help="scale of the participants' grip stiffness and damping (default 1; "
        "e.g. 0.2: a loose grip the device can move)",
    )
    p.add_argument("--quiet", action="store_true")
    return p


def H_values(H_min: float, H_max: float, points: int) -> list[float]:
    """`points` log-spaced values from H_min to H_max (s)."""
    if not (0 < H_min <= H_max and math.isfinite(H_max)):
        raise ValueError(f"need 0 < H-min <= H-max (s), got {H_min!r}, {H_max!r}")
    if points < 1 or (points == 1 and H_min != H_max):
        raise ValueError(f"points must be >= 2 (or 1 with H-min = H-max), got {points!r}")
    if points == 1:
        return [H_min]
    r = math.log(H_max / H_min) / (points - 1)
    return [H_min * math.exp(r * i) for i in range(points)]


def _settings(experiment: str, Hs: list[float]) -> dict:
    from scenes.presets import get_experiment

    base = get_experiment(experiment).settings["C2"]
    return {f"H={h:.4g}": base.with_(H=h, name=f"H={h:.4g}") for h in Hs}


def _plan(experiment: str, names: list[str], seed: int, index: int, stream: int) -> list:
    import numpy as np

    from scenes.presets import get_experiment

    exp = get_experiment(experiment)
    targets = range(len(exp.geometry.targets)) if exp.task == "positioning" else (None,)
    combos = [(n, t) for n in names for t in targets]
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), int(index), stream]))
    return [("main", *combos[i]) for i in rng.permutation(len(combos))]


def run_sweep(
    device: str = "B",
    Hs: list[float] | None = None,
    participants: int = 6,
    seed: int = 0,
    *,
    workers: int | None = None,
    scheduler=None,
    progress=None,
    grip: float = 1.0,
) -> list[dict]:
    """One row per H: H_s, overshoot_mm, T_s, D_m, L (means) with _sd and counts."""
    from .experiment import TRIAL_TIMEOUT, map_jobs, run_participant
    from .stats import mean_sd

    if participants < 1:
        raise ValueError(f"participants must be >= 1, got {participants!r}")
    if not (grip > 0 and math.isfinite(grip)):
        raise ValueError(f"grip must be a finite number > 0, got {grip!r}")
    Hs = Hs or H_values(0.005, 1.0, 9)
    pos, trk = PAIRS[device]
    jobs = []
    for name, stream in ((pos, 2), (trk, 3)):
        settings = _settings(name, Hs)
        for i in range(participants):
            plan = _plan(name, list(settings), seed, i, stream)
            jobs.append((name, i, seed, False, TRIAL_TIMEOUT, False, settings, plan, grip))
    results = map_jobs(
        run_participant, jobs, workers=workers, scheduler=scheduler, progress=progress
    )
    rows = [r for res in results for r in res["rows"]]
    out = []
    for h in Hs:
        key = f"H={h:.4g}"
        sel = [r for r in rows if r["setting"] == key]
        p = [r for r in sel if r["experiment"] == pos]
        t = [r for r in sel if r["experiment"] == trk]
        row: dict = {"H_s": h, "setting": key}
        for col, vals in (
            ("overshoot_mm", [1000.0 * r["overshoot"] for r in p if r["overshoot"] is not None]),
            ("T_s", [r["T"] for r in p if r["T"] is not None]),
            ("D_m", [r["D"] for r in p if r["D"] is not None]),
            ("L", [r["L"] for r in t if r["L"] is not None]),
        ):
            m, sd = mean_sd(vals)
            row[col] = m if vals else None
            row[col + "_sd"] = sd if len(vals) > 1 else None
        row["n_positioning"] = sum(r["T"] is not None for r in p)
        row["n_tracking"] = sum(r["L"] is not None for r in t)
        row["timeouts"] = sum(bool(r["timeout"]) for r in sel)
        out.append(row)
    return out


def format_table(rows: list[dict]) -> str:
    head = f"{'H (s)':>8}{'overshoot (mm)':>16}{'T (s)':>9}{'D (m)':>9}{'L':>8}"
    head += f"{'n':>5}{'timeouts':>10}"
    lines = [head, "-" * len(head)]
    for r in rows:

        def f(key: str, fmt: str, width: int, r=r) -> str:
            v = r.get(key)
            return f"{'-':>{width}}" if v is None else f"{v:>{width}{fmt}}"

        lines.append(
            f"{r['H_s']:>8.4g}{f('overshoot_mm', '.3f', 16)}{f('T_s', '.3f', 9)}"
            f"{f('D_m', '.4f', 9)}{f('L', '.3f', 8)}{r['n_positioning']:>5}{r['timeouts']:>10}"
        )
    return "\n".join(lines)


def write_sweep(folder: str | Path, rows: list[dict], meta: dict) -> list[Path]:
    import csv

    from .figures import sweep_plot

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = [folder / "sweep.json", folder / "sweep.csv"]
    paths[0].write_text(json.dumps({**meta, "rows": rows}, indent=2) + "\n")
    with paths[1].open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]), lineterminator="\n")
        w.writeheader()
        for r in rows:
            w.writerow({k: "" if v is None else v for k, v in r.items()})
    title = (
        f"Device {meta['device']}: H at fixed K, F ({meta['participants']} virtual "
        f"participants, grip x{meta.get('grip', 1.0):g})"
    )
    paths.append(sweep_plot(rows, folder / "sweep.png", title))
    return paths


def run(args) -> int:
    from .experiment import progress_bar

    Hs = H_values(args.H_min, args.H_max, args.points)
    rows = run_sweep(
        args.device,
        Hs,
        args.participants,
        args.seed,
        workers=args.workers,
        scheduler=args.scheduler,
        progress=None if args.quiet else progress_bar("sweep"),
        grip=args.grip,
    )
    meta = {
        "device": args.device,
        "participants": args.participants,
        "seed": args.seed,
        "grip": args.grip,
    }
    paths = write_sweep(args.out, rows, meta)
    if not args.quiet:
        print(format_table(rows))
        print("wrote " + ", ".join(str(p) for p in paths))
    return 0
