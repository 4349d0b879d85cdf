"""Measured passages from a richer truth model with hidden effects (tests, examples, benchmarks).

The truth differs from the model under test in more than the hidden effects, so that a test
cannot pass by reproducing its own numbers (no "inverse crime"):

* FE mesh twice as fine (``element_size`` / 2), modes up to 1.5 × the model's cut-off;
* time step / 4, ``exact`` integration;
* hidden effects at truth fidelity (9 load points per sleeper instead of 2; added mass in the FE
  model and re-solved; joint springs and bearings solved in full, not by Rayleigh–Ritz);
* every channel through a measuring chain (:class:`SensorChain`: MEMS response, causal
  anti-alias filter), sampled at the DAQ rate (500 Hz), white noise (0.005 m/s² rms) and a bias;
* the sidecar's entry time is off by up to ±``entry_time_error_s``, its speed rounded to 0.1 km/h;
* the record starts a random 2.5–3.5 s before the train, so that the noise floor can be measured.

The passages are written in the documented layout (TOML sidecar + CSV) and the tests read them
back through :func:`tbi.measure.load_passages`.
"""

from __future__ import annotations

import dataclasses
import json
import logging
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from ..diagnose.catalogue import get_effect
from ..diagnose.effects.added_mass import AddedMass
from ..diagnose.effects.load_distribution import LoadDistribution
from ..measure.passage import Passage, Sensor, TrainInfo
from ..measure.sidecar import write_passage
from ..model.file import write_model
from ..model.model import Model
from .sensor_response import ACCELEROMETER, DISPLACEMENT_TRANSDUCER, SensorChain

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class PassageSpec:
    """One passage to generate: train name, speed [km/h], direction."""

    train: str
    speed_kmh: float
    direction: str = "+X"


@dataclass(frozen=True)
class HiddenEffect:
    """An effect of the truth: catalogue name (or Effect instance), parameters, optional instance options."""

    effect: Any  # a catalogue name (str) or an Effect instance (has .name)
    params: dict

    @property
    def name(self) -> str:
        return self.effect if isinstance(self.effect, str) else self.effect.name


@dataclass
class Campaign:
    """A synthetic measurement campaign.

    Attributes
    ----------
    model : the model under test (what ``diagnose`` starts from).
    hidden : effects present in the truth but not in ``model``.
    passages : the passages to generate.
    sensors : the sensors (same in every passage).
    fs_hz : DAQ sampling rate [Hz].
    accelerometer, displacement : the measuring chains by sensor quantity.
    mesh_factor, mode_factor, dt_factor : truth refinement relative to the model.
    pre_trigger_s : range of the record length before the first axle enters [s].
    tail_s : record length after the last axle leaves [s].
    entry_time_error_s : the sidecar's entry time is off by a uniform error in ± this [s].
    speed_error_rms : relative rms error of the sidecar speed (0: exact up to rounding).
    gaps : (passage index, sensor id, start [s], length [s]) stretches written as missing.
    extras : per passage, metadata written to the sidecar's [extra] table (e.g. temperature_c),
        visible to the truth's effects like to the user's.
    seed : seed of all randomness (noise, offsets, pre-trigger, entry-time error).
    """

    model: Model
    hidden: Sequence[HiddenEffect]
    passages: Sequence[PassageSpec]
    sensors: Sequence[Sensor]
    fs_hz: float = 500.0
    accelerometer: SensorChain = ACCELEROMETER
    displacement: SensorChain = DISPLACEMENT_TRANSDUCER
    mesh_factor: float = 0.5
    mode_factor: float = 1.5
    dt_factor: float = 0.25
    pre_trigger_s: tuple[float, float] = (2.5, 3.5)
    tail_s: float = 2.0
    entry_time_error_s: float = 0.03
    speed_error_rms: float = 0.0
    gaps: Sequence[tuple[int, str, float, float]] = ()
    extras: Sequence[dict] = ()
    seed: int = 1
    bridge: str = "synthetic bridge (tbi.synth)"
    truth_notes: list[str] = field(default_factory=list)

    def truth_model(self) -> Model:
        """The truth: refined model with the hidden effects (see module docstring)."""
        m = self.model
        base = m.base()
        changes = dict(max_frequency_hz=self.mode_factor * m.max_frequency_hz, ritz_springs=False,
                       dt=self.dt_factor * (m.dt or min(1e-3, 0.5 / self.fs_hz)), method="exact")
        if m.is_fe:
            assert m.structure is not None  # an FE model has a structure
            beam = m.structure.beam
            changes["structure"] = dataclasses.replace(
                m.structure, beam=dataclasses.replace(beam, element_size=self.mesh_factor * float(beam.element_size)))
        truth = base.with_settings(**changes)
        for a in m.effects:  # what the model already has, the truth has too
            truth = truth.with_effect(a.effect, a.params)
        for h in self.hidden:
            effect = h.effect
            if isinstance(effect, str):
                effect = _truth_fidelity(effect)
            truth = truth.with_effect(effect, h.params)
        return truth


def _truth_fidelity(name: str):
    """Catalogue effect at truth fidelity (finer discretisation where it has one)."""
    if name == "load_distribution":
        return LoadDistribution(points_per_sleeper=9)
    if name == "added_mass":
        return AddedMass(fe=True)  # the truth adds the mass in the FE model and re-solves it
    return get_effect(name)


def generate(campaign: Campaign) -> tuple[list[Passage], list[dict]]:
    """The measured passages of ``campaign`` (in memory) and, per passage, the true entry time and speed."""
    rng = np.random.default_rng(campaign.seed)
    truth = campaign.truth_model()
    fs = campaign.fs_hz
    out, truths = [], []
    sensors = tuple(campaign.sensors)
    for i, spec in enumerate(campaign.passages):
        t_pre = float(rng.uniform(*campaign.pre_trigger_s))
        extra = dict(campaign.extras[i]) if i < len(campaign.extras) else {}
        train = truth.train_for(_stub(spec, sensors, fs, t_pre, 10.0))
        v = spec.speed_kmh / 3.6 * (1.0 + campaign.speed_error_rms * float(rng.standard_normal()))
        length = _bridge_length(truth)
        duration = t_pre + (length + float(np.max(train.axle_positions_m))) / v + campaign.tail_s
        n = int(np.floor(duration * fs)) + 1
        stub = _stub(PassageSpec(spec.train, 3.6 * v, spec.direction), sensors, fs, t_pre, (n - 1) / fs)
        stub.extra = extra
        resp = truth.simulate(stub, t_end_s=(n - 1) / fs - t_pre + 0.2)
        t_samples = np.arange(n) / fs - t_pre  # model time of each DAQ sample
        data = np.zeros((n, len(sensors)))
        for quantity, chain in (("acceleration", campaign.accelerometer), ("displacement", campaign.displacement),
                                ("velocity", campaign.accelerometer)):
            cols = [k for k, s in enumerate(sensors) if s.quantity == quantity]
            if not cols:
                continue
            for k in cols:  # sensor-level truth effects: gain, delay
                true = np.nan_to_num(resp.signals[:, [k]]) * resp.gains[k]
                data[:, [k]] = chain.apply(resp.t, true, fs, t_samples - resp.delays_s[k])
            data[:, cols] += chain.noise(rng, (n, len(cols)))
        for (pi, sid, start, length_s) in campaign.gaps:
            if pi == i:
                k = [s.id for s in sensors].index(sid)
                data[int(start * fs):int((start + length_s) * fs), k] = np.nan
        entry = t_pre + float(rng.uniform(-1, 1)) * campaign.entry_time_error_s
        info = TrainInfo(name=spec.train, speed_kmh=round(spec.speed_kmh, 1), direction=spec.direction,
                         entry_time_s=round(entry, 3), speed_source="synthetic (tbi.synth)")
        pid = f"P{i + 1:02d}"
        out.append(Passage(id=pid, fs_hz=fs, data=data, sensors=sensors, train=info, bridge=campaign.bridge,
                           extra=extra))
        truths.append({"id": pid, "true_entry_time_s": t_pre, "true_speed_kmh": 3.6 * v})
    return out, truths


def _stub(spec: PassageSpec, sensors, fs: float, t_pre: float, duration: float) -> Passage:
    n = int(round(duration * fs)) + 1
    return Passage(id="truth", fs_hz=fs, data=np.zeros((max(n, 2), len(sensors))), sensors=tuple(sensors),
                   train=TrainInfo(spec.train, spec.speed_kmh, spec.direction, t_pre))


def _bridge_length(model: Model) -> float:
    if model.is_fe:
        assert model.structure is not None  # an FE model has a structure
        return model.structure.beam.total_length
    md = model.base_modes
    assert md is not None  # a modal model has its modes
    return float(md.coords[:, 0].max() - md.coords[:, 0].min())


def write_campaign(campaign: Campaign, directory: str | Path, *, overwrite: bool = False, digits: int = 9) -> dict:
    """Generate and write: ``measured/`` (sidecars + CSV), ``model.toml`` (the model under test) and
    ``truth.json`` (hidden effects, noise, seed — for tests and documentation only). ``digits``:
    significant digits of the CSV values (6 keeps the rounding 1e-6 of the value, far below the noise).

    Returns
    -------
    dict with the paths and the truth description.
    """
    directory = Path(directory)
    measured = directory / "measured"
    measured.mkdir(parents=True, exist_ok=True)
    passages, truths = generate(campaign)
    for p in passages:
        write_passage(p, measured, overwrite=overwrite, digits=digits)
    model_path = write_model(campaign.model, directory / "model.toml", overwrite=overwrite,
                             comment="the model under test (tbi.synth): the hidden effects are NOT in it")
    truth = {
        "hidden": [{"effect": h.name, "params": dict(h.params)} for h in campaign.hidden],
        "fs_hz": campaign.fs_hz,
        "accelerometer_noise_rms": campaign.accelerometer.noise_rms,
        "displacement_noise_rms": campaign.displacement.noise_rms,
        "refinement": {"mesh_factor": campaign.mesh_factor, "mode_factor": campaign.mode_factor,
                       "dt_factor": campaign.dt_factor},
        "seed": campaign.seed,
        "passages": truths,
    }
    truth_path = directory / "truth.json"
    if truth_path.exists() and not overwrite:
        raise FileExistsError(f"{truth_path}: exists; pass overwrite=True to replace it")
    truth_path.write_text(json.dumps(truth, indent=1))
    return {"measured": measured, "model": model_path, "truth": truth_path, "truth_data": truth}
