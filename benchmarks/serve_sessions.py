"""How many sessions hold real time at once (server side, no browsers).

    python benchmarks/serve_sessions.py [--seconds 10] [--counts 10,20,30,40]

Each session is what a tab runs: a `Session` thread stepping a world of
Experiment III (T = 1/1600 s), a 20 Hz scripted pointer (the hand drags the
tool around a Lissajous, as a browser drag would) queued with `submit`, and
a 30 Hz `snapshot()` (what the page refresh copies). A count is "real time"
when every session's real-time factor is >= 0.99 and none stalled (had to
re-sync); "lag <= 20 ms" when, in addition, every session's lag p99 is
<= 20 ms (the one-browser target). Prints one line per count and the
largest count of each kind.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import threading
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from app.realtime.session import BATCH_PERIOD, Session  # noqa: E402
from app.realtime.world_view import build_world, view_of  # noqa: E402


def run(n: int, seconds: float, batch: float = BATCH_PERIOD) -> dict:
    sys.setswitchinterval(0.001)  # as `serve` does
    sessions = [
        Session(
            build_world("B", "positioning", "C2", seed=i),
            view=view_of,
            name=f"s{i}",
            batch_period=batch,
        )
        for i in range(n)
    ]
    for s in sessions:
        s.submit(lambda w: w.hand.grab(w.device.position()))
        s.start()
    stop = threading.Event()

    def driver():  # one thread plays all the pointers and page refreshes
        t0 = time.perf_counter()
        k = 0
        while not stop.is_set():
            k += 1
            a = time.perf_counter() - t0
            for i, s in enumerate(sessions):
                if k % 3 == 0:  # 30 Hz refresh * 3 / 2 -> 20 Hz pointer, roughly
                    x = 0.05 * math.sin(a + i)
                    y = 0.05 * math.sin(2 * (a + i))
                    s.submit(lambda w, x=x, y=y: w.hand.set_target(x, y))
                s.snapshot()
            stop.wait(1 / 30)

    th = threading.Thread(target=driver, daemon=True)
    th.start()
    time.sleep(1.0)
    marks = [(s.stats.sim_time, s.stats.stalls, s.stats.batches) for s in sessions]
    c0, w0 = time.process_time(), time.perf_counter()
    time.sleep(seconds)
    w1, c1 = time.perf_counter(), time.process_time()
    stats = [s.stats for s in sessions]
    lags = [s.lags() for s in sessions]
    stop.set()
    th.join()
    for s in sessions:
        s.stop()
    rtf = [(st.sim_time - m[0]) / (w1 - w0) for st, m in zip(stats, marks, strict=True)]
    p99 = [
        float(np.percentile(lg[-max(1, st.batches - m[2]) :], 99))
        for lg, st, m in zip(lags, stats, marks, strict=True)
    ]
    stalls = [st.stalls - m[1] for st, m in zip(stats, marks, strict=True)]
    ok = min(rtf) >= 0.99 and max(stalls) == 0
    return {
        "lag_ok": ok and max(p99) <= 0.020,
        "n": n,
        "rtf_min": min(rtf),
        "lag_p99_max_ms": 1e3 * max(p99),
        "stalls": sum(stalls),
        "cpu": (c1 - c0) / (w1 - w0),
        "ok": ok,
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--counts", default="10,12,15,20,30,40")
    ap.add_argument("--batch", type=float, default=BATCH_PERIOD, help="batch period, s")
    args = ap.parse_args()
    best = best_lag = 0
    print(
        f"serve_sessions: T = 1/1600 s, batches every {args.batch * 1e3:g} ms, "
        f"{args.seconds:.0f} s per count, {os.cpu_count()} cores"
    )
    for n in (int(c) for c in args.counts.split(",")):
        r = run(n, args.seconds, args.batch)
        print(
            f"  {n:4d} sessions: min RTF {r['rtf_min']:.4f}, max lag p99 "
            f"{r['lag_p99_max_ms']:.1f} ms, stalls {r['stalls']}, process CPU "
            f"{100 * r['cpu']:.0f} % of one core -> {'real time' if r['ok'] else 'NOT real time'}"
            f"{', lag <= 20 ms' if r['lag_ok'] else ''}"
        )
        if r["lag_ok"]:
            best_lag = n
        if r["ok"]:
            best = n
        else:
            break
    print(f"  largest count in real time: {best}; with every lag p99 <= 20 ms: {best_lag}")
    print(f"  load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
