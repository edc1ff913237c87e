"""CPU of one idle-connected session: sim + page refresh (prints numbers).

    python benchmarks/serve_idle_cpu.py [--seconds 20]

One headless browser tab connected, nobody dragging. The server process's
CPU time (all its threads: session, refresh, viser) over wall time, in % of
one core. The browser runs in its own processes and is not counted.
Target in the issue (classroom scale): <= 3 % of one core.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from benchmarks._browser import demo_with_tab  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seconds", type=float, default=20.0)
    args = ap.parse_args()
    with demo_with_tab() as (_server, tab, _page):
        time.sleep(2.0)  # past the page start-up
        c0, w0 = time.process_time(), time.perf_counter()
        time.sleep(args.seconds)
        c1, w1 = time.process_time(), time.perf_counter()
        st = tab.session.stats
        print(f"serve_idle_cpu: one idle tab, {args.seconds:.0f} s")
        print(
            f"  server process CPU {100 * (c1 - c0) / (w1 - w0):.1f} % of one core "
            f"(T = {tab.session.call(lambda w: w.T) * 1e3:.4g} ms, rtf {st.rtf:.3f})"
        )
    print(f"  load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
