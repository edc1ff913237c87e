"""The last millimetre: candidate models of the person judged against criteria fixed first.

    python benchmarks/last_millimetre.py [--seeds 0,1,2] [--workers 2] [--json]

Each candidate is a structure of `scenes.participant.VirtualParticipant` (`feel`:
the grip feels the handle in the fine corrections; `planned_push`: the learned
friction force in full along every planned motion), with every number fixed
from its source beforehand (docs/person.md, "The last millimetre"). The criteria,
written before any candidate was compared:
1. Exp. I: every measured trial completes (0 timeouts at 20 s) for the paper's
   cohort (8 participants, the whole protocol) at each seed.
2. Fitts' law on device B: Exp. III's C0 trials (14 participants, seed 0, the
   whole protocol) take a mean T within +-20 % of t_r + MT + 0.5 s, with the
   cohort's mean reaction time t_r and MT = -0.055 s + 0.204 s/bit x ID (stylus
   pointing, MacKenzie, Sellen & Buxton 1991), ID = log2(A/W + 1), A = 0.10 m,
   W = 2 x the 1 mm tolerance (`scenes.fitts`).
3. Kept: on device A a 5 cm pointer move takes the tool > 50 % of the way in 1 s
   along each of +-x, +-y, and on device B a 1 N push shows as >= 10 px (the
   page's arms: a person's own pointer has no plan, so these are the same for
   every candidate); the
   sweep's 6 participants (seed 0) overshoot more at H = 0.01 s than at 0.1 s.
Figures, not a test: tests/scenes/test_last_millimetre.py holds the criteria of
the chosen model.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from arm_effort import DIRECTIONS, page_drag  # noqa: E402
from arm_presets import push, px_per_m  # noqa: E402

from app.lab.executors import default_workers  # noqa: E402
from app.lab.experiment import run_experiment  # noqa: E402
from app.lab.sweep import run_sweep  # noqa: E402
from scenes.arm import PAGE_ARMS, arm_preset  # noqa: E402
from scenes.fitts import BAND, trial_time  # noqa: E402
from scenes.presets import get_experiment  # noqa: E402

CANDIDATES = {
    "vision only, learned push by speed (main before)": {"feel": False, "planned_push": False},
    "feel, learned push by speed": {"feel": True, "planned_push": False},
    "vision only, planned push": {"feel": False, "planned_push": True},
    "feel + planned push": {"feel": True, "planned_push": True},
}
# Uncited numbers each structure needs: the speed v_s of the learned push by speed.
UNCITED = {"planned_push": (), "by_speed": ("v_s (LEARNED_SPEED)",)}


def exp_i(choice: dict, seed: int, workers: int, participants: int | None = None) -> dict:
    """Criterion 1: the whole Exp. I for the paper's cohort at `seed`."""
    r = run_experiment("I", participants, seed=seed, workers=workers, arm_choice=choice)
    rows = [x for x in r["rows"] if x["block"] == "main"]
    by = {}
    for x in rows:
        by.setdefault(x["setting"], []).append(x)
    return {
        "timeouts": sum(x["timeout"] for x in rows),
        "by_setting": {s: sum(x["timeout"] for x in xs) for s, xs in sorted(by.items())},
        "cpu_s": r["run"]["cpu_s"] if "run" in r else math.nan,
    }


def exp_iii_c0(choice: dict, workers: int, participants: int | None = None) -> dict:
    """Criterion 2: Exp. III's C0 trials against Fitts' law."""
    r = run_experiment("III", participants, seed=0, workers=workers, arm_choice=choice)
    c0 = [x for x in r["rows"] if x["block"] == "main" and x["setting"] == "C0"]
    reaction = statistics.mean(p.params["reaction"] for p in r["participants"])
    pred = trial_time(get_experiment("III").geometry, reaction)
    T = statistics.mean(x["T"] for x in c0 if not x["timeout"])
    return {"T_s": T, "fitts_s": pred, "ok": abs(T - pred) <= BAND * pred}


def sweep_overshoot(choice: dict, workers: int, participants: int = 6) -> dict[str, float]:
    """Criterion 3's sweep: overshoot (mm) at H 0.01 and 0.1 s, the sweep's cohort."""
    rows = run_sweep("B", [0.01, 0.1], participants, 0, arm_choice=choice, workers=workers)
    return {f"{row['H_s']:g}": row["overshoot_mm"] for row in rows}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="0,1,2")
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--only", default=None, help="run only the candidates whose name has this")
    ap.add_argument("--participants", type=int, default=None, help="(a quick look) cohorts")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    workers = args.workers or default_workers()
    seeds = [int(s) for s in args.seeds.split(",")]
    n = args.participants
    # The page's drag and push: a person's own pointer, the same for every candidate.
    drag = [page_drag(arm_preset(PAGE_ARMS["A"], "A"), d) for d in DIRECTIONS]
    push_px = push(arm_preset(PAGE_ARMS["B"], "B"))["tool"] * px_per_m(800.0)
    out: dict = {"page_drag_share": drag, "push_px": push_px, "candidates": {}}
    for name, choice in CANDIDATES.items():
        if args.only and args.only not in name:
            continue
        c = {
            "exp_I": {s: exp_i(choice, s, workers, n) for s in seeds},
            "fitts": exp_iii_c0(choice, workers, n),
            "device_B": {
                "push_px": push_px,
                "overshoot_mm": sweep_overshoot(choice, workers, n or 6),
            },
        }
        o = c["device_B"]["overshoot_mm"]
        c["met"] = {
            "1": all(v["timeouts"] == 0 for v in c["exp_I"].values()),
            "2": c["fitts"]["ok"],
            "3": min(drag) > 0.5 and push_px >= 10.0 and o["0.01"] > o["0.1"],
        }
        c["uncited"] = list(UNCITED["planned_push" if choice["planned_push"] else "by_speed"])
        out["candidates"][name] = c
        if not args.json:
            _print(name, c, drag)
    if args.json:
        print(json.dumps(out, default=str))
    return 0


def _print(name: str, c: dict, drag: list[float]) -> None:
    print(f"\n{name}")
    for s, v in c["exp_I"].items():
        print(f"  1. Exp. I seed {s}: {v['timeouts']} timeouts {v['by_setting']}", flush=True)
    f = c["fitts"]
    print(f"  2. Exp. III C0 T {f['T_s']:.3f} s against Fitts {f['fitts_s']:.3f} s +-20 %")
    b = c["device_B"]
    o = b["overshoot_mm"]
    print(
        "  3. drag share +x -x +y -y " + " ".join(f"{x:.2f}" for x in drag) + f"; 1 N push "
        f"{b['push_px']:.1f} px; overshoot H 0.01 s {o['0.01']:.2f} mm, 0.1 s {o['0.1']:.2f} mm"
    )
    met = " ".join(f"{k}:{'yes' if v else 'NO'}" for k, v in c["met"].items())
    print(f"  met {met}; uncited numbers: {', '.join(c['uncited']) or 'none'}", flush=True)


if __name__ == "__main__":
    raise SystemExit(main())
