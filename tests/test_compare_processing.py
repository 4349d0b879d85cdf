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
