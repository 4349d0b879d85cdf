"""Golden outputs of the public API, committed before the engines and front-ends were
consolidated (issue 15): `tbi.simulate` (TLM exact and Newmark, VBI smooth and irregular,
1 point and a deck line, with and without the EN 1990 low-pass), `tbi.sweep.sweep_speeds`,
and `tbi run` on a TLM and a VBI scenario.

Each case is reduced to per-point peaks and RMS and the full history at one point. A value
matches when it equals the committed one to 1e-12 relative to the largest magnitude of its
series (the round-off of a reordered sum). `tbi run` with VBI trains was a serial loop of single
passages when these were committed and now runs in the sweep's lane kernel; its lanes do the
single passage's operations, so it is held to the same 1e-12.

The VBI cases were recorded with the contact kinematics of seed 002 (Φ̇ neglected) and pin
that option (``kinematics="seed002"``, ``[solver] kinematics``); the default exact kinematics
has its own cases (``*_exact``), recorded when it was added (proof: tests/test_vbi_kinematics.py).

Bless (only for an intended, explained change): ``TBI_BLESS_GOLDEN=1 pytest tests/test_golden.py``.
"""

from __future__ import annotations

import json
import os
import textwrap
import warnings
from pathlib import Path

import numpy as np
import pytest

import tbi
from tbi.cli import EXIT_FAIL, main
from conftest import REPO

GOLDEN = Path(__file__).parent / "data" / "golden"
MODES = REPO / "examples" / "ss25" / "ss25.modes"
ROUND_OFF = 1e-12


def _series(out: dict, name: str, values) -> None:
    a = np.asarray(values, dtype=float)
    if a.ndim == 1:
        out[name] = a
        return
    a = a.reshape(a.shape[0], -1)
    out[f"{name}.peak"] = np.abs(a).max(axis=0)
    out[f"{name}.rms"] = np.sqrt((a**2).mean(axis=0))
    out[f"{name}.history"] = a[:, a.shape[1] // 2]


def _passage(r) -> dict:
    out: dict = {"t": r.t}
    _series(out, "displacement", r.displacement)
    _series(out, "velocity", r.velocity)
    _series(out, "acceleration", r.acceleration)
    if r.acceleration_raw is not None:
        _series(out, "acceleration_raw", r.acceleration_raw)
    if r.vehicle is not None:
        _series(out, "car_body_acceleration", r.vehicle.car_body_acceleration)
        _series(out, "wheel_forces", r.vehicle.contact_forces())
    return out


def _check(case: str, got: dict, tol=lambda name: ROUND_OFF) -> None:
    path = GOLDEN / f"{case}.npz"
    if os.environ.get("TBI_BLESS_GOLDEN"):
        GOLDEN.mkdir(parents=True, exist_ok=True)
        np.savez_compressed(path, **got)
        return
    want = dict(np.load(path))
    assert sorted(got) == sorted(want), case
    failures = []
    for name, w in want.items():
        g = np.asarray(got[name], dtype=float)
        assert g.shape == w.shape, f"{case}: {name}: shape {g.shape} != {w.shape}"
        scale = max(float(np.abs(w).max(initial=0.0)), 1e-300)
        diff = float(np.abs(g - w).max(initial=0.0)) / scale
        if not diff <= tol(name):
            failures.append(f"{name}: {diff:.2e} > {tol(name):.0e}")
    assert not failures, f"{case}: {failures}"


@pytest.fixture(scope="module")
def bridge():
    return tbi.Bridge.from_file(MODES, damping=0.01)


def _quiet(f, *args, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return f(*args, **kwargs)


@pytest.mark.parametrize("method", ["exact", "newmark"])
def test_tlm_midspan_lowpass(bridge, method):
    r = _quiet(tbi.simulate, bridge, tbi.trains.hslm_a(1), speed_kmh=324.0, outputs="midspan", method=method,
               lowpass_hz="en1990")
    _check(f"tlm_{method}_midspan_en1990", _passage(r))


def test_tlm_deck_axis(bridge):
    r = _quiet(tbi.simulate, bridge, tbi.trains.hslm_a(4), speed_kmh=300.0, outputs="deck_axis")
    _check("tlm_newmark_deck_axis", _passage(r))


@pytest.mark.parametrize("kinematics", ["seed002", "exact"])
def test_vbi_irregular_midspan(bridge, kinematics):
    r = _quiet(tbi.simulate, bridge.with_modes(cutoff="en1990"), tbi.trains.hslm_a(1, model="vbi"),
               speed_kmh=324.0, outputs="midspan", x_start=-15.0, lowpass_hz="en1990",
               irregularity=tbi.track.Irregularity("claus-schiehlen", seed=1), kinematics=kinematics)
    _check("vbi_hslm_a1_rough_midspan" + ("_exact" if kinematics == "exact" else ""), _passage(r))


@pytest.mark.parametrize("kinematics", ["seed002", "exact"])
def test_vbi_smooth_deck_axis(bridge, kinematics):
    r = _quiet(tbi.simulate, bridge, tbi.trains.renfe_s102(model="vbi"), speed_kmh=236.0, outputs="deck_axis",
               record_vehicle=False, kinematics=kinematics)
    _check("vbi_s102_smooth_deck_axis" + ("_exact" if kinematics == "exact" else ""), _passage(r))


def test_tlm_sweep(bridge):
    s = _quiet(tbi.sweep.sweep_speeds, bridge, [tbi.trains.hslm_a(n) for n in (1, 4, 8)],
               speeds_kmh=np.arange(200.0, 451.0, 25.0), outputs="deck_axis", method="exact", lowpass_hz="en1990")
    _check("tlm_sweep_exact_en1990", {"max_acceleration": s.max_acceleration.ravel(),
                                      "max_displacement": s.max_displacement.ravel(),
                                      "static_displacement": s.static_displacement.ravel()})


def _scenario(tmp_path: Path, body: str) -> Path:
    path = tmp_path / "scenario.toml"
    path.write_text(textwrap.dedent(f'''
        title = "golden"
        [bridge]
        modes = "{MODES}"
        damping = 0.01
        [outputs]
        points = ["deck_axis"]
        lowpass_hz = "en1990"
    ''') + textwrap.dedent(body))
    return path


def _summary_numbers(out: Path) -> dict:
    summary = json.loads((out / "summary.json").read_text())
    got = {}

    def walk(prefix, obj):
        if isinstance(obj, dict):
            for k, v in obj.items():
                walk(f"{prefix}.{k}" if prefix else k, v)
        elif isinstance(obj, list) and obj and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                                   for v in np.ravel(obj)):
            got[prefix] = np.ravel(np.asarray(obj, dtype=float))
        elif isinstance(obj, (int, float)) and not isinstance(obj, bool):
            got[prefix] = np.array([float(obj)])

    for key in ("envelope", "per_train", "vehicle"):
        if key in summary:
            walk(key, summary[key])
    table = np.genfromtxt(out / "max_response.csv", delimiter=",", names=True, dtype=None, encoding="utf-8")
    for column in ("max_acceleration_m_s2", "max_displacement_m", "daf"):
        got[f"max_response.{column}"] = np.asarray(table[column], dtype=float)
    return got


def test_tbi_run_tlm(tmp_path):
    path = _scenario(tmp_path, '''
        [trains]
        names = ["HSLM-A1", "HSLM-A6"]
        [speeds]
        start_kmh = 250.0
        stop_kmh = 350.0
        step_kmh = 25.0
        [solver]
        method = "exact"
    ''')
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "-q"]) == EXIT_FAIL  # the deck check fails
    _check("tbi_run_tlm", _summary_numbers(out))


@pytest.mark.parametrize("kinematics", ["seed002", "exact"])
def test_tbi_run_vbi(tmp_path, kinematics):
    path = _scenario(tmp_path, f'''
        [trains]
        names = ["HSLM-A1", "RENFE-S102"]
        model = "vbi"
        [speeds]
        values_kmh = [236.0, 324.0]
        [track]
        irregularity = "german-low"
        seed = 3
        approach_m = 15.0
        [solver]
        tail_s = 0.5
        kinematics = "{kinematics}"
    ''')
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "-q"]) == EXIT_FAIL  # the deck check fails
    _check("tbi_run_vbi" + ("_exact" if kinematics == "exact" else ""), _summary_numbers(out))
