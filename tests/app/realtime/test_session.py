"""The real-time runner: fixed-T batches against a (fake) wall clock."""

from __future__ import annotations

import math
import threading
import time

import numpy as np
import pytest

from app.realtime.session import Session
from scenes.sample import FIELDS, Sample
from scenes.world import make_world


class CountingWorld:
    """t = k T; step returns a Sample with px = k. Can be told to fail."""

    def __init__(self, T: float = 0.001) -> None:
        self.T = T
        self.k = 0
        self.fail_at: int | None = None

    @property
    def t(self) -> float:
        return self.k * self.T

    def step(self) -> Sample:
        if self.fail_at is not None and self.k >= self.fail_at:
            raise RuntimeError("boom")
        s = Sample(self.t, float(self.k), *([0.0] * 14))
        self.k += 1
        return s


def test_batches_catch_up_with_wall_time():
    w = CountingWorld(T=0.001)
    s = Session(w)
    s.advance(10.0)  # origin
    assert w.k == 0
    s.advance(10.0105)
    assert w.k == 10  # floor(10.5 ms / 1 ms)
    s.advance(10.0205)
    assert w.k == 20
    assert s.stats.stalls == 0
    assert s.stats.lag == pytest.approx(0.0205 - 0.010, abs=1e-9)  # before the batch


def test_stall_is_bounded_then_resyncs_and_counted():
    w = CountingWorld(T=0.001)
    s = Session(w, max_catchup=0.05)
    s.advance(0.0)
    s.advance(2.0)  # a 2 s stall: step 50 ms, not 2000
    assert w.k == 50
    assert s.stats.stalls == 1
    s.advance(2.010)  # re-synced at 2.0: just 10 more steps
    assert w.k == 60
    assert s.stats.stalls == 1


def test_physics_does_not_depend_on_batch_timing():
    """Jittery vs regular batches: the same samples (T is fixed)."""
    a, b = make_world("III", "C2"), make_world("III", "C2")
    for w in (a, b):
        w.hand.grab((0.0, 0.0))
        w.hand.set_target(0.03, 0.02)
    sa, sb = Session(a), Session(b)
    out_a, out_b = [], []
    sa.advance(0.0)
    sb.advance(0.0)
    rng = np.random.default_rng(1)
    t = 0.0
    for _ in range(100):
        t += 0.005
        out_a += sa.advance(t)
    t = 0.0
    while len(out_b) < len(out_a):
        t += float(rng.uniform(0.0005, 0.02))
        out_b += sb.advance(t)
    n = len(out_a)
    assert n > 400
    assert out_a == out_b[:n]


def test_commands_run_in_order_before_the_batch():
    w = CountingWorld()
    s = Session(w)
    seen = []
    f1 = s.submit(lambda world: seen.append(("a", world.k)))
    f2 = s.submit(lambda world: seen.append(("b", world.k)) or 42)
    s.advance(0.0)
    assert seen == [("a", 0), ("b", 0)]
    assert f2.result(0) == 42 and f1.done()


def test_command_error_goes_to_its_future_only():
    w = CountingWorld()
    s = Session(w)
    s.advance(0.0)
    bad = s.submit(lambda world: 1 / 0)
    s.advance(0.01)
    with pytest.raises(ZeroDivisionError):
        bad.result(0)
    assert w.k == 10  # the session went on stepping
    assert s.stats.error is None


def test_step_error_pauses_and_is_reported_then_reset_recovers():
    w = CountingWorld()
    w.fail_at = 5
    s = Session(w)
    s.advance(0.0)
    s.advance(0.01)
    st = s.stats
    assert st.paused and st.error == "RuntimeError: boom"
    assert w.k == 5
    s.advance(0.02)  # paused: no stepping, no crash
    assert w.k == 5
    w.fail_at = None
    s.clear_error()
    s.pause(False)
    s.advance(0.03)  # paused batches re-synced the clock: no burst of catch-up steps
    assert w.k == 15
    s.advance(0.04)
    assert w.k == 25


def test_snapshot_history_is_decimated_and_ordered():
    w = CountingWorld(T=0.001)
    s = Session(w, history=0.1, max_catchup=1.0)  # 200 Hz rows: every 5th sample, 20 rows
    s.advance(0.0)
    s.advance(0.0505)
    s.advance(0.3005)  # more than the history holds: the ring wraps
    snap = s.snapshot()
    h = snap.history
    assert h.shape == (20, len(FIELDS))
    k = h[:, FIELDS.index("px")]
    assert np.all(np.diff(k) == 5)
    assert k[-1] == 295  # samples 0..299, every 5th
    assert snap.sample.px == 299.0
    assert snap.seq == 2  # batches that stepped (the first one sets the origin)


def test_listeners_get_every_sample_and_their_errors_are_contained():
    w = CountingWorld()
    s = Session(w)
    got = []
    s.add_listener(got.extend)
    s.add_listener(lambda samples: 1 / 0)
    s.advance(0.0)
    s.advance(0.0071)
    s.advance(0.0152)
    assert [x.px for x in got] == list(range(15))


class HaltingClock:
    """The session thread's wall clock: its own sleeps advance it, up to `until` s,
    where it stops (and `reached` is set). The thread runs as fast as it can and
    the run does not depend on the machine's load."""

    def __init__(self, until: float) -> None:
        self.now = 0.0
        self.until = until
        self.reached = threading.Event()

    def __call__(self) -> float:
        return self.now

    def sleep(self, dt: float) -> None:
        if self.now + dt <= self.until + 1e-12:
            self.now += dt
            time.sleep(0)  # let the other threads run
        else:
            self.reached.set()
            time.sleep(0.001)


def test_thread_steps_against_its_clock_and_stops():
    w = make_world("III", "C2")
    clock = HaltingClock(until=0.6)
    s = Session(w, name="t", clock=clock, sleep=clock.sleep).start()
    try:
        assert clock.reached.wait(60)
        assert s.call(lambda world: world.t) == pytest.approx(0.6, abs=w.T)
        st = s.stats
        assert st.sim_time == pytest.approx(0.6, abs=w.T)
        assert st.stalls == 0 and s.lag_percentile(50) < 0.02
    finally:
        s.stop()
    assert not s.running
    assert s.submit(lambda world: None).exception() is not None


def test_call_without_thread_runs_directly():
    s = Session(CountingWorld())
    assert s.call(lambda world: world.k + 1) == 1


def test_submit_from_many_threads_is_safe():
    w = make_world("III", "C2")
    s = Session(w).start()
    try:

        def pound(i):
            for j in range(50):
                s.submit(lambda world, j=j: world.hand.set_target(0.001 * j, 0.0))

        ts = [threading.Thread(target=pound, args=(i,)) for i in range(4)]
        for t in ts:
            t.start()
        for t in ts:
            t.join()
        assert math.isclose(s.call(lambda world: world.hand.pointer[0]), 0.049)
    finally:
        s.stop()


def test_bad_construction():
    with pytest.raises(ValueError, match="batch_period"):
        Session(CountingWorld(), batch_period=0)
    with pytest.raises(ValueError, match="max_catchup"):
        Session(CountingWorld(), max_catchup=math.nan)


def test_lag_percentile_of_the_batches_of_a_wall_time_window_only():
    from app.realtime.timing import LAG_WINDOW, Timing

    t = Timing()
    for k in range(100):  # a quiet spell: a slow batch every 1/30 s, up to 3.3 s
        t.record_batch(53, 0.033, stalled=False, now=k / 30)
    for k in range(1800):  # then busy: 1.8 s of batches at 1 kHz (fewer than 200 Hz would be)
        t.record_batch(8, 0.004, stalled=False, now=3.4 + k / 1000)
    assert t.lag_percentile(99) == 0.033  # the whole ring holds the quiet spell
    assert t.lag_percentile(99, since=3.4) == 0.004  # the window holds only busy batches
    assert t.lag_percentile(100, since=3.3) == 0.033  # its edge holds the last quiet one
    assert t.lag_percentile(99, since=99.0) == 0.0  # no batch in the window
    for k in range(LAG_WINDOW):  # the ring wraps: the oldest are forgotten
        t.record_batch(1, 0.002, stalled=False, now=10.0 + k / 1000)
    t.record_batch(1, 0.3, stalled=False, now=30.0)
    assert t.lag_percentile(100) == 0.3 and t.lag_percentile(0) == 0.002
    assert t.lag_percentile(0, since=30.0) == 0.3
