"""Axioms of the laws over random gains and inputs (hypothesis)."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from controllers import PSMC, SaturatedPD, TorqueLimitedPSMC

pos = st.floats(-0.5, 0.5, allow_nan=False)
vec = st.tuples(pos, pos)
gain_K = st.floats(1.0, 1e5)
gain_B = st.floats(0.0, 1e3)
gain_H = st.floats(0.0, 1.0)
limit = st.floats(0.01, 20.0)
period = st.sampled_from([1e-3, 1 / 1600, 1e-2])
path = st.lists(st.tuples(vec, vec), min_size=1, max_size=30)
# Jacobians a few degrees away from singular, like a linkage kept in its workspace
jac = st.tuples(st.floats(0.05, 0.4), st.floats(0.05, 0.4), st.floats(0.3, 2.8)).map(
    lambda a: [[a[0], a[1] * math.cos(a[2])], [0.0, a[1] * math.sin(a[2])]]
)


@settings(max_examples=200, deadline=None)
@given(K=gain_K, B=gain_B, H=gain_H, F=limit, T=period, steps=path)
def test_psmc_force_never_exceeds_F(K, B, H, F, T, steps):
    c = PSMC(K=K, B=B, H=H, F=F, T=T)
    for p_d, p in steps:
        assert np.linalg.norm(c.step(p_d, p)) <= F * (1 + 1e-12)


@settings(max_examples=200, deadline=None)
@given(K=gain_K, B=gain_B, H=gain_H, F=limit, T=period, steps=path)
def test_psmc_proxy_displacement_bounded_by_F_over_K(K, B, H, F, T, steps):
    # e(k) is a convex combination of e(k-1) and f(k)/K, so |e| <= F/K from e(0) = 0
    c = PSMC(K=K, B=B, H=H, F=F, T=T)
    for p_d, p in steps:
        c.step(p_d, p)
        assert np.linalg.norm(c.e) <= F / K * (1 + 1e-12)


@settings(max_examples=200, deadline=None)
@given(K=gain_K, B=gain_B, H=gain_H, F_tau=limit, T=period, J=jac, steps=path)
def test_torque_limited_max_torque_never_exceeds_limit(K, B, H, F_tau, T, J, steps):
    c = TorqueLimitedPSMC(K=K, B=B, H=H, F_tau=F_tau, T=T)
    for p_d, p in steps:
        c.step(p_d, p, J)
        assert np.max(np.abs(c.tau)) <= F_tau * (1 + 1e-12)


@settings(max_examples=200, deadline=None)
@given(K=gain_K, H=gain_H, F=limit, T=period, steps=path)
def test_B_equal_K_H_is_saturated_pd(K, H, F, T, steps):
    psmc = PSMC(K=K, B=K * H, H=H, F=F, T=T)
    pd = SaturatedPD(K=K, H=H, F=F, T=T)
    for p_d, p in steps:
        a, b = psmc.step(p_d, p), pd.step(p_d, p)
        assert np.allclose(a, b, rtol=1e-9, atol=1e-12 * F)


@settings(max_examples=100, deadline=None)
@given(K=gain_K, B=gain_B, H=gain_H, F=limit, T=period, p=vec, n=st.integers(1, 20))
def test_zero_error_and_history_give_zero_force(K, B, H, F, T, p, n):
    c = PSMC(K=K, B=B, H=H, F=F, T=T)
    pd = SaturatedPD(K=K, H=H, F=F, T=T)
    for _ in range(n):
        assert list(c.step(p, p)) == [0.0, 0.0]
        assert list(pd.step(p, p)) == [0.0, 0.0]
    assert list(c.e) == [0.0, 0.0]


@settings(max_examples=100, deadline=None)
@given(B=gain_B, H=st.floats(0.001, 1.0), F=limit, T=period, steps=path)
def test_large_K_tends_to_sliding_mode(B, H, F, T, steps):
    # K -> inf: f -> F sgn(p_d - p + H (grad p_d - grad p) / T), the unit vector of s
    c = PSMC(K=1e12, B=B, H=H, F=F, T=T)
    prev = None
    for p_d, p in steps:
        f = c.step(p_d, p)
        p_d, p = np.asarray(p_d), np.asarray(p)
        g = np.zeros(2) if prev is None else (p_d - prev[0]) - (p - prev[1])
        s = (p_d - p) + H * g / T
        prev = (p_d, p)
        if np.linalg.norm(s) > 1e-6:
            assert np.allclose(f, F * s / np.linalg.norm(s), atol=1e-3 * F)
