"""The person who can work the five-bar: effort stiffness and the learned friction, in
real pymunk worlds (the criteria of docs/person.md's "The arm" that hold; see its table)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from scenes.arm import LEARNED_SPEED, PAGE_ARMS, arm_preset
from scenes.scripted import drag_share
from scenes.world import make_world

DRAG = 0.05  # m
DIRECTIONS = [(1, 0), (-1, 0), (0, 1), (0, -1)]


def _page_drag(arm, direction) -> float:
    """Device A, no guidance (C0): the pointer moves 5 cm in 0.25 s at the page's 20 Hz
    and holds; the share of the 5 cm the tool has come 1 s after the move began."""
    dx, dy = direction
    return drag_share(make_world("I", "C0"), arm, DRAG * dx, DRAG * dy)


@pytest.mark.parametrize("direction", DIRECTIONS)
def test_a_5cm_pointer_move_takes_the_device_A_tool_most_of_the_way_within_a_second(direction):
    """Criterion 2: the page's arm of device A works the 16-40 N of joint friction."""
    arm = arm_preset(PAGE_ARMS["A"], "A")
    assert _page_drag(arm, direction) > 0.5


@pytest.mark.parametrize("direction", DIRECTIONS)
def test_the_resting_arm_cannot_and_stiffening_alone_does_not_get_most_of_the_way(direction):
    """The candidates that fail criterion 2 (docs/person.md): the resting arm of main, and the
    arm that stiffens with its effort but has not learned the handle."""
    base = arm_preset(PAGE_ARMS["A"], "A")
    resting = replace(base, effort_stiffness=0.0, learned_friction=0.0)
    stiffening = replace(base, learned_friction=0.0)
    shares = _page_drag(resting, direction), _page_drag(stiffening, direction)
    assert shares[0] < 0.5 and shares[1] < 0.5
    assert shares[1] >= shares[0] - 1e-6  # stiffening helps a little, never hurts


def test_the_arm_stiffens_as_it_pushes_the_sticky_handle():
    """Pushing the five-bar through its friction, the arm's stiffness rises with |h| and
    falls back to rest when it lets go (real pymunk)."""
    w = make_world("I", "C0")
    arm = w.hand.params
    x0, y0 = w.task.home
    w.hand.grab((x0, y0))
    w.hand.set_target(x0 + DRAG, y0)
    ks, hs = [], []
    for _ in range(round(0.5 / w.T)):
        s = w.step()
        ks.append(w.hand.impedance[0])
        hs.append(math.hypot(s.hx, s.hy))
    assert max(hs) > 20.0  # the five-bar's friction needs tens of newtons
    k_peak = max(ks)
    assert k_peak > arm.stiffness + 100.0
    effort = w.hand.state.effort
    assert w.hand.impedance == pytest.approx(arm.impedance(effort))
    w.hand.release()
    w.step()
    assert w.hand.impedance == (arm.stiffness, arm.damping)


def test_friction_force_is_the_five_bars_joint_friction_along_the_motion():
    """J^T f = each joint's friction torque in the sense it turns, in full above v_s;
    zero at rest; half at half the speed (a joint turning slowly enough)."""
    w = make_world("I", "C0")
    dev = w.device
    J = np.array(dev.jacobian())
    t1, t2 = dev.friction_torques()
    # A tool velocity that turns joint 1 forward and joint 2 backward, fast.
    qdot = np.array([1.0, -1.0])
    v = J @ qdot
    f = np.array(dev.friction_force(*v, LEARNED_SPEED))
    assert J.T @ f == pytest.approx([t1, -t2], rel=1e-9)
    assert dev.friction_force(0.0, 0.0, LEARNED_SPEED) == (0.0, 0.0)
    slow = v / np.linalg.norm(v) * 1e-4 * LEARNED_SPEED  # far below v_s: a small share
    tau_slow = J.T @ np.array(dev.friction_force(*slow, LEARNED_SPEED))
    assert np.all(np.abs(tau_slow) < 1e-3 * np.array([t1, t2]))
    assert np.all(np.abs(tau_slow) > 0.0)


def test_friction_force_of_the_point_tool_is_its_coulomb_force():
    w = make_world("III", "C0")
    dev = w.device
    fc = dev.config.friction
    assert math.hypot(*dev.friction_force(0.3, 0.4, LEARNED_SPEED)) == pytest.approx(fc)
    fx, fy = dev.friction_force(0.3 * LEARNED_SPEED / 2, 0.0, LEARNED_SPEED)
    assert (fx, fy) == pytest.approx((0.15 * fc, 0.0))
    assert dev.friction_force(0.0, 0.0, LEARNED_SPEED) == (0.0, 0.0)


def test_a_never_learned_handle_gets_no_learned_force():
    """learned_friction 0: the arm adds nothing; 1: the device's friction force."""
    from scenes.arm import learned_load

    w = make_world("I", "C0")
    w.hand.grab(w.task.home)
    w.hand.set_target(w.task.home[0] + DRAG, w.task.home[1])
    w.run(100)  # the equilibrium point moves
    s = w.hand.state
    full = learned_load(w.hand.params, s, w.device.friction_force)
    assert math.hypot(*full) > 10.0
    none = learned_load(replace(w.hand.params, learned_friction=0.0), s, w.device.friction_force)
    assert none == (0.0, 0.0)
    assert learned_load(w.hand.params, s._replace(gripping=False), w.device.friction_force) == (
        0.0,
        0.0,
    )
