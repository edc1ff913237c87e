"""PNG plots: the paper's bar charts of mean and sd per setting, and the H sweep.

Bars follow `FIGURE_ORDER` (C3, C2, C1, C0, C5, C4, C2: C2 twice) so each
bar stands next to the ones it is compared with; the star marks of the
paired t-test between neighbours are drawn above them, as in the paper.
matplotlib is imported inside the functions (Agg backend, no display).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from scenes.presets import FIGURE_ORDER

from .stats import UNITS, stars

LABELS = {"T": "time T", "D": "path length D", "L": "mean log error L"}


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(plt, fig, path: str | Path) -> Path:
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path)
    plt.close(fig)
    return path


def bar_plot(summary: dict, measure: str, path: str | Path, title: str = "") -> Path:
    """Bars of `measure` mean +- sd per setting in FIGURE_ORDER, stars between neighbours."""
    plt = _pyplot()
    settings = summary["settings"]
    means = [settings[s][f"{measure}_mean"] for s in FIGURE_ORDER]
    sds = [settings[s][f"{measure}_sd"] or 0.0 for s in FIGURE_ORDER]
    means = [float("nan") if m is None else m for m in means]
    fig, ax = plt.subplots(figsize=(6.4, 3.8), dpi=100)
    x = range(len(FIGURE_ORDER))
    ax.bar(x, means, yerr=sds, capsize=4, color="#8aa8c8", edgecolor="black", linewidth=0.6)
    ax.set_xticks(list(x), list(FIGURE_ORDER))
    ax.set_ylabel(f"{LABELS.get(measure, measure)} ({UNITS.get(measure, '')})")
    ax.set_title(title or f"Experiment {summary['experiment']}: {LABELS.get(measure, measure)}")
    tests = {(t["a"], t["b"]): t for t in summary["tests"] if t["measure"] == measure}
    lo = min([0.0] + [m - s for m, s in zip(means, sds, strict=True) if m == m])
    hi = max([0.0] + [m + s for m, s in zip(means, sds, strict=True) if m == m])
    span = hi - lo if hi > lo else 1.0
    for i in range(len(FIGURE_ORDER) - 1):
        a, b = FIGURE_ORDER[i], FIGURE_ORDER[i + 1]
        t = tests.get((a, b)) or tests.get((b, a))
        if t is None or t["p"] is None:
            continue
        mark = stars(t["p"]) or "n.s."
        y = hi + 0.06 * span
        ax.plot([i + 0.1, i + 0.9], [y, y], color="black", linewidth=0.8)
        ax.text(i + 0.5, y + 0.01 * span, mark, ha="center", va="bottom", fontsize=8)
    ax.axhline(0.0, color="black", linewidth=0.6)
    ax.set_ylim(lo - (0.05 * span if lo < 0 else 0.0), hi + 0.2 * span)
    return _save(plt, fig, path)


def sweep_plot(rows: Sequence[dict], path: str | Path, title: str = "") -> Path:
    """Four panels against H (log axis): overshoot, T, D (positioning) and L (tracking)."""
    plt = _pyplot()
    panels = (
        ("overshoot_mm", "overshoot (mm)"),
        ("T_s", "time T (s)"),
        ("D_m", "path length D (m)"),
        ("L", "mean log error L (log10 m)"),
    )
    fig, axes = plt.subplots(1, 4, figsize=(13, 3.4), dpi=100)
    H = [r["H_s"] for r in rows]
    for ax, (key, label) in zip(axes, panels, strict=True):
        mean = [r.get(key) for r in rows]
        sd = [r.get(key + "_sd") or 0.0 for r in rows]
        ok = [i for i, m in enumerate(mean) if m is not None]
        ax.errorbar(
            [H[i] for i in ok],
            [mean[i] for i in ok],
            yerr=[sd[i] for i in ok],
            marker="o",
            capsize=3,
        )
        ax.set_xscale("log")
        ax.set_xlabel("H (s)")
        ax.set_ylabel(label)
        ax.axvline(0.1, color="grey", linestyle=":", linewidth=0.8)
        ax.grid(True, which="both", alpha=0.3)
    fig.suptitle(title or "Time constant H versus overshoot, time, path length and tracking")
    return _save(plt, fig, path)


def map_plot(rows: Sequence[dict], path: str | Path, title: str = "") -> Path:
    """Three heat maps over H (x, log) and arm stiffness k_a (y): overshoot, T and D.

    The H with the lowest mean T of each arm is marked with a white dot.
    """
    import numpy as np

    plt = _pyplot()
    Hs = sorted({r["H_s"] for r in rows})
    ks = sorted({r["k_a"] for r in rows})
    cell = {(r["k_a"], r["H_s"]): r for r in rows}
    panels = (("overshoot_mm", "overshoot (mm)"), ("T_s", "time T (s)"), ("D_m", "path D (m)"))
    fig, axes = plt.subplots(1, 3, figsize=(14, 3.8), dpi=100)
    for ax, (key, label) in zip(axes, panels, strict=True):
        z = np.array(
            [[np.nan if cell[k, h].get(key) is None else cell[k, h][key] for h in Hs] for k in ks]
        )
        im = ax.pcolormesh(np.arange(len(Hs) + 1), np.arange(len(ks) + 1), z, cmap="viridis")
        fig.colorbar(im, ax=ax, label=label)
        ax.set_xticks(np.arange(len(Hs)) + 0.5, [f"{h:.3g}" for h in Hs], rotation=60)
        ax.set_yticks(np.arange(len(ks)) + 0.5, [f"{k:.0f}" for k in ks])
        ax.set_xlabel("H (s)")
        ax.set_ylabel("arm stiffness k_a (N/m)")
        ax.set_title(label)
        if key == "T_s":
            for j, row in enumerate(z):
                if np.isfinite(row).any():
                    ax.plot(np.nanargmin(row) + 0.5, j + 0.5, "o", color="white", markersize=6)
    fig.suptitle(title or "H against arm stiffness")
    return _save(plt, fig, path)
