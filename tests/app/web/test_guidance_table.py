"""The Guidance folder is built from the table of laws: the controller menu, one typed
field per parameter name (plug-in laws and their extra parameters too), the fields of
the law in use only; a law that fails is said in the tab and the session stays on the
law in use. A real server and a raw websocket client (no browser)."""

from __future__ import annotations

import argparse
import math
import signal
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from app.cli.serve import add_parser, main
from app.web.page import inputs
from app.web.page.panels.guidance import controller_menu, parameter_fields, setting_line
from app.web.page.sound import force_level
from app.web.server.demo import DemoServer
from controllers.laws import BUILTIN, LAWS, Law, law_fields
from scenes.presets import Setting, get_setting
from scenes.sample import Sample
from tests.support.laws import GAIN_LAW, LATER_LAW, RAISES_LAW, registered
from tests.support.raw_client import become_a_tab, connect, drain, gui_update
from tests.support.serving import serving
from tests.support.waiting import until

ROOT = str(Path(__file__).resolve().parents[3])


def test_the_menu_is_the_table_of_laws_by_label():
    assert controller_menu() == {LAWS[n].label: n for n in BUILTIN}
    assert list(controller_menu().values()) == list(BUILTIN)  # the paper's order
    with registered(GAIN_LAW):
        menu = controller_menu()
        assert menu["spring with a gain G"] == "gain_spring" and len(menu) == len(BUILTIN) + 1
    twin = Law("twin", LAWS["psmc"].label, GAIN_LAW.params, GAIN_LAW.step)
    menu = controller_menu([LAWS["psmc"], twin])  # a label two laws share: names added
    assert menu == {"PSMC (eq. 11) [psmc]": "psmc", "PSMC (eq. 11) [twin]": "twin"}


def test_one_field_per_parameter_name_over_every_law():
    fields = parameter_fields()
    assert list(fields) == ["K", "B", "H", "F", "F_tau", "T"]
    assert fields["K"] == ("N/m", 1e-3, 1e6) and fields["F_tau"] == ("N m", 0.0, 100.0)
    with registered(GAIN_LAW):
        fields = parameter_fields()
    assert list(fields) == ["K", "B", "H", "F", "F_tau", "T", "G"]  # same name, same field
    assert fields["G"] == ("1", 0.0, 10.0) and fields["K"] == ("N/m", 1e-3, 1e6)
    assert [n for n, *_ in law_fields(GAIN_LAW)] == ["K", "F", "T", "G"]


def test_the_setting_line_lists_the_laws_own_parameters():
    s = get_setting("B", "C2")
    line = setting_line(s)
    assert line.startswith("Setting **C2**: PSMC (eq. 11), K 800 N/m, B 0 N s/m, H 0.1 s")
    assert "T 0.625 ms" in line and "F/K = 1.25 mm" in line and "F_tau" not in line
    assert setting_line(get_setting("B", "C0")) == "Setting **C0**: none, T 0.625 ms"
    a = setting_line(get_setting("A", "C2", "I"))
    assert "F_tau 7 N m" in a and "F/K" not in a and " F 0 N" not in a
    with registered(GAIN_LAW):
        g = setting_line(Setting("mine", "gain_spring", K=100.0, extra={"G": 2.0}))
    assert g.startswith("Setting **mine**: spring with a gain G, K 100 N/m, F 1 N, T 0.625 ms")
    assert g.endswith(", G 2 1; F/K = 10 mm")  # the extra, then the bound on e


def test_the_force_sound_follows_the_laws_limit():
    def sample(fx, tau=(math.nan, math.nan)):
        return Sample(0.0, *[0.0] * 8, fx, 0.0, 0.0, 0.0, *tau, 0.0)

    with registered(GAIN_LAW):
        s = Setting("mine", "gain_spring", F=2.0)
        assert force_level(sample(1.0), s) == 0.5  # |f| / F: its limit is F
    none = get_setting("B", "C2").with_(controller="none", F=1.0)
    assert force_level(sample(1.0), none) == 0.0  # no limit, nothing to hear


def _tab(server, ws) -> int:
    before = set(server.tabs)
    become_a_tab(ws)
    until(lambda: (drain(ws, 0.05), set(server.tabs) - before)[1], what="a session")
    (cid,) = set(server.tabs) - before
    page = server.tabs[cid].page
    until(lambda: page.guidance.shown is not None, what="the first refresh")
    return cid


def _shown_fields(page) -> set[str]:
    return {n for n, f in page.guidance.gui_params.items() if f.visible}


@pytest.fixture
def plugged():
    """A server whose pages were built with three plug-in laws in the table."""
    with registered(GAIN_LAW, RAISES_LAW, LATER_LAW):
        server = DemoServer(port=0, verbose=False, recordings=None)
        ws = connect(server.port)
        try:
            yield server, ws, _tab(server, ws)
        finally:
            ws.close()
            server.stop()
    assert not server.errors, server.errors[0]


def test_a_plug_in_law_is_in_the_menu_with_its_parameters_and_runs(plugged):
    server, ws, cid = plugged
    tab = server.tabs[cid]
    page, g = tab.page, tab.page.guidance
    assert list(g.gui_controller.options) == list(controller_menu())
    assert "spring with a gain G" in g.gui_controller.options
    assert set(g.gui_params) == {"K", "B", "H", "F", "F_tau", "T", "G"}
    assert _shown_fields(page) == {"K", "B", "H", "F", "T"}  # PSMC's (device B, C2)
    with connect(server.port) as other:  # every tab's menu has it
        assert "spring with a gain G" in server.tabs[_tab(server, other)].page.guidance.menu
    # the menu, as the dropdown sends it
    gui_update(ws, g.gui_controller._impl.uuid, "spring with a gain G")
    until(lambda: tab.session.call(lambda w: w.setting.controller) == "gain_spring", what="law")
    until(lambda: _shown_fields(page) == {"K", "F", "T", "G"}, what="the law's own fields")
    assert not g.gui_log["H"].visible and g.gui_log["K"].visible
    # the extra parameter, typed
    assert g.gui_params["G"].commit("2.5") == 2.5
    until(lambda: tab.session.call(lambda w: dict(w.setting.extra)) == {"G": 2.5}, what="G")
    assert tab.session.call(lambda w: w.setting.as_dict())["G"] == 2.5  # as recorded
    # its own range: K up to 1e4 N/m under this law
    K = g.gui_params["K"]
    until(lambda: K.hi == 1e4, what="the law's K range")
    assert K.commit("6e4") is None and "[0.001, 10000] N/m" in K.error
    assert tab.session.call(lambda w: w.setting.K) == 800.0
    # it runs: f = clip(G K (p_d - p), F)
    samples = []
    tab.session.add_listener(samples.extend)
    until(lambda: len(samples) > 10, what="samples")
    for s in samples[-10:]:
        fx, fy = 2.5 * 800.0 * (s.pdx - s.px), 2.5 * 800.0 * (s.pdy - s.py)
        n = max(1.0, math.hypot(fx, fy))  # F = 1 N
        assert (s.fx, s.fy) == pytest.approx((fx / n, fy / n), abs=1e-12)
    # back to PSMC: the extra is dropped, PSMC's fields again
    gui_update(ws, g.gui_controller._impl.uuid, "PSMC (eq. 11)")
    until(lambda: _shown_fields(page) == {"K", "B", "H", "F", "T"}, what="PSMC's fields")
    assert tab.session.call(lambda w: w.setting.extra) == ()
    until(lambda: K.hi == 1e6, what="PSMC's K range")


def test_a_law_that_raises_is_refused_and_the_law_in_use_stays(plugged):
    server, ws, cid = plugged
    tab = server.tabs[cid]
    page, g = tab.page, tab.page.guidance
    gui_update(ws, g.gui_controller._impl.uuid, "a law that raises")
    message = page.messages.gui_message
    until(lambda: message.visible and "raises" in message.content, what="msg")
    msg = message.content
    assert "**Not applied:** controller: law 'raises'" in msg
    assert "ZeroDivisionError: the student divided by zero" in msg and "still on C2" in msg
    until(lambda: g.gui_controller.value == "PSMC (eq. 11)", what="the law in use shown")
    assert tab.session.call(lambda w: w.setting.controller) == "psmc"
    t0 = tab.session.stats.sim_time
    until(lambda: tab.session.stats.sim_time > t0 + 0.1, what="the session to step on")
    assert tab.session.stats.error is None


def test_a_law_that_fails_mid_run_falls_back_and_the_tab_says_so(plugged):
    server, ws, cid = plugged
    tab = server.tabs[cid]
    page, g = tab.page, tab.page.guidance
    gui_update(ws, g.gui_controller._impl.uuid, "a law that fails later")
    until(lambda: tab.session.call(lambda w: w.law_error), what="the law to fail")
    until(lambda: "**Law failed:**" in page.messages.gui_message.content, what="the message")
    msg = page.messages.gui_message.content
    assert "law 'fails_later'" in msg and "RuntimeError: gave up after 200 samples" in msg
    assert "back on C2 (PSMC (eq. 11))" in msg and page.messages.gui_message.visible
    until(lambda: "**Law failed:**" in page.status.gui_status.content, what="the status line")
    until(lambda: g.gui_controller.value == "PSMC (eq. 11)", what="the law in use shown")
    assert tab.session.call(lambda w: w.setting.controller) == "psmc"
    assert _shown_fields(page) == {"K", "B", "H", "F", "T"}
    t0 = tab.session.stats.sim_time
    until(lambda: tab.session.stats.sim_time > t0 + 0.1, what="the session to step on")
    assert tab.session.stats.error is None


def test_the_law_chosen_is_applied_though_the_page_showed_the_old_one_before_the_handler_ran(
    plugged,
):
    """viser sets the menu's value on its loop and runs the handler later: a re-show of
    the law in use in between (a refresh cut short, an error) must not undo the choice."""
    server, ws, cid = plugged
    tab = server.tabs[cid]
    g = tab.page.guidance
    gate = threading.Event()
    inputs._WORKER.submit(gate.wait, 30)  # the handler waits behind this
    try:
        gui_update(ws, g.gui_controller._impl.uuid, "spring with a gain G")
        until(lambda: g.gui_controller.value == "spring with a gain G", what="the value set")
        g.gui_controller.value = "PSMC (eq. 11)"  # the page shows the law in use again
    finally:
        gate.set()
    until(lambda: tab.session.call(lambda w: w.setting.controller) == "gain_spring", what="law")
    until(lambda: g.gui_controller.value == "spring with a gain G", what="the law shown")


def test_serve_law_is_repeatable_and_a_bad_one_exits_2_before_anything_starts(capsys):
    parser = argparse.ArgumentParser()
    add_parser(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["serve", "--law", "a.b:LAW", "--law", "x/y.py:LAW"])
    assert args.law == ["a.b:LAW", "x/y.py:LAW"]
    assert parser.parse_args(["serve"]).law == []
    for spec, why in (
        ("no/such/file.py:LAW", "no such file"),
        ("examples/spring_law.py:NOPE", "has no attribute 'NOPE'"),
        ("no_such_module_hg:LAW", "no module named"),
        ("tests.support.laws:RAISES_LAW", "ZeroDivisionError"),
    ):
        assert main(["--law", spec, "--port", "0"]) == 2
        out, err = capsys.readouterr()
        assert out == ""  # nothing started: no URL printed
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("haptic-guide serve: error: "), err
        assert why in lines[0]
    assert "raises" not in LAWS


def test_serve_with_a_students_law_starts_and_a_bad_law_stops_it_first():
    cmd = [sys.executable, "-m", "app.cli.serve", "--rerun", "off", "--port"]
    spring = "examples/spring_law.py:LAW"
    bad = subprocess.run([*cmd, "0", "--law", spring, "--law", "examples/spring_law.py:X"],
                         cwd=ROOT, capture_output=True, text=True, timeout=60)  # fmt: skip
    assert bad.returncode == 2 and bad.stdout == ""
    assert bad.stderr.strip().splitlines() == [
        "haptic-guide serve: error: examples/spring_law.py has no attribute 'X'; "
        "the laws it defines: LAW"
    ]
    with serving("--rerun", "off", "--port", "0", "--law", spring) as (proc, _):
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=15) == 0


def test_a_device_missing_from_the_build_is_said_and_the_world_stays(plugged, monkeypatch):
    """No pinocchio: building the five-bar fails to import; the page says so (it asks
    the build, not the device's name) and the session runs on with device B."""
    import app.web.page.panels.trial

    def no_five_bar(device, task, setting="C2", seed=0):
        raise ModuleNotFoundError("No module named 'pinocchio'")

    server, ws, cid = plugged
    tab = server.tabs[cid]
    monkeypatch.setattr(app.web.page.panels.trial, "build_world", no_five_bar)
    gui_update(ws, tab.page.trial.gui_device._impl.uuid, "A: five-bar linkage")
    message = tab.page.messages.gui_message
    until(lambda: "not available in this build" in message.content, what="msg")
    assert "A: five-bar linkage is not available in this build" in message.content
    assert tab.session.call(lambda w: w.device.name) == "B"
