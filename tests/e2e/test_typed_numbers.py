"""Every numeric field of the page, typed into by a real headless Chromium.

Each input is typed into every field (fill + Enter) and the applied value is
read from the session; a rejection shows one message under the field, naming
it, its unit and its range, and the field shows the value in use again.
"""

from __future__ import annotations

import time

import pytest

from app.web.page.numbers import SETTLE_S, format_number
from app.web.page.panels.arm import ARM_FIELDS
from tests.support.browser import GUI_GAP_MS, number_box, open_tab, type_number, view, wait_for

pytestmark = pytest.mark.browser

# what is typed -> the number meant (None: not a number at all)
INPUTS = {
    "60000": 60000.0,
    "6e4": 60000.0,
    "6E+04": 60000.0,
    "0.000625": 0.000625,
    "1/1600": 1 / 1600,
    "  2.5  ": 2.5,
    "0.05": 0.05,
    "": None,
    "nan": None,
    "inf": None,
    "abc": None,
    "1e308": 1e308,
    "9" * 40: None,
}


def _fields(tab):
    """(field, label in messages, unit, lo, hi, read the value in use)"""
    page = tab.page
    out = []
    for name, f in page.guidance.gui_params.items():  # the law in use's range and unit
        out.append((f, name, f.unit, f.lo, f.hi, lambda n=name: getattr(view(tab).setting, n)))
    for name, (label, unit, lo, hi, _) in ARM_FIELDS.items():
        out.append((page.arm_panel.gui_fields[name], label, unit, lo, hi,
                    lambda n=name: getattr(view(tab).arm_params, n)))  # fmt: skip
    return out


def _type_everywhere(page, fields, text):
    for field, *_ in fields:
        type_number(page, field, text)


def _check(page, fields, text, meant):
    for field, label, unit, lo, hi, in_use in fields:
        rule = f"{label} must be a number in [{lo:g}, {hi:g}] {unit}"
        box = number_box(page, field)
        if meant is not None and lo <= meant <= hi:
            wait_for(lambda u=in_use: u() == meant, 10, f"{label} = {meant} from {text!r}")
            assert field.error is None
        else:
            wait_for(lambda f=field: f.error is not None, 10, f"{label} to refuse {text!r}")
            assert field.error.startswith(rule), field.error
            shown = page.get_by_text(rule, exact=False)
            shown.first.wait_for(timeout=10_000)
            assert shown.count() == 1  # one message, under this field only
        # the field shows the value in use (parsed, or the old one again)
        expected = format_number(in_use())
        wait_for(lambda b=box, e=expected: b.input_value() == e, 10, f"{label} showing {expected}")


def test_every_numeric_field_takes_numbers_as_typed_and_refuses_the_rest(browser, demo):
    page, tab = open_tab(browser, demo)
    fields = [f for f in _fields(tab) if f[0].visible]  # PSMC's: no F_tau on device B
    assert {f[1] for f in fields} == {"K", "B", "H", "F", "T"} | {
        label for label, *_ in ARM_FIELDS.values()
    }
    page.get_by_text("Arm parameters").click()  # open the folder
    for text, meant in INPUTS.items():
        _type_everywhere(page, fields, text)
        _check(page, fields, text, meant)
        for field, *_ in fields:  # a new value next round: errors shown afresh
            field.error = None
    st = tab.session.stats
    assert st.error is None and tab.session.running


def test_f_tau_on_the_five_bar_and_typing_that_settles_without_enter(browser, demo):
    page, tab = open_tab(browser, demo)
    trial = tab.page.trial
    trial.gui_device.value = "A: five-bar linkage"  # as the dropdown would
    trial.on_world_choice((trial.gui_device.value, trial.gui_task.value))
    wait_for(lambda: view(tab).device == "A", 20, "device A")
    field = tab.page.guidance.gui_params["F_tau"]
    wait_for(lambda: field.visible, 10, "the F_tau field")
    fields = [f for f in _fields(tab) if f[1] == "F_tau"]
    for text in ("6E+04", "1/1600", "  2.5  ", "abc"):
        _type_everywhere(page, fields, text)
        _check(page, fields, text, INPUTS[text])
        field.error = None
    # no Enter: the text is applied once typing has settled (1.5 s), not before
    box = number_box(page, field)
    page.wait_for_timeout(GUI_GAP_MS)  # clear of viser's GUI throttle (type_number)
    typed = time.monotonic()
    box.fill("7e0")
    wait_for(lambda: view(tab).setting.F_tau == 7.0, 10, "F_tau = 7 after settling")
    assert time.monotonic() - typed >= SETTLE_S  # a lower bound: no machine is too fast
    wait_for(lambda: box.input_value() == "7", 10, "the parsed value shown")
