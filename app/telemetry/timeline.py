"""World time to the recording's `sim_time`, kept going across new worlds of one session."""

from __future__ import annotations

from app.telemetry.schema import sim_time_ns


class Timeline:
    """World time (s) -> `sim_time` (ns), kept going when a new world restarts its clock."""

    def __init__(self) -> None:
        self.offset_ns = 0  # added to world time on the timeline (see `rebase`)
        self.last_ns: int | None = None  # timeline time of the newest sample queued

    def ns(self, t: float) -> int:
        return int(sim_time_ns(t)) + self.offset_ns

    def rebase(self, t: float, step: float) -> None:
        """The next samples restart at world time t (s); if that would go back in time,
        the timeline continues one step (s) after the newest sample instead."""
        if self.last_ns is None:
            return
        t_ns = int(sim_time_ns(t))
        if t_ns + self.offset_ns <= self.last_ns:
            self.offset_ns = self.last_ns + int(sim_time_ns(step)) - t_ns
