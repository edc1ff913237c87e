"""The workspace's shapes: line-segment arrays (m), the nodes that show them, the view.

Rings, the 5 cm grid, polylines and force arrows as (n, 2, 3) segment
arrays (pure numpy); `add_lines` and `add_pad` add the two kinds of node the
workspace is made of (app/web/draw/workspace.py, app/web/draw/compare_overlay.py);
`workspace_frame` and `camera_height` say what the camera shows; `effort_width`
how thick the arm's lines are for the person's effort.

Every segment costs the browser a little each frame (software WebGL draws
each one as its own quad), so curves get no more segments than the eye can
tell: a ring gets as many as keep its chords within `CHORD_TOL` of the
circle, and `simplify` drops the points of a path that lie within
`CHORD_TOL` of the path through the others. At the default zoom a pixel is
about 0.3 mm: these are the same pictures. A long line costs the most: software
WebGL shades it along its whole length, so the grid's lines are 5 cm apart
(a 1 cm grid was 122 lines across the canvas, about as much of a dragged
frame as all the rest of bare viser's page: docs/benchmarks.md).
"""

from __future__ import annotations

import math

import numpy as np
import viser

from app.realtime.world_view import WorldView

__all__ = [
    "ARROW_MAX",
    "ARROW_WIDTH",
    "CAMERA_FOV",
    "CHORD_TOL",
    "FORCE_SCALE",
    "GRID_STEP",
    "MIN_ASPECT",
    "NONE",
    "add_lines",
    "add_pad",
    "arrow",
    "camera_height",
    "canvas_aspect",
    "floor_triangle",
    "grid",
    "look_down",
    "polyline",
    "ring",
    "ring_segments",
    "simplify",
    "vertex_colors",
    "workspace_frame",
]

CAMERA_FOV = math.radians(30.0)  # vertical field of view, rad
MIN_ASPECT = 0.8  # narrowest canvas (width / height) the initial view must fit
FORCE_SCALE = 0.03  # arrow length per newton, m/N (the robot's 1 N: 3 cm)
ARROW_MAX = 0.08  # longest arrow drawn (the hand's force is capped there), m
ARROW_WIDTH = 4.0  # an arrow's lines on screen, px
HEAD_LENGTH, HEAD_HALF_WIDTH = 0.007, 0.0035  # an arrow's head: back from the tip, aside, m
HEAD_SHARE = 0.6  # most of an arrow's length its head may take
CHORD_TOL = 5e-5  # farthest a drawn curve strays from the true one, m (~1/6 px)
RING_SEGMENTS = (8, 48)  # fewest and most segments of a ring
GRID_STEP = 0.05  # the grid's spacing, m


def workspace_frame(v: WorldView, aspect: float = MIN_ASPECT) -> tuple[tuple[float, float], float]:
    """Centre (m) and vertical half-size (m) of the area to show for a world on a canvas
    of `aspect` (width / height; one wider than MIN_ASPECT is shown as that one)."""
    pts = [v.centre, *v.targets]
    if v.curve is not None:
        pts += [tuple(q) for q in np.asarray(v.curve)]
    xy = np.asarray(pts, float)
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    mid = (lo + hi) / 2
    half_w, half_h = (hi - lo) / 2 + 0.02
    # Vertical half-size to show: the whole width too on a canvas this narrow.
    extent = max(float(half_h), float(half_w) / min(aspect, MIN_ASPECT), 0.12)
    return (float(mid[0]), float(mid[1])), extent


def canvas_aspect(camera) -> float | None:
    """A client's canvas width / height as its browser last reported it (None before)."""
    # viser's public image_width/height assert the browser has reported; its _state reads 0
    w, h = camera._state.image_width, camera._state.image_height
    return w / h if w > 0 and h > 0 else None


def camera_height(extent: float) -> float:
    """Camera height (m) that shows +-extent vertically with CAMERA_FOV."""
    return extent / math.tan(CAMERA_FOV / 2)


def look_down(camera, centre, extent: float) -> bool:
    """Aim a client's camera straight down at `centre`, showing +-extent (m) vertically;
    False (nothing done) until the browser has sent its camera state."""
    # viser's public update_timestamp asserts it is set; its _state reads 0.0 until then
    if camera._state.update_timestamp == 0.0:
        return False
    cx, cy = centre
    camera.fov = CAMERA_FOV
    camera.up_direction = (0.0, 1.0, 0.0)
    camera.position = (cx, cy, camera_height(extent))  # moves look_at along
    camera.look_at = (cx, cy, 0.0)
    return True


def ring_segments(radius: float, tol: float = CHORD_TOL) -> int:
    """Segments of a ring of `radius` (m) whose chords stay within `tol` (m) of it."""
    lo, hi = RING_SEGMENTS
    if not radius > tol:
        return lo
    return max(lo, min(hi, math.ceil(math.pi / math.acos(1.0 - tol / radius))))


def ring(centre, radius: float, z: float, n: int | None = None) -> np.ndarray:
    """A circle of `radius` (m) around `centre` at height z as n segments (default:
    `ring_segments(radius)`)."""
    n = ring_segments(radius) if n is None else n
    a = np.linspace(0, 2 * np.pi, n + 1)
    pts = np.column_stack(
        (centre[0] + radius * np.cos(a), centre[1] + radius * np.sin(a), np.full(n + 1, z))
    )
    return np.stack((pts[:-1], pts[1:]), axis=1)


def grid(half: float) -> np.ndarray:
    """The grid over [-half, half] (m) as segments: x = const and y = const lines
    every `GRID_STEP`."""
    n = round(half / GRID_STEP)
    c = np.arange(-n, n + 1) * GRID_STEP
    vert = np.stack(
        (np.column_stack((c, -half + 0 * c, 0 * c)), np.column_stack((c, half + 0 * c, 0 * c))),
        axis=1,
    )
    return np.concatenate((vert, vert[:, :, [1, 0, 2]])).astype(np.float32)


def floor_triangle(radius: float) -> tuple[np.ndarray, np.ndarray]:
    """(vertices, faces) of one triangle in z = 0 around the origin, its corners
    `radius` (m) away: a floor whose edges are at radius / 2 from the middle."""
    a = np.radians([90.0, 210.0, 330.0])
    vertices = np.column_stack((radius * np.cos(a), radius * np.sin(a), np.zeros(3)))
    return vertices.astype(np.float32), np.array([[0, 1, 2]], np.uint32)


def polyline(xy: np.ndarray, z: float) -> np.ndarray:
    """The path through points xy (n, 2) at height z as n - 1 segments."""
    pts = np.column_stack((xy, np.full(len(xy), z)))
    return np.stack((pts[:-1], pts[1:]), axis=1)


def simplify(xy: np.ndarray, tol: float = CHORD_TOL, passes: int = 8) -> np.ndarray:
    """Indices of the points of the path xy (n, 2) to draw: the ends, and enough of
    the others that the path through them strays at most `tol` (m) from xy.

    Pass k drops every other point that lies within tol_k of the segment joining
    its neighbours (never two neighbours at once), tol_k growing as 2^k with the
    spans and summing to tol over the passes; a point dropped stays within the
    sum of the later tolerances of the final path (the distance to a segment is
    convex). Vectorized on x and y apart, with few array operations (each costs a
    few microseconds whatever its length): about half the time of the same on
    (n, 2) arrays, 0.5 ms for a 400-point trail on the slower build machine."""
    keep = np.arange(len(xy))
    x, y = np.ascontiguousarray(xy[:, 0]), np.ascontiguousarray(xy[:, 1])
    shares = 2.0 ** np.arange(passes) / (2.0**passes - 1)
    for k in range(passes):
        if len(keep) < 3:
            break
        px, py = x[keep], y[keep]
        abx, aby = px[2:] - px[:-2], py[2:] - py[:-2]
        aqx, aqy = px[1:-1] - px[:-2], py[1:-1] - py[:-2]
        length2 = abx * abx + aby * aby
        length2[length2 == 0] = 1.0  # no length: u = 0, the distance to its end
        u = np.clip((aqx * abx + aqy * aby) / length2, 0, 1)
        ox, oy = aqx - u * abx, aqy - u * aby
        near = ox * ox + oy * oy < (tol * shares[k]) ** 2
        near[1 - k % 2 :: 2] = False
        if near.any():
            stay = np.ones(len(keep), bool)
            stay[1:-1] = ~near
            keep = keep[stay]
    return keep


def arrow(start, vec, z: float) -> np.ndarray:
    """A force arrow from `start` along `vec` (N), FORCE_SCALE m per N and at most
    ARROW_MAX long, at height z, as three line segments (3, 2, 3): the shaft, then the
    head's two strokes, each from HEAD_LENGTH back and HEAD_HALF_WIDTH aside to the tip
    (scaled down on an arrow shorter than HEAD_LENGTH / HEAD_SHARE).

    Lines, not viser's `add_arrows`: its lit, instanced cylinders and cones cost a
    software-WebGL frame 1-2 ms more (docs/benchmarks.md)."""
    x0, y0 = start
    n = math.hypot(*vec)
    k = FORCE_SCALE if n * FORCE_SCALE <= ARROW_MAX else ARROW_MAX / n
    dx, dy = k * vec[0], k * vec[1]
    x1, y1 = x0 + dx, y0 + dy
    shrink = min(1.0, HEAD_SHARE * k * n / HEAD_LENGTH) / (k * n)  # per metre of shaft
    bx, by = x1 - HEAD_LENGTH * shrink * dx, y1 - HEAD_LENGTH * shrink * dy
    sx, sy = -HEAD_HALF_WIDTH * shrink * dy, HEAD_HALF_WIDTH * shrink * dx
    return np.array(
        [
            [[x0, y0, z], [x1, y1, z]],
            [[bx + sx, by + sy, z], [x1, y1, z]],
            [[bx - sx, by - sy, z], [x1, y1, z]],
        ],
        dtype=np.float32,
    )


NONE = np.zeros((1, 2, 3), np.float32)  # a line node's points before its first draw


def vertex_colors(rgb) -> np.ndarray:
    """sRGB colours (uint8, shape (..., 3)) as viser 1.1.1's line segments need their
    per-point colours to show them: its client takes those as linear RGB (a node's one
    colour as sRGB), so sRGB values sent as they are show paler. A node that will get
    per-point colours must also be made with them: the client compiles its material for
    the kind of colour it was made with, and a node made with one colour shows per-point
    colours as light grey (docs/benchmarks.md, "A note for viser")."""
    return _SRGB_TO_LINEAR[np.asarray(rgb, np.uint8)]


def _srgb_to_linear() -> np.ndarray:
    """The 256 sRGB values' linear ones, 0-255 (the trail's colours, every other
    refresh, are a lookup, not a power)."""
    c = np.arange(256) / 255.0
    linear = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    return np.round(255.0 * linear).astype(np.uint8)


_SRGB_TO_LINEAR = _srgb_to_linear()


def add_lines(sc: viser.SceneApi, name: str, points, color, width: float, **kw):
    """Line segments `width` px wide on screen."""
    return sc.add_line_segments(
        name, points, color, thickness=width, thickness_units="screen", **kw
    )


def add_pad(sc: viser.SceneApi, name: str, radius: float, color, opacity: float, z: float,
            height=0.0002, **kw):  # fmt: skip
    """A flat see-through disc that takes drags (casts and takes no shadow)."""
    return sc.add_cylinder(
        name,
        radius=radius,
        height=height,
        color=color,
        opacity=opacity,
        position=(0, 0, z),
        cast_shadow=False,
        receive_shadow=False,
        **kw,
    )


# How hard the person pushes: the arm's and grip's lines thicken with the arm's effort
# as a share of its grip's force cap, in EFFORT_STEPS steps (a step is one message).
ARM_WIDTH = (1.0, 7.0)  # px at no effort and at the cap
EFFORT_STEPS = 6


def effort_width(effort: float, cap: float) -> float:
    """Width (px) of the arm's lines for `effort` N against the grip's cap N: by the
    square root of the share, so that a 1 N push of a 10 N grip shows too."""
    share = min(max(effort / cap, 0.0), 1.0) if cap > 0.0 else 0.0
    lo, hi = ARM_WIDTH
    return lo + round(math.sqrt(share) * EFFORT_STEPS) / EFFORT_STEPS * (hi - lo)
