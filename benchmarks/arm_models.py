"""How each candidate arm model reaches: the evidence for the default (scenes/arm.py).

    python benchmarks/arm_models.py [--experiment III] [--participants 8] [--seed 0] [--json]

Virtual participants (the experiments' intention model, arms drawn from the
cited ranges unless a preset is named) reach every target under C0 (no
guidance), C2 (H = 0.1 s) and C3 (H = 0.01 s), for each candidate: the arm
with and without the feed-forward internal model, and the rigid hand. Per
candidate and setting it prints the mean straightness D / distance, the mean
overshoot past the target (mm), the mean number of sub-movements (primary +
corrections), the mean T (s) and the timeouts. What people are known to do
(the criteria, fixed before any run): unguided reaches nearly straight with a
small overshoot and corrective sub-movements; with H too small they
overshoot, as the robot pulls on while they decelerate (the paper's account).
Figures, not verdicts: docs/person.md says which candidate is the default, and why.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from app.lab.executors import default_workers, map_jobs  # noqa: E402
from app.lab.experiment import ParticipantJob, run_participant  # noqa: E402
from app.lab.stats import mean_sd  # noqa: E402
from scenes.presets import get_experiment  # noqa: E402

SETTINGS = ("C0", "C2", "C3")
CANDIDATES = {
    "drawn arm, feed-forward": {"feedforward": True},
    "drawn arm, no feed-forward": {"feedforward": False},
    "rigid hand": {"arm": "rigid"},
}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--experiment", choices=("I", "III"), default="III")
    p.add_argument("--participants", type=int, default=8)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--workers", type=int, default=None)
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)
    exp = get_experiment(args.experiment)
    table = {s: exp.settings[s] for s in SETTINGS}
    plan = [("main", s, t) for t in range(len(exp.geometry.targets)) for s in SETTINGS]
    distance = math.dist(exp.geometry.centre, exp.geometry.targets[0])
    jobs, keys = [], []
    for label, choice in CANDIDATES.items():
        for i in range(args.participants):
            jobs.append(
                ParticipantJob(exp.name, i, args.seed, False, 20.0, False, table, plan, choice)
            )
            keys.append(label)
    done = map_jobs(run_participant, jobs, workers=args.workers or default_workers())
    out: dict[str, dict] = {}
    for label in CANDIDATES:
        rows = [r for k, res in zip(keys, done, strict=True) if k == label for r in res.rows]
        out[label] = {}
        for s in SETTINGS:
            ok = [r for r in rows if r["setting"] == s and not r["timeout"]]
            cols = {
                "straightness": [r["D"] / distance for r in ok],
                "overshoot_mm": [1000.0 * r["overshoot"] for r in ok],
                "submovements": [r["submovements"] for r in ok],
                "T_s": [r["T"] for r in ok],
            }
            cell = {k: round(mean_sd(v)[0], 3) if v else None for k, v in cols.items()}
            cell["timeouts"] = sum(r["timeout"] for r in rows if r["setting"] == s)
            out[label][s] = cell
    if args.json:
        print(json.dumps(out))
        return 0
    print(f"Experiment {exp.name}, {args.participants} participants x 3 targets, seed {args.seed}")
    head = f"{'candidate':28}{'setting':>8}{'D/dist':>8}{'overshoot mm':>14}{'subs':>8}"
    print(head + f"{'T (s)':>8}{'timeouts':>10}")
    for label, cells in out.items():
        for s, c in cells.items():
            vals = [c[k] for k in ("straightness", "overshoot_mm", "submovements", "T_s")]
            d, o, n, t = ("-" if v is None else f"{v:.3f}" for v in vals)
            print(f"{label:28}{s:>8}{d:>8}{o:>14}{n:>8}{t:>8}{c['timeouts']:>10}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
