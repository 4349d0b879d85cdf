"""Times one VBI passage against the TLM passage of the same train on the same bridge.

The benchmark of issue 6: HSLM-A10 over benches/data/bench_3x25.modes (3 × 25 m continuous
deck, 25 modes, the 75 'deck' points), track 1, 300 km/h, dt = 1 ms, 1 s tail; both through
``tbi.simulate`` (Python boundary included), with the same outputs. Prints the median and
minimum of ``--repeats`` runs of each, interleaved, and the ratios VBI/TLM: with the vehicle
DOF histories off (the same bridge outputs plus car-body accelerations and wheel forces) and
on (all 87 vehicle DOFs × 3 kept as well). A train keeps its vehicle blocks once built (per dt),
so those runs reuse them, as every run of a speed sweep or a diagnosis loop does; the line
"vbi, new train" times the first run of a fresh train object instead, blocks built in the run
(the trains are made before the clock starts). Also prints the dt check of the issue: max deck
acceleration at dt = 1 ms vs 0.5 ms, with all modes and with the EN 1990 cut-off, and a table
of dt = 1, 0.5, 0.25 ms for β = 1/4, β = 1/12 (Fox–Goodwin) and β = 1/4 with the EN 1990
low-pass (``--dt-only`` skips the timing).

    python benches/vbi_bench.py [--repeats 15] [--dt-only]
"""

import argparse
import logging
import statistics
import time
from pathlib import Path

import numpy as np

import tbi

HERE = Path(__file__).parent
log = logging.getLogger("vbi_bench")


def timed(fn, repeats):
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return out


def main() -> None:
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--dt-only", action="store_true", help="only the dt check and table, no timing")
    args = ap.parse_args()
    bridge = tbi.Bridge.from_file(HERE / "data" / "bench_3x25.modes", damping=0.01)
    track = tbi.Track("track1_rail_left", "track1_rail_right")
    train = tbi.trains.hslm_a(10, model="vbi")
    common = dict(speed_kmh=300.0, outputs="deck", track=track, dt=1e-3)
    runs = {
        "tlm": lambda: tbi.simulate(bridge, train, model="tlm", **common),
        "vbi": lambda: tbi.simulate(bridge, train, record_vehicle=False, **common),
        "vbi+vehicle DOFs": lambda: tbi.simulate(bridge, train, record_vehicle=True, **common),
        # The contact kinematics of seed 002 (Φ̇ neglected): the VBI passage before the exact
        # kinematics became the default (the same code path, bit for bit).
        "vbi seed002": lambda: tbi.simulate(bridge, train, record_vehicle=False, kinematics="seed002", **common),
    }
    if not args.dt_only:
        fresh = [tbi.trains.hslm_a(10, model="vbi") for _ in range(args.repeats + 1)]
        runs["vbi, new train"] = lambda: tbi.simulate(bridge, fresh.pop(), record_vehicle=False, **common)
    if not args.dt_only:
        for fn in runs.values():  # warm up: output-point cache, page-ins
            fn()
        times = {k: [] for k in runs}
        for _ in range(args.repeats):
            for k, fn in runs.items():
                times[k] += timed(fn, 1)
        r = runs["tlm"]()
        log.info("HSLM-A10, %d modes, %d points, %d steps, %d repeats (interleaved)", bridge.n_modes, len(r.labels),
                 r.t.size, args.repeats)
        med = {k: statistics.median(v) for k, v in times.items()}
        low = {k: min(v) for k, v in times.items()}
        for k in runs:
            log.info("  %-17s median %7.2f ms   min %7.2f ms   ratio to TLM: median %.2f, min %.2f", k, 1e3 * med[k],
                     1e3 * low[k], med[k] / med["tlm"], low[k] / low["tlm"])
        log.info("  exact / seed002 kinematics (vbi / vbi seed002): median %.3f, min %.3f",
                 med["vbi"] / med["vbi seed002"], low["vbi"] / low["vbi seed002"])

    def peak(dt, b=bridge, **kw):
        if kw.get("model") != "tlm":
            kw["record_vehicle"] = False
        res = tbi.simulate(b, train, speed_kmh=300.0, outputs="deck", track=track, dt=dt, **kw)
        return float(res.max_abs_acceleration().max())

    a1, a2 = peak(1e-3), peak(5e-4)
    cut = bridge.with_modes(cutoff="en1990")
    c1, c2 = peak(1e-3, cut), peak(5e-4, cut)
    log.info("dt check, max deck acceleration at 1 ms vs 0.5 ms: all %d modes %.4f vs %.4f m/s² (%+.2f %%); "
             "EN 1990 cut-off (%d modes) %.4f vs %.4f m/s² (%+.2f %%)", bridge.n_modes, a1, a2, 100 * (a1 / a2 - 1),
             cut.n_modes, c1, c2, 100 * (c1 / c2 - 1))
    assert np.isfinite([a1, a2, c1, c2]).all()
    dt_table(peak, bridge.n_modes)


def dt_table(peak, n_modes: int) -> None:
    """Max deck acceleration (all modes) at dt = 1, 0.5, 0.25 ms for average acceleration, Fox–Goodwin
    (β = 1/12, conditionally stable: dt ≤ 0.9·√6/Ω_max, checked by the core) and average acceleration with the
    EN 1990 low-pass, with the change per halving; the moving-load model's exact recurrence as the floor
    set by sampling the peak of the highest mode (1 − cos(π f dt) = 1.4 % for 52.6 Hz at 1 ms)."""
    steps = (1e-3, 5e-4, 2.5e-4)
    rows = {"beta = 1/4": {}, "beta = 1/12 (Fox-Goodwin)": dict(beta=1.0 / 12.0),
            "beta = 1/4, lowpass en1990": dict(lowpass_hz="en1990"),
            # No integration error at all: what is left is the sampling of the 52 Hz peak.
            "TLM, exact recurrence": dict(model="tlm", method="exact")}
    log.info("dt table, all %d modes, max deck acceleration [m/s²]:", n_modes)
    log.info("  %-27s %9s %9s %9s %11s %13s", "", "1 ms", "0.5 ms", "0.25 ms", "1 vs 0.5", "0.5 vs 0.25")
    for name, kw in rows.items():
        a = [peak(dt, **kw) for dt in steps]
        log.info("  %-27s %9.4f %9.4f %9.4f %+10.2f%% %+12.2f%%", name, *a, 100 * (a[0] / a[1] - 1),
                 100 * (a[1] / a[2] - 1))

if __name__ == "__main__":
    main()
