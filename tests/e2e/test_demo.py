"""The demonstrator end to end: the real server, a real headless Chromium.

Assertions read the server's session state (the truth), not pixels.
"""

from __future__ import annotations

import math

import pytest

from tests.support.browser import drag, node_xy, open_tab, type_number, view, wait_for, world_xy
from tests.support.waiting import steps_on

pytestmark = pytest.mark.browser


def test_drag_is_the_human_force(browser, demo):
    page, tab = open_tab(browser, demo)
    samples = []
    tab.session.add_listener(samples.extend)
    start = node_xy(page, "/ws/tool/grab")
    goal = world_xy(page, 0.0, 0.05, 0.0015)  # 5 cm toward the top target
    assert math.dist(start, goal) > 40  # the drag spans many pixels
    drag(page, start, goal, steps=20, step_s=0.05, hold=0.4)
    during = list(samples)
    wait_for(lambda: not view(tab).hand.gripping, 5, "the release")
    n_release = len(samples)
    wait_for(lambda: len(samples) > n_release + 480, 30, "0.3 s of samples after the release")
    after = samples[n_release:]

    assert max(math.hypot(s.hx, s.hy) for s in during) > 0.1  # the hand pushed
    assert max(s.py for s in during) > 0.03  # the tool went most of the 5 cm
    assert after and all(s.hx == 0.0 and s.hy == 0.0 for s in after)  # let go: h = 0
    assert tab.session.stats.error is None


def test_preset_c3_sets_h(browser, demo):
    page, tab = open_tab(browser, demo)
    page.get_by_role("button", name="C3", exact=True).click()
    wait_for(lambda: tab.session.call(lambda w: w.setting.H) == 0.01, 10, "H = 0.01 s")
    assert tab.session.call(lambda w: w.setting.name) == "C3"


def test_invalid_k_shows_an_error_and_the_session_runs_on(browser, demo):
    page, tab = open_tab(browser, demo)
    type_number(page, tab.page.guidance.gui_params["K"], "-5")
    page.get_by_text("K must be", exact=False).first.wait_for(timeout=10_000)
    st = steps_on(tab.session)
    assert st.error is None and not st.paused
    assert tab.session.call(lambda w: w.setting.K) == 800.0  # unchanged


def test_positioning_trial_by_dragging_onto_the_target(browser, demo):
    page, tab = open_tab(browser, demo)
    page.get_by_role("button", name="Start trial").click()
    wait_for(lambda: view(tab).phase == "reach", 10, "the start beep")
    beeps = page.evaluate("() => Array.from(document.querySelectorAll('audio'), a => a.dataset.n)")
    assert beeps and int(beeps[-1]) >= 3  # 3, 2, 1 (and go): one <audio autoplay> each
    v = view(tab)
    tx, ty = v.targets[v.target]
    drag(page, node_xy(page, "/ws/tool/grab"), world_xy(page, tx, ty, 0.0015), hold=0.3)
    wait_for(lambda: tab.page.results.rows, 20, "a result row")
    row = tab.page.results.rows[0]
    assert row.task == "positioning" and row.setting == "C2" and row.target == v.target
    assert 0.5 < row.T < 15 and row.D > 0.09
    page.get_by_text("T (s)", exact=False).first.wait_for(timeout=10_000)


def test_second_tab_gets_an_independent_session(browser, demo):
    page1, tab1 = open_tab(browser, demo)
    page2, tab2 = open_tab(browser, demo)
    assert tab1.session is not tab2.session
    page1.get_by_role("button", name="C5", exact=True).click()
    wait_for(lambda: tab1.session.call(lambda w: w.setting.name) == "C5", 10, "C5 in tab 1")
    assert tab2.session.call(lambda w: w.setting.name) == "C2"
    drag(page2, node_xy(page2, "/ws/tool/grab"), world_xy(page2, 0.04, 0.0, 0.0015), hold=0.2)
    wait_for(lambda: tab2.session.snapshot().sample.px > 0.02, 5, "tab 2's tool moved")
    assert abs(tab1.session.snapshot().sample.px) < 0.002
    page1.close()
    wait_for(lambda: tab1.client.client_id not in demo.tabs, 10, "tab 1 freed")
    assert not tab1.session.running
    assert tab2.session.running
