"""The class view's plots: per measure, the class's mean +- sd per setting, as one inline
SVG drawn here (no assets, no script), in the paper's order and with its marks.

As the paper's Figs. 6, 10, 14 and 15 and `app.lab.figures.bar_plot`: one bar per
entry of `FIGURE_ORDER` (C3, C2, C1, C0, C5, C4, C2: C2 twice, so each bar stands
next to the ones it is compared with), its height the mean, a whisker of +- one sd,
and over each neighbouring pair whose paired t-test is significant a bracket with
its stars (* p < 0.05, ** p < 0.01). A setting with no mean yet has no bar, and its
label says "no data". Every bar carries `data-setting` and `data-mean` (the mean in
the unit shown), every bracket `data-a`, `data-b` and `data-p`: what the tests read.
"""

from __future__ import annotations

import html
import math

from app.lab.stats import stars
from scenes.presets import FIGURE_ORDER

# measure -> (unit shown, factor from the summary's SI unit, format)
SHOWN = {"T": ("s", 1.0, "{:.2f}"), "D": ("mm", 1000.0, "{:.1f}"), "L": ("log10 m", 1.0, "{:.2f}")}
NAMES = {"T": "time T", "D": "path length D", "L": "mean log error L"}
W, H = 640, 420  # the viewBox, in its units
LEFT, RIGHT, TOP, BOTTOM = 104, 12, 30, 62  # margins of the plot area, viewBox units
FONT = 26  # tick and label size, viewBox units (the page scales the whole plot)
BRACKET = 34  # height of one bracket row, viewBox units
BAR_FILL, BAR_EDGE = "#8aa8c8", "#1b2b3b"


def measure_svg(summary: dict, measure: str) -> str:
    """The plot of `measure` ("T", "D" or "L") of a summary (Contract 4) as one `<svg>`."""
    unit, factor, fmt = SHOWN[measure]
    settings = summary["settings"]
    means = [_scaled(settings.get(s, {}).get(f"{measure}_mean"), factor) for s in FIGURE_ORDER]
    sds = [_scaled(settings.get(s, {}).get(f"{measure}_sd"), factor) or 0.0 for s in FIGURE_ORDER]
    marks = _marks(summary, measure)
    lo = min([0.0] + [m - s for m, s in zip(means, sds, strict=True) if m is not None])
    hi = max([0.0] + [m + s for m, s in zip(means, sds, strict=True) if m is not None])
    span = (hi - lo) or 1.0
    rows = 2 if marks else 1  # room above the bars for the brackets, in bracket rows
    plot_h = H - TOP - BOTTOM - rows * BRACKET
    y_of = _scale(lo, hi, TOP + rows * BRACKET, plot_h)
    step = (W - LEFT - RIGHT) / len(FIGURE_ORDER)
    out = [
        f'<svg class="plot" data-measure="{measure}" viewBox="0 0 {W} {H}" '
        f'role="img" font-size="{FONT}" '
        f'font-family="system-ui,sans-serif" aria-label="{_e(_title(measure))}">'
    ]
    out += _axis(lo, hi, span, y_of, unit, measure)
    for i, (name, m, sd) in enumerate(zip(FIGURE_ORDER, means, sds, strict=True)):
        x = LEFT + i * step
        cx = x + step / 2
        out.append(f'<text x="{cx:.1f}" y="{H - BOTTOM + 34}" text-anchor="middle">{name}</text>')
        if m is None:
            out.append(f'<text x="{cx:.1f}" y="{y_of(0.0) - 8:.1f}" text-anchor="middle" '
                       f'font-size="{FONT * 0.7:g}" fill="#666">no data</text>')  # fmt: skip
            continue
        top, base = sorted((y_of(m), y_of(0.0)))
        out.append(
            f'<rect class="bar" data-setting="{name}" data-mean="{fmt.format(m)}" '
            f'x="{x + step * 0.18:.1f}" y="{top:.1f}" width="{step * 0.64:.1f}" '
            f'height="{max(base - top, 0.5):.1f}" fill="{BAR_FILL}" stroke="{BAR_EDGE}"/>'
        )
        if sd:
            y1, y2 = y_of(m - sd), y_of(m + sd)
            out.append(
                f'<path class="sd" d="M{cx:.1f} {y1:.1f}V{y2:.1f}M{cx - 9:.1f} {y1:.1f}h18'
                f'M{cx - 9:.1f} {y2:.1f}h18" stroke="#000" stroke-width="2" fill="none"/>'
            )
    for i, a, b, p in marks:  # just above the taller of the two; every other one higher
        tops = [y_of(v + s) for v, s in ((means[i], sds[i]), (means[i + 1], sds[i + 1]))
                if v is not None]  # fmt: skip
        y = min([*tops, y_of(0.0)]) - 12 - (BRACKET / 2 if i % 2 else 0)
        x1, x2 = LEFT + (i + 0.5) * step, LEFT + (i + 1.5) * step
        out.append(
            f'<g class="sig" data-a="{a}" data-b="{b}" data-p="{p:.3g}">'
            f'<path d="M{x1:.1f} {y + 8:.1f}V{y:.1f}H{x2:.1f}V{y + 8:.1f}" stroke="#a11" '
            f'stroke-width="2.5" fill="none"/><text x="{(x1 + x2) / 2:.1f}" y="{y - 4:.1f}" '
            f'text-anchor="middle" font-size="{FONT * 1.3:g}" fill="#a11" font-weight="bold">'
            f"{stars(p)}</text></g>"
        )
    out.append("</svg>")
    return "".join(out)


def _title(measure: str) -> str:
    return f"{NAMES[measure]} ({SHOWN[measure][0]}): mean and sd per setting"


def _marks(summary: dict, measure: str) -> list[tuple[int, str, str, float]]:
    """(i, a, b, p) of each significant test between neighbours i, i + 1 of FIGURE_ORDER."""
    tests = {(t["a"], t["b"]): t for t in summary["tests"] if t["measure"] == measure}
    out = []
    for i in range(len(FIGURE_ORDER) - 1):
        a, b = FIGURE_ORDER[i], FIGURE_ORDER[i + 1]
        t = tests.get((a, b)) or tests.get((b, a))
        if t is not None and t["p"] is not None and stars(t["p"]):
            out.append((i, t["a"], t["b"], float(t["p"])))
    return out


def _axis(lo, hi, span, y_of, unit: str, measure: str) -> list[str]:
    """The y axis: its line, ticks at round steps, grid lines, the label; the zero line."""
    out = [f'<line x1="{LEFT}" x2="{LEFT}" y1="{y_of(hi):.1f}" y2="{y_of(lo):.1f}" '
           'stroke="#000" stroke-width="2"/>']  # fmt: skip
    step = _nice(span / 4)
    v = math.ceil(lo / step) * step
    while v <= hi + 1e-9 * span:
        y = y_of(v)
        label = f"{v:.{max(0, -math.floor(math.log10(step)))}f}" if step < 1 else f"{v:.0f}"
        out.append(f'<line x1="{LEFT - 6}" x2="{W - RIGHT}" y1="{y:.1f}" y2="{y:.1f}" '
                   'stroke="#ccc"/>')  # fmt: skip
        out.append(
            f'<text x="{LEFT - 10}" y="{y + FONT * 0.35:.1f}" text-anchor="end">{label}</text>'
        )
        v += step
    mid = (y_of(lo) + y_of(hi)) / 2
    out.append(f'<text transform="translate(24 {mid:.1f}) rotate(-90)" text-anchor="middle">'
               f"{measure} ({_e(unit)})</text>")  # fmt: skip
    out.append(f'<line x1="{LEFT}" x2="{W - RIGHT}" y1="{y_of(0.0):.1f}" y2="{y_of(0.0):.1f}" '
               'stroke="#000" stroke-width="2"/>')  # fmt: skip
    return out


def _scale(lo: float, hi: float, top: float, height: float):
    span = (hi - lo) or 1.0
    return lambda v: top + (hi - v) / span * height


def _nice(raw: float) -> float:
    """A round step (1, 2 or 5 times a power of ten) near `raw`."""
    if raw <= 0 or not math.isfinite(raw):
        return 1.0
    power = 10 ** math.floor(math.log10(raw))
    return next(k * power for k in (1, 2, 5, 10) if k * power >= raw)


def _scaled(v: float | None, factor: float) -> float | None:
    return None if v is None or not math.isfinite(v) else v * factor


def _e(v: object) -> str:
    return html.escape(str(v), quote=True)
