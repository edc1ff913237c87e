"""The memory of a class taking part: idle tabs, then every tab running the protocol.

    python benchmarks/class_memory.py [--tabs 30] [--experiment III] [--seconds 120]

Starts the demonstrator in this process with a class folder (`serve --class DIR`,
rerun off), connects `--tabs` raw websocket clients (a session each), waits, and
reads the resident set size with the tabs idle; then presses "Run it with a virtual
participant" in every tab (the button's own callback) and, every few seconds for
`--seconds`, prints the RSS and the anonymous part of it (the heap: what the runs
hold; the spooled samples are file pages) with the trials done so far. The last
lines give the peak over the idle figure, per tab. On 2 shared cores 30 tabs do not
keep real time: the sessions re-sync and the trials take longer in wall time, but
every trial's samples are still made and spooled.
"""

from __future__ import annotations

import argparse
import gc
import os
import shutil
import sys
import tempfile
import threading
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from app.web.server.capacity import Limits  # noqa: E402
from app.web.server.demo import DemoServer  # noqa: E402
from benchmarks._viser_client import become_a_tab, connect, drain  # noqa: E402

EVERY_S = 5.0  # wall time between two readings, s


def memory_mb() -> tuple[float, float]:
    """(VmRSS, RssAnon) of this process, MB."""
    found = {}
    with open("/proc/self/status") as f:
        for line in f:
            key = line.split(":")[0]
            if key in ("VmRSS", "RssAnon"):
                found[key] = int(line.split()[1]) / 1024
    return found["VmRSS"], found["RssAnon"]


def _read(ws, stop: threading.Event) -> None:
    """Read what the server sends a client until stopped (or the socket closes)."""
    try:
        while not stop.is_set():
            drain(ws, 0.2)
    except Exception:  # closed at the end
        return


def trials_done(server) -> list[int]:
    """The trials each tab's run has done so far (0 before it starts)."""
    done = []
    for tab in list(server.tabs.values()):
        p = tab.session.snapshot().view.protocol
        done.append(0 if p is None else p.trial - (p.status == "running"))
    return done


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tabs", type=int, default=30)
    ap.add_argument("--experiment", default="III", choices=("I", "II", "III", "IV"))
    ap.add_argument("--seconds", type=float, default=120.0)
    args = ap.parse_args()
    folder = tempfile.mkdtemp(prefix="hg-class-memory-")
    limits = Limits(max_sessions=args.tabs, max_per_address=args.tabs, idle_pause_s=0)
    server = DemoServer(port=0, verbose=False, recordings=None, limits=limits,
                        class_dir=folder, class_experiment=args.experiment)  # fmt: skip
    stop = threading.Event()
    sockets = [connect(server.port) for _ in range(args.tabs)]
    for ws in sockets:
        become_a_tab(ws)
        threading.Thread(target=_read, args=(ws, stop), daemon=True).start()
    end = time.monotonic() + 120
    while len(server.tabs) < args.tabs and time.monotonic() < end:
        time.sleep(0.5)
    time.sleep(10.0)  # the pages built and drawn, the sessions stepping
    gc.collect()
    idle, idle_anon = memory_mb()
    print(f"class_memory: {len(server.tabs)} tabs of Exp. {args.experiment}, idle: "
          f"RSS {idle:.0f} MB, anonymous {idle_anon:.0f} MB", flush=True)  # fmt: skip
    for tab in list(server.tabs.values()):
        tab.page.take_part.start("virtual")
    t0, peak, peak_anon = time.monotonic(), idle, idle_anon
    while time.monotonic() - t0 < args.seconds:
        time.sleep(EVERY_S)
        rss, anon = memory_mb()
        peak, peak_anon = max(peak, rss), max(peak_anon, anon)
        done = trials_done(server)
        print(f"  {time.monotonic() - t0:4.0f} s: RSS {rss:.0f} MB, anonymous {anon:.0f} MB, "
              f"trials done per tab {min(done)}-{max(done)} "
              f"(mean {sum(done) / max(len(done), 1):.1f})", flush=True)  # fmt: skip
    n = max(len(server.tabs), 1)
    print(f"  peak over idle: RSS +{peak - idle:.0f} MB (+{(peak - idle) / n:.2f} MB a tab), "
          f"anonymous +{peak_anon - idle_anon:.0f} MB (+{(peak_anon - idle_anon) / n:.2f} MB "
          f"a tab)")  # fmt: skip
    stop.set()
    for ws in sockets:
        ws.close()
    server.stop()
    shutil.rmtree(folder, ignore_errors=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
