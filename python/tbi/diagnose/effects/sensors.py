"""Candidates on the measuring side: a sensor's gain (calibration) and its time offset (sync)."""

from __future__ import annotations

import numpy as np

from ...model.effect import Effect, Parameter, PhysicalSize, Screening


class _PerSensor(Effect):
    prefix = ""
    lower = upper = null = 0.0
    unit = ""
    skip_first = False
    min_change = 0.0  # smallest |value − null| of one sensor that is a finding (see each class)

    def physical_size(self, params, model, passage):
        changes = {k[len(self.prefix):]: abs(float(v) - self.null) for k, v in params.items()
                   if k.startswith(self.prefix)}
        if not changes or self.min_change <= 0:
            return None
        worst = max(changes, key=lambda s: changes[s])
        return PhysicalSize(changes[worst] / self.min_change,
                            f"largest {self.title} change {changes[worst]:.3g} {self.unit} at {worst} "
                            f"(threshold {self.min_change:.3g} {self.unit})")

    def parameters(self, model=None, sensor_ids=()):
        ids = list(sensor_ids)[1:] if self.skip_first else list(sensor_ids)
        return tuple(Parameter(f"{self.prefix}{s}", self.unit, self.lower, self.upper, null=self.null,
                               initial=self.null, description=f"{self.title} of sensor {s}") for s in ids)

    def check_params(self, params, model=None, sensor_ids=()):
        for k in params:
            if not k.startswith(self.prefix):
                raise ValueError(f"effect {self.name}: parameters are named {self.prefix}<sensor id>, got {k!r}")
        return super().check_params(params, model, sensor_ids)

    def _values(self, response, params, default):
        out = np.full(len(response.sensor_ids), default, dtype=float)
        for k, sid in enumerate(response.sensor_ids):
            out[k] = params.get(f"{self.prefix}{sid}", default)
        return out


class SensorGain(_PerSensor):
    """Measured = gain × true, per sensor (sensitivity or calibration error, wrong unit factor).

    Smallest finding: |g − 1| ≥ 1 %, the calibration uncertainty of a good accelerometer chain
    (1–2 % on a certificate); a smaller gain is within the sensor's own tolerance.
    """

    name = "sensor_gain"
    title = "sensor gain"
    description = "per-sensor factor between the true and the recorded signal"
    signature = "one sensor's residual is a constant fraction of its signal in every passage and window"
    prefix, unit, lower, upper, null = "gain_", "-", 0.5, 2.0, 1.0
    min_change = 0.01

    def modify_response(self, response, params, ctx):
        return response.with_sensor_changes(gains=response.gains * self._values(response, params, 1.0))

    def describe(self, params):
        return "sensor gains " + ", ".join(f"{k[5:]} × {v:.3f}" for k, v in params.items() if v != 1.0)

    def screen(self, ev):
        if not ev.sensor_gains:
            return Screening(0.0, "no sensor gain estimate")
        g = np.array(list(ev.sensor_gains.values()))
        dev = float(np.max(np.abs(np.log(g))))
        worst = max(ev.sensor_gains, key=lambda s: abs(np.log(ev.sensor_gains[s])))
        return Screening(float(np.clip(dev / 0.1, 0, 1)),
                         "least-squares measured/model amplitude per sensor: "
                         + ", ".join(f"{s} {v:.3f}" for s, v in ev.sensor_gains.items()) + f" (largest: {worst})")


class SensorDelay(_PerSensor):
    """A sensor's samples late by δ relative to the others (DAQ channel sync, filter group delay).

    A common delay of all sensors is absorbed by the fitted entry time, so the first sensor is the
    reference and the others get a delay each.

    Smallest finding: |δ| ≥ 1 ms, half a sample at 500 Hz and 11° of phase at a 30 Hz band top —
    below it a delay is the channel skew of a DAQ and the interpolation of the comparison.
    """

    name = "sensor_delay"
    title = "sensor time offset"
    description = "per-sensor time offset relative to the first sensor"
    signature = "one sensor's residual looks like the derivative of its signal (a shift), the same in every passage"
    prefix, unit, lower, upper, null = "delay_", "s", -0.05, 0.05, 0.0
    min_change = 1e-3
    skip_first = True

    def modify_response(self, response, params, ctx):
        return response.with_sensor_changes(delays_s=response.delays_s + self._values(response, params, 0.0))

    def describe(self, params):
        return "sensor delays " + ", ".join(f"{k[6:]} {1e3 * v:+.2f} ms" for k, v in params.items() if v != 0.0)

    def screen(self, ev):
        if not ev.sensor_lags:
            return Screening(0.0, "no per-sensor lag estimate")
        lags = np.array(list(ev.sensor_lags.values()))
        spread = float(np.max(lags) - np.min(lags))
        return Screening(float(np.clip(spread / (2.0 / ev.fs_hz), 0, 1)),
                         "per-sensor best lag " + ", ".join(f"{s} {1e3 * v:+.2f} ms" for s, v in ev.sensor_lags.items()))
