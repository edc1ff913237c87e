"""A student's law in the page, end to end: the server started as `serve --law
examples/spring_law.py:LAW` starts it (the law loaded into the table before the
server), a real headless Chromium picks it from the controller menu and types its K;
the session runs it (f = clip(K (p_d - p), F)); then a law that fails mid-run: the tab
says so and the session runs on the previous law, which the panel shows.
"""

from __future__ import annotations

import math

import pytest

from controllers import LAWS, load_law
from controllers.plugins import unregister_law
from tests.support.browser import number_box, open_tab, type_number, view, wait_for
from tests.support.laws import FAIL_AFTER

pytestmark = pytest.mark.browser

SPRING = "spring with a force cap"  # examples/spring_law.py's label


@pytest.fixture
def demo_with_laws(demo_server):
    """As `serve --law examples/spring_law.py:LAW --law tests.support.laws:LATER_LAW`."""
    names = [load_law(s).name for s in ("examples/spring_law.py:LAW",
                                         "tests.support.laws:LATER_LAW")]  # fmt: skip
    try:
        yield demo_server()
    finally:
        for name in names:
            unregister_law(name)


def _choose(page, handle, option: str) -> None:
    page.locator(f'[id="{handle._impl.uuid}"]').click()
    page.get_by_role("option", name=option, exact=True).click()


def test_a_students_law_from_the_menu_runs_and_a_failing_law_falls_back(browser, demo_with_laws):
    page, tab = open_tab(browser, demo_with_laws)
    g = tab.page.guidance
    assert {SPRING, "a law that fails later"} <= set(g.gui_controller.options)

    # choose the spring in the menu: its fields (K, F, T) only, with its K range
    _choose(page, g.gui_controller, SPRING)
    wait_for(lambda: view(tab).setting.controller == "spring", 10, "the spring in use")
    wait_for(lambda: g.gui_params["K"].hi == 1e4, 10, "the spring's K range")
    for name in ("K", "F", "T"):
        number_box(page, g.gui_params[name]).wait_for(state="visible", timeout=10_000)
    for name in ("B", "H", "F_tau"):
        number_box(page, g.gui_params[name]).wait_for(state="hidden", timeout=10_000)

    # type a K: it applies, and the sample's force is the spring's
    type_number(page, g.gui_params["K"], "5e0")
    wait_for(lambda: view(tab).setting.K == 5.0, 10, "K = 5 N/m")
    s = view(tab).setting
    assert (s.controller, s.F) == ("spring", 1.0) and s.law is LAWS["spring"]
    assert s.as_dict()["controller"] == "spring"  # as the telemetry records it
    page.get_by_role("button", name="Start trial").click()
    wait_for(lambda: view(tab).phase == "reach", 10, "the start beep")  # p_d: the target
    samples = []
    tab.session.add_listener(samples.extend)
    wait_for(lambda: len(samples) > 50, 10, "samples in the reach")
    far = 0
    for x in samples[-50:]:
        fx, fy = 5.0 * (x.pdx - x.px), 5.0 * (x.pdy - x.py)  # K (p_d - p)
        n = max(1.0, math.hypot(fx, fy))  # clipped to F = 1 N
        assert (x.fx, x.fy) == pytest.approx((fx / n, fy / n), abs=1e-12)
        far += math.hypot(x.pdx - x.px, x.pdy - x.py) > 0.01
    assert far  # p_d away from p: a real force, not 0 = 0

    # a law that fails mid-run: a message in the tab, the spring in use again
    _choose(page, g.gui_controller, "a law that fails later")
    page.get_by_text("Law failed", exact=False).first.wait_for(timeout=15_000)
    assert f"gave up after {FAIL_AFTER} samples" in tab.page.messages.gui_message.content
    v = view(tab)
    assert (v.setting.controller, v.setting.K) == ("spring", 5.0) and v.law_error
    wait_for(lambda: g.gui_controller.value == SPRING, 10, "the panel showing the spring")
    shown = page.locator(f'[id="{g.gui_controller._impl.uuid}"]')
    wait_for(lambda: shown.input_value() == SPRING, 10, "the menu showing the spring")
    t0 = tab.session.stats.sim_time
    wait_for(lambda: tab.session.stats.sim_time > t0 + 0.2, 10, "the session stepping on")
    assert tab.session.stats.error is None and tab.session.running
