"""The three reference passages over the bundled 25 m span, run by the direct all-DOF reference and by
tbi's modal VBI engine, reduced to the same engineering numbers.

Numbers of one run (:class:`PassageNumbers`):

* ``acc_max``: max |deck acceleration| over every beam node, EN 1990 low-pass at 30 Hz
  (max(30 Hz, 1.5 f₁, f₃) = 30 Hz for this span) [m/s²];
* ``acc_quarter``, ``acc_mid``: the same at x = 6.25 m and 12.5 m;
* ``w_quarter``, ``w_mid``: max |deflection| there [m];
* ``dyn_contact``: max |F − P̄| of the first wheelset (sum of its two wheels) while it is on the
  span (entry to just before the exit bearing, where the deck's slope kink gives the wheelset a
  velocity jump that a rigid contact turns into an impulse), low-passed at 30 Hz like the deck
  accelerations [N];
* ``dyn_contact_unfiltered``: the same without the low-pass, for information only: it carries the
  ringing of the deck's high FE modes that each wheelset rolling onto the deck excites, which no
  modal model resolves, and it moves by 4 % between dt = 0.5 and 0.0625 ms [N].

Both runs: the first axle at the span's start at t = 0, dt = 0.5 ms (the reference is converged to
1e-4 there, tests/test_direct_reference.py), until the last axle has left plus 1 s. tbi gets all the
FE model's modes up to ``max_frequency_hz`` with ζ = 1 %; the reference uses the same ζ on every
FE mode.
"""

from __future__ import annotations

import csv
import os
import warnings
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import scipy.linalg as la
from scipy.interpolate import CubicSpline

import tbi
from tbi.signal import lowpass

from .direct_vbi import DirectVbiResult, TrainMatrices, simulate_direct
from .ss25 import BUNDLED, SPAN

DT = 5e-4
ZETA = 0.01
CUTOFF_HZ = 30.0
TAIL_S = 1.0
X_START = 0.0
QUARTER, MID = 6.25, 12.5


@dataclass(frozen=True)
class Case:
    label: str
    train: str            # VBI catalogue name
    speed_kmh: float
    irregular: bool = False

    @property
    def speed(self) -> float:
        return self.speed_kmh / 3.6

    def vbi_train(self):
        return tbi.trains.VbiTrain.from_catalogue(self.train)


CASES = (
    Case("HSLM-A1 324 km/h", "HSLM-A1", 324.0),
    Case("HSLM-A4 378 km/h", "HSLM-A4", 378.0),
    Case("RENFE-S102 236 km/h", "RENFE-S102", 236.0),
)
IRREGULAR_CASE = Case("HSLM-A4 378 km/h, irregular", "HSLM-A4", 378.0, irregular=True)


@dataclass(frozen=True)
class PassageNumbers:
    acc_max: float
    acc_quarter: float
    acc_mid: float
    w_quarter: float
    w_mid: float
    dyn_contact: float
    dyn_contact_unfiltered: float

    def relative_to(self, ref: "PassageNumbers") -> dict[str, float]:
        mine, theirs = asdict(self), asdict(ref)
        return {k: mine[k] / theirs[k] - 1.0 for k in mine}


def irregularity_samples(x_from: float, x_to: float, spacing: float = 0.05, seed: int = 7):
    """A smooth two-rail profile sampled every ``spacing`` m: 12 harmonics per rail between 3 and
    25 m wavelength, amplitudes ∝ λ (about 1 mm rms), random phases, the rails partly correlated."""
    rng = np.random.default_rng(seed)
    lam = np.geomspace(3.0, 25.0, 12)
    amp = 0.35e-3 * lam / lam.max() * 2.0
    x = np.arange(x_from, x_to + spacing, spacing)
    common = sum(a * np.cos(2 * np.pi * x / L + rng.uniform(0, 2 * np.pi)) for a, L in zip(amp, lam))
    zr = common + sum(0.3 * a * np.cos(2 * np.pi * x / L + rng.uniform(0, 2 * np.pi)) for a, L in zip(amp, lam))
    zl = common + sum(0.3 * a * np.cos(2 * np.pi * x / L + rng.uniform(0, 2 * np.pi)) for a, L in zip(amp, lam))
    return x, zl, zr


def write_profile_csv(path: Path, x, zl, zr) -> None:
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(["x_m", "z_left_m", "z_right_m"])
        w.writerows(zip(x.tolist(), zl.tolist(), zr.tolist()))


def profile_range(train, speed: float) -> tuple[float, float]:
    """Covers the last axle at t = 0 to the first axle at the end, 5 m margin."""
    return X_START - train.length_m - 5.0, SPAN.length + train.length_m + speed * TAIL_S + 5.0


def natural_spline_rails(x, zl, zr):
    """The profile between samples as a natural cubic spline (scipy), as the CSV format defines it."""
    spline = CubicSpline(x, np.stack([zr, zl], axis=1), bc_type="natural")

    def rails(xq: np.ndarray):
        v = spline(xq)
        return v[..., 0], v[..., 1]

    return rails


def _irregular_inputs(case: Case, workdir: Path):
    train = case.vbi_train()
    x, zl, zr = irregularity_samples(*profile_range(train, case.speed))
    path = workdir / f"profile_{case.train}.csv"
    if not path.exists():
        write_profile_csv(path, x, zl, zr)
    return path, natural_spline_rails(x, zl, zr)


def passage_duration(train, speed: float) -> float:
    return (SPAN.length - X_START + train.length_m) / speed + TAIL_S


def reduce_reference(d: DirectVbiResult, dt: float = DT) -> PassageNumbers:
    acc = lowpass(d.acceleration, CUTOFF_HZ, dt)
    iq, im = d.node(QUARTER), d.node(MID)
    return PassageNumbers(acc_max=float(np.abs(acc).max()), acc_quarter=float(np.abs(acc[:, iq]).max()),
                          acc_mid=float(np.abs(acc[:, im]).max()),
                          w_quarter=float(np.abs(d.displacement[:, iq]).max()),
                          w_mid=float(np.abs(d.displacement[:, im]).max()),
                          dyn_contact=_dynamic_contact(d.wheel_x[:, 0], d.contact[:, 0, 0],
                                                       d.static_wheel_loads[0].sum(), dt),
                          dyn_contact_unfiltered=_dynamic_contact(d.wheel_x[:, 0], d.contact[:, 0, 0],
                                                                  d.static_wheel_loads[0].sum(), dt, None))


def _dynamic_contact(x1: np.ndarray, force: np.ndarray, static: float, dt: float,
                     cutoff_hz: float | None = CUTOFF_HZ) -> float:
    win = (x1 >= 0.0) & (x1 < SPAN.length)
    dynamic = force[win] - static
    return float(np.abs(dynamic if cutoff_hz is None else lowpass(dynamic, cutoff_hz, dt)).max())


def run_reference(case: Case, *, workdir: Path | None = None, dt: float = DT,
                  modes_up_to_hz: float | None = None) -> PassageNumbers:
    """The reference's numbers; ``modes_up_to_hz``: the same integration on the deck's modes up to
    that frequency only (the check that a modal engine with exact kinematics can meet the targets)."""
    train = case.vbi_train()
    basis = None
    if modes_up_to_hz is not None:
        asm = BUNDLED.assemble()
        free = asm.free
        w2, psi = la.eigh(asm.K.toarray()[np.ix_(free, free)], asm.M.toarray()[np.ix_(free, free)])
        basis = psi[:, np.sqrt(np.maximum(w2, 0.0)) / (2 * np.pi) <= modes_up_to_hz]
    rails = None
    if case.irregular:
        assert workdir is not None, "an irregular case needs a directory for its profile file"
        rails = _irregular_inputs(case, workdir)[1]
    d = simulate_direct(BUNDLED, TrainMatrices.from_vbi_train(train), case.speed, dt=dt,
                        t_end=passage_duration(train, case.speed), x_start=X_START, zeta=ZETA,
                        irregularity=rails, basis=basis)
    return reduce_reference(d, dt)


def tbi_bridge(max_frequency_hz: float) -> tbi.Bridge:
    return tbi.Bridge.from_modes(BUNDLED.solve(max_frequency_hz=max_frequency_hz, damping=ZETA))


def run_tbi(case: Case, *, max_frequency_hz: float = 200.0, workdir: Path | None = None, dt: float = DT,
            **vbi_options) -> PassageNumbers:
    """tbi.simulate with the VBI train; ``vbi_options`` go to tbi.simulate unchanged."""
    train = case.vbi_train()
    bridge = tbi_bridge(max_frequency_hz)
    irregularity = None
    if case.irregular:
        assert workdir is not None, "an irregular case needs a directory for its profile file"
        irregularity = tbi.track.Irregularity.from_file(os.fspath(_irregular_inputs(case, workdir)[0]))
    with warnings.catch_warnings():
        # A band below the EN 1990 cut-off is asked for on purpose by the convergence study.
        warnings.filterwarnings("ignore", message=r"\[modes-below-cutoff\]")
        r = tbi.simulate(bridge, train, speed_m_s=case.speed, outputs="deck_axis", dt=dt, x_start=X_START,
                         tail_s=TAIL_S, lowpass_hz=CUTOFF_HZ, irregularity=irregularity, **vbi_options)
    md = bridge.modes
    index = {int(n): i for i, n in enumerate(md.node_ids)}
    xs = np.array([md.coords[index[int(n)], 0] for n in md.sets["deck_axis"].node_ids])
    iq, im = int(np.argmin(np.abs(xs - QUARTER))), int(np.argmin(np.abs(xs - MID)))
    acc, disp = np.asarray(r.acceleration), np.asarray(r.displacement)
    forces = r.vehicle.wheel_forces[:, 0].sum(axis=1)
    x1 = X_START + case.speed * np.asarray(r.t)
    static = float(r.vehicle.static_wheel_loads[0].sum())
    return PassageNumbers(acc_max=float(np.abs(acc).max()), acc_quarter=float(np.abs(acc[:, iq]).max()),
                          acc_mid=float(np.abs(acc[:, im]).max()), w_quarter=float(np.abs(disp[:, iq]).max()),
                          w_mid=float(np.abs(disp[:, im]).max()),
                          dyn_contact=_dynamic_contact(x1, forces, static, dt),
                          dyn_contact_unfiltered=_dynamic_contact(x1, forces, static, dt, None))
