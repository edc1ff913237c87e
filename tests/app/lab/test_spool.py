"""A running participant's samples on disk: the spool keeps a few hundred in memory,
gives back exactly what was appended, and leaves no file behind; a protocol run in a
class's folder spools there while it runs and hands on the very samples at the end."""

from __future__ import annotations

import gc

import numpy as np

from app.lab.safe_files import is_temp
from app.lab.spool import CHUNK_ROWS, ROW_BYTES, Spool
from app.realtime import protocol
from app.realtime.world_view import build_world
from scenes.sample import samples_to_array
from tests.support.recordings import synthetic


def test_what_is_appended_comes_back_and_only_a_chunk_stays_in_memory(tmp_path):
    samples = synthetic(3 * CHUNK_ROWS + 7)
    spool = Spool(tmp_path)
    assert is_temp(spool.path.name) and spool.path.parent == tmp_path
    for s in samples:
        spool.append(s)
        assert len(spool._buf) < CHUNK_ROWS  # the rest is on disk
    assert spool.rows == len(samples)
    assert spool.path.stat().st_size == 3 * CHUNK_ROWS * ROW_BYTES
    a = spool.view(10, len(samples))
    assert np.array_equal(a, samples_to_array(samples[10:]), equal_nan=True)
    assert not a.flags.writeable
    spool.truncate(100)
    assert spool.rows == 100
    spool.append(samples[-1])  # written over row 100
    b = spool.view(0, 101)
    assert np.array_equal(b, samples_to_array(samples[:100] + samples[-1:]), equal_nan=True)
    spool.close()
    assert list(tmp_path.iterdir()) == []
    assert np.array_equal(b[-1], samples_to_array(samples[-1:])[0], equal_nan=True)  # readable
    assert spool.view(0, 10).shape == (0, samples_to_array(samples).shape[1])


def test_a_spool_dropped_unclosed_removes_its_file(tmp_path):
    spool = Spool(tmp_path)
    for s in synthetic(CHUNK_ROWS):
        spool.append(s)
    assert len(list(tmp_path.iterdir())) == 1
    del spool
    gc.collect()
    assert list(tmp_path.iterdir()) == []


def test_a_run_spools_in_the_folder_and_hands_on_its_samples(tmp_path):
    world = build_world("B", "tracking", "C2")
    run = protocol.start(world, kind="virtual", index=0, practice=False, spool_dir=tmp_path)
    seen, tap_sizes = set(), []
    while run.status == "running":
        world.step()
        if world.tap is not None:
            tap_sizes.append(len(world.tap._buf))
            seen |= {e.name for e in tmp_path.iterdir()}
    assert run.status == "done" and len(run.recorded) == 6
    assert len(seen) == 1 and is_temp(seen.pop())  # one hidden temp file while it ran
    assert list(tmp_path.iterdir()) == []  # removed at the end
    assert max(tap_sizes) < CHUNK_ROWS
    for _setting, t0, _t1, _metrics, array in run.recorded:
        assert array.shape[0] > 0 and t0 <= array[-1, 0] + 1e-9
    # The same samples as the run of the same participant without a folder to spool in.
    again = build_world("B", "tracking", "C2")
    other = protocol.start(again, kind="virtual", index=0, practice=False)
    while other.status == "running":
        again.step()
    assert other.rows == run.rows
    for a, b in zip(run.recorded, other.recorded, strict=True):
        assert a[:4] == b[:4] and np.array_equal(a[4], b[4], equal_nan=True)


def test_a_folder_that_cannot_take_the_spool_loses_nothing(tmp_path, caplog):
    world = build_world("B", "tracking", "C2")
    run = protocol.start(world, kind="virtual", practice=False, spool_dir=tmp_path / "gone")
    while run.status == "running":
        world.step()
    assert run.status == "done" and len(run.recorded) == 6
    assert all(len(r[4]) > 0 for r in run.recorded)
    assert "system's temp folder" in caplog.text
