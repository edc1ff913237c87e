"""The workspace's shapes: no more segments than the eye can tell, no farther than
`CHORD_TOL` from the true curve (app/web/draw/shapes.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from app.web.draw.shapes import (
    ARROW_MAX,
    CHORD_TOL,
    FORCE_SCALE,
    GRID_STEP,
    HEAD_HALF_WIDTH,
    HEAD_LENGTH,
    HEAD_SHARE,
    arrow,
    grid,
    ring,
    ring_segments,
    simplify,
    vertex_colors,
)
from app.web.draw.trail import CHUNK_S, FadingTrail


def test_a_ring_has_as_few_segments_as_keep_it_within_the_tolerance():
    for radius in (0.001, 0.0025, 0.01):
        n = ring_segments(radius)
        assert radius * (1 - math.cos(math.pi / n)) <= CHORD_TOL  # chord to arc
        assert n == 48 or radius * (1 - math.cos(math.pi / (n - 1))) > CHORD_TOL
        seg = ring((0.1, 0.2), radius, 0.0)
        assert seg.shape == (n, 2, 3)
        assert np.allclose(np.hypot(seg[:, 0, 0] - 0.1, seg[:, 0, 1] - 0.2), radius)
    assert ring_segments(0.0) == 8 and ring_segments(10.0) == 48


def test_the_grid_is_few_long_lines_every_grid_step_across_the_square():
    half = 0.25
    seg = grid(half)
    n = round(2 * half / GRID_STEP) + 1  # lines per direction
    assert seg.shape == (2 * n, 2, 3) and seg.dtype == np.float32
    vert, horiz = seg[:n], seg[n:]
    assert np.allclose(vert[:, 0, 0], vert[:, 1, 0])  # x = const
    assert np.allclose(np.diff(vert[:, 0, 0]), GRID_STEP)
    assert np.allclose(vert[:, :, 1], [-half, half])  # each across the whole square
    assert np.allclose(horiz[:, :, [1, 0]], vert[:, :, [0, 1]])  # the same, turned
    assert np.allclose(seg[:, :, 2], 0.0)


@pytest.mark.parametrize("force", [(1.0, 0.5), (-0.1, 0.08), (0.0, -5.0)])
def test_an_arrow_is_a_shaft_to_the_scaled_force_and_a_head_of_two_strokes_at_its_tip(force):
    start = (0.02, -0.01)
    seg = arrow(start, force, 0.003).astype(float)
    assert seg.shape == (3, 2, 3) and np.allclose(seg[:, :, 2], 0.003)
    n = math.hypot(*force)
    length = min(FORCE_SCALE * n, ARROW_MAX)
    tip = np.add(start, np.multiply(force, length / n))
    assert np.allclose(seg[0, 0, :2], start) and np.allclose(seg[0, 1, :2], tip, atol=1e-7)
    assert np.allclose(seg[1:, 1, :2], tip, atol=1e-7)  # both strokes end at the tip
    unit = np.divide(force, n)
    back = [np.dot(tip - s[0, :2], unit) for s in seg[1:]]
    aside = [unit[0] * (s[0, 1] - tip[1]) - unit[1] * (s[0, 0] - tip[0]) for s in seg[1:]]
    head = min(HEAD_LENGTH, HEAD_SHARE * length)
    assert np.allclose(back, head, atol=1e-7)  # as far back as the head is long
    half = head / HEAD_LENGTH * HEAD_HALF_WIDTH
    assert np.allclose(aside, [half, -half], atol=1e-7)  # one stroke to each side


def _distance_to_path(q: np.ndarray, path: np.ndarray) -> np.ndarray:
    a, b = path[:-1], path[1:]
    ab = b - a
    u = np.clip(np.einsum("ij,kj->ik", q, ab) - np.einsum("ij,ij->i", a, ab), 0, None)
    u = np.clip(u / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-30), 0, 1)
    near = a[None] + u[..., None] * ab[None]
    return np.min(np.linalg.norm(q[:, None] - near, axis=2), axis=1)


@pytest.mark.parametrize("seed", range(5))
def test_a_simplified_path_keeps_its_ends_and_strays_less_than_the_tolerance(seed):
    rng = np.random.default_rng(seed)
    t = np.linspace(0, 2, 400)
    w = rng.uniform(0.5, 4, 2)
    xy = 0.03 * np.column_stack((np.sin(w[0] * t), np.sin(w[1] * t + 1))) + rng.normal(
        0, 2e-6, (400, 2)
    )
    keep = simplify(xy)
    assert keep[0] == 0 and keep[-1] == 399 and np.all(np.diff(keep) > 0)
    assert len(keep) < 150  # a smooth path needs far fewer points
    assert _distance_to_path(xy, xy[keep]).max() <= CHORD_TOL * (1 + 1e-9)


def test_a_straight_path_is_two_points_and_a_resting_tool_has_no_trail():
    xy = np.column_stack((np.linspace(0, 0.05, 100), np.zeros(100)))
    keep = simplify(xy)
    assert keep[0] == 0 and keep[-1] == 99 and len(keep) <= 4
    t = np.arange(100) * 0.005
    rest = np.full((100, 2), 0.01)
    trail = FadingTrail(2.0, 2e-4, (0, 0, 255), (255, 255, 255), 0.0)
    assert trail.draw(t, rest) is None
    pts, colors = trail.draw(t, xy)
    assert pts.shape[1:] == (2, 3) and colors.shape == pts.shape
    assert len(pts) <= 1 + 100 * (1 - CHUNK_S / 0.5)  # the first chunk: its two ends
    assert tuple(colors[-1, 1]) == (0, 0, 255)  # the newest end: the new colour
    assert tuple(colors[0, 0]) == (63, 63, 255)  # 0.495 s of 2 s old: a quarter faded


@pytest.mark.parametrize("seed", range(3))
def test_a_trail_redrawn_as_time_goes_strays_less_than_the_tolerance(seed):
    """Chunk by chunk, cached from one redraw to the next (the history a ring that
    drops its oldest rows), the trail passes through the newest point and the window's
    first and keeps every point of the last 2 s within the tolerance."""
    rng = np.random.default_rng(seed)
    t = np.arange(1400) / 200.0 + rng.uniform(0, 10)  # 200 rows a second
    w = rng.uniform(0.5, 4, 2)
    xy = 0.03 * np.column_stack((np.sin(w[0] * t), np.sin(w[1] * t + 1)))
    trail = FadingTrail(2.0, 2e-4, (0, 0, 255), (255, 255, 255), 0.0)
    for end in range(450, 1400, 13):  # a redraw every 13 rows (15 Hz of a 200 Hz history)
        ht, hxy = t[max(0, end - 1200) : end], xy[max(0, end - 1200) : end]
        pts, _ = trail.draw(ht, hxy)
        path = np.concatenate((pts[:, 0, :2], pts[-1:, 1, :2]))
        window = hxy[np.searchsorted(ht, ht[-1] - 2.0) :]
        ends = window[[0, -1]].astype(np.float32)
        assert np.array_equal(path[[0, -1]], ends)
        assert _distance_to_path(window, path).max() <= CHORD_TOL * (1 + 1e-6)
        assert len(path) < len(window) / 2  # most of it simplified


def test_vertex_colors_are_the_srgb_values_linear():
    # sRGB 128 is 21.6 % linear; the ends stay; any shape of colours, uint8 out.
    got = vertex_colors(np.array([[[0, 128, 255], [10, 200, 30]]]))
    assert got.dtype == np.uint8 and got.shape == (1, 2, 3)
    assert got.tolist() == [[[0, 55, 255], [1, 147, 3]]]
    assert vertex_colors((30, 90, 255)).tolist() == [3, 26, 255]
