"""tbi's modal VBI engine against the direct all-DOF reference (tests/reference/direct_vbi.py, its
proofs in tests/test_direct_reference.py) on the bundled 25 m span, no inverse crime: the reference
never uses modes for the response, nor tbi's rail interpolation, coupling or stepping.

With exact contact kinematics (``kinematics="exact"``: the wheel following w(x(t), t) + r(x(t))
with its convective velocity and acceleration) and all modes to 200 Hz, the engine must match
within 0.5 % on the 30 Hz deck accelerations and the deflections, within 2 % on the 30 Hz dynamic
contact force of the first wheelset (the numbers of tests/reference/vbi_cases.py), and converge to
it as modes are added. Measured (benches/vbi_reference_table.py): deck a and w within 0.11 %,
dynamic contact force within 0.22 %. Seed 002's kinematics (``"seed002"``, Φ̇ neglected) miss by
+1.7 % (deflection) and −36 % (dynamic contact force) on HSLM-A4 at 378 km/h, which the reference
must see.
"""

import numpy as np
import pytest

from reference.direct_vbi import TrainMatrices, simulate_direct
from reference.ss25 import BUNDLED
from reference.vbi_cases import (CASES, IRREGULAR_CASE, X_START, Case, irregularity_samples, natural_spline_rails,
                                 passage_duration, reduce_reference, run_reference, run_tbi)
from tbi import _core

#: tbi.simulate options that select exact contact kinematics.
EXACT_KINEMATICS: dict = {"kinematics": "exact"}

#: Tolerances of the validation: deck accelerations and deflections 0.5 %, dynamic contact force 2 %.
TOLERANCE = {"acc_max": 5e-3, "acc_quarter": 5e-3, "acc_mid": 5e-3, "w_quarter": 5e-3, "w_mid": 5e-3,
             "dyn_contact": 2e-2}

ALL_CASES = [*CASES, IRREGULAR_CASE]


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    return tmp_path_factory.mktemp("vbi_reference")


@pytest.fixture(scope="module")
def reference(workdir):
    cache: dict[str, object] = {}

    def get(case: Case):
        if case.label not in cache:
            cache[case.label] = run_reference(case, workdir=workdir)
        return cache[case.label]

    return get


def deviations(case, reference, workdir, max_frequency_hz=200.0):
    return run_tbi(case, max_frequency_hz=max_frequency_hz, workdir=workdir, **EXACT_KINEMATICS).relative_to(
        reference(case))


def test_both_sides_read_the_same_irregularity():
    # The irregular case hands tbi a profile file and the reference scipy's natural cubic spline
    # of the same samples (the file format's definition): the same rails to round-off.
    x, zl, zr = irregularity_samples(-50.0, 100.0)
    right, left = _core.IrregularityProfile.measured(x, zl, zr).evaluate(xq := np.linspace(-40.0, 90.0, 5001))
    zr_ref, zl_ref = natural_spline_rails(x, zl, zr)(xq)
    assert np.abs(zl).max() > 1e-3
    np.testing.assert_allclose(right[:, 0], zr_ref, rtol=0, atol=1e-15)
    np.testing.assert_allclose(left[:, 0], zl_ref, rtol=0, atol=1e-15)


@pytest.mark.slow
@pytest.mark.parametrize("case", CASES, ids=[c.label for c in CASES])
def test_the_targets_are_reachable_by_a_modal_model_with_exact_kinematics(case, reference, workdir):
    # The reference's own integration with the deck reduced to its modes ≤ 200 Hz (19 modes, the
    # position constraint unchanged): what a modal engine with exact kinematics computes. Measured:
    # deck a and w within 0.09 %, dynamic contact force within 0.2 %; asserted 0.2 % and 0.5 %,
    # well inside the engine's 0.5 % and 2 %, so those are a fair target for tbi.
    dev = run_reference(case, workdir=workdir, modes_up_to_hz=200.0).relative_to(reference(case))
    for key in TOLERANCE:
        assert abs(dev[key]) < (5e-3 if key == "dyn_contact" else 2e-3), (case.label, key, dev[key])


@pytest.fixture(scope="module")
def a4_first_wheelset_reference():
    # HSLM-A4 at 378 km/h while its first wheelset crosses (0.26 s of the reference; the windowed
    # number does not depend on what comes later).
    case = CASES[1]
    train = case.vbi_train()
    assert passage_duration(train, case.speed) > 0.26
    d = simulate_direct(BUNDLED, TrainMatrices.from_vbi_train(train), case.speed, dt=5e-4, t_end=0.26,
                        x_start=X_START)
    return reduce_reference(d).dyn_contact


def test_first_wheelset_contact_force_matches_the_reference(a4_first_wheelset_reference):
    # The fast check of the default suite; measured −0.22 %.
    mine = run_tbi(CASES[1], **EXACT_KINEMATICS).dyn_contact
    assert abs(mine / a4_first_wheelset_reference - 1) < TOLERANCE["dyn_contact"]


def test_the_reference_sees_seed002_kinematics_miss(a4_first_wheelset_reference):
    # Without the convective terms the dynamic contact force is about a third low (measured
    # −36 %): the reference tells the two kinematics apart by far more than its tolerance.
    seed002 = run_tbi(CASES[1], kinematics="seed002").dyn_contact
    assert seed002 / a4_first_wheelset_reference - 1 < -0.2


@pytest.mark.slow
@pytest.mark.parametrize("case", ALL_CASES, ids=[c.label for c in ALL_CASES])
def test_modal_engine_matches_the_direct_reference(case, reference, workdir):
    dev = deviations(case, reference, workdir)
    misses = {k: round(dev[k] * 100, 3) for k in TOLERANCE if abs(dev[k]) >= TOLERANCE[k]}
    assert not misses, f"{case.label}: off by (%) {misses}"


@pytest.mark.slow
@pytest.mark.parametrize("case", CASES, ids=[c.label for c in CASES])
def test_modal_engine_converges_to_the_reference_as_modes_are_added(case, reference, workdir):
    # Modes up to 30, 60, 120, 240, 480 Hz: from 120 Hz on every number is within its tolerance,
    # and the deflection and contact-force errors with 480 Hz are no larger than with 30 Hz.
    bands = (30.0, 60.0, 120.0, 240.0, 480.0)
    devs = {band: deviations(case, reference, workdir, band) for band in bands}
    for band in bands[2:]:
        misses = {k: round(devs[band][k] * 100, 3) for k in TOLERANCE if abs(devs[band][k]) >= TOLERANCE[k]}
        assert not misses, f"{case.label}, modes ≤ {band:g} Hz: off by (%) {misses}"
    for key in ("w_mid", "dyn_contact"):
        assert abs(devs[480.0][key]) <= abs(devs[30.0][key]) + 1e-4, (key, devs)
    assert np.isfinite([v for d in devs.values() for v in d.values()]).all()
