"""`serve --workers 2` end to end: the real command, real headless Chromium tabs, real .rrd.

Two tabs opened one right after the other through the one URL land on different
workers (different ports) and both run; SIGTERM on the parent closes both
recordings cleanly. A worker killed with SIGKILL is reported, the other serves on,
and the tab that was on it reconnects to the restarted worker with a note.
"""

from __future__ import annotations

import os
import signal
import urllib.parse

import numpy as np
import pytest

from tests.support.browser import drag, node_xy, wait_for, wait_ready, world_xy
from tests.support.recordings import read_back, series
from tests.support.serving import serving
from tests.support.workers import collect_output, front_port, stats, worker

pytestmark = pytest.mark.browser

NODES = ["/ws/tool/grab", "/ws/tool"]


def _port_of(page) -> int:
    return int(urllib.parse.urlsplit(page.url).port)


def _two_tabs(browser, url: str):
    """Two tabs opened right after each other through the front; both ready."""
    page1 = browser.open(url)
    page2 = browser.open(url)
    for page in (page1, page2):
        wait_ready(page, NODES)
    return page1, page2


def _stepping(port: int, on_port: int, more_than: float = 0.5) -> dict:
    """The worker's one tab, once its session has stepped `more_than` s of sim time."""

    def tab():
        tabs = worker(port, on_port=on_port)["sessions"]
        return tabs and tabs[0]["sim_time"] > more_than and tabs[0]

    return wait_for(tab, 30, f"a session stepping on port {on_port}", every=0.25)


def test_two_tabs_land_on_two_workers_both_run_and_sigterm_closes_both_recordings(
    browser, tmp_path
):
    record = tmp_path / "run.rrd"
    args = ("--workers", "2", "--port", "0", "--record", str(record), "--rerun", "web")
    with serving(*args, timeout=120) as (proc, line):
        port = front_port(line)
        page1, page2 = _two_tabs(browser, line.split()[2])
        p1, p2 = _port_of(page1), _port_of(page2)
        assert p1 != p2 and port not in (p1, p2)  # two workers, neither is the front
        assert {p1, p2} == {w["port"] for w in stats(port)["workers"]}
        for page, goal_x in ((page1, 0.04), (page2, -0.04)):  # each tool dragged 4 cm
            page.bring_to_front()
            drag(page, node_xy(page, "/ws/tool/grab"), world_xy(page, goal_x, 0.0, 0.0015),
                 hold=0.3)  # fmt: skip
        links = []
        for page in (page1, page2):  # each worker's own rerun viewer, linked from its tab
            link = page.get_by_role("link", name="Live plots in rerun")
            link.wait_for(timeout=60_000)
            links.append(urllib.parse.urlsplit(link.get_attribute("href")).port)
        assert links[0] != links[1]
        for p in (p1, p2):
            assert _stepping(port, p)["error"] is None
        k1, k2 = worker(port, on_port=p1)["worker"], worker(port, on_port=p2)["worker"]
        proc.send_signal(signal.SIGTERM)
        out = proc.communicate(timeout=90)[0]
        assert proc.returncode == 0, out
    assert sorted(f.name for f in tmp_path.glob("run*.rrd")) == ["run-w2.rrd", "run.rrd"]
    for k, sign in ((k1, 1.0), (k2, -1.0)):  # worker 1: run.rrd, worker 2: run-w2.rrd
        path = tmp_path / ("run.rrd" if k == 1 else f"run-w{k}.rrd")
        ns, p = series(read_back(path)["signals/p"])  # readable to the end: closed cleanly
        assert len(ns) > 1600 and np.all(np.diff(ns) > 0)  # over a second at 1600 Hz
        assert (sign * p[:, 0]).max() > 0.02  # this tab's drag, 4 cm to its side


def test_a_killed_worker_is_reported_the_other_serves_on_and_its_tab_hears_why(browser):
    with serving("--workers", "2", "--port", "0", "--rerun", "off", timeout=120) as (proc, line):
        lines = collect_output(proc)
        port = front_port(line)
        page1, page2 = _two_tabs(browser, line.split()[2])
        p1, p2 = _port_of(page1), _port_of(page2)
        assert p1 != p2
        _stepping(port, p1)
        killed = worker(port, on_port=p2)
        os.kill(killed["pid"], signal.SIGKILL)
        wait_for(lambda: any("killed by signal 9 (SIGKILL)" in x for x in lines), 20, "the log")
        said = next(x for x in lines if "killed by signal 9" in x)
        assert f"worker {killed['worker']} (pid {killed['pid']}, port {p2}) stopped" in said
        before = _stepping(port, p1)["sim_time"]
        _stepping(port, p1, before + 1.0)  # the other worker's tab runs on
        page2.bring_to_front()  # viser retries its websocket while the page has focus
        note = page2.get_by_text("The worker serving this tab stopped; this is a fresh session")
        try:
            note.first.wait_for(timeout=120_000)
        except Exception as exc:  # say what the server saw, for a failure on a loaded machine
            state = worker(port, killed["worker"])
            raise AssertionError(f"no note on the reconnected tab; worker {state}; "
                                 f"serve said: {lines[-15:]}") from exc  # fmt: skip
        back = worker(port, killed["worker"])
        assert back["state"] == "ready" and back["port"] == p2 and back["restarts"] == 1
        assert back["last_exit"]["code"] == -9
        _stepping(port, p2)  # a fresh session on the restarted worker
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=90) == 0
