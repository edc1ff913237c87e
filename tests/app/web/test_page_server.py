"""The serve subcommand and the page's pure parts (no browser here)."""

from __future__ import annotations

import argparse
import base64
import csv
import gzip
import io
import math
import signal
import urllib.request
import wave
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from app.cli.serve import add_parser
from app.realtime.world_view import build_world, view_of
from app.web.draw.workspace import workspace_frame
from app.web.page.results import ResultsTable
from app.web.page.sound import beep_wav
from app.web.server.demo import SCENES, DemoServer
from app.web.server.page_html import HEAD
from scenes.presets import experiment_for
from tests.support.serving import serving_on_a_free_port

ROOT = str(Path(__file__).resolve().parents[3])


def test_parser_defaults_follow_contract_2():
    parser = argparse.ArgumentParser()
    add_parser(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["serve"])
    assert (args.host, args.port, args.scene, args.setting) == (
        "127.0.0.1",
        8080,
        "positioning",
        "C2",
    )
    assert args.record is None and args.rerun == "web"  # live rerun plots by default
    args = parser.parse_args(["serve", "--scene", "tracking", "--setting", "C3", "--port", "9"])
    assert (args.scene, args.setting, args.port) == ("tracking", "C3", 9)


def test_bad_scene_or_setting_is_a_clear_error():
    with pytest.raises(ValueError, match="unknown scene"):
        DemoServer(port=0, scene="nowhere", verbose=False)
    with pytest.raises(ValueError, match="setting"):
        DemoServer(port=0, setting="C9", verbose=False)


def test_serve_prints_the_url_serves_the_page_and_stops_on_sigterm():
    with serving_on_a_free_port() as (port, proc, line):
        assert f"http://127.0.0.1:{port}" in line
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=10) as r:
            assert r.status == 200 and b"<html" in r.read().lower()
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=15) == 0


@pytest.mark.parametrize("encoding", ["identity", "gzip"])
def test_the_page_carries_its_lines_for_touch_screens_before_viser_s(encoding):
    server = DemoServer(port=0, verbose=False)
    try:
        for path in ("/", "/?fixedDpr=0.5", "/index.html"):
            req = urllib.request.Request(server.url + path, headers={"Accept-Encoding": encoding})
            with urllib.request.urlopen(req, timeout=10) as r:
                body = r.read()
                assert r.headers["Content-Encoding"] == encoding
            html = (gzip.decompress(body) if encoding == "gzip" else body).decode()
            assert html.index("<script") == html.index(HEAD)  # before any code of viser's
    finally:
        server.stop()


@pytest.mark.parametrize("scene", sorted(SCENES))
def test_every_scene_builds_a_world_and_a_view(scene):
    device, task = SCENES[scene]
    w = build_world(device, task)
    w.run(10)
    v = view_of(w)
    assert v.experiment == experiment_for(device, task) and v.device == device
    assert v.task == task and v.setting.name == "C2"
    for aspect in (0.3, 0.46, 0.69, 0.8, 1.6):  # canvas width / height: phones to desktops
        (cx, cy), extent = workspace_frame(v, aspect)
        for x, y in v.targets:
            assert abs(y - cy) <= extent and abs(x - cx) <= extent * min(aspect, 0.8)
    assert workspace_frame(v, 1.6) == workspace_frame(v)  # wide canvases: the initial view
    if task == "tracking":
        assert v.curve.shape == (400, 2)


def test_results_table_summary_and_csv():
    t = ResultsTable()
    R = SimpleNamespace
    for setting, T, D in (("C2", 1.0, 0.11), ("C2", 2.0, 0.12), ("C3", 3.0, 0.2)):
        t.add("III", R(kind="positioning", setting=setting, target=0, T=T, D=D, L=None))
    t.add("IV", R(kind="tracking", setting="C2", target=None, T=None, D=None, L=-2.5))
    s = {(x.experiment, x.setting, x.measure): x for x in t.summary()}
    assert s["III", "C2", "T"].mean == 1.5 and s["III", "C2", "T"].n == 2
    assert s["III", "C2", "T"].sd == pytest.approx(math.sqrt(0.5))
    assert math.isnan(s["III", "C3", "D"].sd) and s["IV", "C2", "L"].mean == -2.5
    assert "| III | C2 | T (s) | 1.5 |" in t.markdown()
    rows = list(csv.reader(io.StringIO(t.to_csv())))
    assert rows[0][:4] == ["trial", "experiment", "task", "setting"]
    assert rows[1][:5] == ["1", "III", "positioning", "C2", "0"] and float(rows[1][5]) == 1.0
    assert rows[4][4] == "" and float(rows[4][7]) == -2.5
    t.clear()
    assert t.summary() == [] and "No trials" in t.markdown()


def test_beep_is_a_short_wav():
    with wave.open(io.BytesIO(beep_wav(880.0, 0.1)), "rb") as w:
        assert w.getnchannels() == 1 and w.getframerate() == 8000 and w.getnframes() == 800


def test_serve_with_record_writes_an_rrd_per_tab(tmp_path):
    """--record: the telemetry hook gets each tab's session (no browser: a fake tab)."""
    from app.cli.serve import attach_telemetry
    from app.realtime.session import Session

    server = DemoServer(port=0, verbose=False)
    try:
        args = SimpleNamespace(record=str(tmp_path / "s.rrd"), rerun="off")
        close = attach_telemetry(server, args)
        assert close is not None and server.session_hooks and server.close_hooks
        session = Session(build_world("B", "positioning"))
        tab = SimpleNamespace(session=session, client=SimpleNamespace(client_id=1))
        for hook in server.session_hooks:
            hook(tab)
        session.advance(0.0)
        session.advance(0.05)
        for hook in server.close_hooks:
            hook(tab)
        close()
        assert (tmp_path / "s.rrd").stat().st_size > 0
    finally:
        server.stop()
    assert attach_telemetry(server, SimpleNamespace(record=None, rerun="off")) is None


def test_force_sound_follows_the_force_and_is_silent_when_it_hardly_pushes():
    from app.web.page.sound import SOUND_LEVELS, force_level, force_tone, tone_step
    from scenes.presets import get_setting
    from scenes.sample import Sample

    def sample(fx, tau=(math.nan, math.nan)):
        return Sample(0.0, *[0.0] * 8, fx, 0.0, 0.0, 0.0, *tau, 0.0)

    b, a = get_setting("B", "C2"), get_setting("A", "C2", "I")
    assert force_level(sample(0.5), b) == 0.5 and force_level(sample(3.0), b) == 1.0
    assert force_level(sample(0.0, (3.5, -7.0)), a) == 1.0  # eq. 16: max|tau_i| / F_tau
    assert force_level(sample(1.0), get_setting("B", "C0")) == 0.0  # F = 0: no guidance
    assert force_level(None, b) == 0.0 and force_level(sample(1.0), None) == 0.0
    assert tone_step(0.0) == tone_step(0.04) == 0 and tone_step(math.nan) == 0
    assert tone_step(0.06) == 1 and tone_step(1.0) == SOUND_LEVELS
    steps = [tone_step(x / 100) for x in range(5, 101)]
    assert steps == sorted(steps)  # louder and higher with the force

    def pcm(step):
        with wave.open(io.BytesIO(base64.b64decode(force_tone(step)))) as w:
            return np.frombuffer(w.readframes(w.getnframes()), np.uint8)

    assert np.ptp(pcm(SOUND_LEVELS)) > 2 * np.ptp(pcm(1))


def test_arm_fields_widen_the_cited_ranges_and_the_arm_line_says_it():
    from app.web.page.panels.arm import ARM_FIELDS, PAGE_SPAN, arm_line
    from scenes.arm import ARM_RANGES, EFFORT_LIMITS, arm_preset

    for name in ("mass", "stiffness"):
        lo, hi, unit, _ = ARM_RANGES[name]
        assert ARM_FIELDS[name][1:4] == (unit, lo / PAGE_SPAN, hi * PAGE_SPAN)
    assert ARM_FIELDS["stiffness"][2] > 0  # k_a > 0 (ArmParams)
    for name, (label, unit, lo, hi) in EFFORT_LIMITS.items():  # the CLI's limits too
        assert ARM_FIELDS[name][:4] == (label, unit, lo, hi)
    line = arm_line(arm_preset("normal", "B"))
    # 1 N moves the hand 1 / (400 + 9 x 1) m = 2.4 mm
    assert "2.6 Hz" in line and "damping ratio 0.20" in line and "2.4 mm" in line
    assert "stiffens by 9 N/m per N" in line and "learned 100 %" in line
    assert "rigid" in arm_line(arm_preset("rigid", "B"))


def test_the_arm_now_line_gives_the_effort_and_the_stiffness_it_brings():
    from dataclasses import replace

    from app.web.page.panels.arm import arm_now
    from scenes.arm import ArmState, arm_preset

    p = arm_preset("stiff", "A")
    assert "not gripping" in arm_now(p, ArmState()) and "800 N/m" in arm_now(p, ArmState())
    pushing = arm_now(p, ArmState()._replace(gripping=True, effort=30.0))
    assert "pushing 30.0 N" in pushing and "1070 N/m" in pushing  # 800 + 9 x 30
    assert "33.5 N s/m" in pushing  # 20 + 0.05 x 270
    assert "rigid" in arm_now(replace(p, rigid=True), ArmState())


def test_compare_table_has_a_row_per_setting_with_its_numbers():
    from app.realtime import compare
    from app.web.page.panels.compare import compare_table

    w = build_world("B", "positioning")
    c = compare.start(w, arm="normal")
    while w.driver is c and len(c.rows) < 2:
        w.step()
    html = compare_table(compare.view(w))
    assert html.count("<tr data-setting=") == 4
    r = c.rows[1]
    assert f"{r.T:.2f}" in html and f"{r.D * 1e3:.1f}" in html and "C1 (H = 0.5 s)" in html
    assert "..." in html  # C2 running
