"""How many tabs `serve` holds in real time, each streaming as a dragged tab does.

    python benchmarks/serve_sessions.py [--workers 1,2] [--counts 10,20,30,40]
                                        [--seconds 10] [--repo CHECKOUT[,CHECKOUT]]

For each worker count and each tab count (ascending, stopping at the first
that fails), starts `python -m app serve --port 0 --workers W --rerun off`
(Record toggle off, no idle pause, limits opened to the count) as its own
process, and opens that many lightweight tabs (benchmarks/_tab_clients.py:
websocket clients speaking viser's protocol, one asyncio loop in this
process) on the URL it prints. Each tab receives every message the server
sends and drags the tool with 20 Hz drag updates. Over the last `--seconds`
of dragging, the server's `/stats.json` gives every session's sim time,
stalls and lag; a count is "real time" when every session's real-time
factor is >= 0.99 and none stalled, and it is held when, in addition,
every tab saw at least HELD_REFRESHES of the page's 30 refreshes a second
(the tool's position updates it received: what a student sees). Prints one
line per count: the slowest session's RTF, stalls, the worst lag p99, the
server's CPU (all its processes), the refreshes a tab saw (slowest, mean),
the server's CPU per refresh delivered (its CPU / all tabs' refreshes) and
what a tab received. With two checkouts (`--repo before,after`) each count
runs each in turn: a before/after in one run.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import signal
import subprocess
import sys
import tempfile
import threading
import time
import urllib.request

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from benchmarks._tab_clients import refreshes, run_tabs  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DRAG_AFTER = 3.0  # s after the last tab opened: the pages are built
STAGGER = 0.2  # s between tabs opening (a class joining, 5 tabs a second)
HELD_REFRESHES = 28.0  # a dragging tab is held at >= this many of the page's 30 refreshes/s


def start_server(workers: int, n: int, repo: str) -> tuple[subprocess.Popen, str]:
    limit = str(max(n, 1))
    proc = subprocess.Popen(
        [sys.executable, "-m", "app", "serve", "--port", "0", "--workers", str(workers),
         "--rerun", "off", "--recordings", tempfile.gettempdir(),
         "--idle-pause", "0", "--idle-timeout", "0",
         "--max-sessions", limit, "--max-sessions-per-address", limit],
        cwd=repo, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )  # fmt: skip
    end = time.monotonic() + 120
    for line in proc.stdout:
        m = re.search(r"haptic-guide: open (\S+)", line)
        if m:
            threading.Thread(target=lambda: [None for _ in proc.stdout], daemon=True).start()
            return proc, m.group(1)
        if time.monotonic() > end:
            break
    proc.kill()
    raise RuntimeError(f"serve --workers {workers} printed no URL")


def stats(url: str, last: float) -> dict:
    """The server's per-session timing (its /stats.json), lags over the last `last` s."""
    base = url.split("?")[0].rstrip("/")
    with urllib.request.urlopen(f"{base}/stats.json?last={last:g}", timeout=10) as resp:
        return json.load(resp)


def sessions_of(report: dict) -> dict[tuple[int, int], dict]:
    """(worker, tab) -> that session's stats."""
    return {(w["worker"], s["tab"]): s for w in report["workers"] for s in w["sessions"]}


def cpu_by_process(pid: int) -> dict[int, float]:
    """CPU time (user + system) so far of a process and of each of its children, s (to
    the clock tick, from /proc; `ps` rounds to whole seconds)."""
    tick = os.sysconf("SC_CLK_TCK")
    kids = subprocess.run(["pgrep", "-P", str(pid)], capture_output=True, text=True).stdout
    out = {}
    for p in [pid, *map(int, kids.split())]:
        try:
            with open(f"/proc/{p}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
        except OSError:  # gone meanwhile
            continue
        out[p] = (int(fields[11]) + int(fields[12])) / tick  # utime, stime
    return out


def cpu_seconds(pid: int) -> float:
    """CPU time of a process and its children so far, s."""
    return sum(cpu_by_process(pid).values())


def run(workers: int, n: int, seconds: float, repo: str = ROOT, drag: bool = True) -> dict:
    proc, url = start_server(workers, n, repo)
    marks: dict[str, object] = {}

    def measure():
        time.sleep(n * STAGGER + DRAG_AFTER + 1.0)  # one second into the drags
        marks["a"], marks["cpu_a"], marks["t_a"] = stats(url, 1), cpu_by_process(proc.pid), \
            time.perf_counter()  # fmt: skip
        marks["client_a"], marks["mono_a"] = time.process_time(), time.monotonic()
        time.sleep(seconds)
        marks["t_b"], marks["cpu_b"] = time.perf_counter(), cpu_by_process(proc.pid)
        marks["mono_b"] = time.monotonic()
        marks["client_b"] = time.process_time()
        marks["b"] = stats(url, seconds)

    th = threading.Thread(target=measure, daemon=True)
    th.start()
    try:
        tabs = run_tabs(url, n, drag_after=DRAG_AFTER, seconds=seconds + 1.5, stagger=STAGGER,
                        drag=drag)  # fmt: skip
        th.join(30)
    finally:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(30)
        except subprocess.TimeoutExpired:
            proc.kill()
    a, b = sessions_of(marks["a"]), sessions_of(marks["b"])
    wall = marks["t_b"] - marks["t_a"]
    common = sorted(set(a) & set(b))
    rtf = [(b[k]["sim_time"] - a[k]["sim_time"]) / wall for k in common]
    stalls = sum(b[k]["stalls"] - a[k]["stalls"] for k in common)
    p99 = [b[k]["lag_p99"] for k in common]
    fps = [b[k]["fps"] for k in common if b[k].get("fps") is not None]  # the pages' own count
    errors = [t.error for t in tabs if t.error]
    seen = refreshes(tabs, marks["mono_a"], marks["mono_b"])  # per tab, a second
    real_time = len(common) == n and not errors and min(rtf) >= 0.99 and stalls == 0
    held = sum(r >= HELD_REFRESHES for r in seen) if real_time and drag else 0
    ok = real_time and (not drag or held == n)
    each = {p: (t - marks["cpu_a"].get(p, 0.0)) / wall for p, t in marks["cpu_b"].items()}
    cpu = sum(each.values())
    span = seconds + 1.5 + DRAG_AFTER + n * STAGGER
    return {
        "n": n,
        "sessions": len(common),
        "workers_used": len({k[0] for k in common}),
        "rtf_min": min(rtf) if rtf else float("nan"),
        "lag_p99_max_ms": 1e3 * max(p99) if p99 else float("nan"),
        "stalls": stalls,
        "cpu": cpu,
        "cpu_busiest": max(each.values(), default=float("nan")),  # one process's, of a core
        "refresh_min": min(seen) if seen else float("nan"),
        "refresh_mean": sum(seen) / len(seen) if seen else float("nan"),
        "fps_min": min(fps) if fps else float("nan"),  # /stats.json (older checkouts: nan)
        "real_time": real_time,
        "tabs_held": held,  # dragging tabs in real time at >= HELD_REFRESHES refreshes/s
        # server CPU per refresh delivered to a tab, s (all tabs' refreshes)
        "cpu_per_refresh": cpu / sum(seen) if sum(seen) else float("nan"),
        "client_cpu": (marks["client_b"] - marks["client_a"]) / wall,
        "kb_s": sum(t.bytes for t in tabs) / max(n, 1) / span / 1e3,
        "msgs_per_frame": sum(t.messages for t in tabs) / max(1, sum(t.frames for t in tabs)),
        "frames_s": sum(t.frames for t in tabs) / max(n, 1) / span,
        "errors": errors[:3],
        "ok": ok,
        "target": ok and max(p99) <= 0.020,
    }


def line(r: dict) -> str:
    """One count's figures, as printed by this benchmark and capacity.py."""
    held = f", {r['tabs_held']} of {r['n']} tabs held" if r["real_time"] else ""
    return (
        f"min RTF {r['rtf_min']:.4f}, stalls {r['stalls']}, max lag p99 "
        f"{r['lag_p99_max_ms']:.1f} ms, server CPU {100 * r['cpu']:.0f} % of a core "
        f"(its busiest process {100 * r['cpu_busiest']:.0f} %, the tabs' "
        f"{100 * r['client_cpu']:.0f} %); "
        f"refreshes/s per tab {r['refresh_min']:.1f} (slowest), {r['refresh_mean']:.1f} (mean), "
        f"page fps {r['fps_min']:.0f} (slowest), "
        f"{1e3 * r['cpu_per_refresh']:.2f} ms server CPU per refresh; "
        f"{r['msgs_per_frame']:.1f} messages/frame, {r['kb_s']:.0f} kB/s"
        f"{'; tab errors: ' + '; '.join(r['errors']) if r['errors'] else ''}"
        f" -> {'real time' if r['real_time'] else 'NOT real time'}"
        f"{held}"
    )


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--counts", default="10,20,30,40")
    ap.add_argument("--workers", default="1,2", help="worker counts to try, e.g. 1,2")
    ap.add_argument(
        "--repo",
        default=ROOT,
        help="the checkouts whose `python -m app` to run, "
        "comma-separated: each count runs each in turn (before/after in one run)",
    )
    args = ap.parse_args()
    repos = args.repo.split(",")
    print(f"serve_sessions: tabs streaming + dragging at 20 Hz, {args.seconds:g} s per count, "
          f"{os.cpu_count()} cores, repos {', '.join(repos)}; a tab is held when its session "
          f"is in real time and it gets >= {HELD_REFRESHES:g} refreshes/s")  # fmt: skip
    for workers in (int(w) for w in args.workers.split(",")):
        best, failed = dict.fromkeys(repos, 0), set()
        for n in (int(c) for c in args.counts.split(",")):
            for repo in [r for r in repos if r not in failed]:
                r = run(workers, n, args.seconds, repo)
                tag = f" [{repo}]" if len(repos) > 1 else ""
                print(f"  --workers {workers}, {n:3d} tabs{tag}: {line(r)}", flush=True)
                if r["ok"]:
                    best[repo] = n
                else:
                    failed.add(repo)
            if len(failed) == len(repos):
                break
        for repo, held in best.items():
            tag = f" [{repo}]" if len(repos) > 1 else ""
            print(f"  --workers {workers}{tag}: largest count held (every tab in real time at "
                  f">= {HELD_REFRESHES:g} refreshes/s): {held}", flush=True)  # fmt: skip
    print(f"  load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
