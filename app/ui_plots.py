"""The page's live plots (viser uPlot): the robot force against its limit, and
the proxy displacement |e| against F/K, over the last few seconds of a snapshot.

On device A under the torque-limited PSMC (eq. 16) the force plot shows
max|tau_i| against F_tau instead, and the F/K bound is not drawn.
"""

from __future__ import annotations

import numpy as np
import viser

from app.session import Snapshot
from scenes.sample import FIELDS

PLOT_SECONDS = 4.0  # live plot window, s

# (title, series) of the force plot: Cartesian limit F, or joint-torque limit F_tau.
PLOT_F = (
    "robot force |f| and its limit F",
    (
        viser.uplot.Series(label="t (s)"),
        viser.uplot.Series(label="|f| (N)", stroke="orange", width=2),
        viser.uplot.Series(label="F (N)", stroke="red", dash=[4, 4]),
    ),
)
PLOT_F_JOINT = (
    "joint torques max|tau_i| and their limit F_tau",
    (
        viser.uplot.Series(label="t (s)"),
        viser.uplot.Series(label="max|tau_i| (N m)", stroke="orange", width=2),
        viser.uplot.Series(label="F_tau (N m)", stroke="red", dash=[4, 4]),
    ),
)


class LivePlots:
    """The two plots, added to `gui` where this is built (inside a folder of the page)."""

    def __init__(self, gui: viser.GuiApi) -> None:
        self.joint = False  # the force plot shows joint torques (eq. 16)
        empty = (np.zeros(2), np.zeros(2), np.zeros(2))
        self.gui_plot_f = gui.add_uplot(
            empty,
            PLOT_F[1],
            title=PLOT_F[0],
            scales={"x": {"time": False}},
            aspect=2.0,
        )
        self.gui_plot_e = gui.add_uplot(
            empty,
            (
                viser.uplot.Series(label="t (s)"),
                viser.uplot.Series(label="|e| (mm)", stroke="purple", width=2),
                viser.uplot.Series(label="F/K (mm)", stroke="red", dash=[4, 4]),
            ),
            title="proxy displacement |e| and F/K",
            scales={"x": {"time": False}},
            aspect=2.0,
        )

    def draw(self, snap: Snapshot, s) -> None:
        """The last PLOT_SECONDS of the history; `s`: the setting shown (or None)."""
        h = snap.history
        if len(h) < 2:
            return
        keep = h[h[:, 0] >= h[-1, 0] - PLOT_SECONDS]
        t = keep[:, 0]
        f = np.hypot(keep[:, FIELDS.index("fx")], keep[:, FIELDS.index("fy")])
        e = np.hypot(keep[:, FIELDS.index("ex")], keep[:, FIELDS.index("ey")]) * 1e3
        joint = s is not None and s.controller == "tl_psmc"
        if joint != self.joint:  # eq. 16 limits the joint torques, not |f|
            self.joint = joint
            self.gui_plot_f.title, self.gui_plot_f.series = PLOT_F_JOINT if joint else PLOT_F
        if joint:
            tau = np.abs(keep[:, [FIELDS.index("tau1"), FIELDS.index("tau2")]])
            f = np.nan_to_num(tau.max(axis=1))
            F = np.full(len(t), s.F_tau)
            FK = np.full(len(t), np.nan)  # no F/K bound on e under a torque limit
        else:
            F = np.full(len(t), s.F if s is not None else np.nan)
            FK = np.full(len(t), s.F / s.K * 1e3 if s is not None and s.K > 0 else np.nan)
        self.gui_plot_f.data = (t, f, F)
        self.gui_plot_e.data = (t, e, FK)
