"""`Telemetry.blind`: while on, the live stream gets nothing (samples, settings, limits,
trial marks) and the file everything; turned off, the live stream is told the
settings as they are then. The live stream read by rerun's own client connected
before (`rerun <grpc url> --save`), both files read back with rerun's reader."""

from __future__ import annotations

import numpy as np

from app.telemetry.sinks import open_telemetry
from scenes.sample import samples_to_array
from tests.support.live_viewer import live_entities, live_rows, saving_live
from tests.support.recordings import SETTINGS, T, read_back, series, synthetic
from tests.support.waiting import until

N = 800  # samples per part: before, during, after, 0.5 s each at 1600 Hz


def live_p(live) -> np.ndarray:
    """The times of the live client's signals/p so far (none while it is unreadable)."""
    return series(live_rows(live).get("signals/p", []))[0]


def test_a_blind_telemetry_sends_the_live_stream_nothing(tmp_path):
    live, path = tmp_path / "live.rrd", tmp_path / "file.rrd"
    tel = open_telemetry(record=path, live="grpc", settings=SETTINGS, flush_rows=100)
    parts = [samples_to_array(synthetic(N, t0=k * N * T, seed=k)) for k in range(3)]
    secret = {**SETTINGS, "setting": "C4", "H": 0.25}
    with saving_live(tel.grpc_uri, live):
        until(lambda: "session" in live_entities(live), 30, "the live client connected")
        tel.extend(parts[0])
        tel.flush()
        tel.blind(True)
        tel.log_settings(secret, t=parts[1][0, 0])
        tel.trials.start(parts[1][0, 0], trial=1, setting="C4")
        tel.extend(parts[1])
        tel.trials.end(parts[1][-1, 0], trial=1, metrics={"L": -2.0})
        tel.log_settings(SETTINGS, t=parts[2][0, 0])  # back as before: nothing to tell live
        tel.blind(False)
        tel.extend(parts[2])
        tel.flush()
        until(lambda: len(live_p(live)) >= 2 * N, 30, "live samples")
    tel.close()

    seen, kept = read_back(live), read_back(path)
    lo, hi = int(parts[1][0, 0] * 1e9) - 1, int(parts[1][-1, 0] * 1e9) + 1
    ns = series(kept["signals/p"])[0]
    assert len(ns) == 3 * N and ((ns >= lo) & (ns <= hi)).sum() == N  # the file: all of it
    assert {r["setting"][0] for r in kept["session/changes"]} == {"C4", "C2"}
    marks = sorted((r for r in kept["trials"] if r.get("event")), key=lambda r: r["_ns"])
    assert [r["event"] for r in marks] == [["start"], ["end"]]  # chunks come in any order
    for entity, rows in seen.items():  # live: nothing at all in the blind part
        times = np.array([r["_ns"] for r in rows if not r["_static"]], dtype=np.int64)
        assert not ((times >= lo) & (times <= hi)).any(), entity
    assert len(series(seen["signals/p"])[0]) == 2 * N
    assert "session/changes" not in seen and not [r for r in seen.get("trials", [])
                                                  if not r["_static"]]  # fmt: skip
    assert [r["setting"] for r in seen["session"]] == [["C2"]]


def test_turned_off_the_live_stream_is_told_the_settings_now(tmp_path):
    live, path = tmp_path / "live.rrd", tmp_path / "file.rrd"
    tel = open_telemetry(record=path, live="grpc", settings=SETTINGS, flush_rows=100)
    a = samples_to_array(synthetic(N))
    with saving_live(tel.grpc_uri, live):
        until(lambda: "session" in live_entities(live), 30, "the live client connected")
        tel.blind(True)
        tel.extend(a[: N // 2])
        tel.log_settings({**SETTINGS, "setting": "C0", "K": 0.0})
        tel.blind(False)
        tel.extend(a[N // 2 :])
        tel.flush()
        until(lambda: "session/changes" in live_entities(live), 30, "the change told live")
    tel.close()
    changes = read_back(live)["session/changes"]
    assert [r["setting"] for r in changes] == [["C0"]]
    assert changes[0]["_ns"] >= int(a[N // 2 - 1, 0] * 1e9) - 1  # at the newest sample then
