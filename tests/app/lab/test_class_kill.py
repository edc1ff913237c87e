"""A kill (SIGKILL) at each step of adding a participant leaves every file of the class's
folder readable and no .rrd without its rows; the next `ClassDir` puts a .rrd that the
kill left in its temp file into place and removes the rest.

A real subprocess adds one participant, then a second one with `os.replace` wrapped so
that the process SIGKILLs itself just before the n-th rename (the .rrd's, trials.csv's,
the plots', tables.txt's, summary.json's), for n = 1, 2, ... until the add goes through.
Real participants of Experiment IV (`run_participant`), rerun's own reader."""

from __future__ import annotations

import json
import os
import pickle
import signal
import subprocess
import sys
from pathlib import Path

import matplotlib.image
import pytest

from app.lab.class_dir import ClassDir, FinishedRun, read_trials
from app.lab.experiment import ParticipantJob, run_participant
from app.lab.safe_files import is_temp
from tests.support.recordings import read_back, series

ROOT = Path(__file__).resolve().parents[3]

KILL_BEFORE_RENAME = """
import os, pickle, signal, sys
from app.lab.class_dir import ClassDir
cd = ClassDir(sys.argv[1], "IV")
first, second = pickle.loads(open(sys.argv[2], "rb").read())
cd.add(first)
n, real, calls = int(sys.argv[3]), os.replace, [0]
def replace(src, dst):
    calls[0] += 1
    if calls[0] == n:
        os.kill(os.getpid(), signal.SIGKILL)
    real(src, dst)
os.replace = replace
cd.add(second)
print(calls[0])
"""


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> Path:
    """Two virtual participants of Experiment IV with their recordings, pickled."""
    done = [run_participant(ParticipantJob("IV", i, 0, practice=False, record=True))
            for i in range(2)]  # fmt: skip
    path = tmp_path_factory.mktemp("runs") / "runs.pickle"
    path.write_bytes(pickle.dumps(
        [FinishedRun("IV", "human", tuple(r.rows), tuple(r.recorded)) for r in done]))  # fmt: skip
    return path


def readable(entry: Path) -> None:
    """Fails unless the class's file reads back whole, as its reader reads it."""
    if entry.name == "trials.csv":
        read_trials(entry)
    elif entry.suffix == ".json":
        json.loads(entry.read_text(encoding="utf-8"))
    elif entry.suffix == ".txt":
        entry.read_text(encoding="utf-8")
    elif entry.suffix == ".png":
        assert matplotlib.image.imread(entry).size > 0
    elif entry.suffix == ".rrd":
        assert series(read_back(entry)["signals/p"])[0].size > 0
    else:
        raise AssertionError(f"{entry.name}: not a class's file")


def test_a_kill_before_any_rename_leaves_every_file_readable_and_no_orphan(tmp_path, runs):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    killed = 0
    for n in range(1, 12):
        folder = tmp_path / f"kill{n}"
        folder.mkdir()
        cmd = [sys.executable, "-c", KILL_BEFORE_RENAME, str(folder), str(runs), str(n)]
        proc = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, timeout=300)
        if proc.returncode == 0:
            assert int(proc.stdout) == n - 1, "every rename of the add was a kill point"
            break
        assert proc.returncode == -signal.SIGKILL, proc.stderr.decode()[-2000:]
        killed += 1
        rows = read_trials(folder / "trials.csv")
        ids = {r["participant"] for r in rows}
        assert len(ids) in (1, 2), f"kill {n}: {len(ids)} participants"
        for pid in ids:
            assert sum(r["participant"] == pid for r in rows) == 6, f"{pid}'s rows not whole"
        for entry in folder.iterdir():
            if entry.name.startswith("."):
                assert entry.name == ".class.lock" or is_temp(entry.name), entry.name
                continue
            readable(entry)
            if entry.suffix == ".rrd":
                assert entry.stem in ids, f"kill {n}: {entry.name} has no rows"
        cd = ClassDir(folder, "IV")  # the next start: the .rrd in place, the temp files gone
        assert not [e.name for e in folder.iterdir() if is_temp(e.name)]
        assert {e.stem for e in folder.glob("*.rrd")} == ids, f"kill {n}"
        assert cd.summary()["participants"] == len(ids)
        assert json.loads((folder / "summary.json").read_text())["participants"] == len(ids)
    else:
        raise AssertionError("the add never went through")
    print(f"\n{killed} kill points, each before a rename of the add")
    assert killed >= 5  # the .rrd, trials.csv, the plot, tables.txt, summary.json
