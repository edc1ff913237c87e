"""Make the README's picture of the page, docs/page.png, from headless Chromium.

    python docs/make_pictures.py [--out docs/page.png] [--width 960]

A real demonstrator (`DemoServer`, the tracking task of Exp. IV, setting C2)
and Debian's Chromium at 1280x800: the tool is dragged 3.2 cm off the red
dot and held, so the picture shows the Lissajous curve, the pointer's cross,
the hand, the proxy and its coupling, and the robot's force pulling back.
The screenshot is scaled down to `--width` px.
"""

from __future__ import annotations

import argparse
import math
import shutil
import sys
import tempfile
import time
from pathlib import Path

from PIL import Image

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the repository

from app.telemetry.viewer import free_port  # noqa: E402
from benchmarks._chromium import CHROMIUM, CHROMIUM_ARGS  # noqa: E402
from benchmarks._page_js import PROJECT, READY, WORLD_TO_SCREEN  # noqa: E402

VIEWPORT = {"width": 1280, "height": 800}


def _dist(a, b) -> float:
    return math.hypot(a[0] - b[0], a[1] - b[1])


def _wait(pred, what: str, timeout: float = 60.0):
    end = time.monotonic() + timeout
    while not (value := pred()):
        if time.monotonic() > end:
            raise SystemExit(f"make_pictures: no {what} within {timeout:.0f} s")
        time.sleep(0.05)
    return value


def page_picture(out: Path, width: int) -> None:
    from playwright.sync_api import sync_playwright

    from app.web.server.demo import DemoServer

    server = DemoServer(port=free_port(), scene="tracking", verbose=False, recordings=None)
    user_data = tempfile.mkdtemp(prefix="hg-pictures-")
    try:
        with sync_playwright() as pw:
            ctx = pw.chromium.launch_persistent_context(
                user_data, executable_path=CHROMIUM, args=CHROMIUM_ARGS,
                headless=True, viewport=VIEWPORT,
            )  # fmt: skip
            page = ctx.new_page()
            page.goto(server.url + "/")
            page.wait_for_function(READY, arg=["/ws/tool/grab"], timeout=120_000)
            tab = _wait(lambda: next(iter(server.tabs.values()), None), "a session")
            _wait(lambda: tab.page.echo.shown("world") is not None, "the first refresh")
            # the software-WebGL notice is headless Chromium's, not the page's
            page.add_style_tag(content='[class*="Notification-root"] { display: none; }')
            x0, y0 = page.evaluate(PROJECT, "/ws/tool/grab")
            sample = tab.session.snapshot().sample
            x1, y1 = page.evaluate(WORLD_TO_SCREEN, [sample.px + 0.025, sample.py + 0.02, 0.0])
            page.mouse.move(x0, y0)
            page.mouse.down()
            for i in range(1, 21):  # 3.2 cm off the red dot in 0.6 s, then held
                page.mouse.move(x0 + i / 20 * (x1 - x0), y0 + i / 20 * (y1 - y0))
                time.sleep(0.03)
            far = 0.4 * _dist((x1, y1), (x0, y0))
            _wait(lambda: _dist(page.evaluate(PROJECT, "/ws/tool"), (x0, y0)) > far,
                  "the tool drawn on its way")  # fmt: skip
            time.sleep(0.3)
            shot = Path(user_data) / "page.png"
            page.screenshot(path=str(shot))
            page.mouse.up()
            ctx.close()
        image = Image.open(shot)
        image = image.resize((width, round(image.height * width / image.width)), Image.LANCZOS)
        out.parent.mkdir(parents=True, exist_ok=True)
        image.convert("P", palette=Image.ADAPTIVE, colors=128).save(out, optimize=True)
        print(f"wrote {out} ({image.width}x{image.height}, {out.stat().st_size // 1024} KiB)")
    finally:
        server.stop()
        shutil.rmtree(user_data, ignore_errors=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path(__file__).with_name("page.png"))
    ap.add_argument("--width", type=int, default=960)
    args = ap.parse_args()
    page_picture(args.out, args.width)


if __name__ == "__main__":
    main()
