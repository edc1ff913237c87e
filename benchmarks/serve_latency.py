"""Server-to-browser latency in headless Chromium (prints numbers).

    python benchmarks/serve_latency.py [--changes 60]

With one tab of the demonstrator open, two measurements:

1. transport: the server moves a probe node (and flushes) every 150 ms; the
   page watches the probe's three.js object every animation frame and notes
   the wall time of the first frame in which it has moved;
2. end to end: a command moves the session's tool (setting C0, hand let go,
   so it stays put); the change goes through the session batch, the 30 Hz
   page refresh, the websocket, and the frame: the first frame in which
   `/ws/tool` is at the new place.
 Same machine, same
clock (Python `time.time()`, browser `performance.timeOrigin + now()`).
The frame that shows the change is drawn right after that animation-frame
callback, so the numbers are the latency to the frame, within one frame.
Software WebGL; the issue expects ~40 ms.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from benchmarks._browser import demo_with_tab  # noqa: E402
from benchmarks._page_js import WATCH  # noqa: E402


def _match(page, sent: dict[float, float], tol: float) -> np.ndarray:
    """Latencies (s): first frame whose x is within tol of each sent x."""
    lat = []
    for x, t_ms in page.evaluate("() => window.__seen"):
        for key in list(sent):
            if abs(x - key) <= tol:
                lat.append(t_ms / 1e3 - sent.pop(key))
                break
    return np.array(lat)


def report(what: str, lat: np.ndarray, n: int) -> None:
    a = lat * 1e3
    print(f"serve_latency, {what}: {len(a)} of {n} changes seen")
    if len(a):
        print(
            f"  server change -> frame, ms: median {np.median(a):.1f}  "
            f"p90 {np.percentile(a, 90):.1f}  min {a.min():.1f}  max {a.max():.1f}"
        )


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--changes", type=int, default=60)
    args = ap.parse_args()
    with demo_with_tab() as (server, tab, page):
        probe = server.viser.scene.add_icosphere(
            "/bench/probe", radius=0.002, color=(0, 0, 0), position=(0.2, 0.2, 0.0)
        )
        page.wait_for_function(
            "() => window.__viserMutable.nodeRefFromName['/bench/probe'] !== undefined",
            timeout=30_000,
        )
        page.evaluate(WATCH, "/bench/probe")
        time.sleep(0.5)
        sent = {}
        for i in range(1, args.changes + 1):
            x = round(0.2 + 0.001 * i, 6)
            sent[x] = time.time()
            probe.position = (x, 0.2, 0.0)
            server.viser.flush()
            time.sleep(0.15)
        time.sleep(0.5)
        report("transport (probe node, flushed)", _match(page, sent, 1e-7), args.changes)

        from scenes.presets import get_setting

        tab.session.call(lambda w: w.set_setting(get_setting("B", "C0")))
        tab.session.call(lambda w: w.hand.release())
        page.evaluate(WATCH, "/ws/tool")
        time.sleep(0.5)
        sent = {}
        for i in range(1, args.changes + 1):
            x = round(0.001 * i - 0.03, 6)
            tab.session.submit(lambda w, x=x: w.device.reset((x, 0.0)))
            sent[x] = time.time()
            time.sleep(0.15)
        time.sleep(0.5)
        report("end to end (session -> refresh -> frame)", _match(page, sent, 2e-4), args.changes)
        print(f"  load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
