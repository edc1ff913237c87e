"""The class view: one standalone HTML page of a class's results (`serve --class DIR`),
made to be projected.

`class_html` is pure: a summary (Contract 4, `app.lab.class_dir.ClassDir.summary`),
the finished participants per kind, the paper's tests (`app.lab.paper`), the runs in
progress (their trial, never their setting) and the students' link in, the page out:
the link as text and QR code (app/web/server/join.py), who is running now, one plot
per measure (app/web/server/class_plot.py), the tables, and the teacher's controls
(download trials.csv; a new class, POST). Its type scales with the window's width
(readable from the back of a room at 1920x1080 and at 1280x800). It reloads itself
every `REFRESH_S` s (a meta refresh: the numbers move as participants finish), loads
nothing from anywhere (no script, no asset), and escapes every value. The routes are
`app.web.server.routes.serve_class`.
"""

from __future__ import annotations

import html
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from app.lab.class_progress import SAVING, Progress
from app.lab.paper import agreement
from app.lab.stats import stars
from app.web.server.class_plot import NAMES, SHOWN, measure_svg
from app.web.server.join import qr_svg

REFRESH_S = 5  # the page reloads itself this often, s
MARKS = {"agrees": "\u2713 agrees", "opposite": "\u2717 opposite", "": ""}
MISSING = "not in the spec"
PSEUDO_HAPTICS = (
    "Pseudo-haptics: each participant moved a mouse or a tablet pen driving a simulated "
    "device, not the paper's devices, so the force was seen, not felt. Compare the class's "
    "tests with the paper's by their sign, not by their size."
)
LOOPBACK_ONLY = (
    "Only this machine can open this link: serve --host 0.0.0.0 for the students' devices."
)
# The type follows the window's width: 1.5vw is 29 px at 1920 and 19 px at 1280 wide.
_STYLE = (
    "html{font-size:clamp(16px,1.5vw,36px)}"
    "body{font-family:system-ui,sans-serif;margin:0.5em 1em;line-height:1.25}"
    "h1{font-size:1.6em;margin:0.1em 0 0.3em}h2{font-size:1.15em;margin:0.4em 0 0.25em}"
    ".layout{display:grid;grid-template-columns:minmax(11em,15em) 1fr;gap:0 1.5em}"
    "@media (max-width:900px){.layout{grid-template-columns:1fr}}"
    ".qr{display:block;width:100%;max-width:15em;height:auto}"
    ".url{font-family:ui-monospace,monospace;font-size:0.85em;word-break:break-all;margin:0.3em 0}"
    ".plots{display:grid;grid-template-columns:repeat(auto-fit,minmax(20em,1fr));gap:0 1.2em}"
    ".plot{width:100%;height:auto;max-width:44em}figure{margin:0}"
    ".running{font-size:1.3em;font-weight:bold;margin:0.6em 0 0.2em}"
    ".progress{padding:0;margin:0.2em 0}.progress li{display:inline-block;"
    "border:2px solid #1b2b3b;border-radius:0.4em;padding:0 0.35em;margin:0.1em 0.25em 0.1em 0}"
    ".tables{font-size:0.8em}"
    "table{border-collapse:collapse;margin:0.5em 0 1.2em}"
    "th,td{border:1px solid #999;padding:0.2em 0.5em;text-align:right}"
    "th:first-child,td:first-child{text-align:left}"
    ".note{background:#f3f0e0;padding:0.4em 0.7em}.agrees{color:#176117}.opposite{color:#a11}"
    ".controls{border-top:2px solid #999;margin-top:1em;font-size:0.85em}"
    "button{font-size:1em;padding:0.2em 0.7em}"
)


@dataclass(frozen=True)
class Join:
    """The students' link (`url`, with their token when one is needed), and whether it
    is this machine's only (a loopback bind: other devices cannot open it)."""

    url: str
    loopback: bool = False


def class_html(
    summary: dict | None,
    counts: Mapping[str, int],
    experiment: str,
    paper: Mapping[tuple[str, str, str], tuple[float, float]],
    include_virtual: bool,
    *,
    running: Sequence[Progress] = (),
    join: Join | None = None,
    moved: str = "",
) -> str:
    """The page of a class of experiment `experiment`: the students' link (`join`, text
    and QR code), the runs in progress (`running`: their trial), who finished (`counts`,
    humans and virtual; whether the virtual ones are in `summary`), a plot per measure
    of each setting's mean and sd with the significant comparisons marked, each
    setting's n, mean and sd, and the paired t-tests with the paper's t and p beside
    them (`paper`: (a, b, measure) -> (t, p), "not in the spec" where missing) and
    whether the signs agree; then the controls. `summary` None: nobody has finished
    yet. `moved`: the sub-folder a new class just moved the last one's files to."""
    title = f"Experiment {experiment}: the class"
    parts = [
        "<!doctype html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f'<meta http-equiv="refresh" content="{REFRESH_S}">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>{_e(title)}</title><style>{_STYLE}</style></head><body>",
        f"<h1>{_e(title)}</h1>",
        '<div class="layout"><aside>',
        *_join(join),
        *_running(running),
        f'<p class="who">{_e(_who(counts, include_virtual))}</p>',
        "</aside><main>",
    ]
    if moved:
        parts.append(f'<p class="note moved">A new class: the last one\'s files are in '
                     f"{_e(moved)}/ of the class folder.</p>")  # fmt: skip
    if summary is None:
        parts.append("<p>No participant has finished yet. This page reloads itself.</p>")
    else:
        measures = [m for m in SHOWN if any(f"{m}_mean" in s for s in summary["settings"].values())]
        parts += _plots(summary, measures)
        parts.append(f'<p class="note">{_e(PSEUDO_HAPTICS)}</p>')
        parts.append('<section class="tables">')
        parts += _settings_table(summary, measures) + _tests_table(summary, paper)
        parts.append("</section>")
    parts += _controls(summary is not None)
    parts.append("</main></div></body></html>")
    return "\n".join(parts) + "\n"


def _join(join: Join | None) -> list[str]:
    """The students' link, as text and as a QR code."""
    if join is None:
        return []
    note = f'<p class="note">{_e(LOOPBACK_ONLY)}</p>' if join.loopback else ""
    return [
        '<section class="join"><h2>Join: scan, or open</h2>',
        qr_svg(join.url),
        f'<p class="url">{_e(join.url)}</p>{note}</section>',
    ]


def _running(running: Sequence[Progress]) -> list[str]:
    """How many run the protocol now, and at which trial (nothing else of their run)."""
    n = len(running)
    out = [f'<p class="running">Taking part now: {n}</p>']
    if running:
        items = "".join(
            f"<li>trial {p.trial} of {p.trials}"
            + (f" ({p.block})" if p.block in ("practice", SAVING) else "")
            + (" (virtual)" if p.kind == "virtual" else "") + "</li>"
            for p in running
        )  # fmt: skip
        out.append(f'<ul class="progress">{items}</ul>')
    return out


def _plots(summary: dict, measures: list[str]) -> list[str]:
    """One plot per measure, in the paper's order, the significant comparisons marked."""
    out = ['<section class="plots">']
    for m in measures:
        caption = f"{NAMES[m]} ({SHOWN[m][0]}): mean \u00b1 sd"
        out.append(f"<figure><h2>{_e(caption)}</h2>{measure_svg(summary, m)}</figure>")
    out.append("</section>")
    out.append("<p>Bars: the class's mean per setting, whiskers \u00b1 one sd, in the "
               "paper's order (C2 twice). Red brackets: the paired t-test between the two "
               "is significant, * p &lt; 0.05, ** p &lt; 0.01.</p>")  # fmt: skip
    return out


def _controls(has_trials: bool) -> list[str]:
    """Download trials.csv; start a new class (a page that asks first: `new_class_html`)."""
    out = ['<section class="controls"><h2>The teacher\'s controls</h2><p>']
    if has_trials:
        out.append('<a class="download" href="/class/trials.csv" download>Download '
                   "trials.csv</a> (every trial of this class) \u00b7 ")  # fmt: skip
    out.append('<a class="new" href="/class/new">Start a new class\u2026</a></p></section>')
    return out


def new_class_html(experiment: str, counts: Mapping[str, int], running: int) -> str:
    """The page that asks before a new class (GET /class/new; no reload, so the teacher's
    click is not lost): what moves, and the button that POSTs to /class/new."""
    people = sum(int(n) for n in counts.values())
    busy = (f"<p class=\"note\">{running} taking part now: a new class waits until they "
            "finish (or close their tabs).</p>" if running else "")  # fmt: skip
    return "\n".join([
        "<!doctype html>",
        '<html lang="en"><head><meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>A new class?</title><style>{_STYLE}</style></head><body>",
        f"<h1>Experiment {_e(experiment)}: start a new class?</h1>",
        f"<p>The {people} participants who finished, their trials.csv, summary, tables, "
        "plots and recordings move into a dated sub-folder of the class folder "
        "(class-YYYYmmdd-HHMMSS). Nothing is deleted. The class view then starts empty.</p>",
        busy,
        '<form class="new" method="post" action="/class/new">'
        '<button type="submit">Start a new class</button> '
        '<a href="/class">Back to the class</a></form>',
        "</body></html>",
    ]) + "\n"  # fmt: skip


def _who(counts: Mapping[str, int], include_virtual: bool) -> str:
    humans, virtual = int(counts.get("human", 0)), int(counts.get("virtual", 0))
    text = f"People who finished: {humans}."
    if virtual:
        text += f" Virtual participants: {virtual}, " + (
            "included in the tables." if include_virtual
            else "not in the tables (/class?virtual=1 includes them)."
        )  # fmt: skip
    elif include_virtual:
        text += " Virtual participants: none."
    return text


def _settings_table(summary: dict, measures: list[str]) -> list[str]:
    head = ["setting", "n"]
    for m in measures:
        head += [f"{m} mean ({SHOWN[m][0]})", f"{m} sd"]
    rows = ["<h2>Each setting</h2>", f"<table>{_tr(head, 'th')}"]
    for name, s in summary["settings"].items():
        cells = [name, s.get("n", 0)]
        for m in measures:
            cells += [_value(m, s.get(f"{m}_mean")), _value(m, s.get(f"{m}_sd"))]
        rows.append(_tr(cells))
    rows.append("</table>")
    return rows


def _tests_table(summary: dict, paper: Mapping) -> list[str]:
    head = ["comparison", "measure", "t", "df", "p", "", "paper t", "paper p", "sign"]
    rows = [
        f"<h2>Paired t-tests (the class: {_e(summary['participants'])} participants)</h2>",
        f"<table>{_tr(head, 'th')}",
    ]
    for x in summary["tests"]:
        t, p = x["t"], x["p"]
        ref = paper.get((x["a"], x["b"], x["measure"]))
        sign = agreement(t, ref)
        ours = [f"{x['a']}-{x['b']}", x["measure"], _num(t, "{:.2f}"), x["df"], _num(p, "{:.3g}")]
        ours.append(stars(p) if p is not None else "")
        if ref is None:
            theirs = f'<td colspan="2">{_e(MISSING)}</td>'
        else:
            theirs = _tds([_num(ref[0], "{:.2f}"), f"{_num(ref[1], '{:.3g}')} {stars(ref[1])}"])
        mark = f'<td class="{_e(sign)}">{_e(MARKS[sign])}</td>'
        rows.append(f"<tr>{_tds(ours)}{theirs}{mark}</tr>")
    rows += [
        "</table>",
        "<p>* p &lt; 0.05, ** p &lt; 0.01 (paired two-sided t-test of a - b, pairs: the "
        "same participant, and target in positioning). \u2713: the class's t has the sign "
        "of the paper's.</p>",
    ]
    return rows


def _tr(cells: list, tag: str = "td") -> str:
    return f"<tr>{_tds(cells, tag)}</tr>"


def _tds(cells: list, tag: str = "td") -> str:
    return "".join(f"<{tag}>{_e(c)}</{tag}>" for c in cells)


def _value(measure: str, v: float | None) -> str:
    _, factor, fmt = SHOWN[measure]
    return _num(None if v is None else v * factor, fmt)


def _num(v: float | None, fmt: str) -> str:
    return "\u2013" if v is None else fmt.format(v)


def _e(v: object) -> str:
    return html.escape(str(v), quote=True)
