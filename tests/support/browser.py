"""Driving the demonstrator's page in headless Chromium (the e2e tests and the benchmarks).

Facts from the design (measured on this machine): Debian's /usr/bin/chromium
driven by Playwright, software WebGL (swiftshader), a small 800x600 viewport,
`?fixedDpr=0.5`, the environment map off. A page is ready when the server sees
a client whose camera has `image_width > 0`, the nodes are in
`window.__viserMutable.nodeRefFromName` and the canvas is opaque. A node's
screen position comes from projecting its three.js object with
`__viserMutable.camera`; a drag is page.mouse down / move / up on it.
"""

from __future__ import annotations

import math
import shutil
import tempfile
import time
from collections.abc import Callable

from app.web.draw.shapes import canvas_aspect
from benchmarks._page_js import PROJECT, READY, WORLD_TO_SCREEN
from tests.support.chromium import CHROMIUM, CHROMIUM_ARGS, VIEWPORT
from tests.support.waiting import until

READY_TIMEOUT = 60.0  # s; software WebGL on 2 cores is slow to start


def wait_for(pred: Callable[[], object], timeout: float, what: str, every: float = 0.05):
    """Poll pred() until it is truthy; returns its value or fails the test."""
    return until(pred, timeout, what, every)


class Browser:
    """One headless Chromium with a fresh user-data dir; pages are tabs. `viewport`
    (CSS px, default VIEWPORT) and `touch`: a touch screen (a phone's or a tablet's
    browser: touch events, the page's viewport meta honoured)."""

    def __init__(self, pw, viewport: dict | None = None, touch: bool = False) -> None:
        self.user_data = tempfile.mkdtemp(prefix="hg-chromium-")
        self.context = pw.chromium.launch_persistent_context(
            self.user_data,
            executable_path=CHROMIUM,
            args=CHROMIUM_ARGS,
            headless=True,
            viewport=viewport or VIEWPORT,
            has_touch=touch,
            is_mobile=touch,
        )

    def open(self, url: str):
        page = self.context.new_page()
        page.goto(url + "/?fixedDpr=0.5")
        return page

    def close(self) -> None:
        try:
            self.context.close()
        finally:
            shutil.rmtree(self.user_data, ignore_errors=True)


def wait_ready(page, nodes: list[str], client_ready: Callable[[], bool] | None = None) -> None:
    """Wait for the server-side client (if given) and the page's nodes and canvas."""
    if client_ready is not None:
        wait_for(client_ready, READY_TIMEOUT, "a client with a camera")
    page.wait_for_function(READY, arg=nodes, timeout=READY_TIMEOUT * 1000)


def node_xy(page, name: str) -> tuple[float, float]:
    """Screen position (CSS px) of scene node `name`."""
    xy = page.evaluate(PROJECT, name)
    assert xy is not None, f"node {name} not in the page"
    return float(xy[0]), float(xy[1])


def world_xy(page, x: float, y: float, z: float = 0.0) -> tuple[float, float]:
    """Screen position (CSS px) of viser world point (x, y, z)."""
    sx, sy = page.evaluate(WORLD_TO_SCREEN, [x, y, z])
    return float(sx), float(sy)


def number_box(page, field):
    """The text box of an `app.web.page.numbers.NumberField`: the input of its label's form."""
    label = page.locator(f'label[for="{field.handle._impl.uuid}"]')
    return label.locator("xpath=ancestor::form[1]//input")


# viser's client sends every GUI message through one 50 ms throttle that keeps only the
# latest message of any kind, so a message followed within 50 ms by another never goes
# (text typed, then the form's "dirty" note, drop it). A person never types that soon
# after a click; a test must not either.
GUI_GAP_MS = 120


def type_number(page, field, text: str, enter: bool = True):
    """Type `text` into the box of NumberField `field` (then Enter), clear of viser's
    GUI throttle after the page's last GUI message; returns the box."""
    box = number_box(page, field)
    page.wait_for_timeout(GUI_GAP_MS)  # not a wait for an outcome: the throttle's gap
    box.fill(text)
    if enter:
        box.press("Enter")
    return box


def drag(page, start, end, steps: int = 20, step_s: float = 0.04, hold: float = 0.0) -> None:
    """Press at `start`, move to `end` in `steps` (viser sends ~20 Hz), release."""
    (x0, y0), (x1, y1) = start, end
    page.mouse.move(x0, y0)
    page.mouse.down()
    for i in range(1, steps + 1):
        a = i / steps
        page.mouse.move(x0 + a * (x1 - x0), y0 + a * (y1 - y0))
        time.sleep(step_s)
    if hold:
        time.sleep(hold)
    page.mouse.up()


def open_tab(browser, demo):
    """Open a tab; returns (page, its TabApp) once the page is ready."""
    before = set(demo.tabs)
    page = browser.open(demo.url)

    def new_tab():
        for cid, tab in list(demo.tabs.items()):
            if cid not in before and canvas_aspect(tab.client.camera) is not None:
                return tab
        return None

    tab = wait_for(new_tab, 60, "a session for the new tab")
    wait_ready(page, ["/ws/tool/grab", "/ws/tool"])
    wait_for(lambda: tab.page.echo.shown("world") is not None, 10, "the first refresh")
    return page, tab


def view(tab):
    return tab.session.snapshot().view


_CANVAS_CENTRE = """() => {
  const r = window.__viserMutable.canvas.getBoundingClientRect();
  return [r.left + r.width / 2, r.top + r.height / 2];
}"""
_VISIBLE = """(name) => {
  const o = window.__viserMutable.nodeRefFromName[name];
  return !!o && o.visible;
}"""
_FRAMES = """(n) => new Promise(done => {
  const tick = k => k ? requestAnimationFrame(() => tick(k - 1)) : done(true);
  tick(n);
})"""
_CAMERA = "() => window.__viserMutable.camera.matrixWorld.elements.slice()"
PX = 2.0  # how close a node must be to where it belongs on the screen, CSS px


def page_camera_after(page, frames: int = 10) -> list[float]:
    """The page's camera (its world matrix) once `frames` more frames were drawn (a
    camera still easing after a drag has moved on by then)."""
    page.evaluate(_FRAMES, frames)
    return page.evaluate(_CAMERA)


def wait_free_target_shown(page, tab, timeout: float = 30.0) -> None:
    """Wait for the page to show a free-play world: its camera straight down on the
    workspace's centre, the target's grab pad visible where the session has the target."""
    from app.web.draw.shapes import workspace_frame

    def shown() -> bool:
        (cx, cy), _ = workspace_frame(view(tab))
        s = tab.session.snapshot().sample
        if not page.evaluate(_VISIBLE, "/ws/p_d_grab"):
            return False
        on_centre = math.dist(world_xy(page, cx, cy, 0.0), page.evaluate(_CANVAS_CENTRE)) < PX
        pad = node_xy(page, "/ws/p_d_grab")
        return on_centre and math.dist(pad, world_xy(page, s.pdx, s.pdy, 0.0008)) < PX

    wait_for(shown, timeout, "the page to show the free-play world")
