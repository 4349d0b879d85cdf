"""Candidate: the bearings are elastic, not rigid."""

from __future__ import annotations

import dataclasses
import math

from ...model.effect import MIN_FREQUENCY_CHANGE, Effect, Parameter, PhysicalSize, Screening, frequency_change


def _frequency_size(effect: Effect, params, model, passage) -> PhysicalSize:
    """Size of a spring effect: the largest change of the first frequencies against 0.5 %."""
    change = frequency_change(effect, params, model, passage)
    return PhysicalSize(change / MIN_FREQUENCY_CHANGE, f"changes the first frequencies by up to {100 * change:.3g} % "
                                                      f"(threshold {100 * MIN_FREQUENCY_CHANGE:g} %)")


class ElasticBearings(Effect):
    """Every support gets the vertical stiffness kz [N/m] (per support line; both deck ends at a joint).

    Elastomeric bearings and soft abutments lower the frequencies, the first bending mode more
    than the higher ones (its end rotation is largest relative to its curvature). FE level,
    re-solved and cached; fitted on a log scale.
    
    Smallest finding: bearings that move one of the first four frequencies by ≥ 0.5 %
    (:data:`tbi.model.effect.MIN_FREQUENCY_CHANGE`, the stiffness effect's threshold): a stiffer
    bearing is "rigid" for every measurement.
    """

    name = "elastic_bearings"
    title = "elastic bearings"
    description = "vertical stiffness kz of every bearing line instead of rigid supports"
    signature = ("frequencies lower than the model's, the first mode relatively most; deflection at the "
                 "supports")

    def available(self, model):
        return None if model.is_fe else "needs a beam FE model (the model is a mode file)"

    def parameters(self, model=None, sensor_ids=()):
        return (Parameter("kz", "N/m", 1e8, 1e14, null=math.inf, initial=1e10, log=True, grid=13,
                          description="vertical stiffness of each bearing line"),)

    def modify_structure(self, structure, params, ctx):
        kz = params["kz"]
        if math.isinf(kz):
            return structure
        supports = tuple(dataclasses.replace(s, kz=kz) for s in structure.beam.supports)
        return dataclasses.replace(structure, beam=dataclasses.replace(structure.beam, supports=supports))

    def physical_size(self, params, model, passage):
        return _frequency_size(self, params, model, passage)

    def describe(self, params):
        return f"elastic bearings kz = {params['kz']:.3g} N/m"

    def screen(self, ev):
        if len(ev.peak_ratios) < 2:
            return Screening(0.0, "fewer than two identified peaks")
        r = [p["ratio"] for p in ev.peak_ratios]
        lower_first = r[0] < min(r[1:]) - 0.005 and r[0] < 0.995
        return Screening(0.6 if lower_first else 0.0,
                         "the first peak is lowered more than the others" if lower_first else
                         "the frequency ratios do not fall most for the first mode")
