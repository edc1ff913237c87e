"""The workspace's colours in the browser's own pixels: the fading trail (per-point
colours) and the force arrows show the colours the server sends.

viser 1.1.1 shows per-point line colours paler than sent, and as light grey on a node
made with one colour (app/web/draw/shapes.py `vertex_colors`); the trail was light
grey until this was caught. Screenshots of real headless Chromium, sampled where the
page's own three.js nodes put the lines.
"""

from __future__ import annotations

import io
import math
import time

import numpy as np
import pytest
from PIL import Image

from app.web.draw.workspace import GREEN, ORANGE, RED
from tests.support.browser import node_xy, open_tab, wait_for, world_xy

pytestmark = pytest.mark.browser

ALONG = (0.3, 0.5, 0.7, 0.85)  # where along an arrow's shaft its colour is sampled

# Screen x, y of both ends of each segment of a line node: [[x0, y0, x1, y1], ...].
SEGMENTS_XY = """(name) => {
  const m = window.__viserMutable;
  let line = null;
  m.nodeRefFromName[name].traverse((c) => {
    if (c.geometry && c.geometry.attributes.instanceStart) line = c;
  });
  const r = m.canvas.getBoundingClientRect();
  const g = line.geometry.attributes;
  const out = [];
  for (let k = 0; k < g.instanceStart.count; k++) {
    const seg = [];
    for (const end of [g.instanceStart, g.instanceEnd]) {
      const v = m.camera.position.clone().set(end.getX(k), end.getY(k), end.getZ(k));
      line.localToWorld(v).project(m.camera);
      seg.push(r.left + (v.x + 1) / 2 * r.width, r.top + (1 - v.y) / 2 * r.height);
    }
    out.push(seg);
  }
  return out;
}"""


def _to_segment(q, seg) -> float:
    """Distance (px) from point q to the segment (x0, y0, x1, y1, ...)."""
    a, b, q = np.array(seg[:2]), np.array(seg[2:4]), np.asarray(q)
    u = np.clip(np.dot(q - a, b - a) / max(np.dot(b - a, b - a), 1e-9), 0.0, 1.0)
    return float(np.linalg.norm(q - a - u * (b - a)))


def _patch(shot: np.ndarray, xy) -> np.ndarray:
    """The pixels within 3 px of xy (a line is a few px wide), as floats (7, 7, 3)."""
    x, y = round(xy[0]), round(xy[1])
    return shot[y - 3 : y + 4, x - 3 : x + 4].astype(float)


def _most(shot: np.ndarray, xy, score) -> float:
    """The highest `score(r, g, b)` of a pixel within 3 px of xy."""
    patch = _patch(shot, xy)
    return float(np.max(score(patch[..., 0], patch[..., 1], patch[..., 2])))


def _nearest(shot: np.ndarray, xy, rgb) -> float:
    """The smallest distance (RGB, 0-255) to `rgb` of a pixel within 3 px of xy."""
    return float(np.min(np.linalg.norm(_patch(shot, xy) - np.asarray(rgb, float), axis=-1)))


def _shafts_moved(a, b) -> float:
    """How far (px) the arrows' shafts (segments 0 and 3) moved between two reads."""
    return max(math.dist(a[k][j : j + 2], b[k][j : j + 2]) for k in (0, 3) for j in (0, 2))


def _screenshot(page) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(page.screenshot())).convert("RGB"))


def test_the_trail_and_the_force_arrows_show_their_colours(browser, demo):
    page, tab = open_tab(browser, demo)
    x0, y0 = node_xy(page, "/ws/tool/grab")
    s0 = tab.session.snapshot().sample
    # A caret, up and right then down and right, to a point a little below p_d's level: the
    # trail bends away from the arrows, which come to lie nearly level (f back towards p_d,
    # h on towards the pointer), clear of the saturation label above the tool and of the
    # grid line through p_d.
    peak = world_xy(page, s0.pdx + 0.015, s0.pdy + 0.02)
    end = world_xy(page, s0.pdx + 0.03, s0.pdy - 0.004)
    page.mouse.move(x0, y0)
    page.mouse.down()
    for (xa, ya), (xb, yb) in (((x0, y0), peak), (peak, end)):  # then held
        for i in range(1, 16):
            page.mouse.move(xa + i / 15 * (xb - xa), ya + i / 15 * (yb - ya))
            time.sleep(0.03)

    def pulled():
        s = tab.session.snapshot().sample
        return math.hypot(s.fx, s.fy) > 0.2 and math.hypot(s.hx, s.hy) > 0.2

    wait_for(pulled, 10, "the robot's and the hand's forces")
    wait_for(lambda: tab.page.workspace.n_trail.visible and tab.page.workspace.n_forces.visible, 10,
             "the trail and the arrows drawn")  # fmt: skip
    # At once (the trail fades in TRAIL_SECONDS): where the page draws it and the arrows.
    trail = page.evaluate(SEGMENTS_XY, "/ws/trail")
    # The arrows' shafts: f's is segment 0 of the node, h's segment 3 (after f's head).
    forces = page.evaluate(SEGMENTS_XY, "/ws/forces")
    f, h = forces[0], forces[3]
    tool = node_xy(page, "/ws/tool")
    shot = _screenshot(page)

    # The trail's segments clear of the tool and the arrows' shafts: blue (fading to light
    # blue), not the light grey of viser's per-point colours on a one-colour node.
    mids = [((s[0] + s[2]) / 2, (s[1] + s[3]) / 2) for s in trail]
    clear = [
        q for q in mids if math.dist(q, tool) > 20 and min(_to_segment(q, f), _to_segment(q, h)) > 8
    ]
    assert clear, f"no segment of the trail clear of the tool and the arrows ({len(trail)})"
    blue = max(_most(shot, q, lambda r, g, b: b - r) for q in clear)
    assert blue > 50, f"the trail is not blue: b - r at most {blue:.0f}"  # ~90; grey: ~20

    # The arrows still move as the tool settles: their pixels are taken from a screenshot
    # with the same shafts (within 1 px) before and after it.
    def still_shot():
        before = page.evaluate(SEGMENTS_XY, "/ws/forces")
        shot = _screenshot(page)
        after = page.evaluate(SEGMENTS_XY, "/ws/forces")
        both = len(before) == len(after) == 6  # two arrows of three segments
        return (after, shot) if both and _shafts_moved(before, after) < 1.0 else None

    forces, shot = wait_for(still_shot, 30, "the arrows at rest across a screenshot")
    page.mouse.up()
    f, h = forces[0], forces[3]

    def along(seg):  # points along a shaft, some clear of the tool's see-through pad
        return [(seg[0] + a * (seg[2] - seg[0]), seg[1] + a * (seg[3] - seg[1])) for a in ALONG]

    # The arrows' shafts in the colours sent: f orange or red, h green (paler if viser's
    # per-point colours were sent as they are, darker if viser stopped taking them as linear).
    f_off = min(_nearest(shot, q, c) for q in along(f) for c in (ORANGE, RED))
    assert f_off < 40, f"f's arrow is {f_off:.0f} from orange and red"
    h_off = min(_nearest(shot, q, GREEN) for q in along(h))
    assert h_off < 40, f"h's arrow is {h_off:.0f} from green"
