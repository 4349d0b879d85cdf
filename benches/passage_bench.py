"""Times single moving-load (TLM) passages through ``tbi.simulate`` (Python boundary included).

Cases, interleaved repeat by repeat:
- ``ss25 exact``: the shared benchmark (../shared/bench/ss25_hslm_a1.json): HSLM-A1 at
  300 km/h over the 25 m simply supported span, 3 modes (101 nodes), midspan, dt = 1 ms,
  1 s tail, the exact recurrence;
- ``ss25 newmark``: the same with average-acceleration Newmark;
- ``3x25 A10 75pt``: HSLM-A10 (as moving loads) at 300 km/h over the 3 × 25 m deck of
  benches/data/bench_3x25.modes (25 modes, 75 'deck' points, track 1), the case of
  benches/benches/vbi.rs.

Prints a table: case, median, min and n (ms). With ``--against PYTHONPATH`` the script runs
itself in subprocesses, alternating this checkout's package and the other one round by round
(the same time window), and prints both tables side by side:

    python benches/passage_bench.py [--repeats 200]
    python benches/passage_bench.py --against /work/wt/baseline/python [--rounds 6 --repeats 100]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
SHARED_BENCH = REPO.parent / "shared" / "bench" / "ss25_hslm_a1.json"
BENCH_COPY = REPO / "tests" / "data" / "bench" / "ss25_hslm_a1.json"


def cases() -> dict:
    import tbi

    sys.path.insert(0, str(REPO / "tests"))
    from analytic import ss_beam_modes  # the benchmark beam's exact modes, as the tests build them

    spec = json.loads((SHARED_BENCH if SHARED_BENCH.exists() else BENCH_COPY).read_text())
    beam, tr = spec["beam"], spec["train"]
    ss25 = tbi.Bridge(ss_beam_modes(beam["L"], beam["m"], beam["EI"], len(spec["modes"]["n"]), n_nodes=101,
                                    damping=spec["damping"]["zeta"]))
    a1 = SimpleNamespace(name="HSLM-A1", axle_positions_m=np.array(tr["axle_offsets_m"]),
                         axle_loads_n=np.array(tr["axle_loads_N"]))
    ss = dict(speed_kmh=spec["speeds"]["single_kmh"], outputs=spec["outputs"][0]["x"], dt=spec["time"]["dt"],
              tail_s=spec["time"]["tail_s"])
    deck = tbi.Bridge.from_file(HERE / "data" / "bench_3x25.modes", damping=0.01)
    a10 = tbi.trains.hslm_a(10, model="vbi")
    track = tbi.Track("track1_rail_left", "track1_rail_right")
    return {
        "ss25 exact": lambda: tbi.simulate(ss25, a1, method="exact", **ss),
        "ss25 newmark": lambda: tbi.simulate(ss25, a1, method="newmark", **ss),
        "3x25 A10 75pt": lambda: tbi.simulate(deck, a10, model="tlm", speed_kmh=300.0, outputs="deck", track=track,
                                              dt=1e-3),
    }


def measure(repeats: int) -> dict[str, list[float]]:
    runs = cases()
    for fn in runs.values():  # warm up: output-point cache, page-ins
        fn()
    times: dict[str, list[float]] = {k: [] for k in runs}
    for _ in range(repeats):
        for k, fn in runs.items():
            t0 = time.perf_counter()
            fn()
            times[k].append(time.perf_counter() - t0)
    return times


def table(times: dict[str, list[float]]) -> list[tuple[str, float, float, int]]:
    return [(k, 1e3 * statistics.median(v), 1e3 * min(v), len(v)) for k, v in times.items()]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=200, help="repeats per case (per round with --against)")
    ap.add_argument("--against", metavar="PYTHONPATH", help="the other checkout's python/ directory")
    ap.add_argument("--rounds", type=int, default=6, help="alternating rounds with --against")
    ap.add_argument("--json", action="store_true", help=argparse.SUPPRESS)  # worker mode
    args = ap.parse_args()
    if args.json:
        print(json.dumps(measure(args.repeats)))
        return
    if not args.against:
        print(f"{'case':<16} {'median ms':>10} {'min ms':>8} {'n':>6}")
        for k, med, low, n in table(measure(args.repeats)):
            print(f"{k:<16} {med:10.3f} {low:8.3f} {n:6d}")
        return
    paths = {"before": args.against, "after": str(REPO / "python")}
    pooled: dict[str, dict[str, list[float]]] = {p: {} for p in paths}
    for _ in range(args.rounds):
        for label, path in paths.items():
            env = dict(os.environ, PYTHONPATH=path, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
            out = subprocess.run([sys.executable, __file__, "--json", "--repeats", str(args.repeats)], env=env,
                                 check=True, capture_output=True, text=True).stdout
            for k, v in json.loads(out).items():
                pooled[label].setdefault(k, []).extend(v)
    rows = {label: table(t) for label, t in pooled.items()}
    print(f"before: {paths['before']}\nafter:  {paths['after']}\n"
          f"{args.rounds} alternating rounds x {args.repeats} repeats per case")
    print(f"{'case':<16} {'before median':>14} {'min':>7} {'after median':>13} {'min':>7} {'n':>6} {'speed-up':>9}")
    for (k, bm, bl, n), (_, am, al, _) in zip(rows["before"], rows["after"]):
        print(f"{k:<16} {bm:11.3f} ms {bl:7.3f} {am:10.3f} ms {al:7.3f} {n:6d} {bm / am:8.2f}x")


if __name__ == "__main__":
    main()
