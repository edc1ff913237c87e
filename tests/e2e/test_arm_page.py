"""The arm on the real page: the robot's push made visible, the Arm panel, Compare H.

Assertions read the server's session state (the truth) and the page's own
scene nodes and panel, not pixels.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from app.web.draw.workspace import Z_HAND, Z_POINTER, Z_PROXY, Z_TOOL
from scenes.arm import PAGE_ARMS, arm_preset
from tests.support.browser import (
    drag,
    node_xy,
    number_box,
    open_tab,
    type_number,
    view,
    wait_for,
    world_xy,
)
from tests.support.waiting import steps_on

pytestmark = pytest.mark.browser

COULOMB = 0.05  # the point tool's Coulomb friction, N


def _by_id(page, handle):
    return page.locator(f'[id="{handle._impl.uuid}"]')


def _choose(page, handle, option: str) -> None:
    _by_id(page, handle).click()
    page.get_by_role("option", name=option, exact=True).click()


def test_a_held_pointer_shows_the_robot_push_as_offsets(browser, demo):
    """Pointer held still, the robot pushing with F = 1 N (C2, reach): the hand gives
    |h| / k_a, the tool |h| (1/k_a + 1/k_g), and the page draws them apart."""
    page, tab = open_tab(browser, demo)
    arm = tab.session.call(lambda w: w.hand.params)
    assert arm == arm_preset(PAGE_ARMS["B"], "B")  # the page's default arm
    assert tab.page.arm_panel.gui_preset.value == PAGE_ARMS["B"]
    _by_id(page, tab.page.view.gui_sound).click()  # force sound on
    _choose(page, tab.page.view.gui_e_gain, "x10")  # e magnified ten times
    page.get_by_role("button", name="Start trial").click()
    wait_for(lambda: view(tab).phase == "countdown", 10, "the countdown")
    # Grab the tool at home and hold still (a drag starts after a few pixels).
    x0, y0 = node_xy(page, "/ws/tool/grab")
    page.mouse.move(x0, y0)
    page.mouse.down()
    for dx in (2, 4, 6, 8):
        page.mouse.move(x0 + dx, y0)
        time.sleep(0.08)
    wait_for(lambda: view(tab).hand.gripping, 5, "the grip")
    wait_for(lambda: view(tab).phase == "reach", 10, "the start beep")
    steps_on(tab.session, 2.0)  # the arm settles (damping ratio 0.2 at 16 rad/s: ~0.3 s decay)
    snap = tab.session.snapshot()
    s, hs, v = snap.sample, snap.view.hand, snap.view
    page_xy = {n: node_xy(page, n) for n in ("/ws/pointer", "/ws/hand", "/ws/tool", "/ws/p_s")}
    beeps = page.evaluate(
        "() => Array.from(document.querySelectorAll('audio'), a => a.dataset.kind)"
    )
    page.mouse.up()

    # The model: the robot's F = 1 N, the grip force h balances it within friction.
    assert math.hypot(s.fx, s.fy) == pytest.approx(1.0, abs=1e-6) and s.saturated
    h = math.hypot(s.hx, s.hy)
    assert 1.0 - COULOMB - 0.01 <= h <= 1.0 + COULOMB + 0.01
    ka, kg = arm.impedance(hs.effort)[0], arm.grip_stiffness  # k_a at the arm's effort
    hand_off = math.dist((hs.x, hs.y), (hs.ux, hs.uy))
    tool_off = math.dist(s.p, (hs.ux, hs.uy))
    assert hand_off == pytest.approx(h / ka, rel=0.03)
    assert tool_off == pytest.approx(h * (1 / ka + 1 / kg), rel=0.03)
    assert 0.95 / ka < hand_off < 1.06 / ka  # ~2.5 mm for the normal arm
    # Toward the target: the robot moved the tool (and the hand) that way.
    tx, ty = v.targets[v.target]
    assert (s.px - hs.ux) * (tx - hs.ux) + (s.py - hs.uy) * (ty - hs.uy) > 0

    # The page draws pointer, hand, tool where they are: apart by many pixels.
    for name, (x, y, z) in {
        "/ws/pointer": (hs.ux, hs.uy, Z_POINTER),
        "/ws/hand": (hs.x, hs.y, Z_HAND),
        "/ws/tool": (s.px, s.py, Z_TOOL),
        "/ws/p_s": (s.px + 10 * s.ex, s.py + 10 * s.ey, Z_PROXY),  # the x10 view of e
    }.items():
        assert math.dist(page_xy[name], world_xy(page, x, y, z)) < 1.5, name
    px_per_m = math.dist(world_xy(page, 0, 0, 0), world_xy(page, 0, 0.01, 0)) / 0.01
    apart = math.dist(page_xy["/ws/pointer"], page_xy["/ws/tool"])
    assert apart == pytest.approx(tool_off * px_per_m, abs=2.0) and apart > 10
    assert math.dist(page_xy["/ws/tool"], page_xy["/ws/p_s"]) > 15  # 10 |e| = 12.5 mm
    # The force sound: the loudest, highest step while the robot pushes with F.
    assert f"force{8}" in beeps
    assert tab.session.stats.error is None


def test_compare_h_runs_end_to_end_and_a_drag_cancels_it(browser, demo):
    page, tab = open_tab(browser, demo)
    page.get_by_role("button", name="Compare H (C0, C1, C2, C3)").click()
    wait_for(lambda: (view(tab).compare or 0) and view(tab).compare.status == "done", 40, "done")
    c = view(tab).compare
    assert [r.setting for r in c.rows] == ["C0", "C1", "C2", "C3"]
    for r in c.rows:
        assert r.reached and all(math.isfinite(x) for x in (r.T, r.D, r.overshoot))
    assert c.duration < 20.0  # sim time = wall time: the whole lesson in under 20 s
    assert view(tab).setting.name == "C2"  # the page's setting back
    assert not tab.page.results.rows  # its trials are in its own table, not in Results
    # The table on the page: four rows with numbers; the four paths in the workspace.
    rows = page.locator("table.compare-h tr[data-setting]")
    wait_for(lambda: rows.count() == 4, 10, "the table's rows")
    text = rows.nth(2).inner_text()
    assert "C2" in text and f"{c.rows[2].T:.2f}" in text and f"{c.rows[2].D * 1e3:.1f}" in text
    shown = page.evaluate(
        "() => ['C0','C1','C2','C3'].map(n => "
        "window.__viserMutable.nodeRefFromName['/ws/compare/' + n].visible)"
    )
    assert shown == [True, True, True, True]
    t, *ys = tab.page.compare_panel.plot.gui_plot.data  # the approach, one series per setting
    assert len(ys) == 4 and all(np.isfinite(y).sum() > 50 for y in ys)

    # Again, and a drag takes over: cancelled cleanly, the rows so far kept.
    page.get_by_role("button", name="Compare H (C0, C1, C2, C3)").click()
    wait_for(lambda: view(tab).compare.status == "running", 10, "running")
    # At rest at home before the second trial's start beep (settle + countdown: 0.8 s).
    wait_for(
        lambda: view(tab).compare.current == "C1" and view(tab).phase in ("idle", "countdown"),
        15,
        "the second trial's countdown",
    )
    home = world_xy(page, *c.home, 0.0015)
    wait_for(lambda: math.dist(node_xy(page, "/ws/tool/grab"), home) < 3, 5, "the tool drawn home")
    drag(page, home, world_xy(page, 0.03, 0.0, 0.0015), steps=10, hold=0.2)
    wait_for(lambda: view(tab).compare.status == "cancelled", 10, "cancelled")
    v = view(tab)
    assert "drag" in v.compare.note and len(v.compare.rows) in (1, 2)
    assert v.setting.name == "C2" and v.phase == "idle" and not v.autopilot
    assert tab.session.call(lambda w: w.driver) is None
    page.get_by_text("Stopped after", exact=False).first.wait_for(timeout=10_000)
    assert tab.session.stats.error is None


def test_arm_panel_rejects_bad_values_and_applies_presets(browser, demo):
    page, tab = open_tab(browser, demo)
    before = tab.session.call(lambda w: w.hand.params)
    page.get_by_text("Arm parameters", exact=True).click()  # open the folder
    fields = tab.page.arm_panel.gui_fields
    number_box(page, fields["mass"]).wait_for(state="visible", timeout=10_000)
    type_number(page, fields["mass"], "50")
    page.get_by_text("mass must be a number in [0.1, 20] kg", exact=False).first.wait_for(
        timeout=10_000
    )
    steps_on(tab.session, 0.1)
    assert tab.session.call(lambda w: w.hand.params) == before  # nothing changed
    # A valid value applies, and the preset selector says "custom".
    type_number(page, fields["stiffness"], "6.5e2")  # as a scientist writes it
    wait_for(lambda: tab.session.call(lambda w: w.hand.params.stiffness) == 650.0, 10, "k_a")
    wait_for(lambda: tab.page.arm_panel.gui_preset.value == "custom", 5, "custom")
    # A preset keeps the device's grip; the feed-forward box is its own choice.
    _choose(page, tab.page.arm_panel.gui_preset, "stiff")
    wait_for(lambda: tab.session.call(lambda w: w.hand.params) == arm_preset("stiff", "B"), 10, "")
    _by_id(page, tab.page.arm_panel.gui_feedforward).click()
    want = arm_preset("stiff", "B", feedforward=False)
    wait_for(lambda: tab.session.call(lambda w: w.hand.params) == want, 10, "feed-forward off")
    page.get_by_text("damping ratio", exact=False).first.wait_for(timeout=10_000)
    # A new device: the same preset with that device's (firmer) grip.
    _choose(page, tab.page.trial.gui_device, "A: five-bar linkage")
    wait_for(lambda: view(tab).device == "A", 15, "device A")
    assert tab.session.call(lambda w: w.hand.params) == arm_preset("stiff", "A", feedforward=False)
    wait_for(lambda: tab.page.arm_panel.gui_preset.value == "stiff", 5, "the selector")
    # the magnified e is for device B (hidden by the page's next refresh, up to 1/30 s later)
    wait_for(lambda: not tab.page.view.gui_e_gain.visible, 5, "the magnified e hidden on device A")
    assert tab.session.stats.error is None
