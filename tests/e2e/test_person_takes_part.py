"""A person's run, tested as a person: real Chromium takes part in Experiment IV (tracking)
with real pointer drags on the tool's handle, following the red dot with a scripted
lag. The class's trials.csv then has the run's rows as kind `human`, summary.json
counts that person, and the class view shows them.

The follower reads the red dot where the page draws it (the screen position of the
`/ws/p_d` node, projected with the page's camera), keeps the last few positions and
moves the pointer to the one `LAG` - 1 readings back (about 50 ms behind), by the dot's
displacement since the grab (the drag keeps the tool's offset from the pointer). It
grabs the tool anew in each trial's countdown. Without guidance (C0) only the person
moves the tool (a hand that never moves leaves it at home): the participant's .rrd
shows it carried along the curve in that trial.

The page draws the dot some 0.1-0.2 s late on software WebGL and the follower reads
it about 10 times a second, so this person lags the dot much more than a real one
(the trials' L is printed, not judged).
"""

from __future__ import annotations

import json
import math
import time
import urllib.request
from collections import deque

import numpy as np
import pytest

from app.lab.class_dir import read_trials
from scenes.presets import COMPARISONS
from tests.support.browser import node_xy, open_tab, view, wait_for
from tests.support.recordings import read_back, series

pytestmark = pytest.mark.browser

RUN_S = 600  # the longest a person's run of 12 trials (about 80 s) may take on a loaded machine
LAG = 2  # the pointer goes where the dot was LAG - 1 readings ago (each ~50 ms): the lag
READ_S = 0.03  # pause between two readings, s
SETTINGS = {s for pair in COMPARISONS for s in pair}


def trial_path(recording: dict, setting: str) -> np.ndarray:
    """The tool's positions (n, 2) in the measured trial of `setting` of a participant's
    .rrd (read back), from its start mark to its end mark."""
    marks = [r for r in recording["trials"] if not r["_static"] and r.get("event")]
    start = next(r["_ns"] for r in marks if r["event"] == ["start"] and r["setting"] == [setting])
    end = min(r["_ns"] for r in marks if r["event"] == ["end"] and r["_ns"] > start)
    ns, p = series(recording["signals/p"])
    return p[(ns >= start) & (ns <= end)]


def grab(page, tab) -> tuple[float, float]:
    """Press on the tool's handle and drag a few pixels until the hand grips it; the
    pointer's place."""
    page.mouse.up()
    wait_for(lambda: not view(tab).hand.gripping, 10, "the hand let go")

    def at_home() -> bool:  # the countdown on the page: the tool drawn on the dot, at rest
        tool, dot = node_xy(page, "/ws/tool/grab"), node_xy(page, "/ws/p_d")
        return view(tab).phase == "countdown" and math.dist(tool, dot) < 3.0

    wait_for(at_home, 20, "the tool at home in the countdown")
    x, y = node_xy(page, "/ws/tool/grab")
    page.mouse.move(x, y)
    page.mouse.down()
    for dx in (2, 4, 6, 8):
        page.mouse.move(x + dx, y)
        time.sleep(0.08)
    wait_for(lambda: view(tab).hand.gripping, 10, "the grip")
    return x + 8, y


def follow_the_dot(page, tab) -> int:
    """Drag the tool after the red dot until the run is over; the readings made."""
    trial, readings = None, 0
    while (p := view(tab).protocol).status == "running":
        if p.trial != trial:  # a new trial, in its countdown: take the tool again
            trial = p.trial
            pointer, dot0 = grab(page, tab), node_xy(page, "/ws/p_d")
            behind = deque([dot0], maxlen=LAG)
        behind.append(node_xy(page, "/ws/p_d"))
        dx, dy = behind[0][0] - dot0[0], behind[0][1] - dot0[1]
        page.mouse.move(pointer[0] + dx, pointer[1] + dy)
        readings += 1
        time.sleep(READ_S)
    page.mouse.up()
    return readings


def test_a_person_takes_part_by_dragging_and_is_counted(browser, demo_server, tmp_path):
    from app.web.server.routes import CLASS_PATH, class_route

    demo = demo_server(class_dir=tmp_path, class_experiment="IV")
    page, tab = open_tab(browser, demo)
    page.locator(f'[id="{tab.page.take_part.gui_start._impl.uuid}"]').click()
    wait_for(lambda: (p := view(tab).protocol) is not None and p.status == "running"
             and view(tab).task == "tracking", 30, "the person's run of Exp. IV")  # fmt: skip
    page.wait_for_function("() => !!window.__viserMutable.nodeRefFromName['/ws/p_d']",
                           timeout=30_000)  # fmt: skip
    t0 = time.monotonic()
    readings = follow_the_dot(page, tab)
    assert time.monotonic() - t0 < RUN_S
    p = view(tab).protocol
    assert p.status == "done" and p.kind == "human", p.note

    def pooled() -> bool:
        return (tmp_path / "trials.csv").exists() and (tmp_path / "summary.json").exists()

    wait_for(pooled, 60, "the person pooled in the class")
    rows = read_trials(tmp_path / "trials.csv")
    assert len(rows) == 12 and {r["kind"] for r in rows} == {"human"}
    assert len({r["participant"] for r in rows}) == 1 and {r["experiment"] for r in rows} == {"IV"}
    main = [r for r in rows if r["block"] == "main"]
    assert {r["setting"] for r in main} == SETTINGS and not any(r["timeout"] for r in main)
    L = {r["setting"]: round(r["L"], 2) for r in main}
    assert all(np.isfinite(list(L.values())))
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["experiment"] == "IV" and summary["participants"] == 1
    assert {s: v["n"] for s, v in summary["settings"].items()} == dict.fromkeys(SETTINGS, 1)
    path = trial_path(read_back(tmp_path / f"{rows[0]['participant']}.rrd"), "C0")
    span = np.ptp(path, axis=0)  # the curve spans 170 mm x 102 mm
    assert span[0] > 0.05 and span[1] > 0.03, f"the drags moved the tool {span} m in C0"

    demo.door.routes[CLASS_PATH] = class_route(demo.door, demo.class_dir)
    html = urllib.request.urlopen(f"http://127.0.0.1:{demo.port}{CLASS_PATH}", timeout=30)
    text = html.read().decode()
    assert "Experiment IV" in text and "People who finished: 1." in text
    print(f"\n{readings} readings of the red dot; L {L}; C0's tool path spans {span} m")
