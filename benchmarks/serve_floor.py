"""The floor under serve_sessions: what a tab costs a server that has none of our code.

    python benchmarks/serve_floor.py [--counts 5,10] [--messages 1,8] [--seconds 10]

For each number of messages K and each tab count, starts a bare viser server
in its own process (`--serve PORT K`): every client gets K small nodes, all
moved every frame at 30 Hz and flushed (the rate and, with K = 8, the
messages per frame that `serve_sessions.py` reports for our page), and a
draggable pad that the tabs drag. It then opens that many lightweight tabs
(benchmarks/_tab_clients.py, the same tabs as serve_sessions: they receive
every message and send drag updates at 20 Hz) and reads the server's CPU
time over `--seconds`. No world is stepped and no page is computed there:
this is viser's own cost of streaming such a page.

It also times one world step of the browser's default session (the point
tool under PSMC, hand gripping; `haptic-guide bench`'s
`world_step_point_tool_psmc_us`) and prints, for each K, the most tabs the
machine's cores could hold if a tab cost only these two: the steps at 1600
Hz and bare viser's streaming. Our page and session cost more than that, so
it is an upper bound on what serve_sessions can reach here.
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import threading
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from app.telemetry.viewer import free_port  # noqa: E402
from benchmarks._tab_clients import TOOL, TOOL_PAD, refreshes, run_tabs  # noqa: E402
from benchmarks.serve_sessions import STAGGER, cpu_seconds  # noqa: E402

FRAME_HZ = 30.0  # frames a second to every tab (our workspace's rate)
STEP_HZ = 1600.0  # world steps a second of the default session (T = 1/1600 s)
DRAG_AFTER = 3.0  # s after the last tab opened


def serve(port: int, k: int) -> None:
    """A bare viser server: K nodes per client moved at FRAME_HZ; a draggable pad."""
    import viser

    server = viser.ViserServer(host="127.0.0.1", port=port, verbose=False)
    server.scene.configure_environment_map(None)
    tabs: dict[int, tuple] = {}
    lock = threading.Lock()

    @server.on_client_connect
    def _(client) -> None:
        sc = client.scene
        names = [TOOL, *(f"/n{i}" for i in range(1, k))]  # the tabs count the tool's updates
        nodes = [sc.add_icosphere(name, radius=0.002, color=(0, 0, 0)) for name in names]
        pad = sc.add_cylinder(TOOL_PAD, radius=0.012, height=0.0005, color=(30, 90, 255))
        pad.on_drag(lambda event: None)  # the drag messages reach a handler, as on our page
        with lock:
            tabs[client.client_id] = (client, nodes)

    @server.on_client_disconnect
    def _(client) -> None:
        with lock:
            tabs.pop(client.client_id, None)

    t0, frame = time.perf_counter(), 0
    print("ready", flush=True)
    while True:
        frame += 1
        a = time.perf_counter() - t0
        with lock:
            items = list(tabs.values())
        for client, nodes in items:
            for i, node in enumerate(nodes):
                node.position = (0.03 * math.cos(a + i), 0.03 * math.sin(a + i), 0.0)
            client.flush()
        time.sleep(max(0.0, t0 + frame / FRAME_HZ - time.perf_counter()))


def run(k: int, n: int, seconds: float) -> dict:
    """Server CPU (fraction of a core) and what a tab received, n tabs, K messages."""
    port = free_port()
    proc = subprocess.Popen([sys.executable, os.path.abspath(__file__), "--serve", str(port),
                             str(k)], stdout=subprocess.PIPE, text=True)  # fmt: skip
    try:
        if not any(line.strip() == "ready" for line in proc.stdout):
            raise RuntimeError("the bare server did not start")
        threading.Thread(target=lambda: [None for _ in proc.stdout], daemon=True).start()
        marks: dict[str, tuple[float, float]] = {}

        def measure() -> None:
            time.sleep(n * STAGGER + DRAG_AFTER + 1.0)  # one second into the drags
            marks["a"] = (cpu_seconds(proc.pid), time.perf_counter(), time.monotonic())
            time.sleep(seconds)
            marks["b"] = (cpu_seconds(proc.pid), time.perf_counter(), time.monotonic())

        th = threading.Thread(target=measure, daemon=True)
        th.start()
        tabs = run_tabs(f"http://127.0.0.1:{port}", n, drag_after=DRAG_AFTER,
                        seconds=seconds + 1.5, stagger=STAGGER)  # fmt: skip
        th.join(30)
    finally:
        proc.kill()
        proc.wait(10)
    (c0, w0, m0), (c1, w1, m1) = marks["a"], marks["b"]
    span = seconds + 1.5 + DRAG_AFTER + n * STAGGER
    seen = refreshes(tabs, m0, m1)
    cpu = (c1 - c0) / (w1 - w0)
    return {
        "cpu": cpu,
        "refresh_min": min(seen),
        "cpu_per_refresh": cpu / sum(seen) if sum(seen) else float("nan"),  # s
        "frames_s": sum(t.frames for t in tabs) / n / span,
        "msgs_per_frame": sum(t.messages for t in tabs) / max(1, sum(t.frames for t in tabs)),
        "errors": [t.error for t in tabs if t.error][:3],
    }


def step_us() -> float:
    """One world step of the default browser session, us (median, as `haptic-guide bench`)."""
    from app.lab.bench import cases, median_us

    return median_us(cases()["world_step_point_tool_psmc_us"], 2000, 7)


def dragged_world_cpu(seconds: float = 4.0) -> float:
    """The CPU (fraction of a core) of a dragged tab's world in its session, stepped
    as serve steps it and nothing else: the default scene, a batch every
    `BATCH_PERIOD` of a clock run here (so the machine's load does not change the
    work), the hand pulled to the next point of a circle at the tabs' `DRAG_HZ`, a
    snapshot at each of the page's `REFRESH_HZ` refreshes; no page, no viser."""
    from app.realtime.session import BATCH_PERIOD, Session
    from app.realtime.world_view import build_world, view_of
    from app.web.page.drags import _take_over
    from app.web.server.tab import REFRESH_HZ
    from benchmarks._tab_clients import DRAG_HZ

    now = [0.0]
    session = Session(build_world("B", "positioning", "C2"), view=view_of, clock=lambda: now[0])
    session.advance(0.0)
    session.submit(lambda w: _take_over(w, 0.05, 0.0))
    drag = refresh = 0.0
    c0, k = time.process_time(), 0
    while now[0] < seconds:
        k += 1
        now[0] = k * BATCH_PERIOD
        if now[0] >= drag:
            x, y = 0.05 * math.cos(now[0]), 0.05 * math.sin(now[0])
            session.submit(lambda w, x=x, y=y: w.hand.set_target(x, y))
            drag += 1.0 / DRAG_HZ
        session.advance(now[0])
        if now[0] >= refresh:
            session.snapshot()
            refresh += 1.0 / REFRESH_HZ
    return (time.process_time() - c0) / seconds


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--counts", default="5,10", help="tab counts, e.g. 5,10")
    ap.add_argument("--messages", default="1,8", help="messages per frame K, e.g. 1,8")
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--serve", nargs=2, type=int, metavar=("PORT", "K"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.serve:
        serve(*args.serve)
        return 0
    cores = os.cpu_count() or 1
    steps = step_us() * 1e-6 * STEP_HZ  # fraction of a core per session
    print(f"serve_floor: bare viser, K nodes moved at {FRAME_HZ:g} Hz per tab, tabs dragging at "
          f"20 Hz, {args.seconds:g} s per count, {cores} cores")  # fmt: skip
    print(f"  world step {steps / STEP_HZ * 1e6:.1f} us: {100 * steps:.1f} % of a core per "
          f"session at {STEP_HZ:g} Hz")  # fmt: skip
    for k in (int(m) for m in args.messages.split(",")):
        per_tab = []
        for n in (int(c) for c in args.counts.split(",")):
            r = run(k, n, args.seconds)
            per_tab.append(r["cpu"] / n)
            print(f"  K {k}, {n:3d} tabs: server CPU {100 * r['cpu']:.0f} % of a core "
                  f"({100 * r['cpu'] / n:.1f} % per tab); per tab {r['frames_s']:.0f} frames/s, "
                  f"{r['refresh_min']:.1f} refreshes/s (slowest), "
                  f"{1e3 * r['cpu_per_refresh']:.2f} ms server CPU per refresh, "
                  f"{r['msgs_per_frame']:.1f} messages/frame"
                  f"{'; tab errors: ' + '; '.join(r['errors']) if r['errors'] else ''}",
                  flush=True)  # fmt: skip
        floor = min(per_tab) + steps
        print(f"  K {k}: a tab costs at least {100 * floor:.1f} % of a core (steps + bare "
              f"viser): {cores} cores hold at most {int(cores / floor)} tabs",
              flush=True)  # fmt: skip
    print(f"  load average {os.getloadavg()[0]:.2f} on {cores} cores")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
