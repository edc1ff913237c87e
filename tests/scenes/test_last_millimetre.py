"""The last millimetre in real pymunk worlds: the criteria of docs/person.md's "The last
millimetre" that the default person meets (benchmarks/last_millimetre.py runs the whole
protocols at three seeds; these run each criterion's trials on their own)."""

from __future__ import annotations

import math
import statistics

import pytest

from app.lab.experiment import ParticipantJob, run_participant
from scenes.fitts import BAND, index_of_difficulty, trial_time
from scenes.presets import get_experiment


def _unguided(experiment: str, participants: int, seed: int = 0) -> list[tuple]:
    """(row, participant params) of every participant x target under C0, no practice."""
    exp = get_experiment(experiment)
    table = {"C0": exp.settings["C0"]}
    plan = tuple(("main", "C0", t) for t in range(len(exp.geometry.targets)))
    out = []
    for i in range(participants):
        job = ParticipantJob(experiment, i, seed, False, 20.0, False, table, plan)
        res = run_participant(job)
        out += [(row, res.params) for row in res.rows]
    return out


def test_the_papers_eight_participants_finish_every_unguided_reach_on_the_five_bar():
    """Criterion 1 (the reaches of it that need it most): the paper's 8 participants of
    Exp. I x 3 targets, no guidance, against 16-40 N of joint friction: none times out
    at 20 s, and each ends inside the 0.5 mm tolerance with a path at least the way."""
    rows = _unguided("I", get_experiment("I").participants)
    assert len(rows) == 24
    timeouts = [row for row, _ in rows if row["timeout"]]
    assert not timeouts, f"{len(timeouts)} of 24 timed out"
    assert all(row["D"] >= 0.15 - 0.0005 for row, _ in rows)


def test_unguided_reaches_on_the_stylus_take_the_time_of_fitts_law():
    """Criterion 2: Exp. III's 14 participants x 3 targets under C0 take a mean T within
    +-20 % of t_r + MT + 0.5 s (MacKenzie, Sellen & Buxton 1991's stylus, ID 5.67 bits)."""
    geo = get_experiment("III").geometry
    assert index_of_difficulty(0.10, 0.002) == pytest.approx(math.log2(51.0))
    rows = _unguided("III", get_experiment("III").participants)
    reaction = statistics.mean(p["reaction"] for _, p in rows)
    predicted = trial_time(geo, reaction)
    assert predicted == pytest.approx(reaction - 0.055 + 0.204 * math.log2(51.0) + 0.5)
    T = statistics.mean(row["T"] for row, _ in rows if not row["timeout"])
    assert abs(T - predicted) <= BAND * predicted, (T, predicted)


def test_fitts_refuses_what_has_no_width():
    with pytest.raises(ValueError, match="width > 0"):
        index_of_difficulty(0.1, 0.0)
