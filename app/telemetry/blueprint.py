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


def make_blueprint(
    *, has_tau: bool = True, live: bool = True, window_s: float = WINDOW_S
) -> rrb.Blueprint:
    """The teaching layout. has_tau adds the joint-torque plot (linkage devices)."""
    if window_s <= 0:
        raise ValueError(f"window_s must be > 0 s, got {window_s!r}")
    ranges = _window(window_s) if live else None

    def plot(name: str, contents: list[str], **kw) -> rrb.TimeSeriesView:
        return rrb.TimeSeriesView(
            origin="/", contents=contents, name=name, time_ranges=ranges, **kw
        )

    def show(*visible: bool) -> rr.SeriesLines:
        return rr.SeriesLines.from_fields(visible_series=list(visible))

    # /limits holds [+F, -F, +F/K, -F/K, +F_tau, -F_tau]; /derived/norms [|f|, |e|].
    force_limits = show(*([False] * 6)) if has_tau else show(True, True, False, False, False, False)
    left = [
        plot(
            "f: robot force (N), |f| <= F",
            ["/signals/f", "/derived/norms", "/limits"],
            overrides={"/derived/norms": show(True, False), "/limits": force_limits},
        ),
        plot(
            "e = p_s - p: proxy displacement (m), |e| <= F/K",
            ["/signals/e", "/derived/norms", "/limits"],
            overrides={
                "/derived/norms": show(False, True),
                "/limits": show(False, False, not has_tau, not has_tau, False, False),
            },
        ),
    ]
    if has_tau:
        left.append(
            plot(
                "tau: joint torques (N m), |tau_i| <= F_tau",
                ["/signals/tau", "/limits"],
                overrides={"/limits": show(False, False, False, False, True, True)},
            )
        )
    left += [
        plot("h: human force (N)", ["/signals/h"]),
        plot(
            "saturated (1 = force at its limit), in trial",
            ["/signals/saturated", "/trials/active"],
            axis_y=rrb.ScalarAxis(range=(-0.1, 1.1), zoom_lock=True),
        ),
    ]
    positions = ["/signals/p", "/signals/p_s", "/signals/p_d"]
    middle = [
        plot("x: p, p_s, p_d (m)", positions, overrides={p: _X for p in positions}),
        plot("y: p, p_s, p_d (m)", positions, overrides={p: _Y for p in positions}),
    ]
    workspace = rrb.Spatial2DView(
        origin="/workspace",
        name="workspace (top view): p blue, p_s orange, p_d green",
        # the paths of the last window_s seconds (live or not); the points: the newest
        overrides={"/workspace/paths": rrb.VisibleTimeRanges([_window(window_s)])},
    )
    right = [
        workspace,
        rrb.Tabs(
            rrb.TextDocumentView(origin="/session", contents=["/session"], name="settings"),
            rrb.TextLogView(origin="/", contents=["/trials", "/session/changes"], name="trials"),
        ),
    ]
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(*left),
            rrb.Vertical(*middle),
            rrb.Vertical(*right, row_shares=[3, 1]),
            column_shares=[3, 2, 2],
        ),
        rrb.TimePanel(timeline=TIMELINE, state="expanded"),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
    )


def save_blueprint(path: str, application_id: str, **kw) -> None:
    """Write the layout as a `.rbl` for the given application id (what `review` loads)."""
    make_blueprint(**kw).save(application_id, path)
