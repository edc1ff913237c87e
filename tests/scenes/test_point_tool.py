"""Real pymunk physics of the point tool: Coulomb friction, acceleration, stopping."""

from __future__ import annotations

import pytest

from scenes.point_tool import PointTool, PointToolConfig, quantize

T = 1 / 1600


def test_push_below_friction_does_not_move():
    d = PointTool(PointToolConfig(mass=0.2, friction=0.05, T=T))
    for _ in range(1600):
        d.step(0.03, 0.035, 0.0, 0.0)  # |push| = 0.046 N < 0.05 N
    assert d.position() == (0.0, 0.0)
    assert d.velocity() == (0.0, 0.0)


def test_push_above_friction_accelerates_at_push_minus_friction_over_mass():
    d = PointTool(PointToolConfig(mass=0.2, friction=0.05, T=T))
    n = 800
    for _ in range(n):
        d.step(0.06, 0.0, 0.04, 0.08)  # robot + human = (0.1, 0.08) N
    push = (0.1**2 + 0.08**2) ** 0.5
    a = (push - 0.05) / 0.2
    vx, vy = d.velocity()
    assert (vx**2 + vy**2) ** 0.5 == pytest.approx(a * n * T, rel=1e-9)
    assert vy / vx == pytest.approx(0.8, rel=1e-9)  # along the push


def test_sliding_tool_stops_when_theory_says():
    m, Fc, v0 = 0.3, 0.06, 0.2
    d = PointTool(PointToolConfig(mass=m, friction=Fc, T=T))
    d.body.velocity = (v0, 0.0)
    d._read()
    t_stop = m * v0 / Fc  # 1.0 s
    x_stop = v0 * t_stop / 2  # 0.1 m
    k = 0
    while d.velocity()[0] > 0.0:
        d.step(0.0, 0.0, 0.0, 0.0)
        k += 1
        assert k < 10_000
    assert k * T == pytest.approx(t_stop, abs=2 * T)
    assert d.position()[0] == pytest.approx(x_stop, abs=v0 * T)
    x = d.position()
    for _ in range(100):
        d.step(0.0, 0.0, 0.0, 0.0)
    assert d.position() == x  # and stays stopped


def test_viscous_damping_slows_the_tool():
    d = PointTool(PointToolConfig(mass=0.2, friction=0.0, damping=2.0, T=T))
    for _ in range(3200):  # 2 s, time constant m / c = 0.1 s
        d.step(0.1, 0.0, 0.0, 0.0)
    assert d.velocity()[0] == pytest.approx(0.1 / 2.0, rel=1e-3)  # terminal F / c


def test_encoder_quantization():
    assert quantize(0.00012, 5e-5) == pytest.approx(1e-4)
    assert quantize(-0.00013, 5e-5) == pytest.approx(-1.5e-4)
    d = PointTool(PointToolConfig(quantization=1e-4, T=T))
    d.reset((0.01234, -0.00051))
    assert d.measured_position() == pytest.approx((0.0123, -0.0005))
    assert d.position() == (0.01234, -0.00051)


@pytest.mark.parametrize("field", ["mass", "friction", "damping", "quantization", "T"])
def test_bad_config_is_named(field):
    with pytest.raises(ValueError, match=f"^{field} must be"):
        PointToolConfig(**{field: -1.0})


def test_fast_path_is_bit_identical_to_the_public_api():
    runs = []
    for fast in (True, False):
        d = PointTool(PointToolConfig(mass=0.2, friction=0.05, damping=0.5, T=T), fast=fast)
        trace = []
        for k in range(3000):
            push = 0.2 if (k // 400) % 2 == 0 else -0.15
            d.step(push, 0.3 * push, 0.01 * (k % 7), 0.0)
            trace.append((*d.position(), *d.velocity()))
        runs.append(trace)
    assert runs[0] == runs[1]
    assert max(abs(x) for x, *_ in runs[0]) > 0.01  # it really moved
