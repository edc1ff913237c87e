"""`serve`'s capacity against the machine's own floor, as ratios measured in one run.

    python benchmarks/capacity.py [--workers 2] [--drag-counts 16,20,24,28,32,36,40]
                                  [--still-counts 20,40,60,80,100] [--seconds 8]
                                  [--repo CHECKOUT[,CHECKOUT]] [--no-still]

One run, side by side on the same machine (shared cores make only ratios of one run
mean much):

1. the floor (benchmarks/serve_floor.py): a world step timed, and bare viser
   streaming K nodes at 30 Hz to `--floor-tabs` lightweight dragging tabs, for K = 1
   and K = our page's messages per frame (measured in 3. first, rounded); the most
   tabs the cores hold at that cost: cores / (bare viser per tab + the steps);
2. the server alone, no tab: its CPU (the base every count below carries);
3. dragging tabs `serve --workers W` holds (benchmarks/serve_sessions.py: every
   session's RTF >= 0.99, no stall, and every tab sees >= 28 of the page's 30
   refreshes a second), counts ascending to the first that fails, against the floor
   for the page's own message count (target >= 0.9x); and at each count, the server's
   CPU per refresh delivered to a tab against bare viser's per frame (target <= 1.5x);
   with `--repo before,after`, each checkout's dragging tabs against the one floor;
4. tabs nobody touches (they only receive the stream), the same way, against the
   floor of a one-node page (target >= 1x);
   and what of it is the dragged world's steps alone (serve_floor.dragged_world_cpu:
   the default scene stepped as serve steps it, the hand pulled at 20 Hz): the part no
   page can cut with the paper's T = 1/1600 s;
5. an idle tab's cost: (server CPU with the smallest count of 4. - the server alone)
   / that count, against its world's steps alone (the step x 1600 Hz; target <= 1.2x);
   and, CPU only, the tab counts the cores would hold at the per-tab costs of 3. and 4.

The browser's side (our page per drag against bare viser's, target <= 1.5x) is
benchmarks/page_cost.py.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from app.web.server.tab import REFRESH_HZ  # noqa: E402
from benchmarks import serve_floor, serve_sessions  # noqa: E402


def _held(workers: int, counts: list[int], seconds: float, drag: bool,
          repo: str = serve_sessions.ROOT) -> tuple[int, list]:  # fmt: skip
    """The largest count held (ascending, to the first that fails): in real time, and
    dragging tabs at >= serve_sessions.HELD_REFRESHES refreshes a second."""
    best, rows = 0, []
    for n in counts:
        r = serve_sessions.run(workers, n, seconds, repo, drag=drag)
        rows.append(r)
        print(f"    {n:3d} tabs: {serve_sessions.line(r)}", flush=True)
        if not r["ok"]:
            break
        best = n
    return best, rows


def _alone(workers: int, seconds: float) -> float:
    """The server's CPU with no tab, fraction of a core."""
    proc, _url = serve_sessions.start_server(workers, workers, serve_sessions.ROOT)
    try:
        time.sleep(2.0)
        c0, t0 = serve_sessions.cpu_seconds(proc.pid), time.perf_counter()
        time.sleep(seconds)
        return (serve_sessions.cpu_seconds(proc.pid) - c0) / (time.perf_counter() - t0)
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.wait(30)


def _floor(k: int, n: int, seconds: float, steps: float, cores: int) -> tuple[float, float]:
    """The tabs the cores hold at bare viser's cost + the steps; bare viser's server CPU
    per frame delivered, s."""
    r = serve_floor.run(k, n, seconds)
    per_tab = r["cpu"] / n
    tabs = cores / (per_tab + steps)
    print(f"  floor K {k}: bare viser {100 * per_tab:.2f} % of a core per tab ({n} tabs, "
          f"{r['msgs_per_frame']:.1f} messages/frame, {r['refresh_min']:.1f} refreshes/s "
          f"(slowest), {1e3 * r['cpu_per_refresh']:.2f} ms per frame) + steps "
          f"{100 * steps:.2f} % -> {cores} cores hold {tabs:.0f} tabs", flush=True)  # fmt: skip
    return tabs, r["cpu_per_refresh"]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--drag-counts", default="16,20,24,28,32,36,40")
    ap.add_argument("--still-counts", default="20,40,60,80,100")
    ap.add_argument("--floor-tabs", type=int, default=10)
    ap.add_argument("--seconds", type=float, default=8.0)
    ap.add_argument(
        "--repo",
        default=serve_sessions.ROOT,
        help="the checkouts whose `python -m app` to run, comma-separated: the "
        "dragging tabs of each, against one floor (before/after in one run)",
    )
    ap.add_argument("--no-still", action="store_true", help="skip the tabs nobody touches")
    args = ap.parse_args()
    cores = os.cpu_count() or 1
    W = args.workers
    repos = args.repo.split(",")
    step_s = serve_floor.step_us() * 1e-6
    steps = step_s * serve_floor.STEP_HZ
    print(f"capacity: {cores} cores, --workers {W}, {args.seconds:g} s per count; world step "
          f"{step_s * 1e6:.1f} us = {100 * steps:.2f} % of a core at "
          f"{serve_floor.STEP_HZ:g} Hz; a dragging tab is held when in real time at >= "
          f"{serve_sessions.HELD_REFRESHES:g} refreshes/s", flush=True)  # fmt: skip

    dragged_world = serve_floor.dragged_world_cpu()
    print(f"  a dragged tab's world in its session, nothing else: {100 * dragged_world:.2f} "
          f"% of a core = {1e3 * dragged_world / REFRESH_HZ:.2f} ms per refresh",
          flush=True)  # fmt: skip

    alone = _alone(W, args.seconds)
    print(f"  the server alone, no tab: {100 * alone:.1f} % of a core", flush=True)

    drag_counts = [int(c) for c in args.drag_counts.split(",")]
    dragged = {}
    for repo in repos:
        print(f"  dragging tabs{' [' + repo + ']' if len(repos) > 1 else ''}:", flush=True)
        dragged[repo] = _held(W, drag_counts, args.seconds, True, repo)
    k_page = max(1, round(dragged[repos[-1]][1][0]["msgs_per_frame"]))
    still_counts = [int(c) for c in args.still_counts.split(",")]
    if not args.no_still:
        print("  tabs nobody touches:", flush=True)
        held_still, still_rows = _held(W, still_counts, args.seconds, drag=False)

    floor_page, floor_frame = _floor(k_page, args.floor_tabs, args.seconds, steps, cores)
    floor_one, _ = _floor(1, args.floor_tabs, args.seconds, steps, cores)

    print("ratios (this run):")
    for repo in repos:
        held_drag, rows = dragged[repo]
        tag = f" [{repo}]" if len(repos) > 1 else ""
        more = "" if held_drag < drag_counts[-1] else f" (or more: {drag_counts[-1]} was the last)"
        print(f"  dragging tabs held{tag} {held_drag}{more} / floor for K {k_page} "
              f"{floor_page:.0f} = {held_drag / floor_page:.2f}x (target >= 0.9x)")  # fmt: skip
        per = ", ".join(f"{r['n']} tabs {r['cpu_per_refresh'] / floor_frame:.2f}x"
                        for r in rows)  # fmt: skip
        print(f"  server CPU per refresh delivered{tag} / bare viser's per frame at K {k_page} "
              f"({1e3 * floor_frame:.2f} ms): {per} (target <= 1.5x)")  # fmt: skip
        world = dragged_world / REFRESH_HZ / floor_frame
        print(f"    of which the dragged world's steps alone: {world:.2f}x; so a page that cost "
              f"bare viser's frame and nothing more would cost {1 + world:.2f}x; the most tabs "
              f"the cores hold at bare viser's cost + those steps: "
              f"{cores / (floor_frame * REFRESH_HZ + dragged_world):.0f}")  # fmt: skip
        drag_tab = (rows[0]["cpu"] - alone) / rows[0]["n"]
        print(f"  per dragging tab, CPU only{tag}: {100 * drag_tab:.2f} % of a core "
              f"({rows[0]['n']} tabs, less the server alone) -> {cores / drag_tab:.0f} tabs = "
              f"{cores / drag_tab / floor_page:.2f}x the floor")  # fmt: skip
    if not args.no_still:
        first = still_rows[0]
        idle = (first["cpu"] - alone) / first["n"]
        more_still = "" if held_still < still_counts[-1] else (
            f" (or more: {still_counts[-1]} was the last)")  # fmt: skip
        print(f"  untouched tabs held {held_still}{more_still} / floor for K 1 {floor_one:.0f} = "
              f"{held_still / floor_one:.2f}x (target >= 1x)")  # fmt: skip
        print(f"  an idle tab {100 * idle:.2f} % of a core ({first['n']} tabs, less the server "
              f"alone) -> {cores / idle:.0f} tabs = {cores / idle / floor_one:.2f}x the floor; "
              f"/ its steps alone {100 * steps:.2f} % = {idle / steps:.2f}x "
              f"(target <= 1.2x)")  # fmt: skip
    print(f"  load average {os.getloadavg()[0]:.2f} on {cores} cores")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
