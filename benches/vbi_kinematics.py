"""Exact against seed 002 contact kinematics on the bundled 25 m span (examples/ss25): the peaks
an engineer reads, side by side.

For each reference case (HSLM-A4 at 378 km/h, HSLM-A1 at 324 km/h, RENFE-S102 at 236 km/h,
smooth rails, dt = 0.5 ms, 1 s tail): max |deck acceleration| low-passed at 30 Hz and max
|deflection| at quarter and mid span, the dynamic part of the first wheelset's contact force
max |F − P̄| (both wheels), and the first car body's max |acceleration|.

    python benches/vbi_kinematics.py [--dt 5e-4]
"""

from __future__ import annotations

import argparse
import warnings
from pathlib import Path

import numpy as np

import tbi

MODES = Path(__file__).parent.parent / "examples" / "ss25" / "ss25.modes"
CASES = [("HSLM-A4", lambda: tbi.trains.hslm_a(4, model="vbi"), 378.0),
         ("HSLM-A1", lambda: tbi.trains.hslm_a(1, model="vbi"), 324.0),
         ("RENFE-S102", lambda: tbi.trains.renfe_s102(model="vbi"), 236.0)]


def peaks(bridge, train, kmh, dt, kinematics):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = tbi.simulate(bridge, train, speed_kmh=kmh, outputs=["quarter_span", "midspan"], dt=dt,
                         lowpass_hz=30.0, record_vehicle=False, kinematics=kinematics)
    v = r.vehicle
    dynamic = np.abs(v.wheel_forces[:, 0, :] - v.static_wheel_loads[0]).max()
    return np.concatenate([np.abs(r.acceleration).max(axis=0), np.abs(r.displacement).max(axis=0),
                           [dynamic, np.abs(v.car_body_acceleration[:, 0]).max()]])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dt", type=float, default=5e-4)
    args = ap.parse_args()
    bridge = tbi.Bridge.from_file(MODES, damping=0.01)
    names = ["a quarter [m/s²]", "a mid [m/s²]", "w quarter [mm]", "w mid [mm]", "ΔF wheelset 1 [kN]",
             "a body 1 [m/s²]"]
    scale = np.array([1, 1, 1e3, 1e3, 1e-3, 1])
    print(f"bundled 25 m span ({bridge.n_modes} modes), smooth rails, dt = {args.dt * 1e3:g} ms, "
          "acceleration low-passed at 30 Hz")
    for name, make, kmh in CASES:
        old, new = (peaks(bridge, make(), kmh, args.dt, k) for k in ("seed002", "exact"))
        print(f"{name} at {kmh:g} km/h")
        for label, o, n in zip(names, old * scale, new * scale):
            print(f"  {label:20s} seed002 {o:10.4f}   exact {n:10.4f}   exact/seed002 − 1 = {100 * (n / o - 1):+6.2f} %")


if __name__ == "__main__":
    main()
