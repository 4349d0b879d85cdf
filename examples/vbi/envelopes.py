"""Deck-acceleration envelopes against the upper speed limit V_lim for the three train models of
seed 002 Fig. 9d — moving loads (TLM), vehicle–bridge interaction (VBI) and VBI with track
irregularities (VBI-η) — for the ten HSLM-A trains on the bundled 25 m span.

    python examples/vbi/envelopes.py [--step 3.6] [--out docs/img/ss25_tlm_vbi.png]

2580 passages (10 trains x 86 speeds x 3 models); about 4 min on one core of a shared
2-core machine (VBI-η 165 s, VBI 64 s, TLM 4 s); ``--step 7.2`` halves that.

For each model the peak deck acceleration over all trains, all deck-axis points and all
speeds in [144, V_lim] km/h is plotted against V_lim (the envelope an engineer reads when a
line speed is raised). As in seed 002: modes up to the EN 1990 A2 cut-off (30 Hz here: 4 of
the 6 modes), 1 % damping, 15 m of rigid track before the bridge for the VBI runs, one
Claus–Schiehlen realisation with wavelengths 3–25 m. The bundled span stands in for the
seed's Jabalón bridge, so the numbers differ from the seed's; the comparison of the models
is the point.
"""

import argparse
import time
from pathlib import Path

import numpy as np

import tbi
from tbi.plot import _pyplot

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]


def peaks(bridge, trains, speeds, **kw):
    """(n_trains, n_speeds) max |deck acceleration| over the deck-axis points [m/s²]."""
    out = np.zeros((len(trains), len(speeds)))
    for i, train in enumerate(trains):
        for j, v in enumerate(speeds):
            r = tbi.simulate(bridge, train, speed_kmh=float(v), outputs="deck_axis", **kw)
            out[i, j] = r.max_abs_acceleration().max()
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--step", type=float, default=3.6, help="speed step [km/h]")
    ap.add_argument("--out", default=str(ROOT / "docs" / "img" / "ss25_tlm_vbi.png"))
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    bridge = tbi.Bridge.from_file(ROOT / "examples" / "ss25" / "ss25.modes", damping=0.01).with_modes(cutoff="en1990")
    speeds = np.round(np.arange(144.0, 450.0 + 1e-9, args.step), 6)
    x0, x1 = bridge.rail_extent()
    approach = 15.0  # m of rigid track before the bridge, as seed 002's track extensions
    models = {
        "TLM": dict(trains=[tbi.trains.hslm_a(n) for n in range(1, 11)], kw=dict(method="exact")),
        "VBI": dict(trains=[tbi.trains.hslm_a(n, model="vbi") for n in range(1, 11)],
                    kw=dict(x_start=x0 - approach, record_vehicle=False)),
        "VBI-η": dict(trains=[tbi.trains.hslm_a(n, model="vbi") for n in range(1, 11)],
                      kw=dict(x_start=x0 - approach, record_vehicle=False,
                              irregularity=tbi.track.Irregularity("claus-schiehlen", seed=args.seed))),
    }
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(8, 4.5), dpi=100)
    for name, m in models.items():
        t0 = time.perf_counter()
        p = peaks(bridge, m["trains"], speeds, **m["kw"])
        env = np.maximum.accumulate(p.max(axis=0))
        print(f"{name}: {p.size} passages in {time.perf_counter() - t0:.1f} s; "
              f"max {env[-1]:.2f} m/s² (V_lim = 450 km/h), at V_lim = 300 km/h: {env[np.searchsorted(speeds, 300.0)]:.2f}")
        ax.plot(speeds, env, lw=1.8, label=name)
    ax.axhline(3.5, color="crimson", ls="--", lw=1.2, label="3.5 m/s² (ballasted)")
    ax.set_xlabel("upper speed limit V_lim [km/h]")
    ax.set_ylabel("max deck acceleration over [144, V_lim] [m/s²]")
    ax.set_title(f"25 m span ({bridge.n_modes} modes ≤ 30 Hz), HSLM-A1…A10, ΔV = {args.step:g} km/h: "
                 f"TLM vs VBI vs VBI-η (seed {args.seed})", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(args.out)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
