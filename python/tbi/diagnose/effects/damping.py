"""Candidate: the modal damping differs from the model's."""

from __future__ import annotations

import numpy as np

from ...model.effect import Effect, Parameter, Screening

#: Smallest damping change [-] that is a finding (docstring of :class:`ModalDamping`).
MIN_DAMPING_CHANGE = 0.001


class ModalDamping(Effect):
    """One damping ratio ζ for every mode instead of the model's.

    Modal level: ``Bridge.with_damping`` (no re-solve). Bridges are often more (ballast,
    bearings, joints) or less damped than the EN 1991-2 Table 6.6 lower bounds a design model uses.

    Smallest finding: |ζ − ζ_model| ≥ 0.1 % of critical (:data:`MIN_DAMPING_CHANGE`). Damping
    identified from repeated passages of one bridge scatters by more than that, and EN 1991-2
    Table 6.6 itself moves in steps of ~0.1–0.5 % per span class; a smaller change does not alter
    a design check.
    """

    name = "damping"
    title = "modal damping"
    description = "modal damping ratio ζ of every mode (c_j = 2ζω_j), replacing the model's value"
    signature = ("resonant build-up and free decay at the model's frequencies but with another rate: the "
                 "residual grows in the free decay and near resonance speeds, amplitude not phase")

    def parameters(self, model=None, sensor_ids=()):
        z0 = 0.01 if model is None else model.mean_damping
        return (Parameter("zeta", "-", 0.001, 0.10, null=z0, initial=z0, min_change=MIN_DAMPING_CHANGE,
                          description="modal damping ratio of every mode"),)

    def modify_bridge(self, bridge, params, ctx):
        return bridge.with_damping(params["zeta"])

    def describe(self, params):
        return f"modal damping ζ = {100 * params['zeta']:.3g} %"

    def screen(self, ev):
        if ev.decay is None:
            return Screening(0.0, "no free decay long enough to measure damping")
        zm, zs = ev.decay["measured"], ev.decay["model"]
        ratio = zm / zs if zs > 0 else np.inf
        score = float(np.clip(abs(np.log(ratio)) / np.log(2.0), 0, 1))
        return Screening(score, f"free decay of the {ev.decay['frequency_hz']:.3g} Hz mode: ζ ≈ {100 * zm:.2g} % "
                                f"measured vs {100 * zs:.2g} % in the model")
