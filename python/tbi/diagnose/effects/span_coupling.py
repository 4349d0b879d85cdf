"""Candidate: adjacent simply supported decks are coupled through rails and ballast at the joints."""

from __future__ import annotations

import dataclasses

import numpy as np

from ...model.effect import Effect, Parameter, Screening
from ...model.structure import JointSpring
from .bearings import _frequency_size


def _ei_over_l(model) -> float:
    spans = model.structure.beam.spans
    return float(np.mean([float(s.EI) / float(s.length) for s in spans]))


class SpanCoupling(Effect):
    """A rotational spring k between the two deck ends at every deck joint.

    Continuous rails and ballast carry moment across the joint, so the decks do not vibrate
    independently: the mode in which neighbouring decks bend in phase (opposite end rotations)
    stiffens, the one in antiphase does not, and a measured peak splits in two. FE level: a spring
    k_rot [N·m/rad] on (θy_a − θy_b) at each joint (:class:`tbi.model.JointSpring`); re-solved, cached.
    Fitted on a log scale between 1e-5 (no measurable effect) and 100 × EI/L of the spans.

    Smallest finding: a coupling that moves one of the first four frequencies by ≥ 0.5 % (the
    stiffness effect's threshold, :data:`tbi.model.effect.MIN_FREQUENCY_CHANGE`).
    """

    name = "span_coupling"
    title = "coupling between adjacent spans"
    description = "rotational spring across every deck joint (rails and ballast continuous over the joint)"
    signature = ("a measured peak split into two near a model frequency of the (independent) spans; the response "
                 "of the unloaded span during the passage is larger than the model's")

    def available(self, model):
        if not model.is_fe:
            return "needs a beam FE model (the model is a mode file)"
        if not model.structure.joints():
            return "the model has no deck joint (Support(continuous=False))"
        return None

    def parameters(self, model=None, sensor_ids=()):
        scale = _ei_over_l(model) if model is not None and model.is_fe else 1e9
        return (Parameter("k_rot", "N·m/rad", 1e-5 * scale, 100 * scale, null=0.0, initial=0.3 * scale, log=True,
                          grid=15, description="rotational stiffness across each deck joint"),)

    def modify_structure(self, structure, params, ctx):
        k = params["k_rot"]
        if k <= 0:
            return structure
        others = tuple(s for s in structure.joint_springs if s.k_rot == 0)
        springs = tuple(JointSpring(j, k_rot=k) for j in structure.joints())
        return dataclasses.replace(structure, joint_springs=others + springs)

    def physical_size(self, params, model, passage):
        return _frequency_size(self, params, model, passage)

    def describe(self, params):
        return f"joint coupling k_rot = {params['k_rot']:.3g} N·m/rad"

    def screen(self, ev):
        if ev.split_peaks:
            s = ev.split_peaks[0]
            return Screening(0.8, f"measured peaks at {s[0]:.3g} and {s[1]:.3g} Hz near the model's repeated "
                                  f"span frequency {s[2]:.3g} Hz")
        return Screening(0.0, "no split peak near the repeated span frequencies")
