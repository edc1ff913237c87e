"""Blind while running: a rerun client connected to a tab's live stream before Take part
sees nothing of the run (no samples, no settings, no limits, no trial marks), while
the tab's recording (`serve --record`) holds all of it; /stats.json, read all through
the run, names no setting either (the page's frames: tests/e2e/test_hidden_setting.py).

The server is the real one with `--record PATH --rerun web` (`attach_to_server`), the
run is Experiment IV's protocol by the virtual participant (12 trials, about 50 s),
the client is rerun's own executable (`rerun <grpc url> --save live.rrd`), and both
files are read back with rerun's reader.
"""

from __future__ import annotations

import json
import re
import urllib.parse
import urllib.request
from types import SimpleNamespace

import numpy as np
import pytest

from app.telemetry.feed import attach_to_server
from app.web.page.panels.guidance import controller_menu
from app.web.server.load_report import one_server_stats
from app.web.server.routes import STATS_PATH, stats_route
from scenes.presets import COMPARISONS
from tests.support.browser import open_tab, view, wait_for
from tests.support.live_viewer import live_entities, live_rows, saving_live
from tests.support.recordings import read_back

pytestmark = pytest.mark.browser

RUN_S = 400  # the longest one virtual run of Exp. IV (12 trials) may take on a loaded machine, s


def grpc_uri_of(tab) -> str:
    """The live stream a tab's viewer link points at (its `?url=`)."""
    wait_for(lambda: tab.links.url, 30, "the tab's live viewer link")
    query = urllib.parse.urlparse(tab.links.url).query
    return urllib.parse.parse_qs(query)["url"][0]


def setting_words() -> re.Pattern:
    """A setting's name (C0-C5), or a law's name or menu label."""
    names = {w for label, law in controller_menu().items() for w in (label, law) if law != "none"}
    words = "|".join(re.escape(n) for n in sorted(names))
    return re.compile(rf"(?<!\w)(C[0-5]|{words})(?!\w)")


def temporal_ns(rows: dict, entity: str) -> np.ndarray:
    return np.array([r["_ns"] for r in rows.get(entity, []) if not r["_static"]], dtype=np.int64)


def strings_in(rows: dict) -> set[str]:
    out = set()
    for entity_rows in rows.values():
        for row in entity_rows:
            for value in row.values():
                for x in value if isinstance(value, list) else [value]:
                    if isinstance(x, str):
                        out.add(x)
    return out


def test_a_viewer_connected_before_the_run_sees_nothing_of_it(browser, demo_server, tmp_path):
    (tmp_path / "class").mkdir()
    demo = demo_server(class_dir=tmp_path / "class", class_experiment="IV")
    close_all = attach_to_server(demo, SimpleNamespace(record=tmp_path / "tab.rrd", rerun="web"))
    demo.door.routes[STATS_PATH] = stats_route(demo.door, lambda s: one_server_stats(demo, 8, s))
    stats_url = f"http://127.0.0.1:{demo.port}{STATS_PATH}"
    page, tab = open_tab(browser, demo)
    live = tmp_path / "live.rrd"
    with saving_live(grpc_uri_of(tab), live):
        wait_for(lambda: "signals/p" in live_entities(live), 60, "the live samples before the run")
        page.locator(f'[id="{tab.page.take_part.gui_virtual._impl.uuid}"]').click()
        stats = []

        def done() -> bool:  # meanwhile, /stats.json as a student's browser gets it
            p = view(tab).protocol
            if p is not None and p.status == "running":
                stats.append(urllib.request.urlopen(stats_url, timeout=30).read().decode())
            return p is not None and p.status == "done"

        wait_for(done, RUN_S, "the virtual participant's run done", every=1.0)
        # After the run the live stream goes on: the client has it once samples arrive again.
        rows0 = wait_for(lambda: live_rows(live), 60, "the live file readable")
        n0 = len(temporal_ns(rows0, "signals/p"))
        wait_for(lambda: len(temporal_ns(live_rows(live), "signals/p")) > n0, 60,
                 "live samples after the run")  # fmt: skip
    close_all()  # the tab's recording closed cleanly

    seen, kept = read_back(live), read_back(tmp_path / "tab.rrd")
    active = temporal_ns(kept, "trials/active")
    assert len(active) == 2 * 12, "the recording holds the 12 trials' starts and ends"
    changes = [r for r in kept["session/changes"] if not r["_static"]]
    names = {s for pair in COMPARISONS for s in pair}  # C0-C5, the run's settings
    run_changes = [r for r in changes if r["_ns"] <= active.max()]
    run_start = min(r["_ns"] for r in run_changes if r["_ns"] >= active.min() - 4_000_000_000)
    run_end = int(active.max())
    in_run = {r["setting"][0] for r in run_changes if run_start <= r["_ns"] <= run_end}
    assert in_run == names, f"the recording names every setting of the run: {in_run}"
    kept_p = temporal_ns(kept, "signals/p")
    steps = (run_end - run_start) // 625_000  # the run's steps at 1600 Hz
    assert ((kept_p >= run_start) & (kept_p <= run_end)).sum() >= steps, "every sample kept"

    # What the live client got: samples before and after the run, nothing in it.
    for entity in seen:
        ns = temporal_ns(seen, entity)
        during = ns[(ns >= run_start) & (ns <= run_end)]
        assert len(during) == 0, f"{entity}: {len(during)} rows during the run reached the viewer"
    live_p = temporal_ns(seen, "signals/p")
    assert (live_p < run_start).any() and (live_p > run_end).any()
    assert len(temporal_ns(seen, "trials")) == 0, "no trial mark reached the viewer"
    for r in seen.get("session/changes", []):
        assert r["_ns"] > run_end, f"a change of setting at {r['_ns']} ns reached the viewer"
    assert "setting hidden" not in strings_in(seen)

    assert len(stats) > 10 and all(json.loads(text)["n_sessions"] == 1 for text in stats)
    leaks = [m.group(0) for text in stats if (m := setting_words().search(text))]
    assert not leaks, f"/stats.json named {leaks[:5]} during the run"
