"""Candidate: the bridge is stiffer or softer than modelled (all frequencies scaled)."""

from __future__ import annotations

import dataclasses

import numpy as np

from ...model.effect import MIN_FREQUENCY_CHANGE, Effect, Parameter, Screening


class FrequencyScale(Effect):
    """Every natural frequency × s with the mode shapes kept: stiffness × s² (e.g. concrete E, cracking).

    Modal level: ``Bridge.with_frequency_scale`` (no re-solve).

    Smallest finding: |s − 1| ≥ 0.5 % (:data:`tbi.model.effect.MIN_FREQUENCY_CHANGE`): measured
    frequencies of one bridge move by more than that with temperature and vibration amplitude, so
    a smaller scale is not a stiffness an engineer could act on, however well determined.
    """

    name = "stiffness"
    title = "stiffness (frequency scale)"
    description = "all natural frequencies multiplied by s, shapes unchanged (stiffness × s²)"
    signature = ("the measured spectral peaks sit at one common ratio of the model frequencies; the residual "
                 "is a phase drift that grows with time in the free decay; static deflection changes by 1/s²")

    def parameters(self, model=None, sensor_ids=()):
        return (Parameter("scale", "-", 0.80, 1.25, null=1.0, initial=1.0, grid=19,
                          min_change=MIN_FREQUENCY_CHANGE,
                          description="factor on every natural frequency"),)

    def modify_bridge(self, bridge, params, ctx):
        return bridge.with_frequency_scale(params["scale"])

    def modify_static(self, residual_modes, params, ctx):
        # K × s² with the same shapes: every flexibility, and so the residual one, / s².
        c = 1.0 / params["scale"] ** 2
        return dataclasses.replace(residual_modes, shapes={k: v * c for k, v in residual_modes.shapes.items()})

    def describe(self, params):
        return f"frequencies × {params['scale']:.4f} (stiffness × {params['scale'] ** 2:.4f})"

    def screen(self, ev):
        if not ev.peak_ratios:
            return Screening(0.0, "no clear spectral peak to compare with the model modes")
        r = np.array([p["ratio"] for p in ev.peak_ratios])
        spread = float(np.std(np.log(r))) if r.size > 1 else 0.0
        mean = float(np.exp(np.mean(np.log(r))))
        shift = abs(np.log(mean))
        score = float(np.clip(shift / 0.02, 0, 1) * np.clip(1 - spread / max(shift, 1e-9), 0, 1))
        peaks = ", ".join(f"{p['measured_hz']:.3g}/{p['model_hz']:.3g} Hz" for p in ev.peak_ratios[:4])
        return Screening(score, f"measured/model peak frequencies {peaks}: mean ratio {mean:.3f}, "
                                f"spread {100 * spread:.2g} %")
