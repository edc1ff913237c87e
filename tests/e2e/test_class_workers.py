"""Virtual participants are numbered per class, not per process: `serve --workers 2
--class DIR`, one real Chromium tab on each worker runs the protocol with the virtual
participant, and the class's two are cohort 0's participants 0 and 1 (their plans and
their T and D, as `haptic-guide experiment` computes them); a restart counts on."""

from __future__ import annotations

import math
import urllib.parse

import pytest

from app.lab.class_dir import ClassDir, read_trials
from app.lab.experiment import ParticipantJob, run_participant
from tests.support.browser import wait_for, wait_ready
from tests.support.serving import serving
from tests.support.workers import collect_output

pytestmark = pytest.mark.browser

RUN_S = 600  # the longest two virtual runs of 36 trials may take at once on a loaded machine, s
NODES = ["/ws/tool/grab", "/ws/tool"]


def _plan(row: dict) -> tuple:
    return row["block"], row["setting"], row["target"]


def _same(a, b) -> bool:
    return (a is None and b is None) or (
        a is not None and b is not None and math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12)
    )


def test_two_workers_run_the_classs_virtual_participants_0_and_1(browser, tmp_path):
    args = ("--workers", "2", "--port", "0", "--rerun", "off", "--class", str(tmp_path))
    with serving(*args, timeout=120) as (proc, line):
        collect_output(proc)  # (the pipe never fills)
        pages = [browser.open(line.split()[2]) for _ in range(2)]
        for page in pages:
            wait_ready(page, NODES)
        ports = {urllib.parse.urlsplit(page.url).port for page in pages}
        assert len(ports) == 2, "one tab on each worker"
        for page in pages:
            page.get_by_text("Run it with a virtual participant").first.click()
        for page in pages:
            page.get_by_text("of 36", exact=False).first.wait_for(timeout=60_000)

        def pooled() -> bool:
            path = tmp_path / "trials.csv"
            return path.exists() and len(read_trials(path)) == 72

        wait_for(pooled, RUN_S, "both virtual participants pooled", every=0.5)
    rows = read_trials(tmp_path / "trials.csv")
    ids = list(dict.fromkeys(r["participant"] for r in rows))
    matched = []
    for k in range(2):  # cohort 0's participants 0 and 1, as `experiment` runs them
        want = run_participant(ParticipantJob("III", k, 0, practice=True)).rows
        for pid in ids:
            got = [r for r in rows if r["participant"] == pid]
            if [_plan(r) for r in got] == [_plan(r) for r in want] and all(
                _same(g[m], w[m]) for g, w in zip(got, want, strict=True) for m in ("T", "D")
            ):
                matched.append((k, pid))
    assert sorted(k for k, _ in matched) == [0, 1] and len({p for _, p in matched}) == 2, matched
    with ClassDir(tmp_path) as cd:  # a restart on the folder: the class's third is 2
        assert cd.next_virtual() == 2
