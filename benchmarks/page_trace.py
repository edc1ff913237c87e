"""Where a dragged frame's time goes in the browser: Chromium's trace, ours against bare viser.

    python benchmarks/page_trace.py [--rounds 2] [--repo PATH ...] [--viewport 1280x800]

page_cost.py's drag (the same pages, servers and 40 pointer moves, rounds
alternating the order), traced by Chromium; printed per frame of the page
(its main thread's `ProxyMain::BeginMainFrame`s during the drag), for each
page: the busiest threads' time, and the self time of the events that make a
frame in software WebGL:

- `CommandBufferService:PutChanged` on CrGpuMain: SwiftShader running the
  canvas's GL commands;
- `CommandBufferProxyImpl::WaitForGetOffset` on CrRendererMain: the page's
  thread waiting for them (the canvas read back for the software compositor);
- `FunctionCall` on CrRendererMain: the page's scripts (viser's message
  handling, React, three.js);
- `SoftwareRenderer::DoDrawQuad` on VizCompositorThread: compositing the page;
- `ThreadPool_RunTask` on the ThreadPoolForegroundWorkers: raster of the page's
  HTML (the panel, the plots, the labels).

The page's thread is busy all through a drag, so its time per frame is what
each pointer move waits for. Only the ratios of one run mean much.
"""

from __future__ import annotations

import argparse
import collections
import json
import sys
from pathlib import Path

HERE = Path(__file__).resolve()
sys.path.insert(0, str(HERE.parents[1]))

from benchmarks._page_js import PROJECT  # noqa: E402
from benchmarks._page_servers import BARE_DISC, Child  # noqa: E402
from benchmarks.page_cost import OUR_PADS, moves, open_page  # noqa: E402

CATEGORIES = ["devtools.timeline", "disabled-by-default-devtools.timeline", "gpu", "toplevel",
              "v8.execute", "blink", "cc", "viz"]  # fmt: skip
ROWS = (  # (label, thread name prefix, event name)
    ("SwiftShader running the GL commands", "CrGpuMain", "CommandBufferService:PutChanged"),
    ("the page's thread waiting for them", "CrRendererMain",
     "CommandBufferProxyImpl::WaitForGetOffset"),
    ("the page's scripts", "CrRendererMain", "FunctionCall"),
    ("software compositing", "VizCompositorThread", "SoftwareRenderer::DoDrawQuad"),
    ("raster of the page's HTML", "ThreadPoolForegroundWorker", "ThreadPool_RunTask"),
)  # fmt: skip
THREADS = ("CrRendererMain", "CrGpuMain", "VizCompositorThread", "ThreadPoolForegroundWorker")
FRAME = ("CrRendererMain", "ProxyMain::BeginMainFrame")


def self_times(events: list[dict]) -> tuple[collections.Counter, collections.Counter, int]:
    """(self time by (thread, event), busy time by thread, frames) of a trace's complete
    events, us; nested events' time counts to the innermost."""
    names = {(e["pid"], e["tid"]): e["args"]["name"]
             for e in events if e.get("ph") == "M" and e.get("name") == "thread_name"}  # fmt: skip
    per_thread = collections.defaultdict(list)
    for e in events:
        if e.get("ph") == "X" and "dur" in e:
            per_thread[names.get((e["pid"], e["tid"]), "?")].append(e)
    own, busy, frames = collections.Counter(), collections.Counter(), 0
    for thread, es in per_thread.items():
        es.sort(key=lambda e: (e["ts"], -e["dur"]))
        stack: list[tuple[float, str]] = []  # (end, name) of the open events
        for e in es:
            while stack and stack[-1][0] <= e["ts"]:
                stack.pop()
            end = e["ts"] + e["dur"]
            if stack:
                own[(thread, stack[-1][1])] -= min(end, stack[-1][0]) - e["ts"]
            else:
                busy[thread] += e["dur"]
            own[(thread, e["name"])] += e["dur"]
            stack.append((end, e["name"]))
            frames += (thread, e["name"]) == FRAME
    return own, busy, frames


def by_prefix(counter: collections.Counter, thread: str, name: str | None = None) -> float:
    """The sum over the threads whose name starts with `thread` (of one event, if named)."""
    return sum(v for k, v in counter.items()
               if (k if name is None else k[0]).startswith(thread)
               and (name is None or k[1] == name))  # fmt: skip


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--moves", type=int, default=40)
    ap.add_argument("--repo", action="append", type=Path, help="a checkout whose page to trace")
    ap.add_argument("--viewport", default="1280x800")
    ap.add_argument("--dpr", type=float, default=0.5, help="the page's ?fixedDpr=")
    args = ap.parse_args()
    if args.rounds < 1 or args.moves < 1:
        ap.error("--rounds and --moves must be at least 1")
    from playwright.sync_api import sync_playwright

    from benchmarks._chromium import CHROMIUM, CHROMIUM_ARGS

    repos = [p.resolve() for p in (args.repo or [Path.cwd()])]
    w, h = (int(v) for v in args.viewport.split("x"))
    children = {}
    try:
        for repo in repos:
            children[f"ours ({repo.name})"] = Child("ours", repo)
        children["bare"] = Child("bare", HERE.parents[1])
        total = {name: [collections.Counter(), collections.Counter(), 0, 0.0] for name in children}
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS,
                                         headless=True)  # fmt: skip
            ctx = browser.new_context(viewport={"width": w, "height": h})
            for r in range(args.rounds):
                order = list(children) if r % 2 == 0 else list(children)[::-1]
                for name in order:
                    child = children[name]
                    grabs = OUR_PADS if child.kind == "ours" else [BARE_DISC]
                    page, grab = open_page(ctx, child, grabs, args.dpr)
                    xy = page.evaluate(PROJECT, grab)
                    browser.start_tracing(page=page, categories=CATEGORIES)
                    dt = moves(page, xy, args.moves, 2.0 if r % 2 == 0 else -2.0, drag=True)
                    trace = json.loads(browser.stop_tracing())
                    page.close()
                    own, busy, frames = self_times(trace.get("traceEvents", trace))
                    t = total[name]
                    t[0].update(own)
                    t[1].update(busy)
                    t[2], t[3] = t[2] + frames, t[3] + dt
                    print(f"round {r + 1} {name}: drag {dt * 1e3:.0f} ms, {frames} frames",
                          flush=True)  # fmt: skip
            browser.close()
    finally:
        for c in children.values():
            c.close()
    names = list(total)
    print(f"\npage_trace: ms per frame of the drag, {args.rounds} rounds")
    print(f"  {'':44s}" + "".join(f"{n[:16]:>17s}" for n in names))
    print(f"  {'frames a second during the drag':44s}"
          + "".join(f"{total[n][2] / total[n][3]:17.1f}" for n in names))  # fmt: skip
    for thread in THREADS:
        print(f"  {'busy: ' + thread:44s}"
              + "".join(f"{by_prefix(total[n][1], thread) / total[n][2] / 1e3:17.2f}"
                        for n in names))  # fmt: skip
    for label, thread, event in ROWS:
        print(f"  {label:44s}"
              + "".join(f"{by_prefix(total[n][0], thread, event) / total[n][2] / 1e3:17.2f}"
                        for n in names))  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
