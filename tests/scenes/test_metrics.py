"""The paper's measures: straight paths and constant errors give known values."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from scenes.metrics import mean_log_error, path_length
from scenes.presets import EXPERIMENTS
from scenes.tasks import Positioning, Tracking

T = 1 / 1600


def test_straight_constant_speed_path_through_the_positioning_task():
    geo = EXPERIMENTS["III"].geometry
    task = Positioning(geo, T, seed=0)
    task.start_trial(0.0, target=0)
    (cx, cy), (gx, gy) = geo.centre, geo.targets[0]
    v = 0.2  # m/s: reaches the target (0.10 m) at 0.5 s, stays there
    k = 0
    event = None
    while event != "done":
        t = k * T
        tr = max(t - geo.countdown, 0.0)
        a = min(v * tr / geo.radius, 1.0)
        event = task.update(t, (cx + a * (gx - cx), cy + a * (gy - cy)))
        k += 1
        assert k < 100_000
    r = task.results[-1]
    # within tolerance 1 mm from (0.1 - 0.001) / 0.2 = 0.495 s, plus the 0.5 s dwell
    assert pytest.approx(0.495 + 0.5, abs=1.5 * T) == r.T
    assert pytest.approx(0.10, rel=1e-9) == r.D
    assert task.phase == "idle"
    assert task.desired(k * T) == geo.centre


def test_path_length_of_a_polyline():
    assert path_length(np.array([[0, 0], [3, 4], [3, 0]])) == pytest.approx(9.0)
    assert path_length(np.zeros((1, 2))) == 0.0


def test_reach_counts_the_dwell_in_samples():
    geo = dataclasses.replace(EXPERIMENTS["III"].geometry, dwell=0.2)
    task = Positioning(geo, 0.01)
    task.start_trial(-geo.countdown, target=0)  # the start beep at t = 0
    gx, gy = geo.targets[0]
    events = [
        task.update(k * 0.01, (gx + 1.0, gy) if k < 40 else (gx, gy))  # outside until 40
        for k in range(100)
    ]
    assert events.index("done") == 60  # 40 + 0.2 s / 0.01 s
    assert abs(task.results[-1].T - 0.6) < 1e-9  # reach time includes the dwell


def test_constant_1mm_error_gives_L_minus_3():
    t = np.arange(0, 3.2, T)
    pd = np.column_stack((np.sin(t), np.cos(t)))
    direction = np.column_stack((np.cos(3 * t), np.sin(3 * t)))
    p = pd + 1e-3 * direction
    assert mean_log_error(t, p, pd, 0.08, 3.12) == pytest.approx(-3.0, abs=1e-9)


def test_tracking_task_L_for_a_constant_error():
    geo = EXPERIMENTS["IV"].geometry
    task = Tracking(geo, T)
    task.start_trial(0.0)
    k, event = 0, None
    while event != "done":
        t = k * T
        pdx, pdy = task.desired(t)
        event = task.update(t, (pdx, pdy + 0.01))  # always 1 cm off the red dot
        k += 1
        assert k < 100_000
    r = task.results[-1]
    assert pytest.approx(-2.0, abs=1e-9) == r.L
    assert r.T is None and r.D is None


def test_L_window_must_hold_samples():
    with pytest.raises(ValueError, match="no samples"):
        mean_log_error(np.array([0.0]), np.zeros((1, 2)), np.zeros((1, 2)), 1.0, 2.0)


def test_lissajous_of_experiment_iv():
    g = EXPERIMENTS["IV"].geometry
    assert g.duration == pytest.approx(3.2)
    assert g.desired(0.0) == (0.0, 0.0)
    x, y = g.desired(0.4)  # a quarter lap: W t = pi / 2
    assert x == pytest.approx(0.085)
    assert y == pytest.approx(0.051 * math.sin(math.pi), abs=1e-12)
