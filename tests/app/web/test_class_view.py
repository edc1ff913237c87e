"""The class view: the page of a real class's summary, the paper's tests beside it, the
escaping, and GET /class over real HTTP through the front door."""

from __future__ import annotations

import copy
import math
import os
import re

import pytest

from app.lab.class_dir import CLASS_FIELDS, ClassDir, FinishedRun
from app.lab.experiment import ParticipantJob, run_participant
from app.lab.paper import PAPER_TESTS, agreement
from app.lab.stats import stars
from app.web.server.class_view import MISSING, class_html
from tests.support.workers import get


@pytest.fixture(scope="module")
def klass(tmp_path_factory):
    """A class of Experiment III: two people and one virtual participant (real runs)."""
    cd = ClassDir(tmp_path_factory.mktemp("class"))
    for i, kind in enumerate(("human", "virtual", "human")):
        res = run_participant(ParticipantJob("III", i, 0, practice=False))
        cd.add(FinishedRun("III", kind, tuple(res.rows)))
    return cd


def cells(page: str, first: str) -> list[str]:
    """The cells of the table row whose first cell is `first`."""
    for row in re.findall(r"<tr>(.*?)</tr>", page):
        found = [re.sub(r"<[^>]+>", "", c) for c in re.findall(r"<t[dh][^>]*>(.*?)</t[dh]>", row)]
        if found and found[0] == first:
            return found
    raise AssertionError(f"no row {first!r}")


def test_the_page_shows_who_finished_each_setting_and_the_tests(klass):
    summary, counts = klass.summary(), klass.counts()
    page = class_html(summary, counts, "III", PAPER_TESTS["III"], False)
    assert page.startswith("<!doctype html>")
    assert "<title>Experiment III: the class</title>" in page
    assert "<h1>Experiment III: the class</h1>" in page
    assert '<meta http-equiv="refresh" content="5">' in page
    assert "People who finished: 2. Virtual participants: 1, not in the tables" in page
    assert "pseudo-haptics" in page.lower() and "mouse or a tablet" in page
    assert "not the paper&#x27;s devices" in page  # escaped, as every value
    assert not re.search(r"src=|https?://|@import|<script|<link", page)  # nothing loaded
    assert re.findall(r'href="([^"]*)"', page) == ["/class/trials.csv", "/class/new"]  # links
    for name, s in summary["settings"].items():
        row = cells(page, name)
        assert row[1] == str(s["n"]) and s["n"] == 6  # 2 people x 3 targets
        assert row[2] == f"{s['T_mean']:.2f}" and row[3] == f"{s['T_sd']:.2f}"
        assert row[4] == f"{1000 * s['D_mean']:.1f}" and row[5] == f"{1000 * s['D_sd']:.1f}"
    assert "T mean (s)" in page and "D mean (mm)" in page
    assert page.count(f">{MISSING}<") == 0 and len(summary["tests"]) == 12
    assert cells(page, "C2-C1")[6:8] == ["-7.28", "6.55e-09 **"]  # Table V, T
    bare = class_html(summary, counts, "III", {}, False)
    assert bare.count(f">{MISSING}<") == len(summary["tests"]) == 12
    for x in summary["tests"][:2]:
        row = next(
            c
            for c in (re.findall(r"<tr>(.*?)</tr>", page))
            if f"<td>{x['a']}-{x['b']}</td><td>{x['measure']}</td>" in c
        )
        assert f"<td>{x['t']:.2f}</td><td>{x['df']}</td><td>{x['p']:.3g}</td>" in row


def test_virtual_participants_are_said_to_be_included_when_they_are(klass):
    page = class_html(klass.summary(True), klass.counts(), "III", {}, True)
    assert "Virtual participants: 1, included in the tables." in page
    assert "participants)</h2>" in page and "(the class: 3 participants)" in page
    assert cells(page, "C2")[1] == "9"


def test_nobody_yet():
    page = class_html(None, {"human": 0, "virtual": 0}, "IV", {}, False)
    assert "<h1>Experiment IV: the class</h1>" in page and "No participant has finished" in page
    assert "<table>" not in page


def test_the_paper_beside_the_class_and_where_their_signs_agree(klass):
    summary = klass.summary()
    tests = {(x["a"], x["b"], x["measure"]): x for x in summary["tests"]}
    same, other = ("C3", "C2", "T"), ("C1", "C0", "D")
    paper = {
        same: (math.copysign(4.0, tests[same]["t"]), 0.004),
        other: (-math.copysign(2.5, tests[other]["t"]), 0.03),
    }
    page = class_html(summary, klass.counts(), "III", paper, False)
    rows = re.findall(r"<tr>(.*?)</tr>", page)
    agree = next(r for r in rows if "<td>C3-C2</td><td>T</td>" in r)
    assert f"<td>{paper[same][0]:.2f}</td><td>0.004 **</td>" in agree
    assert '<td class="agrees">\u2713 agrees</td>' in agree
    opposite = next(r for r in rows if "<td>C1-C0</td><td>D</td>" in r)
    assert '<td class="opposite">\u2717 opposite</td>' in opposite and "0.03" in opposite
    assert page.count(f">{MISSING}<") == 10


def test_agreement_is_by_the_sign_of_t():
    table = {("C3", "C2", "T"): (-3.2, 0.01), ("C2", "C1", "T"): (2.1, 0.04)}
    assert agreement(-0.5, table[("C3", "C2", "T")]) == "agrees"
    assert agreement(0.5, table[("C3", "C2", "T")]) == "opposite"
    assert agreement(7.0, table[("C2", "C1", "T")]) == "agrees"
    assert agreement(7.0, table.get(("C1", "C0", "T"))) == ""  # not in the table
    assert agreement(None, table[("C2", "C1", "T")]) == ""
    assert agreement(math.nan, table[("C2", "C1", "T")]) == ""
    assert agreement(1.0, (math.nan, 0.5)) == ""
    assert {e: len(t) for e, t in PAPER_TESTS.items()} == {"I": 12, "II": 6, "III": 12, "IV": 6}
    assert PAPER_TESTS["I"][("C2", "C1", "T")] == (-16.57, 2.78e-14)  # Table II
    assert PAPER_TESTS["IV"][("C5", "C4", "L")] == (8.98, 4.53e-8)  # Table VIII
    assert stars(PAPER_TESTS["I"][("C3", "C2", "T")][1]) == ""  # printed "(**)", p 0.125: ns


def test_everything_on_the_page_is_escaped(klass):
    summary = copy.deepcopy(klass.summary())
    summary["settings"]["<b>C9</b>"] = summary["settings"].pop("C5")
    summary["tests"][0]["a"] = '<img src=x onerror="alert(1)">'
    page = class_html(summary, {"human": 2}, "<script>alert(1)</script>", {}, False)
    assert "<script>" not in page and "<b>" not in page and "<img" not in page
    assert "&lt;script&gt;alert(1)&lt;/script&gt;: the class" in page
    assert "&lt;b&gt;C9&lt;/b&gt;" in page
    assert "&lt;img src=x onerror=&quot;alert(1)&quot;&gt;-C2" in page


def test_get_class_answers_the_page_on_this_machine_or_with_the_teachers_token(front, klass):
    server = front(klass)
    r = get(server.port, "/class")
    assert r.status == 200
    assert r.getheader("Content-Type") == "text/html; charset=utf-8"
    assert r.getheader("Cache-Control") == "no-store"
    page = r.body.decode("utf-8")
    assert page == class_html(klass.summary(), klass.counts(), "III", PAPER_TESTS["III"], False)
    r = get(server.port, "/class?virtual=1")
    assert "Virtual participants: 1, included in the tables." in r.body.decode()
    guarded = front(klass, token="sesame", teacher_token="teach")
    assert get(guarded.port, "/class").status == 403
    r = get(guarded.port, "/class?token=sesame&virtual=1")  # the students' token: not the view
    assert r.status == 403 and b"the class view is the teacher's" in r.body
    assert get(guarded.port, "/class/trials.csv?token=sesame").status == 403
    r = get(guarded.port, "/class?token=teach&virtual=1")
    assert r.status == 200 and b"(the class: 3 participants)" in r.body
    cookie = r.getheader("Set-Cookie")
    assert cookie.startswith(f"haptic_guide_teacher_{guarded.port}=teach;")
    r = get(guarded.port, "/class/trials.csv", Cookie=cookie.split(";")[0])
    assert r.status == 200 and r.body == (klass.path / "trials.csv").read_bytes()
    assert r.getheader("Content-Type") == "text/csv; charset=utf-8"
    assert 'filename="class-III-trials.csv"' in r.getheader("Content-Disposition")


def test_a_bad_trials_csv_on_disk_is_said_in_one_line_never_a_500(front, tmp_path):
    (tmp_path / "class").mkdir()
    server = front(ClassDir(tmp_path / "class"))
    trials = tmp_path / "class" / "trials.csv"
    header = ",".join(CLASS_FIELDS)
    for bad, why in (
        (lambda: trials.write_text(header + "\n" + "x" * 200_000 + "\n"), "field limit"),
        (lambda: (trials.unlink(), os.mkfifo(trials)), "is a FIFO"),
        (lambda: (trials.unlink(), trials.mkdir()), "is a folder"),
    ):
        bad()
        r = get(server.port, "/class")
        assert r.status == 409, (r.status, r.body)
        (line,) = r.body.decode().splitlines()
        assert line.startswith("haptic-guide: the class folder cannot be read: ") and why in line
