"""Device A kinematics: pinocchio model, closed-form assembly, J, tool inertia."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from scenes.fivebar import FiveBarConfig, FiveBarKinematics
from scenes.presets import EXPERIMENTS

KIN = FiveBarKinematics()
CFG = KIN.config


def random_configs(n: int, seed: int = 0) -> list[tuple[float, float]]:
    """Base angles drawn uniformly from the stop box, kept when inside all stops."""
    rng = np.random.default_rng(seed)
    out: list[tuple[float, float]] = []
    while len(out) < n:
        q1 = rng.uniform(*CFG.q1_limits)
        q2 = rng.uniform(*CFG.q2_limits)
        if KIN.within_limits(q1, q2):
            out.append((q1, q2))
    return out


def task_points() -> list[tuple[float, float]]:
    """Experiment I centre and targets (both triangle orientations), the Exp. II curve."""
    pos, trk = EXPERIMENTS["I"].geometry, EXPERIMENTS["II"].geometry
    cx, cy = pos.centre
    pts = [pos.centre, *pos.targets, *[(2 * cx - x, 2 * cy - y) for x, y in pos.targets]]
    t = np.linspace(0.0, 2 * math.pi / trk.W, 400)
    pts += [trk.desired(float(s)) for s in t]
    return pts


def fd_jacobian(q1: float, q2: float, h: float = 1e-6) -> np.ndarray:
    cols = []
    for d1, d2 in ((h, 0.0), (0.0, h)):
        a = np.array(KIN.fk(q1 + d1, q2 + d2))
        b = np.array(KIN.fk(q1 - d1, q2 - d2))
        cols.append((a - b) / (2 * h))
    return np.column_stack(cols)


def test_jacobian_matches_central_differences_of_fk():
    worst = 0.0
    for q in random_configs(500):
        J = np.array(KIN.jacobian(*q))
        err = np.linalg.norm(J - fd_jacobian(*q)) / np.linalg.norm(J)
        worst = max(worst, err)
    assert worst <= 1e-6


def test_jacobian_is_not_trivially_symmetric():
    """Guards the FD test: J changes with the configuration and has full rank."""
    Js = [np.array(KIN.jacobian(*q)) for q in random_configs(20, seed=1)]
    assert max(np.abs(a - Js[0]).max() for a in Js) > 0.05
    assert min(abs(np.linalg.det(a)) for a in Js) > 0.01


def test_fk_ik_round_trip_in_joint_space():
    for q in random_configs(300, seed=2):
        back = KIN.ik(*KIN.fk(*q))
        assert back == pytest.approx(q, abs=1e-10)


def test_ik_fk_round_trip_in_task_space():
    for p in task_points():
        assert KIN.fk(*KIN.ik(*p)) == pytest.approx(p, abs=1e-12)


def test_pinocchio_closes_the_loop_at_the_closed_form_assembly():
    for q in random_configs(100, seed=3):
        qf = KIN.full_q(*q)
        tip1, tip2 = KIN.branch_tips(qf)
        assert np.linalg.norm(tip1 - tip2) < 1e-12
        assert tip1 == pytest.approx(KIN.fk(*q), abs=1e-12)


def test_newton_closure_on_pinocchio_finds_the_closed_form_elbows():
    for q in random_configs(100, seed=5):
        assert KIN.solve_passive(*q) == pytest.approx(KIN.passive(*q), abs=1e-10)


def test_working_mode_elbows_out_tool_beyond_elbows():
    q1, q2 = KIN.ik(0.0, 0.0)
    (e1x, e1y), (e2x, e2y) = KIN.elbows(q1, q2)
    (b1x, _), (b2x, _) = KIN.base_points()
    assert e1x < b1x < b2x < e2x
    assert e1y < 0.0 and e2y < 0.0  # the tool (0, 0) is beyond both elbows


def test_task_workspace_lies_inside_the_stops_with_margin():
    """Every task point and a 2 cm circle around it is reachable inside the stops."""
    r = 0.02
    for x, y in task_points():
        for a in np.linspace(0.0, 2 * math.pi, 12, endpoint=False):
            p = (x + r * math.cos(a), y + r * math.sin(a))
            assert KIN.within_limits(*KIN.ik(*p)), p


def test_clear_of_singularities_everywhere_inside_the_stops():
    """Elbows >= 18 deg from straight/folded; distal links >= 55 deg from collinear."""
    for q1, q2 in random_configs(2000, seed=4):
        q3, q4 = KIN.passive(q1, q2)
        assert min(abs(math.sin(q3)), abs(math.sin(q4))) >= math.sin(math.radians(18))
        between = (q1 + q3) - (q2 + q4)  # angle between the two distal links
        assert abs(math.sin(between)) >= math.sin(math.radians(55))
        sv = np.linalg.svd(np.array(KIN.jacobian(q1, q2)), compute_uv=False)
        assert sv[1] / sv[0] > 0.25


def test_tool_inertia_at_origin_matches_the_paper():
    lam = KIN.tool_inertia_at(0.0, 0.0)
    assert lam[0, 0] == pytest.approx(3.0, rel=0.10)
    assert lam[1, 1] == pytest.approx(1.3, rel=0.10)
    assert abs(lam[0, 1]) < 1e-9  # symmetric linkage at a symmetric pose
    assert np.allclose(lam, lam.T)


def test_tool_inertia_depends_on_position():
    a = KIN.tool_inertia_at(0.0, 0.0)
    b = KIN.tool_inertia_at(0.2, 0.05)
    assert np.abs(a - b).max() > 0.2
    assert np.all(np.linalg.eigvalsh(b) > 0.0)


def test_tool_inertia_scales_with_motor_inertia():
    light = FiveBarKinematics(replace(CFG, motor_inertia=0.0)).tool_inertia_at(0.0, 0.0)
    heavy = FiveBarKinematics(replace(CFG, motor_inertia=2 * CFG.motor_inertia))
    lam = KIN.tool_inertia_at(0.0, 0.0)
    assert np.allclose(heavy.tool_inertia_at(0.0, 0.0) - lam, lam - light, atol=1e-9)


def test_unreachable_and_unassemblable_raise():
    with pytest.raises(ValueError, match="out of reach"):
        KIN.ik(0.0, 2.0)
    with pytest.raises(ValueError, match="cannot assemble"):
        short = FiveBarKinematics(replace(CFG, distal_length=0.5))
        short.fk(math.pi, 0.0)  # elbows 1.4 m apart > 2 L2 = 1.0 m


@pytest.mark.parametrize(
    "field, value",
    [
        ("proximal_length", 0.0),
        ("distal_length", -1.0),
        ("T", math.nan),
        ("motor_inertia", -0.1),
        ("encoder_resolution", math.inf),
        ("q1_limits", (1.0, 0.5)),
    ],
)
def test_config_rejects_bad_values(field, value):
    with pytest.raises(ValueError, match=field):
        FiveBarConfig(**{field: value})
