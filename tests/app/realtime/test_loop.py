"""The shared loop: many sessions stepped in turn by one thread, each as if alone."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

from app.realtime.loop import HOUSEKEEPING, PHYSICS, Loop, shared
from app.realtime.session import BATCH_PERIOD, Session
from scenes.world import make_world


class FakeClock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def _pointer(k: int):
    """The 20 Hz drag script of tick k (every 10th 5 ms tick), or None."""
    if k % 10:
        return None
    x, y = 0.03 * np.sin(0.05 * k), 0.02 * np.sin(0.1 * k)
    return lambda w: w.hand.set_target(float(x), float(y))


def _drive(sessions, loop, clock, ticks, *, stall_at=None, fail=None):
    """Grab, then `ticks` ticks of 5 ms (one of 0.5 s at `stall_at`), pointer
    moves queued as a tab would. Returns each session's samples as an array."""
    got = {id(s): [] for s in sessions}
    for s in sessions:
        s.add_listener(got[id(s)].extend)
        s.submit(lambda w: w.hand.grab(w.device.position()))
        s.start()
    for k in range(ticks):
        clock.now += 0.5 if k == stall_at else 0.005
        move = _pointer(k)
        for s in sessions:
            if move is not None:
                s.submit(move)
        if fail is not None and k == fail[1]:
            fail[0].submit(lambda w: setattr(w, "step", _boom))
        loop.run_once()
    return [np.array(got[id(s)]) for s in sessions]


def _boom():
    raise RuntimeError("boom")


def _sessions(clock, loop, n=3):
    settings = ["C2", "C3", "C1", "C0"]
    return [
        Session(make_world("III", settings[i % 4], seed=i), clock=clock, loop=loop, name=f"s{i}")
        for i in range(n)
    ]


def _alone(i, ticks, **kw):
    clock = FakeClock()
    loop = Loop(0.005, clock=clock, run=False)
    s = _sessions(clock, loop, n=i + 1)[i]
    return _drive([s], loop, clock, ticks, **kw)[0], s


def test_sessions_stepped_together_give_the_samples_each_gives_alone():
    clock = FakeClock()
    loop = Loop(0.005, clock=clock, run=False)
    together = _drive(_sessions(clock, loop), loop, clock, 200)
    for i, samples in enumerate(together):
        alone, _ = _alone(i, 200)
        assert len(samples) > 900  # 1 s at 1600 Hz, less the first batch
        assert np.array_equal(samples, alone, equal_nan=True)
    assert not np.array_equal(together[0], together[1])  # the sessions differ


def test_a_raising_session_pauses_alone():
    clock = FakeClock()
    loop = Loop(0.005, clock=clock, run=False)
    sessions = _sessions(clock, loop)
    together = _drive(sessions, loop, clock, 120, fail=(sessions[1], 60))
    st = sessions[1].stats
    assert st.paused and st.error == "RuntimeError: boom"
    assert not sessions[0].stats.paused and not sessions[2].stats.paused
    for i in (0, 2):
        assert np.array_equal(together[i], _alone(i, 120)[0], equal_nan=True)
    assert len(together[1]) < len(together[0])


def test_a_job_that_raises_is_reported_and_the_others_run():
    loop = Loop(0.005, run=False)
    calls, errors = [], []
    loop.add("a", lambda: calls.append("a"))
    loop.add("bad", lambda: 1 / 0, errors.append)
    loop.add("c", lambda: calls.append("c"))
    loop.run_once()
    loop.run_once()
    assert calls == ["a", "c", "a", "c"]
    assert [type(e) for e in errors] == [ZeroDivisionError] * 2


def test_a_batch_that_raises_pauses_only_its_session():
    clock = FakeClock()
    loop = Loop(0.005, clock=clock, run=False)
    a, b = _sessions(clock, loop, n=2)
    a.start()
    b.start()
    a.advance = _boom  # a bug outside the stepping
    for _ in range(3):
        clock.now += 0.005
        loop.run_once()
    assert a.paused and not b.paused
    assert b.stats.steps > 0


def test_stall_resyncs_each_session_and_is_counted_per_session():
    clock = FakeClock()
    loop = Loop(0.005, clock=clock, run=False)
    sessions = _sessions(clock, loop)
    together = _drive(sessions, loop, clock, 100, stall_at=50)
    for i, s in enumerate(sessions):
        alone, s_alone = _alone(i, 100, stall_at=50)
        assert s.stats.stalls == 1 == s_alone.stats.stalls
        assert np.array_equal(together[i], alone, equal_nan=True)
        # 98 ticks of 5 ms after the first (the origin), and max_catchup (0.1 s) for
        # the stall, not the 0.5 s lost
        assert s.stats.sim_time == pytest.approx(98 * 0.005 + 0.1, abs=2 / 1600)


def test_stopped_session_leaves_the_loop_and_fails_its_commands():
    clock = FakeClock()
    loop = Loop(0.005, clock=clock, run=False)
    a, b = _sessions(clock, loop, n=2)
    a.start()
    b.start()
    assert len(loop) == 2
    a.stop()
    assert len(loop) == 1 and id(b) in loop
    assert a.submit(lambda w: None).exception() is not None
    assert not a.running and b.running


def test_one_thread_runs_many_sessions_in_real_time():
    loop = Loop(0.005, name="test-loop")
    sessions = [Session(make_world("III", "C2", seed=i), loop=loop) for i in range(5)]
    for s in sessions:
        s.start()
    try:
        names = set()
        for s in sessions:
            names.add(s.call(lambda w: threading.current_thread().name))
        assert names == {"test-loop"}
        end = time.monotonic() + 30
        while min(s.stats.sim_time for s in sessions) < 0.2 and time.monotonic() < end:
            time.sleep(0.01)
        assert min(s.stats.sim_time for s in sessions) >= 0.2
    finally:
        for s in sessions:
            s.stop()
    assert len(loop) == 0


def test_remove_waits_for_a_running_job():
    loop = Loop(0.001)
    started, release, done = threading.Event(), threading.Event(), []

    def job():
        started.set()
        release.wait(5)
        done.append(1)

    loop.add("slow", job)
    assert started.wait(5)
    threading.Timer(0.05, release.set).start()
    loop.remove("slow")
    assert done == [1]  # remove returned only after the job finished


def test_shared_loops_are_per_job_not_per_period_and_bad_periods_are_refused():
    def clock() -> float:  # loops of this test's own (the process's stay as they are)
        return time.perf_counter()

    physics = shared(PHYSICS, BATCH_PERIOD, clock)
    assert shared(PHYSICS, BATCH_PERIOD, clock) is physics and physics.name == PHYSICS
    other = shared(HOUSEKEEPING, BATCH_PERIOD, clock)  # the physics' period: a loop of its own
    assert other is not physics and other.name == HOUSEKEEPING
    assert shared(PHYSICS, BATCH_PERIOD) is not physics  # another clock, another loop
    with pytest.raises(ValueError, match=r"the physics loop runs every 0\.005 s, not 0\.01"):
        shared(PHYSICS, 0.01, clock)
    with pytest.raises(ValueError, match="period"):
        Loop(0.0)


def test_a_periodic_job_runs_at_its_own_rate_between_the_ticks_and_paces_nothing():
    clock = FakeClock()
    loop = Loop(0.005, clock=clock, run=False)
    calls = {"batch": [], "a": [], "b": []}
    order = []
    loop.add("a", lambda: (calls["a"].append(clock.now), order.append("a")), every=1 / 30)
    loop.add("batch", lambda: (calls["batch"].append(clock.now), order.append("batch")))
    busy = []
    for k in range(600):  # 3 s of 5 ms ticks
        clock.now += 0.005
        if k == 3:  # a page opened later: its own phase
            loop.add("b", lambda: calls["b"].append(clock.now), every=1 / 30)
        busy.append(loop.run_once())
    assert len(calls["batch"]) == 600 and all(busy)
    assert order[:2] == ["batch", "a"]  # the batches of a tick first, then the pages
    assert 89 <= len(calls["a"]) <= 91 and 88 <= len(calls["b"]) <= 90  # 30 a second
    gaps = np.diff(calls["a"])
    assert gaps.min() >= 0.03 - 1e-9 and gaps.max() <= 0.035 + 1e-9  # never bunched up
    assert set(calls["a"]) != set(calls["b"])  # spread over the ticks
    loop.remove("batch")
    assert not any(loop.run_once() for _ in range(20))  # the periodic jobs alone: not busy
    loop.remove("a")
    with pytest.raises(ValueError, match="every must be >= the period"):
        loop.add("c", lambda: None, every=0.001)
    assert "c" not in loop


def test_a_periodic_job_late_by_more_than_its_period_is_not_made_up():
    clock = FakeClock()
    loop = Loop(0.005, clock=clock, run=False)
    calls = []
    loop.add("p", lambda: calls.append(clock.now), every=0.05)
    loop.run_once()
    clock.now += 0.5  # a stall of ten periods
    for _ in range(4):
        loop.run_once()
        clock.now += 0.005
    assert len(calls) == 2  # once at the start, once after the stall: no burst


def test_periodic_jobs_due_together_are_spread_over_the_ticks():
    clock = FakeClock()
    loop = Loop(0.005, clock=clock, run=False)
    ran: list[list[str]] = []
    for i in range(8):  # eight pages at 30 Hz: 1.2 calls a tick, so at most 3 in one
        loop.add(f"p{i}", lambda i=i: ran[-1].append(f"p{i}"), every=1 / 30)
    for _ in range(60):
        ran.append([])
        loop.run_once()
        clock.now += 0.005
    assert max(len(tick) for tick in ran) == 3
    assert ran[0] == ["p0", "p1", "p2"] and ran[1] == ["p3", "p4", "p5"]  # the rest next
    counts = {f"p{i}": sum(t.count(f"p{i}") for t in ran) for i in range(8)}
    assert set(counts.values()) <= {9, 10}  # every page at its 30 Hz over 0.3 s


def test_a_quiet_session_is_stepped_by_catch_up_and_gives_the_same_samples():
    clock = FakeClock()
    loop_a, loop_b = Loop(0.005, clock=clock, run=False), Loop(0.005, clock=clock, run=False)
    a = Session(make_world("III", "C2", seed=3), clock=clock, loop=loop_a)
    b = Session(make_world("III", "C2", seed=3), clock=clock, loop=loop_b, quiet_after=0.05)
    got = {"a": [], "b": []}
    a.add_listener(got["a"].extend)
    b.add_listener(got["b"].extend)
    quiet_ticks = 0
    for s in (a, b):
        s.submit(lambda w: w.hand.grab(w.device.position()))
        s.start()
    for k in range(400):
        clock.now += 0.005
        loop_a.run_once()
        loop_b.run_once()
        quiet_ticks += b.quiet
        if k % 6 == 5:  # the page refresh, at 1/30 s
            b.catch_up()
        if k % 42 == 41:  # a pointer move every 0.21 s, just after a refresh (so both
            x = 0.01 * (k // 42 % 3)  # worlds take it at the same sim time)
            for s in (a, b):
                s.submit(lambda w, x=x: w.hand.set_target(x, 0.0))
    assert quiet_ticks > 200  # b spent most of the run quiet
    assert a.catch_up() == []  # never quiet: the loop steps it
    b.catch_up()
    assert np.array_equal(np.array(got["a"]), np.array(got["b"]), equal_nan=True)
    assert b.stats.batches < a.stats.batches  # fewer, larger batches


def test_the_loop_sleeps_when_no_job_has_work_until_woken(monkeypatch):
    import app.realtime.loop as loop_module

    monkeypatch.setattr(loop_module, "IDLE_WAIT", 60.0)
    loop = Loop(0.001)
    calls = []
    called = threading.Event()

    def job():
        calls.append(1)
        called.set()
        return False  # nothing to do

    loop.add("quiet", job)
    assert called.wait(5)
    time.sleep(0.3)
    n = len(calls)
    assert n <= 2  # asleep: not called every 1 ms
    called.clear()
    loop.wake()  # input came
    assert called.wait(5) and len(calls) > n
    loop.remove("quiet")


def test_submit_wakes_a_sleeping_loop_and_the_session_is_batched_again():
    loop = Loop(0.005, name="test-quiet")
    s = Session(make_world("III", "C2"), loop=loop, quiet_after=0.0).start()
    try:
        assert s.call(lambda w: w.t, timeout=5) >= 0.0  # a quiet session's command runs
        assert s.quiet  # no command since: quiet, the loop skips it
        t0 = s.stats.sim_time
        time.sleep(0.2)
        assert s.stats.sim_time == t0  # nobody caught it up
        s.catch_up()
        assert s.stats.sim_time > t0
    finally:
        s.stop()
