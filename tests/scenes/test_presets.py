"""The paper's tables as data."""

from __future__ import annotations

import pytest

from scenes.presets import COMPARISONS, EXPERIMENTS, SETTING_NAMES, get_setting


@pytest.mark.parametrize(
    ("device", "exp", "name", "H", "K", "B"),
    [
        ("A", "I", "C1", 0.5, 60000.0, 210.0),
        ("A", "II", "C3", 0.01, 60000.0, 210.0),
        ("A", "I", "C5", 0.1, 600.0, 210.0),
        ("A", "I", "PD", 0.1, 60000.0, 6000.0),
        ("B", "III", "C2", 0.1, 800.0, 0.0),
        ("B", "IV", "C2", 0.1, 400.0, 0.0),
        ("B", "IV", "C4", 0.1, 80.0, 0.0),
        ("B", "III", "C5", 0.1, 8.0, 0.0),
        ("B", "III", "PD", 0.1, 800.0, 80.0),
    ],
)
def test_table_values(device, exp, name, H, K, B):
    s = get_setting(device, name, exp)
    assert (s.H, s.K, s.B) == (H, K, B)
    if device == "A":
        assert (s.controller, s.F_tau, s.T) == ("tl_psmc", 7.0, 1e-3)
    else:
        assert (s.controller, s.F, s.T) == ("psmc", 1.0, 1 / 1600)


def test_plain_pd_is_B_equal_K_H():
    for exp in EXPERIMENTS.values():
        s = exp.settings["PD"]
        assert pytest.approx(s.K * s.H) == s.B


def test_every_experiment_has_every_setting_and_c0_is_off():
    for exp in EXPERIMENTS.values():
        assert set(exp.settings) == set(SETTING_NAMES)
        assert exp.settings["C0"].controller == "none"
    assert [e.participants for e in EXPERIMENTS.values()] == [8, 8, 14, 19]
    assert len(COMPARISONS) == 6


def test_geometry_of_experiments_i_and_iii():
    for name, radius in (("I", 0.15), ("III", 0.10)):
        g = EXPERIMENTS[name].geometry
        cx, cy = g.centre
        for x, y in g.targets:
            assert ((x - cx) ** 2 + (y - cy) ** 2) ** 0.5 == pytest.approx(radius)
        (x0, y0), (x1, y1) = g.targets[:2]
        assert ((x1 - x0) ** 2 + (y1 - y0) ** 2) ** 0.5 == pytest.approx(radius * 3**0.5)


def test_unknown_names_are_clear():
    with pytest.raises(ValueError, match="unknown setting 'C9'"):
        get_setting("B", "C9")
    with pytest.raises(ValueError, match="devices are"):
        get_setting("Z", "C2")
    with pytest.raises(ValueError, match="uses device B"):
        get_setting("A", "C2", "III")


def test_experiment_for_device_and_task():
    from scenes.presets import DEFAULT_EXPERIMENT, experiment_for

    assert [
        experiment_for(d, t)
        for d, t in (
            ("A", "positioning"),
            ("A", "tracking"),
            ("B", "positioning"),
            ("B", "tracking"),
            ("B", "free"),
        )
    ] == ["I", "II", "III", "IV", "III"]
    assert DEFAULT_EXPERIMENT == {"A": "I", "B": "III"}
    with pytest.raises(ValueError, match="no experiment for device 'Z'"):
        experiment_for("Z", "tracking")
