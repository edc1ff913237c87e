"""Telemetry recordings read back with rerun's own reader (real rerun, no mocks)."""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import pytest
import rerun as rr

from app.telemetry.recorder import Telemetry
from app.telemetry.schema import SATURATED, SCHEMA_ENTITIES, SIGNALS, TAU, sim_time_ns
from app.telemetry.sinks import open_telemetry
from scenes.sample import FIELDS, Sample, samples_to_array
from tests.support.recordings import SETTINGS, T, duration_type, read_back, series, synthetic


@pytest.fixture
def recording(tmp_path: Path) -> tuple[Path, list[Sample]]:
    path = tmp_path / "session.rrd"
    samples = synthetic(1237)  # not a multiple of the batch size
    with open_telemetry(record=path, settings=SETTINGS, file_flush_rows=200) as tel:
        tel.trials.start(0.1, target=2)
        for s in samples[:700]:
            tel.extend((s,))
        tel.extend(samples[700:])
        tel.trials.end(0.6, {"T": 0.5, "D": 0.0123})
    return path, samples


def test_every_schema_entity_is_on_sim_time_with_exact_values(recording) -> None:
    path, samples = recording
    rows = read_back(path)
    a = samples_to_array(samples)
    expected_ns = sim_time_ns(a[:, 0])
    for entity in SCHEMA_ENTITIES:
        assert entity in rows, f"{entity} missing"
        assert duration_type(path, entity) == "duration[ns]"
        ns, values = series(rows[entity])
        np.testing.assert_array_equal(ns, expected_ns)
        if entity in SIGNALS:
            cols = [FIELDS.index(c) for c in SIGNALS[entity]]
        elif entity == TAU:
            cols = [FIELDS.index("tau1"), FIELDS.index("tau2")]
        else:
            assert entity == SATURATED
            cols = [FIELDS.index("saturated")]
        # exact, bit for bit: same float64 values, no rounding on the way
        assert values.shape == (len(samples), len(cols))
        assert np.array_equal(values, a[:, cols]), entity


def test_sim_time_is_integer_ns_of_the_sample_time() -> None:
    assert sim_time_ns(0.0) == 0
    assert sim_time_ns(1.0 / 1600.0) == 625_000
    assert sim_time_ns(96000 / 1600.0) == 60_000_000_000
    assert sim_time_ns(0.001 * 12345) == 12_345_000_000


def test_settings_are_static_under_session(recording) -> None:
    path, _ = recording
    session = [r for r in read_back(path)["session"] if r["_static"]]
    assert len(session) == 1
    row = session[0]
    for key, value in SETTINGS.items():
        assert row[key] == [value], key
    assert "| K | 60000 |" in row["TextDocument:text"][0]  # the table shown in the viewer


def test_trials_are_marked_with_start_end_and_metrics(recording) -> None:
    path, _ = recording
    rows = read_back(path)
    trials = sorted(rows["trials"], key=lambda r: r["_ns"])
    assert [r["event"] for r in trials] == [["start"], ["end"]]
    assert [r["_ns"] for r in trials] == [100_000_000, 600_000_000]
    assert trials[0]["trial"] == ["1"] and trials[1]["trial"] == ["1"]
    assert trials[0]["target"] == [2]
    assert trials[1]["T"] == [0.5] and trials[1]["D"] == [0.0123]
    assert "trial 1 end" in trials[1]["TextLog:text"][0]
    ns, active = series(rows["trials/active"])
    assert ns.tolist() == [100_000_000, 600_000_000]
    assert active[:, 0].tolist() == [1.0, 0.0]


def test_settings_changed_mid_session_are_recorded_when_they_change(tmp_path: Path) -> None:
    path = tmp_path / "change.rrd"
    with open_telemetry(record=path, settings=SETTINGS) as tel:
        tel.extend(synthetic(400))
        tel.log_settings(SETTINGS, t=0.1)  # nothing changed: nothing logged
        tel.log_settings({**SETTINGS, "K": 30000.0, "setting": "custom"}, t=0.2)
        tel.extend(synthetic(400, t0=400 * T))
    rows = read_back(path)
    static = [r for r in rows["session"] if r["_static"]]
    assert static[0]["K"] == [60000.0]  # the static entry keeps the session's start
    changes = rows["session/changes"]
    assert len(changes) == 1
    assert changes[0]["_ns"] == 200_000_000
    assert changes[0]["K"] == [30000.0]
    assert changes[0]["changed"] == ["K,setting"]
    assert "K 60000 -> 30000" in changes[0]["TextLog:text"][0]
    # the plotted limits: F_tau at each batch end and at the change; no force limit here
    ns, limits = series(rows["limits"])
    assert 200_000_000 in ns
    assert np.all(limits[:, 4:] == [7.0, -7.0]) and np.isnan(limits[:, :4]).all()


def test_point_tool_has_no_tau_entity(tmp_path: Path) -> None:
    path = tmp_path / "point.rrd"
    settings = {**SETTINGS, "device": "B", "controller": "psmc", "F": 1.0, "K": 800.0}
    del settings["F_tau"]
    with open_telemetry(record=path, settings=settings) as tel:
        tel.extend(synthetic(500, tau=False))
    rows = read_back(path)
    assert TAU not in rows
    for entity in (*SIGNALS, SATURATED):
        assert len(series(rows[entity])[0]) == 500
    _, limits = series(rows["limits"])
    assert np.all(limits[:, :4] == [1.0, -1.0, 1.0 / 800.0, -1.0 / 800.0])
    assert np.isnan(limits[:, 4:]).all()


def test_an_array_records_the_same_values_as_samples(tmp_path: Path) -> None:
    samples = synthetic(333)
    a, b = tmp_path / "a.rrd", tmp_path / "b.rrd"
    with open_telemetry(record=a, settings=SETTINGS, file_flush_rows=64) as tel:
        for s in samples:
            tel.extend((s,))
    with open_telemetry(record=b, settings=SETTINGS, file_flush_rows=1000) as tel:
        tel.extend(samples_to_array(samples))
    ra, rb = read_back(a), read_back(b)
    for entity in SCHEMA_ENTITIES:
        na, va = series(ra[entity])
        nb, vb = series(rb[entity])
        assert np.array_equal(na, nb) and np.array_equal(va, vb)


def test_derived_norms_and_workspace_are_decimated_but_exact(recording) -> None:
    path, samples = recording
    rows = read_back(path)
    a = samples_to_array(samples)
    ns, norms = series(rows["derived/norms"])
    idx = np.arange(0, len(a), 4)  # every 4th sample of the session, across batches
    np.testing.assert_array_equal(ns, sim_time_ns(a[idx, 0]))
    f = np.hypot(a[idx, FIELDS.index("fx")], a[idx, FIELDS.index("fy")])
    e = np.hypot(a[idx, FIELDS.index("ex")], a[idx, FIELDS.index("ey")])
    assert np.array_equal(norms, np.column_stack((f, e)))
    pieces = sorted(
        (r for r in rows["workspace/paths"] if not r["_static"]), key=lambda r: r["_ns"]
    )
    assert len(pieces) == 4  # one per batch sent: 3 x 200 appended, then 637 at once
    for name, cols in (("p", [1, 2]), ("p_s", [5, 6]), ("p_d", [3, 4])):
        i = ("p", "p_s", "p_d").index(name)
        strips = [np.array(r["LineStrips2D:strips"][i]) for r in pieces]
        for before, after in zip(strips, strips[1:], strict=False):
            assert np.array_equal(before[-1], after[0])  # each piece joins the previous one
        assert np.allclose(strips[-1][-1], a[-1, cols], rtol=1e-6, atol=1e-12)  # float32
    assert pieces[-1]["_ns"] == sim_time_ns(a[-1, 0])
    (now,) = [r for r in rows["workspace/now"] if r["_ns"] == pieces[-1]["_ns"]]
    assert np.allclose(now["Points2D:positions"], a[-1, [1, 2, 5, 6, 3, 4]].reshape(3, 2))


def test_close_is_idempotent_and_leaves_a_complete_file(tmp_path: Path) -> None:
    path = tmp_path / "closed.rrd"
    tel = open_telemetry(record=path, settings=SETTINGS)
    tel.extend(synthetic(50))  # below the batch size: sent by close()
    tel.close()
    tel.close()
    tel.extend(synthetic(50))  # after close: ignored, no error
    tel.flush()
    assert tel.closed
    reader = rr.chunk.RrdReader(path)
    assert len(reader.recordings()) == 1
    assert reader.store() is not None  # the footer (manifest) was written
    assert len(series(read_back(path)["signals/p"])[0]) == 50


@pytest.mark.parametrize("make", [open_telemetry, Telemetry], ids=["open_telemetry", "Telemetry"])
def test_without_sinks_nothing_is_kept(make) -> None:
    tel = make(settings=SETTINGS)
    assert not tel.enabled
    tel.extend(synthetic(2000))
    tel.extend(samples_to_array(synthetic(100)))
    tel.trials.start(0.0)
    tel.trials.end(0.5, {"T": 0.4})
    tel.close()
    assert tel.buffered == 0


def test_a_flusher_thread_sends_without_the_caller_flushing(tmp_path: Path) -> None:
    path = tmp_path / "thread.rrd"
    tel = open_telemetry(record=path, settings=SETTINGS, flush_interval_s=0.02, file_flush_rows=20)
    try:
        tel.extend(synthetic(30))
        for _ in range(200):
            if tel.buffered == 0:
                break
            time.sleep(0.01)
        assert tel.buffered == 0
    finally:
        tel.close()
    assert len(series(read_back(path)["signals/p"])[0]) == 30


def test_two_sessions_in_one_process_keep_their_own_recordings(tmp_path: Path) -> None:
    a, b = tmp_path / "a.rrd", tmp_path / "b.rrd"
    ta = open_telemetry(record=a, settings=SETTINGS)
    tb = open_telemetry(record=b, settings={**SETTINGS, "setting": "C3"})
    ta.extend(synthetic(100, seed=1))
    tb.extend(synthetic(300, seed=2))
    ta.close()
    tb.close()
    assert len(series(read_back(a)["signals/f"])[0]) == 100
    assert len(series(read_back(b)["signals/f"])[0]) == 300
    assert read_back(b)["session"][0]["setting"] == ["C3"]


def test_invalid_arguments_are_rejected() -> None:
    with pytest.raises(ValueError, match="live"):
        open_telemetry(live="browser")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="flush_rows"):
        open_telemetry(flush_rows=0)
    with pytest.raises(ValueError, match="flush_interval_s"):
        open_telemetry(flush_interval_s=0.0)
    with pytest.raises(ValueError, match="flush_interval_s"):
        Telemetry(flush_interval_s=math.inf)
    tel = open_telemetry()
    with pytest.raises(ValueError, match="shape"):
        tel.extend(np.zeros((3, 4)))


def test_file_every_keeps_every_nth_sample_exactly(tmp_path: Path) -> None:
    path = tmp_path / "thin.rrd"
    samples = synthetic(1001)
    with open_telemetry(record=path, settings=SETTINGS, file_every=4, file_flush_rows=100) as tel:
        for i in range(0, len(samples), 7):  # odd batch sizes: the phase carries over
            tel.extend(samples[i : i + 7])
    a = samples_to_array(samples)[::4]
    ns, p = series(read_back(path)["signals/p"])
    np.testing.assert_array_equal(ns, sim_time_ns(a[:, 0]))
    assert np.array_equal(p, a[:, 1:3])
    with pytest.raises(ValueError, match="file_every"):
        open_telemetry(file_every=0)
