"""The workspace's shapes: line-segment arrays (m), the nodes that show them, the view.

Rings, the 1 cm grid, polylines and force arrows as (n, 2, 3) segment
arrays (pure numpy); `_lines` and `_pad` add the two kinds of node the
workspace is made of (app/web/workspace.py, app/web/compare_overlay.py);
`workspace_frame` and `camera_height` say what the camera shows.
"""

from __future__ import annotations

import math

import numpy as np
import viser

from app.realtime.world_view import WorldView

CAMERA_FOV = math.radians(30.0)  # vertical field of view, rad
MIN_ASPECT = 0.8  # narrowest canvas (width / height) the initial view must fit
FORCE_SCALE = 0.03  # arrow length per newton, m/N (the robot's 1 N: 3 cm)
ARROW_MAX = 0.08  # longest arrow drawn (the hand's force is capped there), m


def workspace_frame(v: WorldView) -> tuple[tuple[float, float], float]:
    """Centre (m) and half-size (m) of the area to show for a world."""
    pts = [v.centre, *v.targets]
    if v.curve is not None:
        pts += [tuple(q) for q in np.asarray(v.curve)]
    xy = np.asarray(pts, float)
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    mid = (lo + hi) / 2
    half_w, half_h = (hi - lo) / 2 + 0.02
    # Vertical half-size to show, for a canvas as narrow as MIN_ASPECT.
    extent = max(float(half_h), float(half_w) / MIN_ASPECT, 0.12)
    return (float(mid[0]), float(mid[1])), extent


def camera_height(extent: float) -> float:
    """Camera height (m) that shows +-extent vertically with CAMERA_FOV."""
    return extent / math.tan(CAMERA_FOV / 2)


def _ring(centre, radius: float, z: float, n: int = 48) -> np.ndarray:
    a = np.linspace(0, 2 * np.pi, n + 1)
    pts = np.column_stack(
        (centre[0] + radius * np.cos(a), centre[1] + radius * np.sin(a), np.full(n + 1, z))
    )
    return np.stack((pts[:-1], pts[1:]), axis=1)


def _grid_lines(half: float) -> tuple[np.ndarray, np.ndarray]:
    """x = const and y = const lines every 1 cm over [-half, half]; True every 5 cm."""
    n = round(half / 0.01)
    k = np.arange(-n, n + 1)
    c = k * 0.01
    vert = np.stack(
        (np.column_stack((c, -half + 0 * c, 0 * c)), np.column_stack((c, half + 0 * c, 0 * c))),
        axis=1,
    )
    horiz = vert[:, :, [1, 0, 2]]
    major = np.concatenate((k % 5 == 0, k % 5 == 0))
    return np.concatenate((vert, horiz)).astype(np.float32), major


def _grid(half: float) -> np.ndarray:
    return _grid_lines(half)[0]


def GRID_COLORS(half: float) -> np.ndarray:  # noqa: N802 (reads like the constant it is)
    major = _grid_lines(half)[1]
    c = np.where(major[:, None], 200, 235).astype(np.uint8)
    return np.repeat(np.repeat(c[:, None, :], 2, axis=1), 3, axis=2)


def _polyline(xy: np.ndarray, z: float) -> np.ndarray:
    pts = np.column_stack((xy, np.full(len(xy), z)))
    return np.stack((pts[:-1], pts[1:]), axis=1)


def _arrow(start, vec, z: float) -> np.ndarray:
    n = math.hypot(*vec)
    k = FORCE_SCALE if n * FORCE_SCALE <= ARROW_MAX else ARROW_MAX / n
    return np.array(
        [[[start[0], start[1], z], [start[0] + k * vec[0], start[1] + k * vec[1], z]]],
        dtype=np.float32,
    )


NONE = np.zeros((1, 2, 3), np.float32)  # a line node's points before its first draw


def _lines(sc: viser.SceneApi, name: str, points, color, width: float, **kw):
    """Line segments `width` px wide on screen."""
    return sc.add_line_segments(
        name, points, color, thickness=width, thickness_units="screen", **kw
    )


def _pad(sc: viser.SceneApi, name: str, radius: float, color, opacity: float, z: float,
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
