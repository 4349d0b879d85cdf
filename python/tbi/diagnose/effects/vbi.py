"""Candidates that need the multibody vehicle–bridge interaction (VBI) engine of ``tbi.simulate``.

* :class:`VehicleBridgeInteraction`: the catalogue's multibody trains instead of moving axle loads
  (``modify_train`` swaps in ``tbi.trains.VbiTrain``, ``modify_simulation`` sets ``model="vbi"``),
  with the stiffness of every suspension element scaled by a fitted factor.
* :class:`TrackIrregularity`: a vertical track profile acting through the vehicles, with a
  fitted amplitude factor. An irregularity's *realisation* decides the response, so this needs
  the track's own profile (``Model.track_irregularity``: a measured profile file, or a spectrum
  with the seed that made it); without one it is not screened.

If ``tbi.simulate`` has no ``model="vbi"`` both are listed as unavailable ("not screened: VBI
engine not available").
"""

from __future__ import annotations

import dataclasses
import inspect
import math
import re
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from ...model.effect import Effect, Parameter, Screening
from ...simulate import simulate
from ...trains.vbi_train import SHIPPED, VbiTrain, shipped_vbi_file, vbi_catalogue_train


def vbi_unavailable_reason() -> str | None:
    """None if ``tbi.simulate`` can run ``model="vbi"``, else why not."""
    if "model" not in inspect.signature(simulate).parameters:
        return "VBI engine not available (tbi.simulate has no model='vbi')"
    return None


def _vbi_options(options: dict) -> dict:
    """VBI runs by Newmark-β (average acceleration), whose period error (ωΔt)²/12 is 1e-4 for the
    first mode at 1 ms — visible in long free decays —, so the step is halved (idempotent)."""
    if options.get("model") == "vbi":
        return options
    return {**options, "model": "vbi", "method": "newmark", "dt": 0.5 * float(options["dt"])}


@lru_cache(maxsize=32)
def _catalogue_vbi(name: str) -> VbiTrain:
    return vbi_catalogue_train(name)


def vbi_train_for(model: Any, passage: Any) -> VbiTrain:
    """The multibody train of ``passage`` under ``model``'s train table.

    In order: a multibody train given for the passage's train name (``Model(trains=...)`` or a
    train file in the model file's ``[trains]``); the shipped VBI model of the catalogue train the
    name is mapped to (``"S102" = "RENFE-S102"``); the shipped VBI model of the name itself. An
    axle-list train given for the name is an error, not silently replaced by a catalogue vehicle.
    """
    name = passage.train.name
    trains = getattr(model, "trains", {}) or {}
    refs = getattr(model, "train_refs", {}) or {}
    given = trains.get(name)
    if isinstance(given, VbiTrain):
        return given
    if given is not None:
        mapped = refs.get(name, getattr(given, "name", ""))
        if mapped.upper() in SHIPPED and _is_catalogue_axle_train(given, mapped):
            return _catalogue_vbi(mapped)
        raise ValueError(f"train {name!r}: the model gives it as axle loads ({refs.get(name, given.name)!r}); "
                         "VBI needs a multibody train file (docs/vbi-matrices.md §5) or a catalogue name "
                         f"with a VBI model ({', '.join(SHIPPED)})")
    try:
        return _catalogue_vbi(name)
    except ValueError:
        raise ValueError(f"no VBI model of train {name!r}: map it to a catalogue train in the model's [trains] "
                         f"table ({', '.join(SHIPPED)}) or give a multibody train file there") from None


def _is_catalogue_axle_train(train: Any, name: str) -> bool:
    """Whether ``train`` is the catalogue's axle list of ``name`` (not a user-edited copy)."""
    from ... import trains as catalogue

    try:
        ref = catalogue.get(name)
    except (KeyError, ValueError):
        return False
    return (np.array_equal(np.asarray(train.axle_positions_m), ref.axle_positions_m)
            and np.array_equal(np.asarray(train.axle_loads_n), ref.axle_loads_n))


#: The shipped VBI data file of each shipped train's VBI name prefix.
_SHIPPED_FILES = (("HSLM-A", "hslm_a.toml"), ("RENFE-S100", "renfe_s100.toml"), ("RENFE-S102", "renfe_s102.toml"),
                  ("Metro-Type-A", "metro_type_a.toml"))
#: A suspension stiffness in a VBI data file (``primary_stiffness_n_per_m = ...`` or ``stiffness_n_per_m``
#: in an inline table): every spring of K_v, K_vw, K_w of seed 002 Eq. 5.
_STIFFNESS = re.compile(r"(stiffness_n_per_m\s*=\s*)([0-9.eE+-]+)")


def _data_file_text(train: VbiTrain) -> tuple[str, str] | None:
    """(text, file) of the VBI data file ``train`` was read from, or None (built from matrices)."""
    path = Path(train.source)
    if train.source and path.is_file():
        return path.read_text(encoding="utf-8"), str(path)
    if train.source.startswith("tbi VBI catalogue"):
        for prefix, filename in _SHIPPED_FILES:
            if train.name.startswith(prefix):
                return shipped_vbi_file(filename), filename
    return None


@lru_cache(maxsize=64)
def _scaled_train(base: VbiTrain, scale: float) -> VbiTrain:
    """``base`` with every suspension stiffness × ``scale`` (cached per train object and factor).

    From its data file when known (every stiffness scaled in the text: the hinged car bodies keep
    their reference-point outputs), else from its matrices (K_v, K_vw, K_w scaled).
    """
    if scale == 1.0:
        return base
    source = _data_file_text(base)
    if source is not None:
        text, file = source
        scaled = _STIFFNESS.sub(lambda m: f"{m.group(1)}{scale * float(m.group(2))!r}", text)
        return VbiTrain.from_toml(scaled, file=f"{file} (suspension x {scale:.4g})", name=base.name)
    m = base.matrices()
    labels = list(base.dof_labels)
    body_names = set(base.car_body_labels)
    bodies = [i for i, lab in enumerate(labels) if lab.endswith(":z") and lab.split(":")[0] in body_names] or [0]
    return VbiTrain.from_matrices(f"{base.name} (suspension x {scale:.4g})", mass_v=m["mass_v"],
                                  damping_v=m["damping_v"], stiffness_v=scale * m["stiffness_v"],
                                  damping_vw=m["damping_vw"], stiffness_vw=scale * m["stiffness_vw"],
                                  mass_w=m["mass_w"], damping_w=m["damping_w"], stiffness_w=scale * m["stiffness_w"],
                                  gravity_v=m["gravity_v"], gravity_w=m["gravity_w"],
                                  axle_distances_m=base.axle_distances_m, labels=labels, car_bodies=bodies)


class VehicleBridgeInteraction(Effect):
    """Multibody trains (suspensions, car bodies, bogies) coupled to the bridge modes (seed 002 Eq. 8).

    The passage's multibody train is :func:`vbi_train_for`: a multibody train file from the model's
    ``[trains]`` table, the shipped VBI model of the catalogue train the name is mapped to, or of
    the name itself.
    Parameter: a factor on every suspension stiffness of the shipped vehicle (primary and
    secondary, K_v, K_vw, K_w of seed 002 Eq. 5) — the suspension is what lets the car bodies
    absorb the deck's motion. Its "no effect" value is not a number: the moving-load model is not a
    VBI model with some suspension, so acceptance rests on the held-out gain alone.
    """

    name = "vbi"
    title = "vehicle–bridge interaction"
    description = "multibody train (primary/secondary suspension, car body) coupled to the bridge modes"
    signature = ("measured resonant peaks lower than the moving-load model's, more so at resonance speeds and "
                 "for heavy, stiffly suspended vehicles; little change away from resonance")

    def available(self, model):
        return vbi_unavailable_reason()

    def parameters(self, model=None, sensor_ids=()):
        return (Parameter("suspension_scale", "-", 0.25, 4.0, null=math.nan, initial=1.0, log=True,
                          description="factor on the suspension stiffnesses of the shipped vehicle"),)

    def modify_train(self, train, params, ctx):
        return _scaled_train(vbi_train_for(ctx.model, ctx.passage), float(params["suspension_scale"]))

    def modify_simulation(self, options, params, ctx):
        return _vbi_options(options)

    def describe(self, params):
        return f"VBI trains, suspension stiffness × {params['suspension_scale']:.3g}"

    def screen(self, ev):
        if ev.amplitude_ratio is None:
            return Screening(0.0, "no amplitude estimate")
        a = ev.amplitude_ratio
        return Screening(float(np.clip((1 - a) / 0.1, 0, 1)) if a < 1 else 0.0,
                         f"measured/model amplitude {a:.3f} (VBI lowers the resonant response)")


def _scaled_irregularity(base, amplitude: float):
    """``base`` (a :class:`tbi.track.Irregularity`) with its amplitude × ``amplitude``."""
    return dataclasses.replace(base, amplitude=float(base.amplitude) * float(amplitude))


class TrackIrregularity(Effect):
    """The track's vertical irregularity (its own profile, ``Model.track_irregularity``) × an amplitude.

    Acts only through the vehicles, so it runs the VBI model; if the model has no VBI effect yet
    the catalogue vehicles with their own suspension are used.

    Smallest finding: an amplitude factor ≥ 0.05 — 5 % of the given profile, about the repeatability
    of a track-recording car's vertical profile; a smaller factor means "smooth rails".
    """

    name = "irregularity"
    title = "track irregularity"
    description = "vertical track irregularity of the track's profile, fitted amplitude, acting through the vehicles"
    signature = "broadband residual rising with speed, not at the bridge frequencies"

    def available(self, model):
        reason = vbi_unavailable_reason()
        if reason:
            return reason
        if getattr(model, "track_irregularity", None) is None:
            return ("needs the track's irregularity profile (Model.track_irregularity: a measured profile, "
                    "tbi.track.Irregularity.from_file, or a spectrum with its seed)")
        return None

    def parameters(self, model=None, sensor_ids=()):
        return (Parameter("amplitude", "-", 0.0, 3.0, null=0.0, initial=0.5, min_change=0.05,
                          description="factor on the track profile"),)

    def modify_train(self, train, params, ctx):
        if getattr(train, "model", "tlm") == "vbi":
            return train
        return vbi_train_for(ctx.model, ctx.passage)

    def modify_simulation(self, options, params, ctx):
        base = ctx.model.track_irregularity
        return {**_vbi_options(options), "irregularity": _scaled_irregularity(base, params["amplitude"])}

    def describe(self, params):
        return f"track irregularity × {params['amplitude']:.3g}"
