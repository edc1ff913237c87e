"""What our page costs the browser, against a bare viser page (prints numbers).

    python benchmarks/page_cost.py [--rounds 3] [--repo PATH ...] [--viewport 1280x800]
                                   [--bare-extra rings|discs|onering:K ...]

The same headless Chromium, the same viewport, the same run, one page at a
time: (a) the demonstrator's page (a `DemoServer` started from the code of
each `--repo`, default: the current folder), and (b) a bare viser page with
one draggable disc (one node whose `on_drag` moves it to the pointer;
nothing else, the environment map off and the camera straight down as on
our page). Each server runs in its own process (benchmarks/_page_servers.py,
started in the repo's folder), so both pay the same transport; the pages
are opened and closed in turn, round after round (alternating the order),
and the numbers are medians over the rounds.

For each page:

- drag: press on the disc (our page: the tool's grab pad), 40 pointer
  moves (`page.mouse.move`, back to back, timed with the wall clock), release;
  our server streams the world the drag moves;
- hover: 40 moves over the same place, no button;
- latency, idle and while streaming: the server moves a probe node every
  150 ms and flushes; the page notes the first animation frame in which the
  probe's three.js object has moved (`__viserMutable.nodeRefFromName`).
  "Streaming": our page with the autopilot driving the tool, the bare page
  with its disc moved at 30 Hz.

`--bare-extra KIND:K` adds a bare page with K still shapes besides its disc
(`_page_servers.extra_shapes`: K rings of 13 segments, K lit discs, or the K
rings in one node), to weigh what a shape and a node cost a frame.

Then the ratio ours / bare of each (targets: <= 1.5 for the drag and the
latency). Software WebGL on a shared 2-core machine: only the ratios of one
run mean much. The drag also counts the page's animation frames (a
requestAnimationFrame loop): a drag's time is its frames a move times its
milliseconds a frame, and the two are printed apart, because a move waits
for whole frames of the browser's 60 Hz clock (docs/benchmarks.md).
`--hide NODES` adds our page (the first `--repo`) with those nodes
(`/ws/grid+/ws/targets`) not drawn, though still in the scene: what their
drawing costs. `--browser-arg FLAG` adds a Chromium flag to both, e.g.
`--browser-arg=--disable-frame-rate-limit --browser-arg=--disable-gpu-vsync`.

    python benchmarks/page_cost.py --messages [--repo PATH ...]

instead counts what our server sends one tab while a drag streams (a raw
websocket client, no browser): websocket frames, messages and kB per second,
messages per frame, and the most frequent messages.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve()
sys.path.insert(0, str(HERE.parents[1]))

from benchmarks._page_js import HIDE_DRAWING, PROJECT, WATCH  # noqa: E402
from benchmarks._page_servers import BARE_DISC, EXTRA_KINDS, PROBE, Child  # noqa: E402

PROBE_PERIOD = 0.15  # wall time between probe moves, s
MEASURES = ("drag", "hover", "latency idle", "latency streaming")
# The page's animation frames, counted by a requestAnimationFrame loop (`FRAMES`).
FRAMES = """() => {
  window.__frames = 0;
  const tick = () => { window.__frames += 1; requestAnimationFrame(tick); };
  requestAnimationFrame(tick);
}"""
TWO_FRAMES = "() => new Promise((done) => requestAnimationFrame(() => requestAnimationFrame(done)))"

# --------------------------------------------------------------------- the browser side

READY = """([grabs, probe]) => {
  const m = window.__viserMutable;
  if (!m || !m.canvas || !m.camera || m.nodeRefFromName[probe] === undefined) return false;
  const grab = grabs.find((n) => m.nodeRefFromName[n] !== undefined);
  return getComputedStyle(m.canvas).opacity === '1' && grab !== undefined ? grab : false;
}"""
# Our page's drag pad, and its name before it became a child of the tool (older --repo).
OUR_PADS = ["/ws/tool/grab", "/ws/tool_grab"]


def open_page(ctx, child: Child, grabs: list[str], dpr: float):
    """The page of `child`, built, and the name of its node to drag (the first of grabs)."""
    page = ctx.new_page()
    sep = "&" if "?" in child.url else "?"
    page.goto(f"{child.url}{sep}fixedDpr={dpr:g}")
    if child.ask("tab") != ["ok"]:
        raise RuntimeError(f"{child.kind}: no client with a camera within 60 s")
    grab = page.wait_for_function(READY, arg=[grabs, PROBE], timeout=60_000).json_value()
    time.sleep(1.0)  # the first frames, fonts and plots
    return page, grab


def moves(page, start, n: int, step: float, drag: bool) -> tuple[float, int]:
    """Wall time (s) of n pointer moves from `start`, `step` px apart in x, and the
    page's animation frames in that time (`FRAMES` must be running)."""
    x0, y0 = start
    page.mouse.move(x0, y0)
    if drag:
        page.mouse.down()
    f0 = page.evaluate("() => window.__frames")
    t0 = time.perf_counter()
    for i in range(1, n + 1):
        page.mouse.move(x0 + i * step, y0 + 0.3 * i)
    dt = time.perf_counter() - t0
    frames = page.evaluate("() => window.__frames") - f0
    if drag:
        page.mouse.up()
    return dt, frames


def latency(page, child: Child, n: int, base: float) -> float:
    """Median (s) from a probe move on the server to the first frame that shows it."""
    page.evaluate(WATCH, PROBE)
    time.sleep(0.3)
    sent = {}
    for i in range(1, n + 1):
        x = round(base + 0.001 * i, 6)
        sent[x] = float(child.ask("probe", x)[1])
        time.sleep(PROBE_PERIOD)
    time.sleep(0.5)
    lat = []
    for x, t_ms in page.evaluate("() => window.__seen"):
        for key in list(sent):
            if abs(x - key) <= 1e-7:
                lat.append(t_ms / 1e3 - sent.pop(key))
                break
    if sent:
        print(f"  ({child.kind}: {len(sent)} of {n} probe moves not seen)")
    return statistics.median(lat) if lat else math.nan


def measure(ctx, child: Child, args, r: int, hide: list[str] | None = None) -> dict[str, float]:
    page, grab = open_page(ctx, child, OUR_PADS if child.kind == "ours" else [BARE_DISC], args.dpr)
    try:
        if hide:
            page.evaluate(HIDE_DRAWING, hide)
            page.evaluate(TWO_FRAMES)  # drawn without them before anything is timed
        out = {}
        xy = page.evaluate(PROJECT, grab)
        step = 2.0 if r % 2 == 0 else -2.0
        page.evaluate(FRAMES)
        out["hover"] = moves(page, (xy[0] + 25, xy[1] + 25), args.moves, step, drag=False)[0]
        time.sleep(0.5)
        xy = page.evaluate(PROJECT, grab)
        out["drag"], frames = moves(page, xy, args.moves, step, drag=True)
        out["drag frames"] = float(frames)
        after = page.evaluate(PROJECT, grab)
        if math.dist(xy, after) < 5:
            print(f"  ({child.kind}: the drag did not move {grab})")
        time.sleep(1.5)  # ours: let the tool settle
        out["latency idle"] = latency(page, child, args.changes, 0.2 + 0.1 * r)
        child.ask("stream")
        time.sleep(1.0)
        out["latency streaming"] = latency(page, child, args.changes, 0.25 + 0.1 * r)
        child.ask("still")
        return out
    finally:
        page.close()


def report(results: dict[str, list[dict[str, float]]], moves: int) -> None:
    med = {k: {m: statistics.median(d[m] for d in v) for m in MEASURES} for k, v in results.items()}
    bare = med["bare"]
    n = len(results["bare"])
    print(f"\npage_cost: medians of {n} rounds (40 moves: total ms; latency: median ms)")
    print(f"  {'page':28s}" + "".join(f"{m:>19s}" for m in MEASURES))
    for name, m in med.items():
        print(f"  {name:28s}" + "".join(f"{m[k] * 1e3:19.1f}" for k in MEASURES))
    for name, m in med.items():
        if name != "bare":
            ratios = "".join(f"{m[k] / bare[k]:18.2f}x" for k in MEASURES)
            print(f"  {'ratio ' + name + ' / bare':28s}{ratios}")
    print("  target: <= 1.5x for drag and latency")
    print("  the drag's animation frames (medians): frames, per move, ms a frame (ratio / bare)")
    frames = {k: statistics.median(d["drag frames"] for d in v) for k, v in results.items()}
    per_frame = {
        k: statistics.median(d["drag"] / max(d["drag frames"], 1) for d in v)
        for k, v in results.items()
    }
    for name in results:
        ratio = per_frame[name] / per_frame["bare"]
        print(f"  {name:28s}{frames[name]:8.0f}{frames[name] / moves:10.2f}"
              f"{1e3 * per_frame[name]:10.1f} ms  ({ratio:.2f}x)")  # fmt: skip
    for name, v in results.items():
        each = "  ".join(f"{k} " + "/".join(f"{d[k] * 1e3:.0f}" for d in v) for k in MEASURES)
        print(f"  rounds, {name}: {each}")
    print(f"  load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")


def count(repos: list[Path], seconds: float = 5.0) -> None:
    """What each page's server sends a tab during a drag (no browser)."""
    for repo in repos:
        child = Child("ours", repo)
        try:
            c = json.loads(" ".join(child.ask(f"count:{seconds}")[1:]))
        finally:
            child.close()
        print(f"page_messages, ours ({repo.name}), {seconds:g} s of a drag: "
              f"{c['windows']:.1f} frames/s, {c['messages']:.0f} messages/s, {c['kB']:.0f} kB/s, "
              f"{c['per_window']} messages per frame (median)")  # fmt: skip
        for kind, n in c["kinds"].items():
            print(f"  {n:6.1f}/s  {kind}")


def bare_extra(spec: str) -> str:
    """`--bare-extra KIND:K`, checked: KIND one of EXTRA_KINDS, K a whole number >= 1."""
    kind, _, k = spec.partition(":")
    if kind not in EXTRA_KINDS or not k.isdigit() or int(k) < 1:
        raise argparse.ArgumentTypeError(
            f"{spec!r}: want KIND:K with KIND one of {', '.join(EXTRA_KINDS)} and K >= 1"
        )
    return f"{kind}:{int(k)}"


def hidden_nodes(spec: str) -> str:
    """`--hide NODES`, checked: scene node names, each starting with "/", joined by "+"."""
    names = spec.split("+")
    if not all(n.startswith("/") and len(n) > 1 and " " not in n for n in names):
        raise argparse.ArgumentTypeError(
            f"{spec!r}: want node names joined by '+', e.g. /ws/grid+/ws/targets"
        )
    return spec


def browser_flag(flag: str) -> str:
    """`--browser-arg FLAG`, checked: a Chromium switch, `--name` or `--name=value`."""
    if not flag.startswith("--") or len(flag) < 3 or " " in flag:
        raise argparse.ArgumentTypeError(
            f"{flag!r}: want a Chromium flag such as --disable-gpu-vsync"
        )
    return flag


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--moves", type=int, default=40)
    ap.add_argument("--changes", type=int, default=30, help="probe moves per latency measure")
    ap.add_argument(
        "--repo", action="append", type=Path, help="the checkout whose page to measure (repeatable)"
    )
    ap.add_argument("--viewport", default="1280x800")
    ap.add_argument("--dpr", type=float, default=0.5, help="the page's ?fixedDpr=")
    ap.add_argument("--messages", action="store_true", help="count what a tab receives instead")
    for flag, check, metavar, what in (
        ("--hide", hidden_nodes, "NODES", "also our first page, these nodes not drawn"),
        ("--browser-arg", browser_flag, "FLAG", "one more Chromium flag, e.g. "
         "--browser-arg=--disable-frame-rate-limit"),
        ("--bare-extra", bare_extra, "KIND:K", "also a bare page with K still shapes"),
    ):  # fmt: skip
        ap.add_argument(flag, action="append", type=check, default=[], metavar=metavar,
                        help=f"{what} (repeatable)")  # fmt: skip
    args = ap.parse_args()
    repos = [p.resolve() for p in (args.repo or [Path.cwd()])]
    if args.messages:
        count(repos)
        return 0
    from playwright.sync_api import sync_playwright

    from benchmarks._browser import CHROMIUM, CHROMIUM_ARGS

    names = [f"ours ({p.name})" for p in repos]
    w, h = (int(v) for v in args.viewport.split("x"))
    children = {}
    try:
        for name, repo in zip(names, repos, strict=True):
            children[name] = Child("ours", repo)
        hides = {f"{names[0]} -{spec}": spec.split("+") for spec in args.hide}
        for name in hides:  # our first page again, on the same server
            children[name] = children[names[0]]
        children["bare"] = Child("bare", HERE.parents[1])
        for spec in args.bare_extra:
            children[f"bare+{spec}"] = Child("bare", HERE.parents[1], spec)
        results = {name: [] for name in children}
        with tempfile.TemporaryDirectory(prefix="hg-page-cost-") as user_data, \
                sync_playwright() as pw:  # fmt: skip
            ctx = pw.chromium.launch_persistent_context(
                user_data, executable_path=CHROMIUM, args=CHROMIUM_ARGS + args.browser_arg,
                headless=True,
                viewport={"width": w, "height": h},
            )  # fmt: skip
            for r in range(args.rounds):
                order = list(children) if r % 2 == 0 else list(children)[::-1]
                for name in order:
                    results[name].append(measure(ctx, children[name], args, r, hides.get(name)))
                    d = results[name][-1]
                    print(f"round {r + 1} {name}: " + ", ".join(
                        f"{k} {d[k] * 1e3:.0f} ms" for k in MEASURES), flush=True)  # fmt: skip
            ctx.close()
        report(results, args.moves)
    finally:
        for name, c in children.items():
            if name not in hides:  # (a --hide page's server is its first page's)
                c.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
