"""The class view to project and the teacher's controls: the plot's bars and marks, the
runs in progress without their setting, the students' link as text and QR code, and,
over real HTTP through the front door, the teacher's token, the download of trials.csv
and a new class (POST: the files into a dated sub-folder, refused while a run is on)."""

from __future__ import annotations

import json
import os
import re
import shutil
import xml.etree.ElementTree as ET

import pytest

from app.lab.class_dir import ClassDir, FinishedRun
from app.lab.class_progress import RUNNING, Progress
from app.lab.experiment import ParticipantJob, run_participant
from app.lab.stats import stars
from app.web.server.class_plot import measure_svg
from app.web.server.class_view import Join, class_html
from app.web.server.join import qr_code
from app.web.workers.front import FrontServer
from scenes.presets import FIGURE_ORDER
from tests.support.class_front import IdlePool
from tests.support.qr import svg_modules
from tests.support.workers import get, post


@pytest.fixture(scope="module")
def klass(tmp_path_factory):
    """A class of Experiment III: three people (real runs)."""
    cd = ClassDir(tmp_path_factory.mktemp("class"))
    for i in range(3):
        res = run_participant(ParticipantJob("III", i, 0, practice=False))
        cd.add(FinishedRun("III", "human", tuple(res.rows)))
    return cd


def _bars(svg: str) -> list[tuple[str, str]]:
    root = ET.fromstring(svg)
    return [(r.get("data-setting"), r.get("data-mean")) for r in root.iter("rect")
            if r.get("class") == "bar"]  # fmt: skip


def test_the_plot_has_a_bar_per_setting_in_the_papers_order_with_the_class_means(klass):
    summary = klass.summary()
    for measure, factor, fmt in (("T", 1.0, "{:.2f}"), ("D", 1000.0, "{:.1f}")):
        svg = measure_svg(summary, measure)
        expected = [(s, fmt.format(summary["settings"][s][f"{measure}_mean"] * factor))
                    for s in FIGURE_ORDER]  # fmt: skip
        assert _bars(svg) == expected and len(expected) == 7  # C2 twice, as the paper


def test_the_plot_marks_exactly_the_significant_comparisons_with_their_stars(klass):
    summary, found = klass.summary(), 0
    for measure in ("T", "D"):
        root = ET.fromstring(measure_svg(summary, measure))
        marks = {(g.get("data-a"), g.get("data-b")): "".join(g.itertext())
                 for g in root.iter("g") if g.get("class") == "sig"}  # fmt: skip
        want = {(t["a"], t["b"]): stars(t["p"]) for t in summary["tests"]
                if t["measure"] == measure and t["p"] is not None and stars(t["p"])}  # fmt: skip
        assert marks == want
        found += len(marks)
    assert found > 0  # three people: some comparison is significant
    flat = json.loads(json.dumps(summary))
    for t in flat["tests"]:
        t["p"] = 0.5
    assert 'class="sig"' not in measure_svg(flat, "T")  # nothing significant: no mark
    flat["tests"][0]["p"] = 0.003  # C3-C2 T
    root = ET.fromstring(measure_svg(flat, "T"))
    (only,) = [g for g in root.iter("g") if g.get("class") == "sig"]
    assert (only.get("data-a"), only.get("data-b"), "".join(only.itertext())) == ("C3", "C2", "**")


def test_the_view_shows_the_runs_trials_and_the_join_link_and_its_qr_code(klass):
    url = "http://192.0.2.2:8080/?token=students-token"
    running = [Progress("human", 5, 36, "practice"), Progress("virtual", 20, 36, "main")]
    page = class_html(klass.summary(), klass.counts(), "III", {}, False, running=running,
                      join=Join(url))  # fmt: skip
    assert '<p class="running">Taking part now: 2</p>' in page
    live = re.search(r'<ul class="progress">(.*?)</ul>', page).group(1)
    assert re.sub(r"<[^>]+>", "|", live).strip("|").split("||") == [
        "trial 5 of 36 (practice)", "trial 20 of 36 (virtual)"]  # fmt: skip
    assert f'<p class="url">{url}</p>' in page
    qr = re.search(r'<svg viewBox="[^"]*" class="qr">.*?</svg>', page).group(0)
    assert svg_modules(qr) == [[bool(m) for m in row] for row in qr_code(url).matrix]
    assert page.count('class="plot"') == 2 and "Only this machine" not in page
    page = class_html(None, {}, "III", {}, False, join=Join("http://127.0.0.1:8080/", True))
    assert "Only this machine can open this link" in page and "Taking part now: 0" in page


def test_a_new_class_is_a_post_of_the_teacher_refused_while_a_run_is_on(front, klass, tmp_path):
    folder = tmp_path / "class"
    folder.mkdir()
    shutil.copy(klass.path / "trials.csv", folder / "trials.csv")
    cd = ClassDir(folder)  # redoes the summary, tables and plots from trials.csv
    (folder / "p0000rrd.rrd").write_bytes(b"a recording")
    before = {p.name: p.read_bytes() for p in folder.iterdir()
              if p.is_file() and p.name != ".class.lock"}  # fmt: skip
    assert {"trials.csv", "summary.json", "tables.txt", "T.png", "D.png"} <= set(before)
    server = front(cd, token="sesame", teacher_token="teach")
    form = b"confirm=yes"
    kind = {"Content-Type": "application/x-www-form-urlencoded"}
    assert post(server.port, "/class/new?token=sesame", form, **kind).status == 403
    other_page = {**kind, "Origin": "http://elsewhere.example"}  # a form on another site
    assert post(server.port, "/class/new?token=teach", form, **other_page).status == 403
    ask = get(server.port, "/class/new?token=teach")  # a GET only asks
    assert ask.status == 200 and b'<form class="new" method="post" action="/class/new">' in ask.body
    assert b"The 3 participants who finished" in ask.body and b"Nothing is deleted" in ask.body
    assert get(server.port, "/class/new?token=sesame").status == 403
    assert (folder / "trials.csv").exists()
    assert post(server.port, "/?token=teach", form, **kind).status == 400  # only /class/new
    r = post(server.port, "/class/new?token=teach", b"x" * 5000, **kind)
    assert r.status == 400  # a body past the limit: malformed, nothing moved
    (folder / RUNNING).mkdir(exist_ok=True)
    busy = folder / RUNNING / "abc.json"
    busy.write_text(json.dumps({"pid": os.getpid(), "kind": "human", "trial": 3, "trials": 36,
                                "block": "practice"}))  # fmt: skip
    r = post(server.port, "/class/new?token=teach", form, **kind)
    assert r.status == 409 and b"1 running the protocol" in r.body
    assert {p.name for p in folder.iterdir() if p.is_file()} >= set(before)
    busy.unlink()
    r = post(server.port, "/class/new?token=teach", form, **kind)
    assert r.status == 303, r.body
    name = re.fullmatch(r"/class\?moved=(class-\d{8}-\d{6})", r.getheader("Location")).group(1)
    moved = folder / name
    assert {p.name: p.read_bytes() for p in moved.iterdir()} == before  # nothing lost
    assert {p.name for p in folder.iterdir() if p.is_file()} <= {".class.lock"}
    page = get(server.port, f"/class?token=teach&moved={name}").body.decode()
    assert "No participant has finished yet" in page and f"{name}/ of the class folder" in page
    assert "People who finished: 0." in page and 'class="plot"' not in page


def test_a_post_to_a_server_without_a_class_is_a_405():
    server = FrontServer("127.0.0.1", 0, None)
    server.serve(IdlePool())
    try:
        r = post(server.port, "/class/new", b"confirm=yes")
        assert r.status == 405 and b"takes GET only" in r.body
    finally:
        server.stop()
