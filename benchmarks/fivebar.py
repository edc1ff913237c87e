"""Cost of device A (five-bar) per sample, in microseconds (prints numbers).

    python benchmarks/fivebar.py [--steps 20000]

Reports the median over repeated blocks of: one pymunk device step, one
measurement (encoder quantization + forward kinematics + pinocchio
Jacobian), the torque-limited PSMC law, and whole world steps (Experiment
II with the scripted hand; Experiment I with the hand gripping still).
Numbers are for this machine; they are never a pass/fail threshold.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

from controllers import ProxyState, TorqueLimitedParams, torque_limited_step
from scenes.fivebar import FiveBar


def _median_us(fn, steps: int, blocks: int = 15) -> tuple[float, float]:
    """Median over blocks of (wall, this thread's CPU) time per call, us.

    On a shared machine the CPU figure is the better estimate of the cost.
    """
    per = max(1, steps // blocks)
    wall, cpu = [], []
    for _ in range(blocks):
        t0, c0 = time.perf_counter(), time.thread_time()
        fn(per)
        wall.append((time.perf_counter() - t0) / per * 1e6)
        cpu.append((time.thread_time() - c0) / per * 1e6)
    return statistics.median(wall), statistics.median(cpu)


def _pieces() -> list[tuple[str, object]]:
    """(name, fn(n): run that piece n times) for each piece of a five-bar sample."""
    dev = FiveBar(T=0.001, p=(0.0, -0.06))
    kin = dev.kinematics
    k = [0]

    def drag(n: int) -> None:  # device step under a moving human force
        for _ in range(n):
            k[0] += 1
            a = 0.004 * k[0]
            dev.step(0.0, 0.0, 30.0 * math.cos(a), 30.0 * math.sin(a), (1.0, -1.0))

    def measure(n: int) -> None:  # encoders -> p and J, as once per sample
        for _ in range(n):
            kin.measure(*dev.measured_joint_angles())

    q = kin.ik(0.05, -0.06)

    def fk(n: int) -> None:
        for _ in range(n):
            kin.fk(*q)

    def jac(n: int) -> None:
        for _ in range(n):
            kin.jacobian(*q)

    params = TorqueLimitedParams(K=60000.0, B=210.0, H=0.1, F_tau=7.0, T=0.001)
    J = kin.jacobian(*q)

    def law(n: int) -> None:
        s = ProxyState()
        for i in range(n):
            s, *_ = torque_limited_step(params, s, 0.1, -0.06 + 1e-6 * i, 0.0, -0.06, J)

    from scenes.scripted import ScriptedHand
    from scenes.world import make_world

    world = make_world("II", "C2", driver=ScriptedHand())
    world.start_trial()
    still = make_world("I", "C2")  # as in a browser session: hand gripping, pointer still
    still.hand.grab((0.02, -0.05))
    still.start_trial(0)

    def world_step(n: int) -> None:
        for _ in range(n):
            world.step()

    def still_step(n: int) -> None:
        for _ in range(n):
            still.step()

    return [
        ("device step", drag),
        ("measurement (fk + pinocchio J)", measure),
        ("  fk only", fk),
        ("  pinocchio jacobian only", jac),
        ("torque-limited PSMC law", law),
        ("world step (Exp. II, C2, scripted)", world_step),
        ("world step (Exp. I, C2, hand still)", still_step),
    ]


def bench(steps: int = 20_000) -> dict[str, tuple[float, float]]:
    """Median (wall, CPU) cost in us of each piece of a five-bar sample."""
    out = {}
    for name, fn in _pieces():
        fn(200)  # warm up
        out[name] = _median_us(fn, steps)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20_000)
    args = ap.parse_args()
    print(f"{'median per call':38s} {'wall us':>8s} {'cpu us':>8s}")
    for name, (wall, cpu) in bench(args.steps).items():
        print(f"{name:38s} {wall:8.2f} {cpu:8.2f}")


if __name__ == "__main__":
    main()
