"""Processing, noise floor and warnings of a comparison: identical operations on both signals,
an honest noise floor with short lead-ins, coherent mode cut-offs, summarised warnings.

Measured data come from tbi.synth's richer truth (FE mesh / 2, modes to 1.5 × the cut-off, dt / 4,
a MEMS + anti-alias chain, white noise of a known rms, a bias per channel), never from the model
under test.
"""

import logging

import numpy as np
import pytest
from scipy import signal as sg

from tbi.compare import Processing, compare
from tbi.compare.compare import prepare_dataset
from tbi.compare.processing import prepare
from tbi.synth import viaduct_campaign
from tbi.synth.generator import generate

NOISE = 0.005  # white accelerometer noise of tbi.synth's default chain [m/s²]


def _filtered_white_noise_rms(band_top_hz: float, fs: float, rms: float) -> float:
    """rms of white noise of ``rms`` after the zero-phase 8th-order low-pass: σ·sqrt(2∫|H|⁴df / fs)."""
    sos = sg.butter(8, band_top_hz, fs=fs, output="sos")
    f, h = sg.sosfreqz(sos, worN=20000, fs=fs)
    return rms * float(np.sqrt(2 * np.trapezoid(np.abs(h) ** 4, f) / fs))


@pytest.fixture(scope="module")
def short_lead_in():
    """Two passages whose first axle enters 1.0 s into the record (no quiet stretch of 0.5 s
    before the earliest possible entry), one with a 0.1 s gap on A2."""
    camp = viaduct_campaign([], n_passages=2, pre_trigger_s=(1.0, 1.0), entry_time_error_s=0.0,
                            gaps=[(0, "A2", 3.0, 0.1)])
    passages, _ = generate(camp)
    return camp, passages


def test_measured_and_model_signals_get_identical_processing(short_lead_in):
    # The same signal fed as "measured" (through prepare) and as "model" (through filter_model)
    # must come out identical: offset removal, gap bridging and filter are one set of operations.
    # The model side gets arbitrary values where the record has gaps (they are bridged alike).
    camp, passages = short_lead_in
    band = Processing().resolve_band(camp.model)
    for p in passages:
        pp = prepare(p, band, Processing())
        assert pp.noise_window is None  # the case without a quiet stretch
        as_model = np.nan_to_num(p.data[:, pp.columns], nan=123.0)
        out = pp.filter_model(as_model)
        np.testing.assert_allclose(out[pp.valid], pp.y[pp.valid], rtol=0, atol=1e-12)


def test_short_lead_in_gets_the_right_noise_floor_and_says_how(short_lead_in, caplog):
    # 1.0 s of record before the first axle: the quiet stretch before the *earliest possible*
    # entry (sidecar − 0.5 s − 0.3 s, from 0.25 s) is too short, so every sensor needs another
    # estimate. The truth's noise is white, 0.005 m/s² at 500 Hz, added after the sensor chain:
    # in the band it is σ = 0.005·sqrt(2∫|H|⁴df/fs). The fallback must find it within 20 %
    # (about 3 standard deviations of an rms over ~2 × 50 independent band-limited samples), where
    # the old estimate from the content above the band was 2–8× too high.
    camp, passages = short_lead_in
    with caplog.at_level(logging.WARNING, logger="tbi.compare"):
        cmp = compare(camp.model, passages)
    expected = _filtered_white_noise_rms(cmp.data.band[1], 500.0, NOISE)
    for sid, s in cmp.data.sigma.items():
        assert s == pytest.approx(expected, rel=0.2), sid
        assert cmp.data.sigma_source[sid] == "pre-entry fit"
    lines = [r.getMessage() for r in caplog.records if "noise floor of" in r.getMessage()]
    assert len(lines) == 1 and "A1, A2, A3, A4" in lines[0] and "fitted entry" in lines[0]
    assert "(pre-entry fit)" in cmp.report() and lines[0] in cmp.report()
    d = cmp.to_dict()
    assert d["noise_floor_source"] == {sid: "pre-entry fit" for sid in cmp.data.sigma}
    assert d["warnings"] == cmp.warnings == lines
    # Nothing is missing in these data: the error sits at the floor (1.15: as for long lead-ins).
    assert cmp.error < 1.15


def test_given_noise_levels_win_by_sensor_then_quantity(short_lead_in, tmp_path):
    camp, passages = short_lead_in
    data = prepare_dataset(camp.model, passages, Processing(noise={"acceleration": 0.002, "A3": 0.003}))
    assert data.sigma == {"A1": 0.002, "A2": 0.002, "A3": 0.003, "A4": 0.002}
    assert set(data.sigma_source.values()) == {"given"} and data.warnings == []
    # The same from a model file's [noise] table; Processing(noise=...) wins over it.
    from tbi.model.file import read_model, write_model

    path = write_model(camp.model.with_settings(noise_levels={"acceleration": 0.004}), tmp_path / "m.toml")
    model = read_model(path)
    assert "[noise]" in path.read_text() and model.noise_levels == {"acceleration": 0.004}
    assert prepare_dataset(model, passages).sigma["A1"] == 0.004
    assert prepare_dataset(model, passages, Processing(noise={"A1": 0.001})).sigma["A1"] == 0.001
    with pytest.raises(ValueError, match="finite positive"):
        Processing(noise={"A1": -1.0})


def test_a_mode_cut_off_below_the_band_is_warned(caplog):
    # Band to 42 Hz, modes only to 35 Hz: the 39 Hz modes respond in the band but are missing.
    # (The data come from tbi.synth's truth with modes to 90 Hz.)
    camp = viaduct_campaign([], n_passages=1)
    passages, _ = generate(camp)
    model = camp.model.with_settings(max_frequency_hz=35.0)
    with caplog.at_level(logging.WARNING, logger="tbi.compare"):
        cmp = compare(model, passages, Processing(band_hz=(0.0, 42.0)))
    lines = [w for w in cmp.warnings if "incoherent mode cut-off" in w]
    assert len(lines) == 1 and "end at 35 Hz" in lines[0] and "42 Hz" in lines[0] and "39 Hz" in lines[0]
    assert lines[0] in cmp.report() and lines[0] in cmp.to_dict()["warnings"]
    assert any(lines[0] == r.getMessage() for r in caplog.records)
    # The default cut-off (2 × the band top) is coherent: no warning.
    assert not [w for w in compare(camp.model, passages).warnings if "cut-off" in w]


def test_repeated_processing_warnings_are_one_line_per_cause(caplog):
    # A displacement transducer without a quiet stretch in 5 passages (1 s lead-in) used to give
    # one warning per passage and sensor; now one line names the cause, the sensors and passages.
    camp = viaduct_campaign([], n_passages=5, displacement=True, pre_trigger_s=(1.0, 1.0))
    passages, _ = generate(camp)
    with caplog.at_level(logging.WARNING, logger="tbi.compare"):
        data = prepare_dataset(camp.model, passages)
    offset = [r.getMessage() for r in caplog.records if "displacement offset" in r.getMessage()]
    assert len(offset) == 1, offset
    assert "sensor D1 in 5 passages (P01, P02, P03, P04, … (5 passages))" in offset[0]
    assert offset == [w for w in data.warnings if "displacement offset" in w]
    # Every warning line has its own cause.
    assert len(caplog.records) == len({r.getMessage() for r in caplog.records})


def test_cli_noise_levels_are_parsed_or_refused():
    from tbi.commands.compare import noise_levels
    from tbi.errors import InputError

    assert noise_levels(["acceleration=0.0016", "A3=2e-3"]) == {"acceleration": 0.0016, "A3": 0.002}
    for bad in ("acceleration", "A1=-1", "=0.1", "A1=abc"):
        with pytest.raises(InputError, match="--noise"):
            noise_levels([bad])
