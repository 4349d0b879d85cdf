"""Sweep benchmark: HSLM-A1..A10 × 86 speeds (144–450 km/h by 3.6) = 860 runs on the benchmark
bridge (benches/data/bench_3x25.modes: 3 × 25 m continuous deck, 25 modes, 75 output points;
train on track 1), dt = 1 ms, Newmark:

- TLM: moving loads through the Python API (tbi.sweep.sweep_speeds, the same path as
  ``tbi sweep`` without the record store);
- VBI: the multibody HSLM-A trains (tbi.trains.hslm_a(n, model="vbi")) on smooth rails through
  tbi.sweep.vbi_job (VbiJob + run_vbi_runs, the path of ``tbi sweep`` with model = "vbi"
  without the record store).

Times each whole sweep on 1 and 2 threads (rayon pool size), alternating 1, 2, 1, 2, ... so
that both see the same machine load, and prints the medians and the speed-up. Run:

    python benches/sweep_bench.py [--model tlm|vbi|both] [--repeats 5] [--repeats-vbi 3] [--lowpass]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from pathlib import Path

import numpy as np

import tbi
from tbi.bridge import Track
from tbi.sweep import sweep_speeds
from tbi.sweep.engine import SolverOptions
from tbi.sweep.vbi_job import VbiJob, run_vbi_runs
from tbi.trains import hslm_a

HERE = Path(__file__).parent
MODES = HERE / "data" / "bench_3x25.modes"
TRACK = Track("track1_rail_left", "track1_rail_right")
SPEEDS = np.round(144.0 + 3.6 * np.arange(86), 9)


def one_sweep(bridge, trains, threads: int, lowpass) -> tuple[float, float]:
    """(wall, CPU) seconds of one full sweep."""
    c0, t0 = os.times(), time.perf_counter()
    sw = sweep_speeds(bridge, trains, SPEEDS, outputs="deck", track=TRACK, n_threads=threads, lowpass_hz=lowpass)
    wall, c1 = time.perf_counter() - t0, os.times()
    assert sw.max_acceleration.shape == (10, 86, 75)
    return wall, (c1.user - c0.user) + (c1.system - c0.system)


def one_vbi_sweep(compiled, runs, threads: int) -> tuple[float, float]:
    """(wall, CPU) seconds of one full VBI sweep (compiled job: bridge, trains, profiles)."""
    got = [0]

    def on_record(i, acc, disp, n_steps, t_exit, body, unloading, min_force, sperling_wz):
        got[0] += 1

    c0, t0 = os.times(), time.perf_counter()
    run_vbi_runs(compiled, runs, on_record, n_threads=threads)
    wall, c1 = time.perf_counter() - t0, os.times()
    assert got[0] == len(runs)
    return wall, (c1.user - c0.user) + (c1.system - c0.system)


def print_table(title: str, times: dict, steps: int, repeats: int) -> None:
    print(title)
    print(f"{'threads':>8} {'median wall [s]':>16} {'min wall [s]':>13} {'median CPU [s]':>15} "
          f"{'us / step (CPU)':>16}")
    med = {}
    for threads, samples in times.items():
        walls = [w for w, _ in samples]
        cpus = [c for _, c in samples]
        med[threads] = statistics.median(walls)
        print(f"{threads:>8} {med[threads]:>16.3f} {min(walls):>13.3f} {statistics.median(cpus):>15.3f} "
              f"{1e6 * statistics.median(cpus) / steps:>16.3f}")
    print(f"speed-up 1 -> 2 threads: {med[1] / med[2]:.2f}x (median wall times, {repeats} repeats each); "
          f"load average now {os.getloadavg()[0]:.2f}")


def bench_vbi(bridge, repeats: int, lowpass) -> None:
    vbi_trains = [hslm_a(n, model="vbi") for n in range(1, 11)]
    job = VbiJob.from_bridge(bridge, vbi_trains, max_speed_kmh=float(SPEEDS.max()), outputs="deck", track=TRACK,
                             solver=SolverOptions(lowpass_hz=lowpass))
    compiled = job.compile()
    runs = [(i, float(v), 0) for i in range(len(vbi_trains)) for v in SPEEDS]
    one_vbi_sweep(compiled, runs[:2], 2)  # warm caches
    load0 = os.getloadavg()[0]
    times = {1: [], 2: []}
    for _ in range(repeats):
        for threads in (1, 2):
            times[threads].append(one_vbi_sweep(compiled, runs, threads))
    steps = sum(int(((75.0 + t.length_m) / (v / 3.6) + 1.0) / 1e-3 + 1e-9) + 1 for t in vbi_trains for v in SPEEDS)
    dofs = sorted({t.n_vehicle_dofs + t.n_wheelset_dofs for t in vbi_trains})
    print_table(f"VBI sweep: 10 multibody HSLM-A trains ({dofs[0]}-{dofs[-1]} vehicle DOFs) x 86 speeds = 860 runs, "
                f"smooth rails, {bridge.n_modes} modes, 75 output points, dt = 1 ms, {steps / 1e6:.2f} M steps, "
                f"low-pass {'EN 1990' if lowpass else 'none'}; {os.cpu_count()} CPUs, load average at start "
                f"{load0:.2f}", times, steps, repeats)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", choices=("tlm", "vbi", "both"), default="both")
    ap.add_argument("--repeats", type=int, default=5, help="repeats of the TLM sweep per thread count")
    ap.add_argument("--repeats-vbi", type=int, default=3, help="repeats of the VBI sweep per thread count")
    ap.add_argument("--lowpass", action="store_true", help="low-pass the accelerations (EN 1990 cut-off)")
    args = ap.parse_args()
    bridge = tbi.Bridge.from_file(MODES)
    lowpass = "en1990" if args.lowpass else None
    if args.model in ("tlm", "both"):
        bench_tlm(bridge, args.repeats, lowpass)
    if args.model in ("vbi", "both"):
        bench_vbi(bridge, args.repeats_vbi, lowpass)


def bench_tlm(bridge, repeats: int, lowpass) -> None:
    trains = [hslm_a(n) for n in range(1, 11)]
    sweep_speeds(bridge, trains[:1], SPEEDS[:4], outputs="deck", track=TRACK)  # warm caches
    load0 = os.getloadavg()[0]
    times = {1: [], 2: []}
    for _ in range(repeats):
        for threads in (1, 2):
            times[threads].append(one_sweep(bridge, trains, threads, lowpass))
    steps = 0
    for t in trains:
        for v in SPEEDS:
            steps += int(((75.0 + t.length_m) / (v / 3.6) + 1.0) / 1e-3 + 1e-9) + 1
    print_table(f"TLM sweep: 10 HSLM-A trains x 86 speeds = 860 runs, {bridge.n_modes} modes, 75 output points, "
                f"dt = 1 ms, {steps / 1e6:.2f} M steps, low-pass {'EN 1990' if lowpass else 'none'}; "
                f"{os.cpu_count()} CPUs, load average at start {load0:.2f}", times, steps, repeats)


if __name__ == "__main__":
    main()
