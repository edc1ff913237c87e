"""A class's runs in progress (DIR/.running: their trial, never their setting) and a new
class (the files into a dated sub-folder, nothing deleted, refused while a run is on),
with real files; and serve's --teacher-token checks (one line, exit 2)."""

from __future__ import annotations

import datetime as dt
import json
import os
import subprocess
import sys
import time

import pytest

from app.lab.class_dir import ClassBusy, ClassDir, FinishedRun
from app.lab.class_progress import RUNNING, STALE_S, Progress, ProgressFile, progress_of, running
from app.lab.experiment import ParticipantJob, run_participant
from app.realtime.protocol import ProtocolView
from tests.app.lab.test_class_dir import _serve_refuses


def _view(status="running", trial=4):
    return ProtocolView(serial=1, status=status, kind="human", experiment="III", trial=trial,
                        trials=36, block="practice")  # fmt: skip


def test_a_running_tab_says_its_trial_and_nothing_else_and_goes_when_it_ends(tmp_path):
    tab = ProgressFile(tmp_path)
    tab.show(progress_of(_view()))
    (entry,) = (tmp_path / RUNNING).iterdir()
    data = json.loads(entry.read_text())
    assert data == {"pid": os.getpid(), "kind": "human", "trial": 4, "trials": 36,
                    "block": "practice"}  # fmt: skip
    assert running(tmp_path) == [Progress("human", 4, 36, "practice")]
    tab.show(progress_of(_view(trial=5)))
    assert running(tmp_path) == [Progress("human", 5, 36, "practice")]
    other = ProgressFile(tmp_path)
    other.show(Progress("virtual", 9, 36, "main"))
    assert [p.trial for p in running(tmp_path)] == [9, 5]  # most advanced first
    tab.show(progress_of(_view(status="done")))  # over: its file goes
    assert running(tmp_path) == [Progress("virtual", 9, 36, "main")]
    other.close()
    assert running(tmp_path) == [] and list((tmp_path / RUNNING).iterdir()) == []


def test_files_of_dead_processes_stale_or_broken_ones_are_not_counted_and_go(tmp_path):
    gone = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)  # fmt: skip
    folder = tmp_path / RUNNING
    folder.mkdir()
    alive = {"pid": os.getpid(), "kind": "human", "trial": 2, "trials": 36, "block": "main"}
    (folder / "dead.json").write_text(json.dumps({**alive, "pid": int(gone.stdout)}))
    (folder / "broken.json").write_text("{not json")
    (folder / "stale.json").write_text(json.dumps(alive))
    old = time.time() - STALE_S - 5
    os.utime(folder / "stale.json", (old, old))
    (folder / "live.json").write_text(json.dumps(alive))
    assert running(tmp_path) == [Progress("human", 2, 36, "main")]
    assert sorted(p.name for p in folder.iterdir()) == ["live.json"]


@pytest.fixture(scope="module")
def rows():
    return tuple(run_participant(ParticipantJob("III", 0, 0, practice=False)).rows)


def test_a_new_class_moves_every_file_into_a_dated_folder_and_deletes_nothing(tmp_path, rows):
    cd = ClassDir(tmp_path)
    cd.add(FinishedRun("III", "human", rows))
    cd.next_virtual()  # .virtual: the class's count
    (tmp_path / "older").mkdir()  # a sub-folder stays where it is
    files = {p.name: p.read_bytes() for p in tmp_path.iterdir()
             if p.is_file() and p.name != ".class.lock"}  # fmt: skip
    assert {"trials.csv", "summary.json", "tables.txt", "T.png", "D.png", ".virtual"} <= set(files)
    now = dt.datetime(2026, 12, 20, 9, 5, 7)
    assert cd.new_class(now) == "class-20261220-090507"
    moved = tmp_path / "class-20261220-090507"
    assert {p.name: p.read_bytes() for p in moved.iterdir()} == files
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        ".class.lock", "class-20261220-090507", "older"]  # fmt: skip
    assert cd.summary() is None and cd.rows() == [] and cd.counts() == {"human": 0, "virtual": 0}
    assert cd.next_virtual() == 0  # the new class counts its own
    cd.add(FinishedRun("III", "human", rows))  # the new class takes participants
    assert cd.counts()["human"] == 1
    assert cd.new_class(now) == "class-20261220-090507-2"  # the same second: another name
    cd.close()


def test_no_new_class_while_a_participant_runs(tmp_path, rows):
    cd = ClassDir(tmp_path)
    cd.add(FinishedRun("III", "human", rows))
    tab = ProgressFile(tmp_path)
    tab.show(Progress("human", 3, 36, "practice"))
    with pytest.raises(ClassBusy, match="1 running the protocol"):
        cd.new_class()
    assert (tmp_path / "trials.csv").exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith("class-")]
    tab.close()
    assert cd.new_class().startswith("class-")
    cd.close()


def test_teacher_token_flags_are_checked_in_one_line_with_exit_2(tmp_path):
    assert "needs --class DIR" in _serve_refuses_no_class("--teacher-token", "abc")
    line = _serve_refuses(tmp_path, "--token", "same", "--teacher-token", "same")
    assert "--teacher-token must differ from --token" in line
    line = _serve_refuses(tmp_path, "--teacher-token", "a b&c")
    assert "letters, digits, - and _" in line and "'a b&c'" in line


def _serve_refuses_no_class(*more: str) -> str:
    from tests.app.lab.test_class_dir import ROOT, _env

    r = subprocess.run([sys.executable, "-m", "app", "serve", "--port", "0", "--rerun", "off",
                        "--workers", "1", *more], capture_output=True, text=True, timeout=60,
                       cwd=ROOT, env=_env())  # fmt: skip
    assert r.returncode == 2 and "haptic-guide: open" not in r.stdout
    (line,) = r.stderr.splitlines()
    return line


def test_serve_beyond_loopback_prints_the_students_link_and_the_teachers_own(tmp_path):
    import urllib.parse

    from tests.support.net import non_loopback_address
    from tests.support.serving import serving

    address = non_loopback_address()
    assert address is not None  # this machine has a network address to share
    with serving("--host", "0.0.0.0", "--port", "0", "--workers", "1", "--rerun", "off",
                 "--class", str(tmp_path)) as (proc, line):  # fmt: skip
        lines = [line] + [proc.stdout.readline() for _ in range(3)]
    students = next(x for x in lines if "the students' link:" in x).split()[-1]
    teacher = next(x for x in lines if "the class (" in x).split()[-1]
    s, t = urllib.parse.urlsplit(students), urllib.parse.urlsplit(teacher)
    assert s.hostname == address == t.hostname and s.port == t.port and t.path == "/class"
    tokens = [urllib.parse.parse_qs(u.query)["token"][0] for u in (s, t)]
    assert all(tokens) and tokens[0] != tokens[1]  # the teacher's is not the students'


def test_a_finished_run_counts_as_taking_part_until_it_is_written(tmp_path, rows):
    from app.lab.class_files import LOCK
    from app.lab.safe_files import exclusive
    from tests.support.waiting import until

    cd = ClassDir(tmp_path)
    with exclusive(tmp_path / LOCK):  # another server writing: this run waits for the lock
        future = cd.submit(FinishedRun("III", "human", rows))
        n = len(rows)
        assert running(tmp_path) == [Progress("human", n, n, "saving")]
        with pytest.raises(ClassBusy):
            cd.new_class()  # in this process too (its lock is held here: the test's)
        assert not future.done()
    assert future.result(timeout=30).startswith("p")
    until(lambda: running(tmp_path) == [], 10, "the marker gone once written")
    assert cd.counts()["human"] == 1
    cd.close()
