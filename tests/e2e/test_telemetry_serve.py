"""`serve --record`: start the real server, open a real browser tab, SIGINT, read the file.

`serve` runs one worker per core by default: the tab's samples are in the file of
the worker it landed on (`record_path`), which /stats.json names.
"""

from __future__ import annotations

import signal
from pathlib import Path

import numpy as np
import pytest

from app.telemetry.schema import SATURATED, SIGNALS
from app.web.workers.worker import record_path
from tests.support.recordings import read_back, series
from tests.support.serving import serving
from tests.support.waiting import until
from tests.support.workers import front_port, stats

pytestmark = pytest.mark.browser

RECORDED_S = 1.0  # sim time the tab's session has stepped before SIGINT, s


def _stepping_tab(port: int) -> dict | None:
    """The worker whose one session has stepped RECORDED_S of sim time, if any."""
    for w in stats(port)["workers"]:
        if any(s["sim_time"] > RECORDED_S for s in w["sessions"]):
            return w
    return None


def test_serve_record_survives_sigint_with_a_complete_file(browser, tmp_path: Path) -> None:
    path = tmp_path / "serve.rrd"
    with serving("--port", "0", "--record", str(path), timeout=120) as (proc, line):
        port = front_port(line)
        browser.open(line.split()[2])
        # Not a fixed wait: the tab's session says it has stepped (however loaded the machine).
        w = until(lambda: _stepping_tab(port), 120, f"{RECORDED_S} s of the tab's session")
        proc.send_signal(signal.SIGINT)
        out = proc.communicate(timeout=60)[0]
        assert proc.returncode == 0, out
    recorded = record_path(path, w["worker"])  # serve.rrd for worker 1, serve-wk.rrd for k
    assert sorted(tmp_path.glob("serve*.rrd")) == [recorded], out
    rows = read_back(recorded)  # readable to the end: the file was closed cleanly
    ns, p = series(rows["signals/p"])
    assert len(ns) > RECORDED_S * 1600  # at 1600 Hz
    assert np.all(np.diff(ns) > 0)
    for entity in (*SIGNALS, SATURATED):
        assert np.array_equal(series(rows[entity])[0], ns), entity
    assert rows["session"][0]["_static"]
