"""Which person can work the five-bar? Candidate arms judged against fixed criteria.

    python benchmarks/arm_effort.py [--participants 8] [--seed 0] [--workers 2] [--json]

First it derives the effort slope kappa of `scenes.arm` from the cited
numbers: muscle short-range stiffness k_m = c_m F_m with c_m = 75 /m, the
moment arms D and the links of the two-link arm of Selen, Franklin &
Wolpert (2009, Table 1); an endpoint force f is made by the least muscle
forces (min sum F^2, F >= 0, D^T F = J^T f); joint stiffness D^T diag(c_m
F) D maps to the endpoint through J^-T (.) J^-1. Printed: the added
stiffness per newton along the force and its spread over force directions,
at three postures of the hand in front of the body.

Then each candidate (parameters fixed from the literature first, see the
the arm table of docs/person.md; "co-contracted": every participant at the top of the
measured range, c = 1, as accuracy demands raise co-contraction, Gribble et
al. 2003) against the criteria written before any comparison:
1. Device A, Experiment I, no guidance (C0): the unguided reaches complete
   (the paper's participants finished every trial). Reported: timeouts of
   the paper's 8 participants x 3 targets at 20 s, their mean T and D.
2. The page on device A under C0: the pointer moves 5 cm (in 0.25 s, at
   the page's 20 Hz) and holds; after 1 s the tool has come most of the way
   (> 50 %) in each of +x, -x, +y, -y, with the page's default arm of A.
3. Device B not made worse: the robot's 1 N push shows as >= 10 px at the
   page's default arm of B (benchmarks/arm_presets.py), and virtual
   participants (6, seed 0) overshoot more at H = 0.01 s than at 0.1 s.
Figures, not a test: tests/scenes/test_arm_effort.py holds the criteria.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
from scipy.optimize import minimize

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from arm_presets import push, px_per_m  # noqa: E402

from app.lab.executors import default_workers, map_jobs  # noqa: E402
from app.lab.experiment import ParticipantJob, run_participant  # noqa: E402
from app.lab.sweep import run_sweep  # noqa: E402
from scenes.arm import PAGE_ARMS, arm_preset, cocontracted  # noqa: E402
from scenes.presets import get_experiment  # noqa: E402
from scenes.scripted import drag_share  # noqa: E402
from scenes.world import make_world  # noqa: E402

# Selen, Franklin & Wolpert 2009, Table 1: moment arms (m) of six muscles about
# shoulder and elbow, links l1, l2 (m), and c_m, muscle stiffness per muscle force (1/m).
MOMENT_ARMS = np.array(
    [
        [0.0536, 0.0],
        [-0.0536, 0.0],
        [0.0, 0.0316],
        [0.0, -0.0267],
        [0.0386, 0.0427],
        [-0.0388, -0.0300],
    ]
)
L1, L2, C_M = 0.31, 0.34, 75.0
POSTURES = ((45.0, 90.0), (30.0, 100.0), (60.0, 80.0))  # shoulder, elbow angles, deg

CANDIDATES = {
    "resting (main before)": {"effort_stiffness": 0.0, "learned_friction": 0.0},
    "effort": {"learned_friction": 0.0},
    "effort + learned friction (default)": {},
    "effort + learned friction, co-contracted (c = 1)": {"cocontraction": 1.0},
}
DRAG = 0.05  # m, criterion 2
DIRECTIONS = ((1, 0), (-1, 0), (0, 1), (0, -1))


def _jacobian(q1: float, q2: float) -> np.ndarray:
    s1, s12, c1, c12 = math.sin(q1), math.sin(q1 + q2), math.cos(q1), math.cos(q1 + q2)
    return np.array([[-L1 * s1 - L2 * s12, -L2 * s12], [L1 * c1 + L2 * c12, L2 * c12]])


def _least_muscle_forces(tau: np.ndarray) -> np.ndarray:
    D = MOMENT_ARMS
    cons = {"type": "eq", "fun": lambda F: D.T @ F - tau}
    res = minimize(
        lambda F: F @ F,
        np.ones(len(D)),
        constraints=[cons],
        bounds=[(0.0, None)] * len(D),
        method="SLSQP",
    )
    return res.x


def effort_slope(q1: float, q2: float, f: float = 20.0) -> tuple[float, float, float]:
    """(mean, min, max) over force directions of the endpoint stiffness added along
    an endpoint force of f N, per newton (1/m), at joint angles q1, q2 (rad)."""
    J = _jacobian(q1, q2)
    Ji = np.linalg.inv(J)
    D = MOMENT_ARMS
    along = []
    for a in np.linspace(0.0, 2.0 * math.pi, 36, endpoint=False):
        d = np.array([math.cos(a), math.sin(a)])
        F = _least_muscle_forces(J.T @ (f * d))
        K = Ji.T @ (D.T @ np.diag(C_M * F) @ D) @ Ji
        along.append(d @ K @ d / f)
    return float(np.mean(along)), float(np.min(along)), float(np.max(along))


def page_drag(arm, direction) -> float:
    """Criterion 2: the tool's travel along a 5 cm pointer move after 1 s, as a share."""
    dx, dy = direction
    return drag_share(make_world("I", "C0"), arm, DRAG * dx, DRAG * dy)


def unguided(choice: dict, participants: int, seed: int, workers: int) -> dict:
    """Criterion 1: Exp. I under C0, each participant x 3 targets (no practice)."""
    exp = get_experiment("I")
    table = {"C0": exp.settings["C0"]}
    plan = [("main", "C0", t) for t in range(len(exp.geometry.targets))]
    jobs = [
        ParticipantJob("I", i, seed, False, 20.0, False, table, plan, choice)
        for i in range(participants)
    ]
    rows = [r for res in map_jobs(run_participant, jobs, workers=workers) for r in res.rows]
    ok = [r for r in rows if not r["timeout"]]
    mean = (lambda k: sum(r[k] for r in ok) / len(ok)) if ok else (lambda k: math.nan)
    return {
        "timeouts": sum(r["timeout"] for r in rows),
        "trials": len(rows),
        "T_s": mean("T"),
        "D_m": mean("D"),
    }


def _arm(device: str, choice: dict):
    """The page's arm of `device` with a candidate's changes (a co-contraction level c
    sets k_a and b_a as `scenes.arm.cocontracted` does)."""
    changes = dict(choice)
    c = changes.pop("cocontraction", None)
    if c is not None:
        changes["stiffness"], changes["damping"] = cocontracted(c)
    return replace(arm_preset(PAGE_ARMS[device], device), **changes)


def device_b(choice: dict, seed: int, workers: int) -> dict:
    """Criterion 3: the 1 N push at the page's arm of B (px), overshoot at H 0.01 / 0.1."""
    arm = _arm("B", choice)
    r = push(arm)
    rows = run_sweep("B", [0.01, 0.1], 6, seed, arm_choice=choice, workers=workers)
    over = {f"{row['H_s']:g}": row["overshoot_mm"] for row in rows}
    return {"push_px": r["tool"] * px_per_m(800.0), "overshoot_mm": over}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--participants", type=int, default=8)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    workers = args.workers or default_workers()
    slopes = {
        f"{a:g}/{b:g} deg": effort_slope(math.radians(a), math.radians(b)) for a, b in POSTURES
    }
    out: dict = {"kappa_1_per_m": slopes, "candidates": {}}
    for name, choice in CANDIDATES.items():
        arm_a = _arm("A", choice)
        out["candidates"][name] = {
            "unguided_exp_I": unguided(choice, args.participants, args.seed, workers),
            "page_drag_share": [page_drag(arm_a, d) for d in DIRECTIONS],
            "device_B": device_b(choice, args.seed, workers),
        }
    if args.json:
        print(json.dumps(out))
        return 0
    print("kappa, endpoint stiffness added along the force per N (1/m): mean [min, max]")
    for k, (m, lo, hi) in slopes.items():
        print(f"  posture {k}: {m:.1f} [{lo:.1f}, {hi:.1f}]")
    print(f"\nDevice A page arm: {PAGE_ARMS['A']}; device B page arm: {PAGE_ARMS['B']}")
    for name, c in out["candidates"].items():
        u, d, b = c["unguided_exp_I"], c["page_drag_share"], c["device_B"]
        print(f"\n{name}")
        print(
            f"  1. Exp. I C0: {u['timeouts']} of {u['trials']} time out; "
            f"T {u['T_s']:.2f} s, D {u['D_m'] * 1e3:.1f} mm (of the rest)"
        )
        print(
            "  2. page, 5 cm move, share after 1 s (+x -x +y -y): "
            + " ".join(f"{s:.2f}" for s in d)
        )
        o = b["overshoot_mm"]
        print(
            f"  3. B: 1 N push {b['push_px']:.1f} px; overshoot H 0.01 s {o['0.01']:.2f} mm, "
            f"H 0.1 s {o['0.1']:.2f} mm"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
