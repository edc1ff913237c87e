"""The rerun viewer layout for teaching, sent from code (live, recordings and review).

Left: the robot force f (f_x, f_y, |f| against the limit +-F), the proxy
displacement e (e_x, e_y, |e| against F/K), the joint torques (linkage only,
against +-F_tau), the human force h and the saturation flag (with the trials).
Middle: tool p, proxy p_s and desired p_d along x, and along y.
Right: the workspace seen from above (paths of the last few seconds and the
current points), the session settings and the trial log.

While live the plots scroll with the time cursor over the last `window_s`
seconds; in review (live=False) they show the whole recording.
"""

from __future__ import annotations

import rerun as rr
import rerun.blueprint as rrb

from app.telemetry.schema import TIMELINE

WINDOW_S = 5.0  # live plots show the last 5 s of sim time

_X = rr.SeriesLines.from_fields(visible_series=[True, False])
_Y = rr.SeriesLines.from_fields(visible_series=[False, True])


def _window(window_s: float) -> rrb.VisibleTimeRange:
    return rrb.VisibleTimeRange(
        TIMELINE,
        start=rrb.TimeRangeBoundary.cursor_relative(seconds=-window_s),
        end=rrb.TimeRangeBoundary.cursor_relative(),
    )


def _show(*visible: bool) -> rr.SeriesLines:
    return rr.SeriesLines.from_fields(visible_series=list(visible))


def _plot(
    name: str, contents: list[str], ranges: rrb.VisibleTimeRange | None, **kw
) -> rrb.TimeSeriesView:
    return rrb.TimeSeriesView(origin="/", contents=contents, name=name, time_ranges=ranges, **kw)


def _left(ranges: rrb.VisibleTimeRange | None, has_tau: bool) -> list[rrb.TimeSeriesView]:
    """f, e, tau (if has_tau), h and the saturation flag with the trials."""
    # /limits holds [+F, -F, +F/K, -F/K, +F_tau, -F_tau]; /derived/norms [|f|, |e|].
    force_limits = (
        _show(*([False] * 6)) if has_tau else _show(True, True, False, False, False, False)
    )
    left = [
        _plot(
            "f: robot force (N), |f| <= F",
            ["/signals/f", "/derived/norms", "/limits"],
            ranges,
            overrides={"/derived/norms": _show(True, False), "/limits": force_limits},
        ),
        _plot(
            "e = p_s - p: proxy displacement (m), |e| <= F/K",
            ["/signals/e", "/derived/norms", "/limits"],
            ranges,
            overrides={
                "/derived/norms": _show(False, True),
                "/limits": _show(False, False, not has_tau, not has_tau, False, False),
            },
        ),
    ]
    if has_tau:
        left.append(
            _plot(
                "tau: joint torques (N m), |tau_i| <= F_tau",
                ["/signals/tau", "/limits"],
                ranges,
                overrides={"/limits": _show(False, False, False, False, True, True)},
            )
        )
    left += [
        _plot("h: human force (N)", ["/signals/h"], ranges),
        _plot(
            "saturated (1 = force at its limit), in trial",
            ["/signals/saturated", "/trials/active"],
            ranges,
            axis_y=rrb.ScalarAxis(range=(-0.1, 1.1), zoom_lock=True),
        ),
    ]
    return left


def _middle(ranges: rrb.VisibleTimeRange | None) -> list[rrb.TimeSeriesView]:
    """p, p_s and p_d along x, and along y."""
    positions = ["/signals/p", "/signals/p_s", "/signals/p_d"]
    return [
        _plot("x: p, p_s, p_d (m)", positions, ranges, overrides={p: _X for p in positions}),
        _plot("y: p, p_s, p_d (m)", positions, ranges, overrides={p: _Y for p in positions}),
    ]


def _right(window_s: float) -> list:
    """The workspace from above, then the settings and the trial log as tabs."""
    workspace = rrb.Spatial2DView(
        origin="/workspace",
        name="workspace (top view): p blue, p_s orange, p_d green",
        # the paths of the last window_s seconds (live or not); the points: the newest
        overrides={"/workspace/paths": rrb.VisibleTimeRanges([_window(window_s)])},
    )
    return [
        workspace,
        rrb.Tabs(
            rrb.TextDocumentView(origin="/session", contents=["/session"], name="settings"),
            rrb.TextLogView(origin="/", contents=["/trials", "/session/changes"], name="trials"),
        ),
    ]


def make_blueprint(
    *, has_tau: bool = True, live: bool = True, window_s: float = WINDOW_S
) -> rrb.Blueprint:
    """The teaching layout. has_tau adds the joint-torque plot (linkage devices)."""
    if window_s <= 0:
        raise ValueError(f"window_s must be > 0 s, got {window_s!r}")
    ranges = _window(window_s) if live else None
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(*_left(ranges, has_tau)),
            rrb.Vertical(*_middle(ranges)),
            rrb.Vertical(*_right(window_s), row_shares=[3, 1]),
            column_shares=[3, 2, 2],
        ),
        rrb.TimePanel(timeline=TIMELINE, state="expanded"),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
    )


def save_blueprint(path: str, application_id: str, **kw) -> None:
    """Write the layout as a `.rbl` for the given application id (what `review` loads)."""
    make_blueprint(**kw).save(application_id, path)
