"""The page's status line: task, phase, sim time, lag, RTF, stalls, frames per second,
errors.

`FrameRate` counts the workspace's frames (the page's redraws at up to 30 a second,
whether or not anything moved): what a student sees of the server's pace. The
status line and `/stats.json` (`fps`) show it.
"""

from __future__ import annotations

import viser

from app.realtime.snapshot import Snapshot
from app.realtime.world_view import WorldView
from app.web.draw.sending import Every

STATUS_PERIOD = 0.25  # wall time between status-line updates, s
FPS_WINDOW = 1.0  # wall time over which the frames are counted, s


class FrameRate:
    """Frames a second over the last window of at least `window` s of wall time
    (`fps`: 0 until the first window has passed). One writer (the page's refresh);
    any thread may read `fps`."""

    def __init__(self, window: float = FPS_WINDOW) -> None:
        self.window = window
        self.fps = 0.0
        self._start: float | None = None  # wall time the window began, s
        self._frames = 0

    def frame(self, wall: float) -> None:
        """One frame drawn at `wall` (s)."""
        if self._start is None:
            self._start = wall
            return
        self._frames += 1
        if wall - self._start >= self.window:
            self.fps = self._frames / (wall - self._start)
            self._start, self._frames = wall, 0


def status_text(snap: Snapshot, v: WorldView, fps: float | None = None) -> str:
    """The status line's markdown for one snapshot; `fps`: the page's frames a second
    (None: not shown)."""
    st = snap.stats
    phase = v.phase
    if phase == "countdown":
        phase = f"countdown {-v.trial_time:.1f} s"
    err = f"\n\n**Stopped:** {st.error} (press Reset)" if st.error else ""
    if v.law_error:
        err += f"\n\n**Law failed:** {v.law_error}"
    return (
        f"**{v.task}** (Exp. {v.experiment}, device {v.device}) · phase **{phase}**  \n"
        f"sim t {st.sim_time:.2f} s · lag {st.lag * 1e3:.1f} ms · RTF {st.rtf:.2f} · "
        f"stalls {st.stalls}{f' · {fps:.0f} fps' if fps is not None else ''}"
        f"{' · **paused**' if st.paused else ''}"
        f"{' · **autopilot**' if v.autopilot else ''}{err}"
    )


class StatusLine:
    """One markdown line, redrawn at most every STATUS_PERIOD of wall time."""

    def __init__(self, gui: viser.GuiApi) -> None:
        self.gui_status = gui.add_markdown("starting...")
        self._due = Every(STATUS_PERIOD)

    def draw(self, snap: Snapshot, v: WorldView, wall: float, fps: float | None = None) -> None:
        """The line for this snapshot, if STATUS_PERIOD of `wall` time (s) has passed
        (viser sends it only if the text changed)."""
        if self._due.due(wall):
            self.gui_status.content = status_text(snap, v, fps)
