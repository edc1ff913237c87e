"""Which worker a new tab goes to under `serve --workers N` (pure: no processes, no I/O).

The front keeps one `Load` per worker: what the worker last reported (its
sessions and their client addresses, how many clients it has seen connect) and
the redirects sent to it that have not connected yet (pending, each forgotten
after `PENDING_S`). A worker's load is its sessions plus its pending
redirects, so two tabs opened one right after the other land on different
workers even before either has connected.

`Balancer.choose(address, now)` applies the server's limits (`Limits`) over all
workers together (the total and the per-address cap, pending redirects
included) and sends the tab to the least-loaded worker that is ready, has
reported within `STALE_S` and is below its share of `--max-sessions`
(`shares`); ties go to the lower worker number.
"""

from __future__ import annotations

import collections
from dataclasses import dataclass, field

from app.web.capacity import Limits

PENDING_S = 10.0  # a redirect counts against its worker until it connects, or this long, s
STALE_S = 5.0  # a worker silent this long gets no new tabs, s


def shares(max_sessions: int, workers: int) -> list[int]:
    """max_sessions split over the workers as evenly as whole numbers allow (the
    first ones get the remainder); each worker needs at least one."""
    if workers < 1 or max_sessions < workers:
        raise ValueError(
            f"--max-sessions {max_sessions} is less than --workers {workers}: "
            "every worker needs at least one session"
        )
    q, r = divmod(max_sessions, workers)
    return [q + (1 if k < r else 0) for k in range(workers)]


@dataclass
class Load:
    """The front's view of one worker (worker numbers start at 1)."""

    number: int
    share: int  # its sessions at most
    ready: bool = False
    sessions: int = 0  # as last reported
    addresses: tuple[str | None, ...] = ()  # of its sessions, as last reported
    connects: int = 0  # clients it has seen connect, as last reported
    reported_at: float = float("-inf")  # when it last reported (the front's clock), s
    pending: collections.deque[tuple[float, str | None]] = field(
        default_factory=collections.deque
    )  # (sent at, client address) of redirects not yet connected, oldest first

    @property
    def load(self) -> int:
        return self.sessions + len(self.pending)

    def report(self, sessions: int, addresses: list[str | None], connects: int, now: float) -> None:
        """A report from the worker: new connects settle the oldest pending redirects."""
        for _ in range(min(max(connects - self.connects, 0), len(self.pending))):
            self.pending.popleft()
        self.sessions, self.addresses, self.connects = sessions, tuple(addresses), connects
        self.reported_at, self.ready = now, True
        self.expire(now)

    def expire(self, now: float) -> None:
        while self.pending and now - self.pending[0][0] > PENDING_S:
            self.pending.popleft()

    def reset(self) -> None:
        """The worker stopped (or starts again): nothing known, nothing pending."""
        self.ready, self.sessions, self.addresses, self.connects = False, 0, (), 0
        self.reported_at = float("-inf")
        self.pending.clear()

    def open(self, now: float) -> bool:
        """Ready, heard from lately and below its share: it may get a new tab."""
        return self.ready and now - self.reported_at <= STALE_S and self.load < self.share


class Balancer:
    """The limits of the whole server over its workers, and the least-loaded choice."""

    def __init__(self, limits: Limits, worker_shares: list[int]) -> None:
        self.limits = limits
        self.loads = {k: Load(k, share) for k, share in enumerate(worker_shares, start=1)}

    def choose(self, address: str | None, now: float) -> tuple[int | None, str | None]:
        """(worker number, None) for a new tab from address, its redirect counted as
        pending; or (None, why not) when the server is full or no worker is ready."""
        for load in self.loads.values():
            load.expire(now)
        admitted = [a for load in self.loads.values() for a in load.addresses]
        admitted += [a for load in self.loads.values() for _, a in load.pending]
        reason = self.limits.refusal(address, admitted)
        if reason is not None:
            return None, reason
        ready = [load for load in self.loads.values() if load.ready]
        candidates = [load for load in ready if load.open(now)]
        if not candidates:
            if not ready:
                return None, "no worker is ready (starting or restarting)"
            return None, f"server full ({sum(load.share for load in ready)} sessions)"
        best = min(candidates, key=lambda load: (load.load, load.number))
        best.pending.append((now, address))
        return best.number, None
