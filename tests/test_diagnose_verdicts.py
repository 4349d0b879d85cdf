"""Verdicts of a diagnosis: no physically null effect is accepted, and a model that stays far above
the noise floor is called wrong, with where its residual sits.

Measured data come from tbi.synth's richer truth (FE mesh / 2, modes to 1.5 × the cut-off, the
exact integrator at dt / 4, a MEMS + anti-alias chain, white noise), never from the model under
test; the candidates are restricted to fast ones so that these run by default.
"""

import dataclasses


from tbi.diagnose import diagnose
from tbi.synth import viaduct_campaign
from tbi.synth.generator import generate
from tbi.synth.sensor_response import ACCELEROMETER


def test_model_equal_to_the_truth_accepts_no_physically_null_effect():
    # Model = truth physically; the data are independent: the exact integrator at 0.25 ms on a mesh
    # twice as fine with modes to 90 Hz, the model runs Newmark-β at 1 ms. Newmark's period error
    # (ωΔt)²/12 ≈ 1e-4 at 5.5 Hz is seen by 6 low-noise passages: a frequency scale of 1.0001 fits
    # 50 σ from 1 and lowers the held-out E² by > 1 noise variance, so the statistical tests alone
    # accept "stiffness × 1.0001" — a change 50 × smaller than any stiffness an engineer would act on.
    camp = viaduct_campaign([], n_passages=6, seed=3,
                            accelerometer=dataclasses.replace(ACCELEROMETER, noise_rms=0.007))
    camp = dataclasses.replace(camp, model=camp.model.with_settings(method="newmark", dt=1e-3), dt_factor=0.25)
    passages, _ = generate(camp)
    diag = diagnose(camp.model, passages, effects=["stiffness", "damping", "sensor_gain"], workers=1)
    rnd = diag.rounds[0]
    stiffness = next(c for c in rnd.candidates if c.name == "stiffness")
    assert abs(stiffness.params["scale"] - 1) < 1e-3 and stiffness.fit.significance > 3  # null but "significant"
    assert stiffness.status == "rejected" and stiffness.reason.startswith("physically null")
    assert stiffness.size is not None and stiffness.size.ratio < 0.2
    assert rnd.best is None and diag.found == []
    assert rnd.comparison.error <= 1.5
    assert diag.verdict().startswith("the model agrees with the measurements within noise")
    assert "physically null fits rejected: stiffness" in diag.verdict()


def test_a_residual_far_above_the_floor_that_no_candidate_explains_is_called_a_wrong_model():
    # Hidden: the track 1.2 m off the deck axis (torsion at the deck edges, 13 Hz); searched: only
    # damping and sensor gains, which cannot explain it. The verdict must not read "nothing explains
    # the residual beyond noise" but say the model is still wrong and where: the edge sensors
    # (A2, A3 at y = ±4 m), the band holding the 13 Hz torsion modes.
    camp = viaduct_campaign([("eccentric_track", {"offset_m": 1.2})], n_passages=4, seed=2)
    passages, _ = generate(camp)
    diag = diagnose(camp.model, passages, effects=["damping", "sensor_gain"], workers=1)
    verdict = diag.verdict()
    assert diag.found == [] and diag.rounds[0].comparison.error > 10
    assert verdict.startswith("the model is still wrong") and "no catalogue effect explains it" in verdict
    where = verdict.split("where: ")[1]
    worst_two = where.split("sensors ")[1].split(";")[0].split(", ")[:2]
    assert {w.split(" ")[0] for w in worst_two} == {"A2", "A3"}
    assert "band 8-16 Hz" in where and "km/h" in where
