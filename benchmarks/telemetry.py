"""Telemetry costs: per-step overhead, .rrd size per minute, RSS of a long live stream.

    python benchmarks/telemetry.py [--minutes 30] [--repeats 3] [--json]

1. Overhead: one simulated minute at 1600 Hz (Exp. IV tracking with the
   scripted hand, trials back to back; tau filled with J^T f for a fixed J so
   that all eight schema entities are logged) fed to `Telemetry.extend` in
   batches of 8 samples (5 ms, as a real-time session steps), flushed every
   200 samples with send_columns. us per world step = wall time / samples;
   best of --repeats (a shared machine is noisy: read it as a figure, not a
   threshold).
2. Size: the .rrd of that minute, with the teaching extras (|f|, |e|, limits,
   workspace) and without, then what compresses it further.
3. Memory: a live gRPC server sink (and a file sink) fed --minutes simulated
   minutes as fast as the CPU allows, each case in a fresh interpreter; RSS
   growth after each minute. Nothing in the pipeline depends on wall time (the
   server keeps what it was sent, up to its memory limit; the file sink keeps a
   small manifest entry per chunk), so N simulated minutes stand for N real
   minutes of a session at 1600 Hz. Extrapolate past --minutes with the slope
   of the second half (printed): the gRPC server's share is flat once its limit
   is reached, the file footer grows linearly with the number of chunks.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from app.telemetry.recorder import Telemetry  # noqa: E402
from app.telemetry.sinks import DEFAULT_SERVER_MEMORY_LIMIT, open_telemetry  # noqa: E402
from app.telemetry.viewer import rerun_executable  # noqa: E402
from scenes.sample import FIELDS, Sample, samples_to_array  # noqa: E402

RATE = 1600  # samples per second (device B, T = 1/1600 s)
BATCH = 8  # samples per session batch (5 ms)
SETTINGS = {"device": "A", "controller": "tl_psmc", "K": 60000.0, "B": 210.0, "H": 0.1,
            "F_tau": 7.0, "T": 1.0 / RATE, "scene": "benchmark", "setting": "C2"}  # fmt: skip
J_T = np.array([[0.12, -0.03], [0.05, 0.10]])  # a fixed J^T (m) for plausible torques


def one_minute(experiment: str = "IV") -> np.ndarray:
    """60 s of a real world run with trials back to back, as a samples array."""
    from scenes.scripted import ScriptedHand
    from scenes.world import make_world

    world = make_world(experiment=experiment, setting="C2", seed=0, driver=ScriptedHand())
    rng = np.random.default_rng(0)
    samples: list[Sample] = []
    n = 60 * RATE
    while len(samples) < n:
        if world.task.phase == "idle":  # a new trial by a slightly different "person"
            world.driver = ScriptedHand(
                reaction=rng.uniform(0.15, 0.3),
                duration=rng.uniform(0.4, 0.9),
                lag=rng.uniform(0.05, 0.2),
            )
            world.start_trial()
        samples += world.run(min(400, n - len(samples)))
    a = samples_to_array(samples)
    f = a[:, [FIELDS.index("fx"), FIELDS.index("fy")]]
    a[:, [FIELDS.index("tau1"), FIELDS.index("tau2")]] = f @ J_T.T
    return a


def shifted(a: np.ndarray, minutes: int) -> list[Sample]:
    b = a.copy()
    b[:, 0] += 60.0 * minutes
    return [Sample(*row) for row in b.tolist()]


def feed(tel: Telemetry, samples: list[Sample]) -> float:
    """Wall time to log the samples in session-sized batches, s."""
    t0 = time.perf_counter()
    for i in range(0, len(samples), BATCH):
        tel.extend(samples[i : i + BATCH])
    tel.flush()
    return time.perf_counter() - t0


def rss_mb() -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def overhead(samples: list[Sample], folder: Path, repeats: int) -> dict[str, float]:
    out = {}
    rrd = folder / "o.rrd"
    for name, kw in {
        "file, batches of 1600": {"record": rrd},
        "file, batches of 200": {"record": rrd, "file_flush_rows": 200},
        "file, batches of 200, schema only": {
            "record": rrd,
            "file_flush_rows": 200,
            "plots": False,
        },
        "grpc (batches of 200) + file (1600)": {"record": rrd, "live": "grpc"},
    }.items():
        best = float("inf")
        for _ in range(repeats):
            tel = open_telemetry(settings=SETTINGS, **kw)
            best = min(best, feed(tel, samples))
            tel.close()
        out[f"overhead_us_per_step[{name}]"] = best / len(samples) * 1e6
    return out


def world_step_us(repeats: int) -> float:
    from scenes.scripted import ScriptedHand
    from scenes.world import make_world

    world = make_world(experiment="IV", setting="C2", seed=0, driver=ScriptedHand())
    world.start_trial()
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        world.run(8000)
        best = min(best, (time.perf_counter() - t0) / 8000 * 1e6)
    return best


def size(a: np.ndarray, folder: Path, experiment: str) -> dict[str, float]:
    out = {}
    samples = shifted(a, 0)
    for name, kw in {
        "batches of 1600": {},
        "batches of 200 (as live)": {"file_flush_rows": 200},
        "batches of 1600, schema only": {"plots": False},
        "batches of 1600, every 2nd sample (800 Hz)": {"file_every": 2},
        "batches of 1600, every 4th sample (400 Hz)": {"file_every": 4},
    }.items():
        path = folder / f"{experiment}_{len(out)}.rrd"
        with open_telemetry(record=path, settings=SETTINGS, **kw) as tel:
            feed(tel, samples)
        out[f"rrd_MB_per_min[{experiment},{name}]"] = path.stat().st_size / 1e6
        optimized = folder / f"{experiment}_{len(out)}_opt.rrd"
        proc = subprocess.run(
            [rerun_executable(), "rrd", "optimize", str(path), "-o", str(optimized)],
            capture_output=True,
        )
        if proc.returncode == 0:
            out[f"rrd_MB_per_min[{experiment},{name},rrd optimize]"] = (
                optimized.stat().st_size / 1e6
            )
        if shutil.which("zstd"):
            packed = subprocess.run(
                ["zstd", "-19", "-T2", "-c", str(path)], capture_output=True, check=True
            ).stdout
            out[f"rrd_MB_per_min[{experiment},{name},zstd -19]"] = len(packed) / 1e6
    raw = a.nbytes / 1e6  # the samples themselves, float64
    out["samples_float64_MB_per_min"] = raw
    return out


MEMORY_CASES = {
    "grpc": {"live": "grpc"},
    "grpc+file": {"live": "grpc", "record": "m.rrd"},
    "file": {"record": "m.rrd"},
}


def memory_case(name: str, minutes: int, limit: str) -> list[float]:
    """RSS growth (MB) after each simulated minute, in this (fresh) process."""
    import gc

    a = one_minute("IV")
    with tempfile.TemporaryDirectory() as tmp:
        kw = dict(MEMORY_CASES[name])
        if "record" in kw:
            kw["record"] = Path(tmp) / kw["record"]
        gc.collect()
        start = rss_mb()
        tel = open_telemetry(settings=SETTINGS, server_memory_limit=limit, **kw)
        trace = []
        for m in range(minutes):
            samples = shifted(a, m)
            feed(tel, samples)
            del samples
            gc.collect()
            trace.append(rss_mb() - start)
        tel.close()
    return trace


def memory(minutes: int, limit: str) -> dict[str, float]:
    """Each case in a fresh interpreter, so that one does not inherit another's heap."""
    out = {}
    for name in MEMORY_CASES:
        proc = subprocess.run(
            [sys.executable, __file__, "--memory-case", name, "--minutes", str(minutes),
             "--limit", limit],
            capture_output=True, text=True, check=True,
        )  # fmt: skip
        trace = json.loads(proc.stdout.strip().splitlines()[-1])
        print(f"  RSS growth, {name}, server limit {limit} (MB after each simulated minute):")
        print("   ", " ".join(f"{x:.0f}" for x in trace), flush=True)
        out[f"rss_growth_MB[{name},1 min]"] = trace[0]
        out[f"rss_growth_MB[{name},{minutes} min]"] = trace[-1]
        if minutes >= 10:
            half = minutes // 2
            slope = np.polyfit(np.arange(half, minutes), trace[half:], 1)[0]
            out[f"rss_slope_MB_per_min[{name},last {minutes - half} min]"] = float(slope)
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=int, default=30, help="simulated minutes for RSS")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument(
        "--limit", default=DEFAULT_SERVER_MEMORY_LIMIT, help="gRPC server memory limit"
    )
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--memory-case", choices=tuple(MEMORY_CASES), help=argparse.SUPPRESS)
    parser.add_argument("--skip-memory", action="store_true")
    args = parser.parse_args()
    if args.memory_case:
        print(json.dumps(memory_case(args.memory_case, args.minutes, args.limit)))
        return 0

    results: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        print("generating one minute of world samples (Exp. IV, 1600 Hz) ...", flush=True)
        a = one_minute("IV")
        samples = shifted(a, 0)
        results["world_step_us"] = world_step_us(args.repeats)
        results.update(overhead(samples, folder, args.repeats))
        results.update(size(a, folder, "IV"))
        results.update(size(one_minute("III"), folder, "III"))
    if not args.skip_memory:
        results.update(memory(args.minutes, args.limit))
    if args.json:
        print(json.dumps(results, indent=1))
    else:
        for k, v in results.items():
            print(f"{k:76s} {v:8.2f}")
    return 0


if __name__ == "__main__":
    os.environ.setdefault("RERUN_STRICT", "0")
    sys.exit(main())
