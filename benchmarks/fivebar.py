"""Cost of device A (five-bar) per sample, in microseconds (prints numbers).

    python benchmarks/fivebar.py [--steps 20000]

Reports the median over repeated blocks of: one pymunk device step, one
measurement (encoder quantization + forward kinematics + pinocchio
Jacobian), the torque-limited PSMC law, and a whole world step (Experiment
II, setting C2, scripted hand). Numbers are for this machine; they are
never a pass/fail threshold.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

from controllers import ProxyState, TorqueLimitedParams, torque_limited_step
from scenes.fivebar import FiveBar


def _median_us(fn, steps: int, blocks: int = 15) -> float:
    per = max(1, steps // blocks)
    times = []
    for _ in range(blocks):
        t0 = time.perf_counter()
        fn(per)
        times.append((time.perf_counter() - t0) / per * 1e6)
    return statistics.median(times)


def bench(steps: int = 20_000) -> dict[str, float]:
    """Median cost (us) of each piece of a five-bar sample."""
    dev = FiveBar(T=0.001, p=(0.0, -0.06))
    kin = dev.kinematics
    k = [0]

    def drag(n: int) -> None:  # device step under a moving human force
        for _ in range(n):
            k[0] += 1
            a = 0.004 * k[0]
            dev.step(0.0, 0.0, 30.0 * math.cos(a), 30.0 * math.sin(a), (1.0, -1.0))

    def measure(n: int) -> None:  # encoder -> p and J on a fresh sample each time
        for _ in range(n):
            dev._measured_key = -1  # force a new measurement
            dev.measured_position()
            dev.jacobian()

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

    def world_step(n: int) -> None:
        for _ in range(n):
            world.step()

    out = {}
    for name, fn in (
        ("device step", drag),
        ("measurement (fk + pinocchio J)", measure),
        ("  fk only", fk),
        ("  pinocchio jacobian only", jac),
        ("torque-limited PSMC law", law),
        ("world step (Exp. II, C2)", world_step),
    ):
        fn(200)  # warm up
        out[name] = _median_us(fn, steps)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20_000)
    args = ap.parse_args()
    for name, us in bench(args.steps).items():
        print(f"{name:34s} {us:7.2f} us median")


if __name__ == "__main__":
    main()
