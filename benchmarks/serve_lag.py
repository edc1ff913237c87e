"""Sim lag behind wall time, one headless browser connected (prints numbers).

    python benchmarks/serve_lag.py [--seconds 60] [--drag]

Lag = wall time minus sim time just before each batch (how stale the state
is when a batch brings it up to date). Target in the issue: p99 <= 20 ms.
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

from benchmarks._browser import demo_with_tab  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--drag", action="store_true", help="scripted pointer input meanwhile")
    args = ap.parse_args()
    with demo_with_tab() as (_server, tab, _page):
        s = tab.session
        time.sleep(1.0)  # past the page start-up
        stalls0 = s.stats.stalls
        lags: list[float] = []
        s.add_listener(lambda samples: lags.append(s.stats.lag))
        stop = threading.Event()

        def pointer():
            s.submit(lambda w: w.hand.grab(w.device.position()))
            t0 = time.perf_counter()
            while not stop.wait(0.05):
                a = time.perf_counter() - t0
                x, y = 0.05 * math.sin(a), 0.05 * math.sin(2 * a)
                s.submit(lambda w, x=x, y=y: w.hand.set_target(x, y))

        th = threading.Thread(target=pointer, daemon=True)
        if args.drag:
            th.start()
        w0, t0 = time.perf_counter(), s.stats.sim_time
        time.sleep(args.seconds)
        w1, st = time.perf_counter(), s.stats
        stop.set()
        a = np.array(lags) * 1e3
        print(f"serve_lag: one browser, {args.seconds:.0f} s, drag={args.drag}")
        print(
            f"  batches {len(a)}, lag ms: p50 {np.percentile(a, 50):.2f}  "
            f"p99 {np.percentile(a, 99):.2f}  max {a.max():.2f}"
        )
        print(
            f"  real-time factor {(st.sim_time - t0) / (w1 - w0):.4f}, "
            f"stalls {st.stalls - stalls0}, page refresh errors {tab.refresh_errors}"
        )
    print(f"  load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
