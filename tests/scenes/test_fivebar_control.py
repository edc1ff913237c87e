"""Device A under torque-limited PSMC (eq. 16): torque limit, friction, chatter."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers import TorqueLimitedPSMC
from scenes.fivebar import FiveBar
from scenes.presets import EXPERIMENTS

F_TAU = 7.0  # N m, the device A table
GAINS = {"C2": dict(K=60000.0, B=210.0, H=0.1), "PD": dict(K=60000.0, B=6000.0, H=0.1)}


def hand(dev, target, K=3000.0, B=150.0, cap=60.0):
    (x, y), (vx, vy) = dev.position(), dev.velocity()
    hx, hy = K * (target[0] - x) - B * vx, K * (target[1] - y) - B * vy
    n = math.hypot(hx, hy)
    return (hx * cap / n, hy * cap / n) if n > cap else (hx, hy)


def guided_run(setting: str, seconds: float, desired, hand_target, p0):
    """Run TL-PSMC on the five-bar; returns (tau samples, tool samples, device)."""
    dev = FiveBar(T=0.001, p=p0)
    ctl = TorqueLimitedPSMC(F_tau=F_TAU, T=dev.T, **GAINS[setting])
    taus, tools = [], []
    for k in range(int(round(seconds / dev.T))):
        t = k * dev.T
        p_d = desired(t)
        ctl.step(p_d, dev.measured_position(), dev.jacobian())
        tau = (float(ctl.tau[0]), float(ctl.tau[1]))
        h = hand(dev, hand_target(t)) if hand_target is not None else (0.0, 0.0)
        dev.step(0.0, 0.0, *h, tau)
        taus.append(tau)
        tools.append(dev.position())
    return np.array(taus), np.array(tools), dev


def test_torque_limit_holds_at_every_sample_of_a_long_guided_run():
    """Two laps of Experiment II, hand lagging the red dot by 0.15 s, plus 12 s more."""
    geo = EXPERIMENTS["II"].geometry
    lag = 0.15
    taus, tools, dev = guided_run(
        "C2",
        20.0,
        desired=lambda t: geo.desired(t % geo.duration),
        hand_target=lambda t: geo.desired((t - lag) % geo.duration),
        p0=geo.start,
    )
    assert np.abs(taus).max() <= F_TAU * (1.0 + 1e-12)
    saturated = np.isclose(np.abs(taus).max(axis=1), F_TAU, rtol=1e-9)
    assert saturated.mean() > 0.1  # the limit was really in play
    assert (~saturated).any()
    x, y = tools[:, 0], tools[:, 1]
    assert x.max() > 0.2 and x.min() < -0.2 and y.max() > 0.05 and y.min() < -0.17
    assert dev.closure_error() < 50e-6


def test_guidance_alone_hardly_moves_the_tool():
    """F_tau = 7 N m is below the joint friction: without the human nothing moves."""
    target = EXPERIMENTS["I"].geometry.targets[0]
    start = EXPERIMENTS["I"].geometry.centre
    taus, tools, _ = guided_run("C2", 3.0, lambda t: target, None, start)
    assert np.abs(taus).max() == pytest.approx(F_TAU)  # pushing as hard as allowed
    assert np.linalg.norm(tools - np.array(start), axis=1).max() < 1e-4


def test_guidance_helps_the_human_break_friction():
    """A hand pull too weak alone (below breakaway) moves the tool with guidance."""
    geo = EXPERIMENTS["I"].geometry
    start, target = geo.centre, geo.targets[0]
    weak = lambda t: (start[0], start[1] + 0.004)  # noqa: E731  3000 N/m * 4 mm = 12 N
    _, alone, _ = guided_run("C2", 1.0, lambda t: start, weak, start)
    _, helped, _ = guided_run("C2", 1.0, lambda t: target, weak, start)
    assert np.abs(alone[-1] - start).max() < 1e-4
    assert helped[-1][1] - start[1] > 0.002


def test_plain_pd_setting_chatters_near_the_target_with_quantized_encoders():
    """B = K H amplifies the encoder steps: far more torque switching than PSMC."""
    centre = EXPERIMENTS["I"].geometry.centre

    def wobble(t):  # the hand jiggles the tool about the target: +-15 mm, 1 Hz
        return (centre[0] + 0.015 * math.sin(2 * math.pi * t), centre[1])

    switching = {}
    for name in ("C2", "PD"):
        taus, _, _ = guided_run(name, 2.0, lambda t: centre, wobble, centre)
        switching[name] = np.abs(np.diff(taus, axis=0)).sum() / 2.0  # N m per s
    assert switching["PD"] > 5.0 * switching["C2"]
