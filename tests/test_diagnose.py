"""Diagnosis on data with hidden effects: the effect is found, its parameter recovered, the error falls.

Each case generates measured passages from a richer truth (tbi.synth: mesh / 2, modes to 1.5×,
dt / 4, MEMS + anti-alias chain, 0.005 m/s² noise at 500 Hz, entry times off by up to 30 ms),
writes them in the documented layout, reads them back and runs ``diagnose(..., apply=True)``
with the full catalogue. Asserted, as issue #3 asks:

* the hidden effect ranks first in round 1 and is the only one added (a pair: exactly the two);
* every fitted parameter within 15 % of the truth, measured on the change from "no effect":
  |fitted − true| ≤ 0.15 |true − null| (stricter than 15 % of the value for damping / stiffness);
* the error falls at least 3× and ends within 1.5× the measured noise floor;
* on effect-free data no candidate is accepted.

Four passages per case (two fitted, two held out); each case runs the full catalogue, two or
three rounds, 2–3 minutes each on 2 cores: the matrix is marked slow. The default run keeps one
small diagnosis loop, test_cli_diagnose_apply_writes_ledger_and_revised_model (damping and
sensor gains, --apply, about 30 s); ``pytest --runslow`` (and scripts/test.sh) runs all. The
benchmark (benches/diagnose_bench.py --matrix) runs the same matrix with twelve passages.
"""

import importlib.util
import json
import math
from pathlib import Path

import numpy as np
import pytest

from tbi.cli import main
from tbi.model.file import read_model
from tbi.diagnose import catalogue, diagnose, get_effect, unregister_effect
from tbi.errors import InputError
from tbi.measure import load_passages
from tbi.synth import REFERENCE_EFFECTS, HiddenEffect, viaduct_campaign, write_campaign

N_PASSAGES = 4        # single effects: 2 fitted, 2 held out
N_PASSAGES_PAIR = 4   # pairs: 2 fitted, 2 held out
SINGLES = ["vbi", "irregularity", "damping", "stiffness", "added_mass", "eccentric_track", "span_coupling",
           "load_distribution"]
PAIRS = [("stiffness", "damping"), ("added_mass", "eccentric_track"), ("span_coupling", "load_distribution")]
RESULTS: dict = {}


def _run(hidden, tmp_path, seed, **options):
    n = N_PASSAGES_PAIR if len(hidden) > 1 else N_PASSAGES
    camp = viaduct_campaign([(h, REFERENCE_EFFECTS[h]) for h in hidden], n_passages=n, seed=seed, **options)
    paths = write_campaign(camp, tmp_path)
    passages = load_passages(paths["measured"])
    return camp, diagnose(camp.model, passages, apply=True, max_rounds=len(hidden) + 1)


def _param_errors(diag, hidden):
    """(fitted − true) / (true − null); relative to the true value where no value means "absent" (VBI)."""
    out = {}
    for h in hidden:
        fitted = diag.model.effect_params(h) or {}
        for k, true in REFERENCE_EFFECTS[h].items():
            null = next(p.null for p in get_effect(h).parameters(diag.model) if p.name == k)
            if math.isnan(null):
                out[f"{h}.{k}"] = (fitted[k] - true) / true if k in fitted else math.inf
            else:
                out[f"{h}.{k}"] = (fitted.get(k, null) - true) / (true - null)
    return out


def _record(name, hidden, diag):
    r1 = diag.rounds[0].ranked
    ranks = {h: next(i for i, c in enumerate(r1, 1) if c.name == h) for h in hidden}
    RESULTS[name] = {"ranks_round1": ranks, "found": diag.found, "parameter_errors": _param_errors(diag, hidden),
                     "errors": diag.ledger.errors, "reduction": diag.ledger.errors[0] / diag.ledger.errors[-1]}


@pytest.mark.slow
@pytest.mark.parametrize("hidden", SINGLES)
def test_hidden_effect_is_found_fitted_and_removed(hidden, tmp_path):
    """One hidden effect: rank 1, parameter within 15 %, error ≥ 3× lower, final ≤ 1.5× noise."""
    camp, diag = _run([hidden], tmp_path, seed=11 + SINGLES.index(hidden))
    _record(hidden, [hidden], diag)
    first = diag.rounds[0]
    assert first.ranked[0].name == hidden and first.best is not None and first.best.name == hidden
    assert diag.found == [hidden], diag.verdict()
    for name, err in _param_errors(diag, [hidden]).items():
        assert abs(err) <= 0.15, (name, err)
    errors = diag.ledger.errors
    assert errors[0] / errors[-1] >= 3.0
    assert errors[-1] <= 1.5
    assert diag.rounds[-1].best is None  # the loop stopped because nothing more was found


@pytest.mark.slow
@pytest.mark.parametrize("pair", PAIRS, ids=["+".join(p) for p in PAIRS])
def test_two_hidden_effects_are_untangled(pair, tmp_path):
    """Two hidden effects (hidden pair): the loop adds exactly those two, both parameters within 15 %."""
    camp, diag = _run(list(pair), tmp_path, seed=31 + PAIRS.index(pair))
    _record("+".join(pair), list(pair), diag)
    assert sorted(diag.found) == sorted(pair), diag.verdict()
    for name, err in _param_errors(diag, pair).items():
        assert abs(err) <= 0.15, (name, err)
    errors = diag.ledger.errors
    assert errors[0] / errors[-1] >= 3.0
    assert errors[-1] <= 1.5


@pytest.mark.slow
def test_effect_free_data_accept_nothing(tmp_path):
    """No hidden effect: no candidate accepted (the truth still differs in mesh, modes, dt, sensors).
    The model knows the track profile, so every candidate, irregularity included, is screened."""
    camp, diag = _run([], tmp_path, seed=5, track_profile=True)
    assert all(c.status != "unavailable" for c in diag.rounds[0].candidates), diag.verdict()
    RESULTS["effect-free"] = {"found": diag.found, "errors": diag.ledger.errors,
                              "best_gain": max(c.gain for c in diag.rounds[0].candidates if c.gain is not None)}
    assert diag.found == []
    assert diag.rounds[0].best is None
    assert "the model agrees with the measurements within noise" in diag.verdict()
    assert diag.ledger.errors[0] < 1.15


def test_irregularity_candidate_needs_the_track_profile(tmp_path):
    """Without the track's profile the irregularity candidate is listed, not screened, and says why."""
    camp = viaduct_campaign([], n_passages=2)
    assert camp.model.track_irregularity is None
    passages = load_passages(write_campaign(camp, tmp_path)["measured"])
    diag = diagnose(camp.model, passages, effects=["irregularity", "sensor_gain"], workers=1)
    by_name = {c.name: c for c in diag.rounds[0].candidates}
    assert by_name["irregularity"].status == "unavailable"
    assert by_name["irregularity"].reason.startswith("not screened: needs the track's irregularity profile")
    assert by_name["sensor_gain"].status == "rejected"
    assert get_effect("vbi").available(camp.model) is None  # the VBI engine is in this build


def test_model_file_keeps_the_track_profile(tmp_path):
    from tbi.model.file import read_model, write_model
    from tbi.track import Irregularity

    model = viaduct_campaign([], n_passages=2, track_profile=True).model
    back = read_model(write_model(model.with_effect("irregularity", amplitude=0.8), tmp_path / "m.toml"))
    assert back.track_irregularity == model.track_irregularity
    assert back.effect_params("irregularity") == {"amplitude": 0.8}
    profile = tmp_path / "profile.csv"
    profile.write_text("x_m,z_left_m,z_right_m\n-100,0.001,0.0\n200,0.0,-0.001\n", encoding="utf-8")
    measured = model.with_settings(track_irregularity=Irregularity.from_file(profile))
    back = read_model(write_model(measured, tmp_path / "m2.toml"))
    assert back.track_irregularity.file == profile.resolve()
    bad = (tmp_path / "m2.toml").read_text(encoding="utf-8").replace("[track]", "[track]\nseed = 3")
    (tmp_path / "bad.toml").write_text(bad, encoding="utf-8")
    with pytest.raises(InputError) as e:
        read_model(tmp_path / "bad.toml")
    assert e.value.field == "track.seed" and e.value.line is not None


@pytest.fixture
def temperature_plugin():
    path = Path(__file__).resolve().parents[1] / "examples" / "diagnosis" / "temperature_bearings.py"
    spec = importlib.util.spec_from_file_location("temperature_bearings", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)  # registers the effect
    yield module
    unregister_effect("temperature_bearings")


@pytest.mark.slow
def test_a_user_written_effect_runs_the_same_loop(temperature_plugin, tmp_path):
    # Truth: bearings kz(T) = 5e9 exp(−0.03 (T − 20)); the passages span 0–32 °C. The model already
    # spreads the axle loads over the sleepers (load_distribution): a moving point load stepping onto
    # an elastic bearing is an acceleration impulse whose timing the time grid quantises, a TLM
    # artefact (3× the noise floor at 2e9 N/m) that real rails smooth out.
    effect = temperature_plugin.TemperatureBearings()
    assert "temperature_bearings" in [e.name for e in catalogue()]
    temps = [0.0, 32.0, 8.0, 24.0, 3.0, 28.0]
    camp = viaduct_campaign([], n_passages=6, seed=21, extras=[{"temperature_c": t} for t in temps])
    camp.model = camp.model.with_effect("load_distribution", spacing_m=0.6)
    camp.hidden = [HiddenEffect(effect, {"kz_20": 5e9, "beta": 0.03})]
    passages = load_passages(write_campaign(camp, tmp_path)["measured"])
    assert [p.extra["temperature_c"] for p in passages] == temps
    diag = diagnose(camp.model, passages, apply=True, max_rounds=2,
                    effects=["elastic_bearings", "stiffness", "damping", "temperature_bearings"])
    assert diag.rounds[0].ranked[0].name == "temperature_bearings"
    fitted = diag.model.effect_params("temperature_bearings")
    assert fitted["kz_20"] == pytest.approx(5e9, rel=0.15)
    assert fitted["beta"] == pytest.approx(0.03, rel=0.15)
    assert diag.ledger.errors[-1] <= 1.5


def test_cli_diagnose_apply_writes_ledger_and_revised_model(tmp_path, capsys):
    camp = viaduct_campaign([("damping", REFERENCE_EFFECTS["damping"])], n_passages=4, seed=3)
    paths = write_campaign(camp, tmp_path)
    out = tmp_path / "out"
    assert main(["diagnose", str(paths["model"]), str(paths["measured"]), "--apply", "--out", str(out), "-q",
                 "--effects", "damping,sensor_gain"]) == 0
    text = capsys.readouterr().out
    assert "ledger of model revisions" in text and "modal damping" in text
    ledger = json.loads((out / "ledger.json").read_text())
    assert len(ledger["revisions"]) == 2 and ledger["revisions"][1]["error"] < 1.5
    revised = read_model(out / "model_revised.toml")
    assert revised.effect_params("damping")["zeta"] == pytest.approx(0.022, rel=0.05)
    for name in ("ledger.png", "report.md", "diagnose.json"):
        assert (out / name).exists()
    assert main(["diagnose", str(paths["model"]), str(paths["measured"]), "--json", "--effects", "damping", "-q"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["found"] == [] and "modal damping explains" in result["verdict"]  # no --apply: one round
    assert main(["diagnose", str(paths["model"]), str(paths["measured"]), "--fe-update", "-q"]) == 1
    assert "--fe-update needs --apply" in capsys.readouterr().err


def test_zz_print_results_table():
    """Summary of the hidden-effect matrix of this run (visible with pytest -s / -rA)."""
    lines = ["case                               rank(s)   parameter error(s)          error: first -> last (×)"]
    for name, r in RESULTS.items():
        ranks = ",".join(str(v) for v in r.get("ranks_round1", {}).values()) or "-"
        perr = ", ".join(f"{k.split('.')[-1]} {100 * v:+.1f}%" for k, v in r.get("parameter_errors", {}).items()) or "-"
        e = r["errors"]
        lines.append(f"{name:34s} {ranks:9s} {perr:28s} {e[0]:.3g} -> {e[-1]:.3g} ({e[0] / e[-1]:.3g}×)")
    print("\n" + "\n".join(lines))
    assert np.isfinite([r["errors"][-1] for r in RESULTS.values()]).all()


@pytest.mark.slow
def test_a_diagnosed_stiffness_effect_is_resolved_into_the_fe_model(tmp_path):
    """Issue #5 item 7: the fitted frequency scale s becomes E × s² in the FE model (exact for a
    uniform modulus change), the modal effect leaves the model, and the FE-updated revision's
    error stays at the diagnosed one (within 2 %) in the ledger."""
    from tbi.diagnose.fe_resolution import resolve_in_fe

    true = REFERENCE_EFFECTS["stiffness"]["scale"]
    camp = viaduct_campaign([("stiffness", REFERENCE_EFFECTS["stiffness"])], n_passages=4, seed=61)
    passages = load_passages(write_campaign(camp, tmp_path)["measured"])
    diag = diagnose(camp.model, passages, apply=True, max_rounds=2, workers=1, effects=["stiffness", "damping"])
    assert diag.found == ["stiffness"]
    scale = diag.model.effect_params("stiffness")["scale"]
    n_rev = len(diag.ledger.revisions)
    fe = resolve_in_fe(diag, modes=range(4))
    (factor,) = fe.updates["stiffness"].factors
    assert abs(factor - scale**2) <= 1e-3 * scale**2
    assert abs(factor - true**2) <= 0.15 * (1 - true**2)
    assert fe.model.effect_params("stiffness") is None and diag.model is fe.model
    beam0, beam1 = camp.model.structure.beam, fe.model.structure.beam
    assert beam1.spans[0].EI == pytest.approx(factor * beam0.spans[0].EI, rel=1e-9)
    assert len(diag.ledger.revisions) == n_rev + 1
    assert diag.ledger.revisions[-1].change.startswith("FE update: stiffness -> span[*].E × ")
    assert fe.error_after == diag.ledger.errors[-1]
    assert abs(fe.error_after - fe.error_before) <= 0.02 * fe.error_before


def test_fe_update_needs_an_fe_model():
    from types import SimpleNamespace

    from tbi.diagnose.fe_resolution import resolve_in_fe

    mode_file_model = SimpleNamespace(is_fe=False, effects=())
    with pytest.raises(InputError, match="beam FE model"):
        resolve_in_fe(SimpleNamespace(model=mode_file_model))
