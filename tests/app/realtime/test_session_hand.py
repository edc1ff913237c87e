"""The hand as the page drives it: grab, a ~20 Hz pointer, release."""

from __future__ import annotations

import math

import numpy as np
import pytest

from app.realtime.session import Session
from scenes.world import make_world


def _drag(world, pointer, seconds_per_update=0.05):
    """Grab at the tool, then move the pointer along `pointer` at 20 Hz; returns h per step."""
    world.hand.grab(world.device.position())
    n = round(seconds_per_update / world.T)
    hs = []
    for x, y in pointer:
        world.hand.set_target(x, y)
        hs += [s.h for s in world.run(n)]
    return np.array(hs)


def test_force_is_continuous_between_pointer_updates():
    w = make_world("III", "C0")  # no guidance: h alone moves the tool
    pointer = [(0.0025 * i, 0.0) for i in range(1, 21)]  # 5 cm in 1 s, 20 Hz steps
    h = _drag(w, pointer)
    assert np.abs(h).max() > 0.05
    # A 2.5 mm pointer step every 50 ms through the bare grip spring would be
    # a force step of k_g * 2.5 mm; the smoothed hand changes h per sample
    # by a small fraction of that, also at the pointer updates.
    step_force = w.hand.params.stiffness * 0.0025
    jumps = np.abs(np.diff(h, axis=0)).max(axis=1)
    assert jumps.max() < 0.05 * step_force
    assert w.device.position()[0] > 0.03


def test_force_cap_lets_the_user_override_the_guidance():
    w = make_world("III", "C2")
    cap = w.hand.params.force_cap
    h = _drag(w, [(0.2, 0.0)] * 4)  # a far pointer: the grip force saturates
    mags = np.hypot(h[:, 0], h[:, 1])
    assert mags.max() == pytest.approx(cap, rel=1e-6)
    assert mags.max() <= cap + 1e-9
    assert cap > 5 * w.setting.F  # far above the robot's limit


def test_release_gives_zero_force_at_once():
    w = make_world("III", "C2")
    _drag(w, [(0.03, 0.0)] * 4)
    w.hand.release()
    after = w.run(200)
    assert all(s.hx == 0.0 and s.hy == 0.0 for s in after)


def test_non_finite_pointer_is_rejected_and_changes_nothing():
    w = make_world("III", "C2")
    w.hand.grab((0.0, 0.0))
    w.hand.set_target(0.01, 0.0)
    with pytest.raises(ValueError, match="finite"):
        w.hand.set_target(math.nan, 0.0)
    assert w.hand.pointer == (0.01, 0.0)


def test_hand_commands_through_a_session():
    """What the page does on a drag: commands queued, applied before each batch."""
    w = make_world("III", "C0")
    s = Session(w)
    s.advance(0.0)
    s.submit(lambda world: world.hand.grab((0.0, 0.0)))
    bad = s.submit(lambda world: world.hand.set_target(math.inf, 0.0))
    s.submit(lambda world: world.hand.set_target(0.05, 0.0))
    samples = []
    for i in range(1, 41):
        samples += s.advance(0.025 * i)
    assert bad.exception() is not None
    assert max(abs(x.hx) for x in samples) > 0.1
    assert samples[-1].px > 0.02
    s.submit(lambda world: world.hand.release())
    after = s.advance(1.1)
    assert after and all(x.hx == 0.0 and x.hy == 0.0 for x in after)
