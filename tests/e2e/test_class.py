"""The class as the cohort, end to end: two tabs take Experiment III's protocol with the
autopilot's virtual participant, their trials are pooled in the class's folder, /class
shows the statistics; a run that is stopped adds nothing."""

from __future__ import annotations

import csv
import json
import re
import urllib.request

import pytest

from app.lab.class_dir import CLASS_FIELDS
from app.lab.stats import stars, summarize
from app.realtime.world_view import build_world
from scenes.presets import COMPARISONS
from tests.support.browser import open_tab, view, wait_for

pytestmark = pytest.mark.browser

RUN_S = 600  # the longest two virtual runs of 36 trials may take on a loaded machine, s


@pytest.fixture
def class_demo(demo_server, tmp_path):
    return demo_server(class_dir=tmp_path, class_experiment="III")


def _button(page, handle):
    return page.locator(f'[id="{handle._impl.uuid}"]')


def _rows(path):
    with path.open(newline="") as fh:
        reader = csv.DictReader(fh)
        assert tuple(reader.fieldnames) == CLASS_FIELDS
        return list(reader)


def test_two_tabs_take_the_protocol_and_the_class_pools_them(browser, class_demo, tmp_path):
    from app.web.server.routes import CLASS_PATH, class_route

    tabs = [open_tab(browser, class_demo) for _ in range(2)]
    second = tabs[1][1]  # on tracking: Take part switches it to the class's positioning
    tracking = build_world("B", "tracking", "C2")
    second.session.call(lambda w: second.session.replace_world(tracking))
    wait_for(lambda: second.page.echo.shown("world") == tracking.serial, 20, "tracking shown")
    for page, tab in tabs:
        _button(page, tab.page.take_part.gui_virtual).click()
    wait_for(lambda: view(second).task == "positioning", 20, "the class's task")
    for page, tab in tabs:
        wait_for(lambda tab=tab: view(tab).hidden, 20, "the protocol running")
        page.get_by_text("setting hidden", exact=False).first.wait_for(timeout=20_000)
        page.get_by_text("of 36", exact=False).first.wait_for(timeout=20_000)
        assert not page.get_by_text("Guidance", exact=True).first.is_visible()
    wait_for(lambda: all(view(t).protocol.trial >= 7 for _, t in tabs), 120, "trial 7")
    line = tabs[0][0].get_by_text(re.compile(r"Trial \d+ of 36")).first
    wait_for(lambda: int(re.search(r"Trial (\d+) of", line.inner_text()).group(1)) >= 7, 20,
             "the page at trial 7 or later")  # fmt: skip

    def pooled() -> bool:
        path = tmp_path / "trials.csv"
        return path.exists() and len(_rows(path)) == 72

    wait_for(pooled, RUN_S, "both participants pooled")
    rows = _rows(tmp_path / "trials.csv")
    ids = {r["participant"] for r in rows}
    assert len(ids) == 2 and {r["kind"] for r in rows} == {"virtual"}
    assert {r["experiment"] for r in rows} == {"III"}
    for page, tab in tabs:
        page.get_by_text("Pooled in the class", exact=False).first.wait_for(timeout=30_000)
        assert page.get_by_text("Guidance", exact=True).first.is_visible()  # back on show
        assert not view(tab).hidden and view(tab).protocol.status == "done"

    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["experiment"] == "III" and summary["participants"] == 0  # humans only
    both = class_demo.class_dir.summary(include_virtual=True)
    main = [r for r in class_demo.class_dir.rows() if r["block"] == "main"]
    assert both == summarize("III", "positioning", main, 2, None, COMPARISONS)
    assert both["settings"]["C2"]["n"] + sum(r["timeout"] for r in main
                                             if r["setting"] == "C2") == 6  # fmt: skip

    # /class, as the server answers it (loopback): the class's tests with the virtual ones.
    class_demo.door.routes[CLASS_PATH] = class_route(class_demo.door, class_demo.class_dir)
    url = f"http://127.0.0.1:{class_demo.port}{CLASS_PATH}?virtual=1"
    html = urllib.request.urlopen(url, timeout=30).read().decode()
    assert "Experiment III" in html and "C3-C2" in html.replace("&ndash;", "-")

    # A run that is stopped adds nothing.
    page, tab = tabs[0]
    _button(page, tab.page.take_part.gui_start).click()
    wait_for(lambda: view(tab).hidden, 20, "a person's run")
    page.get_by_text("Trial 1 of 36", exact=False).first.wait_for(timeout=20_000)
    _button(page, tab.page.take_part.gui_stop).click()
    wait_for(lambda: view(tab).protocol.status == "abandoned", 20, "abandoned")
    page.get_by_text("Abandoned after", exact=False).first.wait_for(timeout=20_000)
    class_demo.class_dir.close()
    assert len(_rows(tmp_path / "trials.csv")) == 72


def _student_tab(browser, demo):
    """A tab of the students' link (with their token), once its session is on."""
    from tests.support.browser import canvas_aspect, wait_ready

    before = set(demo.tabs)
    page = browser.context.new_page()
    page.goto(demo.url + "&fixedDpr=0.5")

    def new_tab():
        return next(
            (
                t
                for cid, t in list(demo.tabs.items())
                if cid not in before and canvas_aspect(t.client.camera) is not None
            ),
            None,
        )

    tab = wait_for(new_tab, 60, "a session for the student's tab")
    wait_ready(page, ["/ws/tool/grab", "/ws/tool"])
    return page, tab


def test_the_class_view_to_project_the_join_code_progress_and_the_teachers_controls(
    browser, demo_server, tmp_path
):
    from app.lab.class_dir import ClassDir, FinishedRun
    from app.lab.experiment import ParticipantJob, run_participant
    from app.web.server.join import qr_code
    from app.web.server.routes import serve_class
    from scenes.presets import FIGURE_ORDER
    from tests.support.net import non_loopback_address
    from tests.support.qr import svg_modules

    with ClassDir(tmp_path) as before:  # a class of three people, before the lesson
        for i in range(3):
            res = run_participant(ParticipantJob("III", i, 0, practice=False))
            before.add(FinishedRun("III", "human", tuple(res.rows)))
    demo = demo_server(host="0.0.0.0", class_dir=tmp_path, class_experiment="III")
    address = non_loopback_address()
    assert address is not None and f"//{address}:{demo.port}/?token={demo.token}" in demo.url
    teacher = demo.door.teacher_token
    assert teacher and teacher != demo.token
    serve_class(demo.door, demo.class_dir, demo.url)
    view_url = f"http://{address}:{demo.port}/class?token={teacher}"

    # The students' token does not open the class view (from another address than loopback).
    page = browser.context.new_page()
    denied = page.goto(f"http://{address}:{demo.port}/class?token={demo.token}")
    assert denied.status == 403 and "the teacher's" in page.inner_text("body")

    student, tab = _student_tab(browser, demo)
    _button(student, tab.page.take_part.gui_virtual).click()
    wait_for(lambda: view(tab).hidden and view(tab).protocol.trial >= 2, 120, "trial 2 running")

    assert page.goto(view_url).status == 200
    summary = demo.class_dir.summary()
    for measure, factor, fmt in (("T", 1.0, "{:.2f}"), ("D", 1000.0, "{:.1f}")):
        svg = page.locator(f'svg.plot[data-measure="{measure}"]')
        bars = svg.locator("rect.bar")
        got = [(bars.nth(i).get_attribute("data-setting"), bars.nth(i).get_attribute("data-mean"))
               for i in range(bars.count())]  # fmt: skip
        assert got == [(s, fmt.format(summary["settings"][s][f"{measure}_mean"] * factor))
                       for s in FIGURE_ORDER]  # fmt: skip
        marks = svg.locator("g.sig")
        shown = {(marks.nth(i).get_attribute("data-a"), marks.nth(i).get_attribute("data-b")):
                 marks.nth(i).text_content() for i in range(marks.count())}  # fmt: skip
        assert shown == {
            (t["a"], t["b"]): stars(t["p"])
            for t in summary["tests"]
            if t["measure"] == measure and t["p"] is not None and stars(t["p"])
        }
        assert bars.first.bounding_box()["height"] > 20  # drawn, not an empty box
    assert page.locator("g.sig").count() > 0  # three people: some comparison is significant

    # The students' link as text and QR code (the rendered modules are segno's for it).
    assert page.inner_text("p.url") == demo.url
    qr = page.locator("svg.qr").evaluate("e => e.outerHTML")
    assert svg_modules(qr) == [[bool(m) for m in row] for row in qr_code(demo.url).matrix]
    assert page.locator("svg.qr").bounding_box()["width"] > 150

    # Who is taking part now: the run's trial, never its setting.
    assert page.inner_text("p.running") == "Taking part now: 1"
    item = page.inner_text("ul.progress li")
    assert re.fullmatch(r"trial \d+ of 36( \(practice\))? \(virtual\)", item), item
    aside = page.inner_text("aside").replace(demo.url, "")  # (its random token may hold "C6")
    assert not re.search(r"C\d|PD", aside)  # no setting's name

    # The download is trials.csv's bytes.
    with page.expect_download() as got:
        page.click("a.download")
    assert got.value.path().read_bytes() == (tmp_path / "trials.csv").read_bytes()

    # A new class while a run is on: the page that asks says so, the POST is a 409.
    page.goto(view_url)
    with page.expect_navigation(url=re.compile(r"/class/new$")):
        page.click("a.new")
    assert "1 taking part now" in page.inner_text("body")
    with page.expect_response(lambda r: r.url.endswith("/class/new")) as answer:
        page.click("form.new button")
    assert answer.value.status == 409 and answer.value.request.method == "POST"
    page.wait_for_load_state()
    assert "running the protocol" in page.inner_text("body")
    assert (tmp_path / "trials.csv").exists()

    _button(student, tab.page.take_part.gui_stop).click()
    wait_for(lambda: not demo.class_dir.running(), 30, "the run's progress gone")
    files = {p.name: p.read_bytes() for p in tmp_path.iterdir()
             if p.is_file() and p.name != ".class.lock"}  # fmt: skip
    page.goto(f"http://{address}:{demo.port}/class/new")  # the teacher's cookie: no token
    with page.expect_navigation(url=re.compile(r"/class\?moved=")):
        page.click("form.new button")
    moved = re.search(r"moved=(class-\d{8}-\d{6})", page.url).group(1)
    assert {p.name: p.read_bytes() for p in (tmp_path / moved).iterdir()} == files
    body = page.inner_text("body")
    assert "No participant has finished yet" in body and f"{moved}/ of the class folder" in body
    assert page.locator("svg.plot").count() == 0 and "People who finished: 0." in body
