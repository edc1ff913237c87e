"""Each law against numbers written down from the paper's equations by hand."""

from __future__ import annotations

import numpy as np
import pytest

from controllers import PSMC, NoGuidance, SaturatedPD, TorqueLimitedPSMC

T = 0.01  # a round T keeps the hand arithmetic short


def test_psmc_two_steps_unsaturated_x():
    # K=100, B=2, H=0.1, F=10, T=0.01; p_d = (0.01, 0), p = (0, 0), then p = (0.001, 0).
    c = PSMC(K=100.0, B=2.0, H=0.1, F=10.0, T=T)
    # k=0: no history, s = 0.01. f* = ((2 + 1) * 0.01 + (10 - 2) * 0) / 0.11 = 0.2727...
    f = c.step([0.01, 0.0], [0.0, 0.0])
    assert f == pytest.approx([0.03 / 0.11, 0.0], abs=1e-15)
    # e = (2*0 + 0.01 * f) / (2 + 1) = f / 300
    assert c.e == pytest.approx([0.03 / 0.11 / 300.0, 0.0], abs=1e-15)
    e0 = 0.03 / 0.11 / 300.0
    # k=1: p = 0.001: s = (0.01 - 0.001) + 0.1 * (0 - 0.001) / 0.01 = 0.009 - 0.01 = -0.001
    f = c.step([0.01, 0.0], [0.001, 0.0])
    f1 = (3.0 * -0.001 + 8.0 * e0) / 0.11
    assert f == pytest.approx([f1, 0.0], abs=1e-15)
    assert c.e == pytest.approx([(2.0 * e0 + 0.01 * f1) / 3.0, 0.0], abs=1e-15)


def test_psmc_saturates_along_the_direction():
    # K=1000, B=0, H=0.1, F=1, T=0.01, p_d = (0.3, 0.4), p = 0:
    # s = (0.3, 0.4), f* = (10 * s + 100 * 0) / 0.11 = (27.27, 36.36): |f*| > 1
    # f = (0.6, 0.8) (unit vector of s), e = 0.01 f / 10 = (6e-4, 8e-4)
    c = PSMC(K=1000.0, B=0.0, H=0.1, F=1.0, T=T)
    f = c.step([0.3, 0.4], [0.0, 0.0])
    assert f == pytest.approx([0.6, 0.8], abs=1e-15)
    assert c.saturated
    assert c.e == pytest.approx([6e-4, 8e-4], abs=1e-15)
    # k=1, p unchanged, p_d unchanged: s = (0.3, 0.4) again,
    # f* = (10 s + (100 - 0) e) / 0.11, still saturated along (0.6, 0.8) nearly
    f = c.step([0.3, 0.4], [0.0, 0.0])
    fs = (10 * np.array([0.3, 0.4]) + 100 * np.array([6e-4, 8e-4])) / 0.11
    assert f == pytest.approx(fs / np.linalg.norm(fs), abs=1e-15)


def test_saturated_pd_hand_computed():
    # K=50, H=0.2, F=2, T=0.01. k=0: f* = 50 * (0.01, -0.02) = (0.5, -1.0)
    c = SaturatedPD(K=50.0, H=0.2, F=2.0, T=T)
    assert c.step([0.01, -0.02], [0.0, 0.0]) == pytest.approx([0.5, -1.0], abs=1e-15)
    # k=1: p moves (0.001, 0): s = (0.009, -0.02) + 0.2 * (-0.001, 0) / 0.01 = (-0.011, -0.02)
    # f* = (-0.55, -1.0)
    assert c.step([0.01, -0.02], [0.001, 0.0]) == pytest.approx([-0.55, -1.0], abs=1e-14)
    # k=2: p_d jumps by (0.1, 0): s = (0.109, -0.02) + 20 * (0.1, 0) = (2.109, -0.02)
    # f* = (105.45, -1.0), |f*| > 2 -> 2 f*/|f*|
    f = c.step([0.11, -0.02], [0.001, 0.0])
    fs = np.array([105.45, -1.0])
    assert f == pytest.approx(2 * fs / np.hypot(*fs), abs=1e-12)
    assert c.saturated


def test_torque_limited_psmc_hand_computed():
    # K=1000, B=10, H=0.1, F_tau=0.5, T=0.01, J = [[0.2, 0], [0, 0.1]]
    # k=0: s = (0.02, 0.01), f* = ((10 + 10) s + 0) / 0.11 = (3.6364, 1.8182)
    # tau* = J^T f* = (0.72727, 0.18182); max 0.72727 > 0.5 -> tau = 0.5/0.72727 tau*
    #      = (0.5, 0.125); f = J^-T tau = (2.5, 1.25); e = (0.01 f) / 20 = (1.25e-3, 6.25e-4)
    J = [[0.2, 0.0], [0.0, 0.1]]
    c = TorqueLimitedPSMC(K=1000.0, B=10.0, H=0.1, F_tau=0.5, T=T)
    f = c.step([0.02, 0.01], [0.0, 0.0], J)
    assert c.tau == pytest.approx([0.5, 0.125], abs=1e-14)
    assert f == pytest.approx([2.5, 1.25], abs=1e-13)
    assert c.e == pytest.approx([1.25e-3, 6.25e-4], abs=1e-15)
    assert c.saturated


def test_torque_limited_with_a_full_jacobian():
    # J = [[1, 2], [3, 4]], det = -2; f* small enough not to saturate:
    # K=100, B=0, H=0, T=0.01: s = p_d - p = (0.001, 0), f* = (1 * s) / 0.01 = (0.1, 0)
    # tau = J^T f* = (0.1, 0.2); f = J^-T tau = f* = (0.1, 0)
    c = TorqueLimitedPSMC(K=100.0, B=0.0, H=0.0, F_tau=10.0, T=T)
    f = c.step([0.001, 0.0], [0.0, 0.0], [[1.0, 2.0], [3.0, 4.0]])
    assert c.tau == pytest.approx([0.1, 0.2], abs=1e-14)
    assert f == pytest.approx([0.1, 0.0], abs=1e-14)
    assert not c.saturated


def test_no_guidance_is_zero():
    c = NoGuidance(T=T)
    assert list(c.step([1.0, 1.0], [0.0, 0.0])) == [0.0, 0.0]
    assert list(c.e) == [0.0, 0.0]


def test_reset_clears_proxy_and_history():
    c = PSMC(K=100.0, B=2.0, H=0.1, F=10.0, T=T)
    first = c.step([0.01, 0.0], [0.0, 0.0])
    c.step([0.02, 0.0], [0.005, 0.0])
    c.reset()
    assert list(c.e) == [0.0, 0.0]
    assert c.step([0.01, 0.0], [0.0, 0.0]) == pytest.approx(first, abs=0)
