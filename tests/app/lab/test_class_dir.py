"""A class's folder: rows per finished participant, the summary as `experiment` makes it,
two servers on one folder, a signal at any moment, the folder checks, the recordings.

Real participants (`run_participant`), real files in tmp_path, rerun's own reader."""

from __future__ import annotations

import csv
import json
import logging
import multiprocessing
import os
import pickle
import re
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from app.lab.class_dir import (
    CLASS_FIELDS,
    ClassDir,
    ClassDirError,
    FinishedRun,
    check_class_dir,
    read_trials,
)
from app.lab.experiment import ParticipantJob, run_participant
from app.lab.outputs import write_csv
from app.lab.safe_files import is_temp
from app.lab.stats import SETTINGS, format_tables, summarize
from app.lab.trial_row import CSV_FIELDS
from scenes.presets import COMPARISONS
from tests.support.recordings import read_back, series
from tests.support.waiting import until

ROOT = Path(__file__).resolve().parents[3]
ID = re.compile(r"^p[0-9a-f]{8}$")
SMALL_RRD = 3_000_000  # bytes: a few trials per recording, quick to write and read


@pytest.fixture(scope="module")
def results():
    """Three virtual participants of Experiment III, the first with its practice block."""
    return [
        run_participant(ParticipantJob("III", i, 0, practice=i == 0, record=True)) for i in range(3)
    ]


def finished(result, kind: str = "human", record: bool = False) -> FinishedRun:
    return FinishedRun("III", kind, tuple(result.rows), tuple(result.recorded) if record else ())


def csv_rows(folder: Path) -> tuple[list[str], list[dict]]:
    """(header, rows as text) of folder/trials.csv, read with the csv module only."""
    with (folder / "trials.csv").open(newline="") as fh:
        reader = csv.reader(fh)
        header = next(reader)
        return header, [dict(zip(header, cells, strict=True)) for cells in reader]


def blocks(rows: list[dict]) -> list[str]:
    """The participant ids in the order their rows come; fails if one's rows are split."""
    order: list[str] = []
    for r in rows:
        if not order or order[-1] != r["participant"]:
            assert r["participant"] not in order, f"{r['participant']}'s rows are interleaved"
            order.append(r["participant"])
    return order


def expected_summary(pairs: list[tuple[str, object]]) -> dict:
    """`summarize` as `experiment` calls it, over (id, result) of humans: main trials."""
    rows = [dict(r, participant=pid) for pid, res in pairs for r in res.rows]
    main = [r for r in rows if r["block"] == "main"]
    return summarize("III", "positioning", main, len(pairs), None, COMPARISONS, SETTINGS)


def as_json(value) -> object:
    return json.loads(json.dumps(value))


# -- rows and summary -------------------------------------------------------------------


def test_each_participant_adds_their_rows_under_a_random_id(tmp_path, results):
    cd = ClassDir(tmp_path)
    assert (cd.path, cd.experiment) == (tmp_path, "III")
    assert cd.counts() == {"human": 0, "virtual": 0} and cd.summary() is None
    assert not (tmp_path / "trials.csv").exists()
    kinds = ["human", "virtual", "human", "human"]
    runs = [results[0], results[1], results[2], results[2]]  # the same run twice: two ids
    ids = [cd.add(finished(res, kind)) for res, kind in zip(runs, kinds, strict=True)]
    assert all(ID.match(pid) for pid in ids) and len(set(ids)) == 4

    header, rows = csv_rows(tmp_path)
    assert tuple(header) == CLASS_FIELDS == (*CSV_FIELDS, "kind")
    assert blocks(rows) == ids
    for pid, res, kind in zip(ids, runs, kinds, strict=True):
        mine = [r for r in rows if r["participant"] == pid]
        assert len(mine) == len(res.rows) and {r["kind"] for r in mine} == {kind}
    assert len(rows) == 36 + 3 * 18  # the first with its practice block
    # Read back, every cell has the type and the value it went in with (floats exactly).
    want = [dict(r, participant=pid, kind=k) for pid, res, k in zip(ids, runs, kinds, strict=True)
            for r in res.rows]  # fmt: skip
    assert read_trials(tmp_path / "trials.csv") == want
    assert cd.rows() == want
    assert cd.counts() == {"human": 3, "virtual": 1}
    assert ClassDir(tmp_path).counts() == {"human": 3, "virtual": 1}  # another server


def test_summary_json_is_summarize_over_the_humans_main_trials(tmp_path, results):
    import matplotlib.image as mpimg

    cd = ClassDir(tmp_path)
    humans = [(cd.add(finished(results[0])), results[0])]
    virtual = (cd.add(finished(results[1], "virtual")), results[1])
    humans.append((cd.add(finished(results[2])), results[2]))

    want = expected_summary(humans)
    assert want["participants"] == 2 and want["seed"] is None
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    assert list(on_disk) == ["experiment", "participants", "seed", "settings", "tests"]
    assert on_disk == as_json(want)
    assert cd.summary() == want
    everyone = expected_summary([humans[0], virtual, humans[1]])
    assert cd.summary(include_virtual=True) == everyone and everyone["participants"] == 3
    assert everyone != want
    tables = (tmp_path / "tables.txt").read_text()
    assert format_tables(want, "positioning") in tables
    for m in ("T", "D"):
        img = mpimg.imread(tmp_path / f"{m}.png")
        assert img.shape[0] > 100 and img.shape[1] > 100


def test_virtual_participants_alone_make_no_class_summary(tmp_path, results):
    cd = ClassDir(tmp_path)
    pid = cd.add(finished(results[1], "virtual"))
    assert cd.summary() is None
    assert cd.summary(include_virtual=True) == expected_summary([(pid, results[1])])
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    assert on_disk["participants"] == 0 and on_disk["settings"]["C2"]["n"] == 0
    assert not (tmp_path / "T.png").exists()  # plots once a person has finished


def test_submit_writes_on_the_writer_thread_and_close_finishes_it(tmp_path, results, caplog):
    cd = ClassDir(tmp_path)
    futures = [cd.submit(finished(res)) for res in results]
    bad = cd.submit(FinishedRun("IV", "human", tuple(results[0].rows)))
    cd.close()
    assert all(f.done() for f in futures)
    ids = [f.result() for f in futures]
    assert blocks(csv_rows(tmp_path)[1]) == ids
    with pytest.raises(ClassDirError, match="is experiment III; a run of experiment 'IV'"):
        bad.result()
    assert "a participant was not saved" in caplog.text
    late = cd.submit(finished(results[0]))  # after close: refused, never raised at the caller
    with pytest.raises(ClassDirError, match="closed"):
        late.result(timeout=5)
    assert len(blocks(csv_rows(tmp_path)[1])) == 3


# -- what is refused ------------------------------------------------------------------------


def test_a_trials_csv_with_other_columns_is_refused_and_left_byte_for_byte(tmp_path, results):
    write_csv(tmp_path / "trials.csv", results[1].rows, CSV_FIELDS)  # an experiment's, no kind
    before = (tmp_path / "trials.csv").read_bytes()
    for attempt in (lambda: check_class_dir(tmp_path), lambda: ClassDir(tmp_path)):
        with pytest.raises(ClassDirError, match="not a class's .*refused, left as it is") as e:
            attempt()
        assert "\n" not in str(e.value)
    assert (tmp_path / "trials.csv").read_bytes() == before

    # Changed under a running class (another program rewrote it): the next add refuses.
    other = tmp_path / "other"
    other.mkdir()
    cd = ClassDir(other)
    cd.add(finished(results[0]))
    (other / "trials.csv").write_bytes(before)
    with pytest.raises(ClassDirError, match="refused, left as it is"):
        cd.add(finished(results[1]))
    assert (other / "trials.csv").read_bytes() == before


def test_a_class_is_one_experiment(tmp_path, results):
    assert check_class_dir(tmp_path) == (tmp_path, "III")  # an empty folder: the default
    assert check_class_dir(tmp_path, "IV") == (tmp_path, "IV")
    with pytest.raises(ClassDirError, match="must be one of I, II, III, IV, got 'V'"):
        check_class_dir(tmp_path, "V")
    cd = ClassDir(tmp_path)
    cd.add(finished(results[0]))
    assert check_class_dir(tmp_path, "III") == (tmp_path, "III")
    with pytest.raises(ClassDirError, match="a class of experiment III, not IV"):
        check_class_dir(tmp_path, "IV")
    before = (tmp_path / "trials.csv").read_bytes()
    with pytest.raises(ClassDirError, match="kind must be one of human, virtual, got 'robot'"):
        cd.add(finished(results[1], "robot"))
    with pytest.raises(ClassDirError, match="a run of experiment 'IV' is refused"):
        cd.add(FinishedRun("IV", "human", tuple(results[1].rows)))
    row = dict(results[1].rows[0])
    del row["T"]
    with pytest.raises(ClassDirError, match="trial row 0 lacks T"):
        cd.add(FinishedRun("III", "human", (row,)))
    row = dict(results[1].rows[0], timeout=0)
    with pytest.raises(ClassDirError, match="timeout '0' is not True or False"):
        cd.add(FinishedRun("III", "human", (row,)))
    assert (tmp_path / "trials.csv").read_bytes() == before

    mixed = tmp_path / "mixed"
    mixed.mkdir()
    text = before.decode().splitlines(keepends=True)
    (mixed / "trials.csv").write_text(text[0] + text[1] + text[2].replace("III,", "IV,", 1))
    with pytest.raises(ClassDirError, match="holds experiments III, IV: a class is one"):
        check_class_dir(mixed)


def _writes_as_root(folder: Path) -> bool:
    """Whether a file can be made in folder anyway (root ignores the mode)."""
    probe = folder / "probe"
    try:
        probe.write_text("")
    except OSError:
        return False
    probe.unlink()
    return True


def test_a_missing_file_or_read_only_folder_is_one_line(tmp_path):
    with pytest.raises(ClassDirError, match="does not exist") as e:
        check_class_dir(tmp_path / "missing")
    assert "\n" not in str(e.value)
    (tmp_path / "file").write_text("x")
    with pytest.raises(ClassDirError, match="is not a folder"):
        check_class_dir(tmp_path / "file")
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o555)
    try:
        # root writes in a read-only folder; nobody writes in /proc's folders
        where = "/proc/1" if _writes_as_root(locked) else locked
        with pytest.raises(ClassDirError, match="is not writable"):
            check_class_dir(where)
    finally:
        locked.chmod(0o755)


def test_serve_class_refuses_a_bad_folder_with_exit_2_and_one_line(tmp_path):
    (tmp_path / "file").write_text("x")
    for where, why in (
        (tmp_path / "missing", "does not exist"),
        (tmp_path / "file", "not a folder"),
    ):
        line = _serve_refuses(where)  # one line, not argparse's usage first
        assert str(where) in line and why in line


def _serve_refuses(folder: Path, *more: str) -> str:
    """serve --class folder's one line on stderr (exit 2, nothing served, no hang)."""
    r = subprocess.run(
        [sys.executable, "-m", "app", "serve", "--class", str(folder), "--port", "0",
         "--rerun", "off", "--workers", "1", *more],
        capture_output=True, text=True, timeout=60, cwd=ROOT, env=_env(),
    )  # fmt: skip
    assert r.returncode == 2, r.stderr
    assert "haptic-guide: open" not in r.stdout
    (line,) = r.stderr.splitlines()  # one line, no traceback
    assert line.startswith("haptic-guide serve: error: ")
    return line


def test_bad_class_files_are_one_line_and_exit_2_never_a_traceback_or_a_hang(tmp_path):
    header = ",".join(CLASS_FIELDS) + "\n"
    cases = {
        "long": (lambda t: t.write_text(header + "x" * 200_000 + "\n"), "field limit (131072)"),
        "fifo": (os.mkfifo, "is a FIFO"),
        "dir": (Path.mkdir, "is a folder"),
    }
    for name, (make, why) in cases.items():
        folder = tmp_path / name
        folder.mkdir()
        make(folder / "trials.csv")
        with pytest.raises(ClassDirError, match=re.escape(why)) as e:
            check_class_dir(folder)
        assert "\n" not in str(e.value)
        line = _serve_refuses(folder)
        assert why in line and str(folder / "trials.csv") in line, line
    fifo = tmp_path / "fifo-summary"
    fifo.mkdir()
    os.mkfifo(fifo / "summary.json")
    assert "summary.json is a FIFO" in _serve_refuses(fifo)


def test_a_dangling_lock_symlink_is_refused_and_its_target_never_made(tmp_path):
    folder, target = tmp_path / "class", tmp_path / "elsewhere" / "lock"
    folder.mkdir()
    (tmp_path / "elsewhere").mkdir()
    (folder / ".class.lock").symlink_to(target)
    with pytest.raises(ClassDirError, match="is a symlink: refused"):
        ClassDir(folder)
    line = _serve_refuses(folder)
    assert str(folder / ".class.lock") in line and "symlink" in line
    assert not target.exists() and not os.listdir(tmp_path / "elsewhere")


def test_a_trials_csv_with_a_utf8_bom_is_accepted(tmp_path, results):
    with ClassDir(tmp_path) as cd:
        first = cd.add(finished(results[0]))
    trials = tmp_path / "trials.csv"
    trials.write_bytes(b"\xef\xbb\xbf" + trials.read_bytes())  # as a spreadsheet saves it
    assert check_class_dir(tmp_path) == (tmp_path, "III")
    with ClassDir(tmp_path) as cd:
        assert {r["participant"] for r in cd.rows()} == {first}
        second = cd.add(finished(results[1]))
        assert {r["participant"] for r in cd.rows()} == {first, second}
        assert cd.counts() == {"human": 2, "virtual": 0}
    header, _ = csv_rows(tmp_path)
    assert header == list(CLASS_FIELDS)


def test_serve_refuses_a_class_of_another_experiment_with_exit_2(tmp_path, results):
    with ClassDir(tmp_path) as cd:
        cd.add(finished(results[0]))
    before = (tmp_path / "trials.csv").read_bytes()
    assert _serve_refuses(tmp_path, "--class-experiment", "IV") == (
        f"haptic-guide serve: error: {tmp_path / 'trials.csv'} is a class of experiment III, "
        "not IV (another folder for experiment IV)"
    )
    assert (tmp_path / "trials.csv").read_bytes() == before


# -- two servers, and a signal at any moment --------------------------------------------


def _add_many(folder: str, runs: list, start, ids) -> None:
    """A second process: wait for the other, then add every run (spawned: module level)."""
    cd = ClassDir(folder, max_recording_bytes=SMALL_RRD)
    start.wait(60)
    ids.put([cd.add(run) for run in runs])


def test_two_processes_on_one_folder_never_interleave(tmp_path, results):
    ctx = multiprocessing.get_context("spawn")
    start, queue = ctx.Barrier(2), ctx.Queue()
    runs = [finished(results[i % 3], record=i == 0) for i in range(5)]
    procs = [ctx.Process(target=_add_many, args=(str(tmp_path), runs, start, queue))
             for _ in range(2)]  # fmt: skip
    for proc in procs:
        proc.start()
    try:
        ids = [pid for _ in procs for pid in queue.get(timeout=300)]
    finally:
        for proc in procs:
            proc.join(30)
    assert [proc.exitcode for proc in procs] == [0, 0]
    assert len(set(ids)) == 10
    header, rows = csv_rows(tmp_path)
    assert tuple(header) == CLASS_FIELDS
    order = blocks(rows)
    assert sorted(order) == sorted(ids)
    sizes = {pid: sum(r["participant"] == pid for r in rows) for pid in order}
    assert sorted(sizes.values()) == sorted(len(run.rows) for run in runs * 2)
    cd = ClassDir(tmp_path)
    assert cd.counts() == {"human": 10, "virtual": 0}
    assert json.loads((tmp_path / "summary.json").read_text()) == as_json(cd.summary())
    assert cd.summary()["participants"] == 10


ADD_FOREVER = """
import pickle, sys
from app.lab.class_dir import ClassDir
cd = ClassDir(sys.argv[1], max_recording_bytes=int(sys.argv[3]))
runs = pickle.loads(open(sys.argv[2], "rb").read())
while True:
    for run in runs:
        cd.add(run)
"""


def _env() -> dict:
    return dict(os.environ, PYTHONPATH=str(ROOT))


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL], ids=["SIGTERM", "SIGKILL"])
def test_a_signal_at_any_moment_leaves_every_file_whole(tmp_path, results, sig):
    folder = tmp_path / "class"
    folder.mkdir()
    runs = [finished(results[0], record=True), finished(results[1], "virtual", record=True)]
    (tmp_path / "runs.pickle").write_bytes(pickle.dumps(runs))
    sizes = {"human": len(results[0].rows), "virtual": len(results[1].rows)}
    proc = subprocess.Popen(
        [sys.executable, "-c", ADD_FOREVER, str(folder), str(tmp_path / "runs.pickle"),
         str(SMALL_RRD)], cwd=ROOT, env=_env(), stderr=subprocess.PIPE,
    )  # fmt: skip
    try:
        until(lambda: _participants(folder) >= 3 or proc.poll() is not None, 120, "3 participants")
        assert proc.poll() is None, proc.stderr.read().decode()
        proc.send_signal(sig)
        proc.wait(30)
    finally:
        proc.kill()
        proc.wait()
    assert proc.returncode == -sig

    rows = read_trials(folder / "trials.csv")  # the header is right, every cell parses
    order = blocks(rows)
    assert len(order) >= 3
    for pid in order:
        mine = [r for r in rows if r["participant"] == pid]
        assert len(mine) == sizes[mine[0]["kind"]], f"{pid} is not whole"
    data = {"trials.csv", "summary.json", "tables.txt", "T.png", "D.png"}
    for entry in folder.iterdir():
        if entry.name.startswith("."):
            assert entry.name == ".class.lock" or is_temp(entry.name), entry.name
            continue
        assert entry.name in data or entry.suffix == ".rrd", entry.name
        if entry.suffix == ".rrd":
            assert ID.match(entry.stem)
            assert series(read_back(entry)["signals/p"])[0].size > 0  # whole: it reads back
    for entry in folder.glob("*.rrd"):
        assert entry.stem in order, f"{entry.name} has no rows"  # renamed after its rows
    for pid in order:  # each .rrd is in place, or whole in its temp file (put in place below)
        assert (folder / f"{pid}.rrd").exists() or list(folder.glob(f".{pid}.rrd.*.tmp"))
    summary = json.loads((folder / "summary.json").read_text())
    humans = [pid for pid in order if next(r for r in rows if r["participant"] == pid)["kind"]
              == "human"]  # fmt: skip
    # The summary is of every human, or of all but the last (the signal came in between).
    n = summary["participants"]
    assert n in (len(humans), len(humans) - 1)
    assert summary == as_json(expected_summary([(pid, results[0]) for pid in humans[:n]]))

    cd = ClassDir(folder)  # the next start tidies and catches up
    assert not [e.name for e in folder.iterdir() if is_temp(e.name)]
    for pid in order:
        assert series(read_back(folder / f"{pid}.rrd")["signals/p"])[0].size > 0
    assert json.loads((folder / "summary.json").read_text()) == as_json(cd.summary())
    assert cd.summary()["participants"] == len(humans)


def _take_virtual(folder: str, n: int, start, out) -> None:
    """A second process: wait for the other, then number n virtual participants."""
    cd = ClassDir(folder)
    start.wait(60)
    out.put([cd.next_virtual() for _ in range(n)])


def test_virtual_participants_are_numbered_per_folder_across_processes_and_restarts(tmp_path):
    ctx = multiprocessing.get_context("spawn")
    start, queue = ctx.Barrier(2), ctx.Queue()
    procs = [ctx.Process(target=_take_virtual, args=(str(tmp_path), 20, start, queue))
             for _ in range(2)]  # fmt: skip
    for proc in procs:
        proc.start()
    taken = [queue.get(timeout=120) for _ in procs]
    for proc in procs:
        proc.join(60)
    assert sorted(taken[0] + taken[1]) == list(range(40))  # no two the same, none skipped
    assert all(t == sorted(t) for t in taken)  # each in the order it took them
    with ClassDir(tmp_path) as cd:  # a restart on the same folder counts on
        assert cd.next_virtual() == 40
    (tmp_path / ".virtual").write_text("many\n")
    with pytest.raises(ClassDirError, match=r"\.virtual holds 'many', not the count"):
        check_class_dir(tmp_path)


def test_a_class_from_before_the_count_numbers_on_from_its_virtual_participants(tmp_path, results):
    with ClassDir(tmp_path) as cd:
        for r in results[:2]:
            cd.add(finished(r, kind="virtual"))
    assert not (tmp_path / ".virtual").exists()  # as a class made before the count
    with ClassDir(tmp_path) as cd:
        assert [cd.next_virtual(), cd.next_virtual()] == [2, 3]


def _participants(folder: Path) -> int:
    try:
        return len({r["participant"] for r in read_trials(folder / "trials.csv")})
    except ClassDirError:  # not there yet
        return 0


# -- recordings -----------------------------------------------------------------------------


def test_a_participants_recording_reads_back_with_its_measured_trials(tmp_path, results):
    res = results[0]
    cd = ClassDir(tmp_path)
    pid = cd.add(finished(res, record=True))
    rows = read_back(tmp_path / f"{pid}.rrd")
    marks = [r for r in rows["trials"] if not r["_static"]]
    starts = [r for r in marks if r["event"] == ["start"]]
    ends = [r for r in marks if r["event"] == ["end"]]
    assert len(starts) == len(ends) == len(res.recorded) == 18
    assert [r["setting"][0] for r in starts] == [rec[0] for rec in res.recorded]
    t_ns, _ = series(rows["signals/p"])
    assert len(t_ns) == sum(len(rec[4]) for rec in res.recorded)
    first, last = res.recorded[0][4][0, 0], res.recorded[-1][4][-1, 0]
    assert t_ns[0] == pytest.approx(first * 1e9, abs=1e3)
    assert t_ns[-1] == pytest.approx(last * 1e9, abs=1e3)


def test_a_recording_stops_within_its_cap_and_says_how_many_trials_it_kept(
    tmp_path, results, caplog
):
    res = results[1]
    cd = ClassDir(tmp_path, max_recording_bytes=SMALL_RRD)
    with caplog.at_level(logging.WARNING, logger="app.lab.class_dir"):
        pid = cd.add(finished(res, record=True))
    path = tmp_path / f"{pid}.rrd"
    assert path.stat().st_size <= SMALL_RRD
    starts = [r for r in read_back(path)["trials"] if r["event"] == ["start"]]
    assert 1 <= len(starts) < len(res.recorded)
    line = [r.getMessage() for r in caplog.records if "keeps" in r.getMessage()]
    assert line == [f"class III: {pid}.rrd keeps {len(starts)} of 18 trials (the 3 MB cap "
                    "per recording)"]  # fmt: skip
    assert len(read_trials(tmp_path / "trials.csv")) == len(res.rows)  # every trial's row
