"""One thread for many jobs: the shared real-time loop of a process.

Every `period` seconds the loop's thread calls each of its jobs in turn (in
the order they were added, the periodic ones last). The sessions of a process share one loop: each
batch, every session's job brings its world up to the wall clock
(`Session.advance`, with its own bounded catch-up and re-sync), so N tabs
cost one thread waking every 5 ms instead of N threads contending for the
GIL. A job that raises is
logged and reported to its `on_error`; the other jobs go on. A behind-
schedule loop does not make up lost ticks (each job catches up by itself).
A job returns False when it had nothing to do (a quiet session); when no job
of a tick had anything to do, the thread sleeps until `wake()` (new input),
the next periodic job's time, or `IDLE_WAIT`, and with no jobs at all until one
is added.

A job added with `every=` (longer than the loop's period) is called at most once
per `every` s, on the first tick at or after its time (its phase starts when it
is added, so jobs added at different times spread over the ticks); it is
not due otherwise; what it returns does not count (its time paces it), and a loop
whose other jobs have nothing to do sleeps until the next is due. A tick runs its
other jobs first, then at most its share of the periodic ones (their calls a tick,
rounded up, and one more; the rest run on the next): on an overloaded machine the
sessions' batches all run and the pages' frames thin out, instead of the other way
round (stalls).
The pages' redraws (30 Hz) run this way on the sessions' loop (5 ms): one
thread steps the worlds and draws the pages in turn, so neither waits for the
other's lock or the GIL the other holds, and a refresh is never more than a
tick late.

`shared(job, period)` returns the process's loop of one kind of job (`PHYSICS`:
the sessions' batches and the pages' redraws; `HOUSEKEEPING`: the idle checks),
keyed by what it runs, never by its period: two kinds of job never share a thread
because their periods happen to match. It starts its thread on first use.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from collections.abc import Callable, Hashable

log = logging.getLogger(__name__)

Job = Callable[[], object]  # returns False when it had nothing to do
IDLE_WAIT = 0.25  # longest sleep when no job had anything to do, s
SLACK = 0.5  # a periodic job runs on a tick up to this fraction of the period early
PHYSICS, HOUSEKEEPING = "physics", "housekeeping"  # the shared loops' jobs


class Loop:
    """Call every job every `period` s on one daemon thread (started by the first `add`).

    run=False: no thread; the caller drives `run_once()` (tests, benchmarks).
    """

    def __init__(
        self,
        period: float,
        *,
        clock: Callable[[], float] = time.perf_counter,
        sleep: Callable[[float], None] | None = None,
        name: str = "loop",
        run: bool = True,
    ) -> None:
        if not (period > 0 and math.isfinite(period)):
            raise ValueError(f"period must be > 0 s, got {period!r}")
        self.period = period
        self.name = name
        self._clock = clock
        self._sleep = sleep
        self._jobs: dict[Hashable, tuple[Job, Callable[[BaseException], None] | None]] = {}
        self._every: dict[Hashable, list[float]] = {}  # a periodic job -> [every, next time]
        self._cond = threading.Condition()
        self._current: Hashable | None = None  # the key of the job running now
        self._thread: threading.Thread | None = None
        self._run_thread = run
        self._woken = False
        self._ran = 0  # periodic jobs run this tick

    def add(self, key: Hashable, job: Job, on_error: Callable[[BaseException], None] | None = None,
            every: float | None = None) -> None:  # fmt: skip
        """Call `job()` every period from the next tick on (replaces a job of the same key);
        `every`: at most once per `every` s instead (s, >= the period)."""
        if every is not None and not (every >= self.period and math.isfinite(every)):
            raise ValueError(f"every must be >= the period {self.period!r} s, got {every!r}")
        with self._cond:
            self._jobs[key] = (job, on_error)
            self._every.pop(key, None)
            if every is not None:
                self._every[key] = [every, self._clock()]
            if self._run_thread and (self._thread is None or not self._thread.is_alive()):
                self._thread = threading.Thread(target=self._run, name=self.name, daemon=True)
                self._thread.start()
            self._cond.notify_all()

    def remove(self, key: Hashable, timeout: float = 2.0) -> None:
        """Drop a job; returns once it is not running (unless called from the job itself)."""
        end = time.monotonic() + timeout
        with self._cond:
            self._jobs.pop(key, None)
            self._every.pop(key, None)
            while (
                self._current == key
                and threading.current_thread() is not self._thread
                and time.monotonic() < end
            ):
                self._cond.wait(0.05)

    def wake(self) -> None:
        """Run the next tick now if the thread sleeps for want of work (input came)."""
        with self._cond:
            self._woken = True
            self._cond.notify_all()

    def __contains__(self, key: Hashable) -> bool:
        with self._cond:
            return key in self._jobs

    def __len__(self) -> int:
        with self._cond:
            return len(self._jobs)

    @property
    def alive(self) -> bool:
        """Jobs are being run: by the thread, or by the caller (run=False)."""
        return not self._run_thread or (self._thread is not None and self._thread.is_alive())

    def run_once(self) -> bool:
        """One tick: call every job once, in order, the periodic ones (if due) after the
        others (a batch never waits behind a page of the same tick). True if
        any had something to do (returned anything but False, or raised; a periodic
        job's return does not count: its own time paces it)."""
        with self._cond:
            self._ran = 0
            jobs = sorted(self._jobs.items(), key=lambda kv: kv[0] in self._every)  # batches first
        busy = False
        for key, (job, on_error) in jobs:
            with self._cond:
                if key not in self._jobs or not self._due(key):  # removed, or not its time
                    continue
                self._current = key
            try:
                done = job()
                busy |= key not in self._every and done is not False  # (periodic: paced)
            except Exception as exc:  # one job's failure never stops the others
                busy = True
                log.exception("%s: job %r failed", self.name, key)
                if on_error is not None:
                    try:
                        on_error(exc)
                    except Exception:
                        log.exception("%s: on_error of %r failed", self.name, key)
            finally:
                with self._cond:
                    self._current = None
                    self._cond.notify_all()
        return busy

    def _due(self, key: Hashable) -> bool:
        """(Lock held.) Whether job `key` runs this tick; a periodic one's next time then."""
        timer = self._every.get(key)
        if timer is None:
            return True
        now = self._clock()
        if now < timer[1] - SLACK * self.period:
            return False
        if self._ran >= self._per_tick():  # this tick's share done: the rest on the next
            return False
        self._ran += 1
        nxt = timer[1] + timer[0]
        timer[1] = nxt if nxt > now else now + timer[0]  # late by a period: none made up
        return True

    def _per_tick(self) -> int:
        """(Lock held.) The most periodic jobs one tick runs: their calls a tick, rounded
        up, and one more (a tick stays short: the other jobs are not kept waiting)."""
        return 1 + math.ceil(sum(self.period / t[0] for t in self._every.values()) - 1e-9)

    def _idle_wait(self) -> float:
        """(Lock held.) How long the thread may sleep for want of work, s."""
        if not self._every:
            return IDLE_WAIT
        soonest = min(t[1] for t in self._every.values())
        return min(IDLE_WAIT, max(0.0, soonest - self._clock()))

    def _wait(self, dt: float) -> None:
        if self._sleep is not None:
            self._sleep(dt)
        else:
            time.sleep(dt)

    def _run(self) -> None:
        next_t = self._clock()
        while True:
            with self._cond:
                while not self._jobs:  # nothing to do: sleep until a job comes
                    self._cond.wait()
                    next_t = self._clock()
            if not self.run_once():  # nothing to do: sleep until input (or a while)
                with self._cond:
                    if not self._woken:
                        self._cond.wait(self._idle_wait())
                    self._woken = False
                next_t = self._clock()
                continue
            next_t += self.period
            now = self._clock()
            if next_t < now:  # behind schedule: do not try to make up ticks
                next_t = now
            else:
                self._wait(next_t - now)


_SHARED: dict[tuple, Loop] = {}
_SHARED_LOCK = threading.Lock()


def shared(
    job: str,
    period: float,
    clock: Callable[[], float] = time.perf_counter,
    sleep: Callable[[float], None] | None = None,
) -> Loop:
    """The process's loop that runs `job` (its thread's name) every `period` s, made on
    first use (a clock and sleep of their own, for tests that inject them: another loop).
    ValueError if that loop runs at another period."""
    key = (job, clock, sleep)
    with _SHARED_LOCK:
        loop = _SHARED.get(key)
        if loop is None:
            loop = _SHARED[key] = Loop(period, clock=clock, sleep=sleep, name=job)
    if loop.period != period:
        raise ValueError(f"the {job} loop runs every {loop.period!r} s, not {period!r}")
    return loop
