"""The H sweep (teaching demo): a tiny run writes its table, JSON, CSV and plot."""

from __future__ import annotations

import argparse
import csv
import json

import pytest

from app.cli import sweep as sweep_cli
from app.lab import sweep


def test_H_values_are_log_spaced():
    Hs = sweep.H_values(0.005, 1.0, 9)
    assert Hs[0] == pytest.approx(0.005) and Hs[-1] == pytest.approx(1.0)
    ratios = [b / a for a, b in zip(Hs, Hs[1:], strict=False)]
    assert max(ratios) == pytest.approx(min(ratios))
    with pytest.raises(ValueError, match="H-min"):
        sweep.H_values(0.0, 1.0, 3)


def test_tiny_sweep_writes_its_outputs(tmp_path, capsys):
    import matplotlib.image as mpimg

    parser = argparse.ArgumentParser()
    sweep_cli.add_parser(parser.add_subparsers(dest="command"))
    args = parser.parse_args(
        [
            "sweep",
            "--out",
            str(tmp_path),
            "--participants",
            "1",
            "--points",
            "2",
            "--H-min",
            "0.01",
            "--H-max",
            "0.5",
            "--workers",
            "1",
        ]
    )
    assert sweep_cli.run(args) == 0
    assert "overshoot (mm)" in capsys.readouterr().out
    data = json.loads((tmp_path / "sweep.json").read_text())
    assert [round(r["H_s"], 6) for r in data["rows"]] == [0.01, 0.5]
    for r in data["rows"]:
        assert r["n_positioning"] == 3 and r["n_tracking"] == 1
        assert r["overshoot_mm"] >= 0 and r["T_s"] > 0 and r["D_m"] > 0.09 and r["L"] < -1
    assert len(list(csv.DictReader((tmp_path / "sweep.csv").open()))) == 2
    assert mpimg.imread(tmp_path / "sweep.png").shape[1] > 500


def _args(*argv):
    parser = argparse.ArgumentParser()
    sweep_cli.add_parser(parser.add_subparsers(dest="command"))
    return parser.parse_args(["sweep", *argv])


def test_tiny_map_writes_H_against_arm_stiffness(tmp_path, capsys):
    import matplotlib.image as mpimg

    args = _args(
        "--out", str(tmp_path), "--participants", "1", "--points", "2", "--H-min", "0.01",
        "--H-max", "0.5", "--workers", "1", "--map", "--map-arms", "2", "--feedforward", "off",
    )  # fmt: skip
    assert sweep_cli.run(args) == 0
    out = capsys.readouterr().out
    assert "fastest H per arm" in out
    data = json.loads((tmp_path / "map.json").read_text())
    assert data["feedforward"] is False
    cells = data["rows"]
    assert sorted({round(c["k_a"]) for c in cells}) == [200, 800]
    assert sorted({round(c["H_s"], 6) for c in cells}) == [0.01, 0.5]
    for c in cells:
        assert c["n_positioning"] == 3 and c["T_s"] > 0 and c["D_m"] > 0.09
        assert 0.1 < c["zeta"] < 0.35
    # The soft arm (k_a 200 N/m) and the stiff one (800) differ: the map is not one arm twice.
    soft = [c["D_m"] for c in cells if round(c["k_a"]) == 200]
    stiff = [c["D_m"] for c in cells if round(c["k_a"]) == 800]
    assert soft != stiff
    assert len(list(csv.DictReader((tmp_path / "map.csv").open()))) == 4
    assert mpimg.imread(tmp_path / "map.png").shape[1] > 800


def test_sweep_arm_preset_puts_every_participant_on_it():
    rigid = sweep.run_sweep("B", [0.1], 1, 0, workers=1, arm_choice={"arm": "rigid"})
    drawn = sweep.run_sweep("B", [0.1], 1, 0, workers=1)
    assert rigid[0]["T_s"] != drawn[0]["T_s"]
    with pytest.raises(ValueError, match="arm must be one of"):
        sweep.run_sweep("B", [0.1], 1, 0, workers=1, arm_choice={"arm": "floppy"})
    with pytest.raises(ValueError, match="grip must be"):
        sweep.run_sweep("B", [0.1], 1, 0, workers=1, arm_choice={"grip": 0.0})


def test_the_default_cohort_overshoots_more_at_H_0_01_than_at_0_1_on_device_B():
    """The H lesson survives the effort-following arm (docs/person.md, "The arm", criterion 3):
    the sweep's cohort (6 participants, seed 0) on device B, the default arm model."""
    rows = sweep.run_sweep("B", [0.01, 0.1], 6, 0, workers=2)
    over = {round(r["H_s"], 6): r["overshoot_mm"] for r in rows}
    assert over[0.01] > 2 * over[0.1]
