"""Candidate: more mass on the deck than modelled (ballast depth, saturated ballast, equipment)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ...model.effect import Effect, Parameter, Screening


class AddedMass(Effect):
    """A distributed added mass μ × (the deck's mass per length) on every span.

    Every span's mass per length and polar inertia grow by the same factor (1 + μ) (the added
    polar inertia keeps the span's radius of gyration), so the whole mass matrix is (1 + μ)·M and
    the modes follow exactly without a re-solve: f /= √(1+μ), ψ /= √(1+μ) (mass-normalised shapes of
    the heavier deck). With lumped point masses in the model that is no longer exact, and the FE
    model is changed (``Span.added_mass``) and re-solved instead; ``fe=True`` forces that route
    (the synthetic truth uses it, so that it does not share the shortcut).

    Smallest finding: μ ≥ 1 % of the deck mass, the mass that lowers the frequencies by 0.5 %
    (1/√1.01), the threshold of the stiffness effect — the two are told apart by amplitude only.
    """

    name = "added_mass"
    title = "added mass"
    description = "distributed non-structural mass, a fraction μ of the deck's mass per length, on every span"
    signature = ("frequencies fall by 1/√(1+μ) like a softer deck, but the resonant and free-vibration "
                 "amplitudes fall too (ψ² ∝ 1/(1+μ)) while the quasi-static deflection stays")

    def __init__(self, fe: bool = False) -> None:
        self.fe = bool(fe)

    def _use_fe(self, model) -> bool:
        return model.is_fe and (self.fe or bool(model.structure.beam.point_masses))

    def parameters(self, model=None, sensor_ids=()):
        return (Parameter("mass_ratio", "-", 0.0, 0.6, null=0.0, initial=0.05, grid=13, min_change=0.01,
                          description="added mass / deck mass per length"),)

    def modify_structure(self, structure, params, ctx):
        mu = params["mass_ratio"]
        if mu == 0 or not self._use_fe(ctx.model):
            return structure
        spans = []
        for s in structure.beam.spans:
            extra_m = mu * s.total_mass
            extra_i = mu * s.total_Im
            new_m = float(s.added_mass) + extra_m
            inertia = float(s.added_mass) * float(s.added_radius) ** 2 + extra_i
            spans.append(dataclasses.replace(s, added_mass=new_m, added_radius=math.sqrt(inertia / new_m)))
        return dataclasses.replace(structure, beam=dataclasses.replace(structure.beam, spans=tuple(spans)))

    def modify_modes(self, modes, params, ctx):
        if self._use_fe(ctx.model) or params["mass_ratio"] == 0:
            return modes
        c = 1.0 / math.sqrt(1.0 + params["mass_ratio"])
        return dataclasses.replace(modes, frequencies_hz=modes.frequencies_hz * c,
                                   shapes={k: v * c for k, v in modes.shapes.items()},
                                   source=f"{modes.source} (+ uniform added mass μ = {params['mass_ratio']:.4g})")

    def describe(self, params):
        return f"added mass μ = {100 * params['mass_ratio']:.3g} % of the deck mass"

    def screen(self, ev):
        if not ev.peak_ratios:
            return Screening(0.0, "no clear spectral peak to compare with the model modes")
        r = float(np.exp(np.mean(np.log([p["ratio"] for p in ev.peak_ratios]))))
        amp = ev.amplitude_ratio
        fall = r < 0.995
        words = f"peaks at {r:.3f} × the model frequencies"
        score = float(np.clip((1 - r) / 0.02, 0, 1)) if fall else 0.0
        if amp is not None:
            words += f"; measured/model rms amplitude {amp:.3f}"
            # Added mass predicts amplitudes ≈ r² lower; a pure stiffness change does not.
            score *= float(np.clip(1 - abs(np.log(amp) - 2 * np.log(r)) / max(abs(2 * np.log(r)), 1e-3), 0, 1))
        return Screening(score, words)
