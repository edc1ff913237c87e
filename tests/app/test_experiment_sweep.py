"""The H sweep (teaching demo): a tiny run writes its table, JSON, CSV and plot."""

from __future__ import annotations

import argparse
import csv
import json

import pytest

from app import sweep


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
    sweep.add_parser(parser.add_subparsers(dest="command"))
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
    assert sweep.run(args) == 0
    assert "overshoot (mm)" in capsys.readouterr().out
    data = json.loads((tmp_path / "sweep.json").read_text())
    assert [round(r["H_s"], 6) for r in data["rows"]] == [0.01, 0.5]
    for r in data["rows"]:
        assert r["n_positioning"] == 3 and r["n_tracking"] == 1
        assert r["overshoot_mm"] >= 0 and r["T_s"] > 0 and r["D_m"] > 0.09 and r["L"] < -1
    assert len(list(csv.DictReader((tmp_path / "sweep.csv").open()))) == 2
    assert mpimg.imread(tmp_path / "sweep.png").shape[1] > 500
