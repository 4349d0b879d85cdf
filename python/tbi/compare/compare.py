"""Compare a model with measured passages: simulate each, align, measure the error.

>>> cmp = tbi.compare.compare(model, passages)          # doctest: +SKIP
>>> cmp.error                                             # rms residual / noise floor, all data
>>> print(cmp.report())                                   # where it fails, in words and numbers
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from ..measure.passage import Passage
from ..model.model import Model
from .align import PassageFit, align, fit_speed
from .evidence import Evidence
from .localise import Localisation, localise
from .metrics import WINDOW_NAMES, ChannelMetrics, channel_metrics
from .processing import (NOISE_ABOVE_BAND, NOISE_PRE_ENTRY, NoiseFloor, PreparedPassage, Processing, check_noise_floor,
                         noise_floor, prepare)
from .report import comparison_dict, text_report

log = logging.getLogger(__name__)


@dataclass
class Dataset:
    """Measured passages prepared once for many comparisons (band, masks, noise floor).

    Build it with :func:`prepare_dataset`; every model revision is then judged on the same
    filtered data and the same noise floor.
    """

    passages: list[Passage]
    prepared: list[PreparedPassage]
    band: tuple[float, float]
    processing: Processing
    sigma: dict[str, float]
    sigma_method: dict[str, str]
    sigma_source: dict[str, str] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)

    def weights_sigma(self, pp: PreparedPassage) -> np.ndarray:
        return np.array([self.sigma[s] for s in pp.sensor_ids])

    def subset(self, indices: Sequence[int]) -> "Dataset":
        return Dataset([self.passages[i] for i in indices], [self.prepared[i] for i in indices], self.band,
                       self.processing, self.sigma, self.sigma_method, self.sigma_source, self.warnings)

    @property
    def excluded(self) -> dict[str, dict[str, str]]:
        return {pp.passage.id: pp.excluded for pp in self.prepared if pp.excluded}


def prepare_dataset(model: Model, passages: Sequence[Passage], processing: Processing | None = None,
                    sensors: Sequence[str] | None = None) -> Dataset:
    """Filter, mask and estimate the noise floor of ``passages`` for comparisons with ``model``."""
    processing = processing or Processing()
    if not passages:
        raise ValueError("no passages to compare")
    band = processing.resolve_band(model)
    prepared = [prepare(p, band, processing, list(sensors) if sensors else None) for p in passages]
    prepared = _without_unsimulated_vehicle_channels(model, prepared, band, processing)
    notes = summarise_causes([(cause, pp.passage.id, sid) for pp in prepared for cause, sid in pp.notes]
                             + [(f"not compared: {why}", pp.passage.id, sid)
                                for pp in prepared for sid, why in pp.excluded.items()])
    for pp in prepared:
        if not pp.sensor_ids:
            raise ValueError(f"passage {pp.passage.id}: no sensor can be compared ({pp.excluded})")
    given = (getattr(model, "noise_levels", None), processing.noise)
    floor = noise_floor(prepared, given=given)
    if any(src == NOISE_ABOVE_BAND for src in floor.source.values()):
        # No quiet stretch before the earliest possible entry: align once with the provisional
        # floor, then estimate from the record before each fitted entry time.
        # Alignment weights only: an undefined estimate falls back to the rms of the filtered signal.
        weights = {sid: v if v > 0 else _signal_rms(prepared, sid) for sid, v in floor.sigma.items()}
        provisional = Dataset(list(passages), prepared, band, processing, weights, floor.method)
        taus = [fit.tau for fit in evaluate(model, provisional, speed_factors=[1.0] * len(prepared))]
        floor = noise_floor(prepared, given=given, entry_times_s=taus)
    check_noise_floor(floor)
    warnings = notes + _noise_warnings(floor, processing)
    cutoff = cutoff_warning(model, band)
    if cutoff:
        warnings.append(cutoff)
    for w in warnings:
        log.warning("%s", w)
    return Dataset(list(passages), prepared, band, processing, floor.sigma, floor.method, floor.source, warnings)


def _without_unsimulated_vehicle_channels(model: Model, prepared: list[PreparedPassage], band: tuple[float, float],
                                          processing: Processing) -> list[PreparedPassage]:
    """Vehicle channels the model cannot simulate (it runs moving loads, not multibody trains)
    leave the comparison with the model's reason: one simulation tells."""
    probe = next((pp for pp in prepared if any(pp.passage.sensors[j].on_vehicle for j in pp.columns)), None)
    if probe is None:
        return prepared
    reasons = {sid: why for sid, why in model.simulate(probe.passage).unsimulated.items()
               if probe.passage.sensors[probe.passage.sensor_ids.index(sid)].on_vehicle}
    if not reasons:
        return prepared
    out = []
    for pp in prepared:
        drop = [sid for sid in pp.sensor_ids if sid in reasons]
        if drop:
            keep = [sid for sid in pp.sensor_ids if sid not in reasons]
            excluded = dict(pp.excluded)
            pp = prepare(pp.passage, band, processing, keep)
            pp.excluded = {**excluded, **{sid: reasons[sid] for sid in drop}}
        out.append(pp)
    return out


def summarise_causes(items: Sequence[tuple[str, str, str]]) -> list[str]:
    """One line per cause from (cause, passage id, sensor id) items: the sensors and passages it hit."""
    by_cause: dict[str, dict[str, list[str]]] = {}
    for cause, pid, sid in items:
        by_cause.setdefault(cause, {}).setdefault(sid, []).append(pid)
    out = []
    for cause, sensors in by_cause.items():
        passages = list(dict.fromkeys(p for ps in sensors.values() for p in ps))
        shown = ", ".join(passages[:4]) + (f", … ({len(passages)} passages)" if len(passages) > 4 else "")
        out.append(f"{cause} — sensor{'s' if len(sensors) > 1 else ''} {', '.join(sensors)} in "
                   f"{len(passages)} passage{'s' if len(passages) > 1 else ''} ({shown})")
    return out


def cutoff_warning(model: Model, band: tuple[float, float]) -> str | None:
    """A warning when the model's modes end below the comparison band's top (None if coherent).

    Modes between the cut-off and the band top respond in the band but are missing from the model,
    so the comparison would judge the model on physics it was told to leave out. The default
    cut-off is 2 × the band top (docs/diagnosis.md, "The model").
    """
    top = float(band[1])
    fmax = float(model.max_frequency_hz)
    if model.is_fe:
        if fmax >= top:
            return None
        try:
            assert model.structure is not None
            freqs = model.structure.solve(max_frequency_hz=top).frequencies_hz
            missing = [float(f) for f in freqs if fmax < f <= top]
        except Exception as e:  # the warning must not stop the comparison
            log.debug("cut-off check: %s", e)
            missing = []
        ends = f"the model's modes end at {fmax:.3g} Hz"
    else:
        assert model.base_modes is not None
        available = np.asarray(model.base_modes.frequencies_hz, float)
        kept_top = min(fmax, float(available.max())) if available.size else 0.0
        if kept_top >= top:
            return None
        missing = [float(f) for f in available if kept_top < f <= top]
        ends = (f"the model's modes end at {kept_top:.3g} Hz" + ("" if fmax <= available.max() else
                                                                   " (the last mode of the mode file)"))
    named = (f"; missing in the band: {', '.join(f'{f:.3g}' for f in dict.fromkeys(round(f, 2) for f in missing))} Hz"
             if missing else "")
    return (f"incoherent mode cut-off: {ends}, below the comparison band top {top:.3g} Hz{named} — raise "
            f"max_frequency_hz to ≥ {2 * top:.3g} Hz (2 × the band top, the default) or lower the band")


def _signal_rms(prepared: list[PreparedPassage], sensor_id: str) -> float:
    """rms of a sensor's filtered signal over every valid sample (a scale, not a noise floor)."""
    parts = [pp.y[pp.valid[:, k], k] for pp in prepared for k, sid in enumerate(pp.sensor_ids) if sid == sensor_id]
    values = np.concatenate(parts) if parts else np.zeros(0)
    rms = float(np.sqrt(np.mean(values**2))) if values.size else 0.0
    return rms if rms > 0 else 1.0


def _noise_warnings(floor: NoiseFloor, processing: Processing) -> list[str]:
    """One line per fallback kind of the noise floor, naming the sensors."""
    out = []
    quiet = (f"no quiet stretch of {processing.noise_min_s:g} s before the earliest possible entry "
             f"(sidecar entry − {processing.max_offset_s:g} s − {processing.noise_margin_s:g} s) in any passage")
    for src, words in ((NOISE_PRE_ENTRY, "estimated from the record before the fitted entry time (residual of a "
                                         "smooth fit)"),
                       (NOISE_ABOVE_BAND, "estimated from the content above the band — an upper bound, likely too "
                                          "high; give the noise level (Processing(noise=...), --noise, [noise] in "
                                          "the model file)")):
        ids = [sid for sid, v in floor.source.items() if v == src]
        if ids:
            out.append(f"noise floor of {', '.join(ids)}: {quiet}; {words}")
    return out


def evaluate(model: Model, data: Dataset, *, taus: Sequence[float] | None = None, coarse: bool = True,
             speed_factors: Sequence[float] | None = None) -> list[PassageFit]:
    """Simulate and align every passage of ``data``.

    Parameters
    ----------
    taus : starting entry times (e.g. from a previous fit); default the sidecars'.
    coarse : run the cross-correlation search (else refine from ``taus`` only).
    speed_factors : fixed speed corrections per passage (default 1, or fitted when
        ``data.processing.fit_speed``).
    """
    fits = []
    for i, pp in enumerate(data.prepared):
        sig = data.weights_sigma(pp)
        if data.processing.fit_speed and speed_factors is None:
            fits.append(fit_speed(model, pp, data.processing, sig))
            continue
        f = 1.0 if speed_factors is None else float(speed_factors[i])
        resp = model.simulate(pp.passage, speed_factor=f)
        fits.append(align(resp, pp, data.processing, sig, tau_start=None if taus is None else taus[i],
                          coarse=coarse, speed_factor=f))
    return fits


def error_of(fits: Sequence[PassageFit], data: Dataset) -> float:
    """Pooled error E = sqrt(mean over analysed samples of (residual/σ)²): 1.0 = the noise floor."""
    num, den = 0.0, 0
    for fit in fits:
        sig = data.weights_sigma(fit.prepared)
        num += float(np.sum((fit.residual / sig[None, :]) ** 2))
        den += int(fit.mask.sum())
    return float(np.sqrt(num / den))


@dataclass
class Comparison:
    """Result of :func:`compare`: aligned passages, metrics, and where the model fails.

    Attributes
    ----------
    model, data : what was compared.
    fits : one :class:`PassageFit` per passage.
    metrics : one :class:`ChannelMetrics` per passage × sensor.
    elapsed_s : wall time of the comparison.
    """

    model: Model
    data: Dataset
    fits: list[PassageFit]
    metrics: list[ChannelMetrics]
    elapsed_s: float = 0.0
    _localisation: Localisation | None = field(default=None, repr=False)

    # ------------------------------------------------------------------ pooled numbers
    @property
    def error(self) -> float:
        """rms residual / noise floor over every analysed sample (1.0 = at the noise floor)."""
        return error_of(self.fits, self.data)

    @property
    def nrmse(self) -> float:
        """Pooled normalised rms error: sqrt(Σ(r/σ)² / Σ(y/σ)²) (dimensionless across sensor kinds)."""
        num = den = 0.0
        for fit in self.fits:
            sig = self.data.weights_sigma(fit.prepared)
            num += float(np.sum((fit.residual / sig) ** 2))
            den += float(np.sum((np.where(fit.mask, fit.prepared.y, 0.0) / sig) ** 2))
        return float(np.sqrt(num / den))

    @property
    def warnings(self) -> list[str]:
        """What makes the comparison less trustworthy, one line per cause (noise-floor fallbacks, ...)."""
        return list(self.data.warnings)

    def error_by(self, key: str) -> dict:
        """Pooled error/noise grouped by "sensor", "passage" or "window"."""
        groups: dict = {}
        for m in self.metrics:
            if key == "window":
                for w, v in m.windows.items():
                    g = groups.setdefault(w, [0.0, 0])
                    g[0] += v["error_to_noise"] ** 2 * v["n"]
                    g[1] += v["n"]
                continue
            g = groups.setdefault(getattr(m, key), [0.0, 0])
            g[0] += m.error_to_noise**2 * m.n
            g[1] += m.n
        order = WINDOW_NAMES if key == "window" else list(groups)
        return {k: float(np.sqrt(groups[k][0] / groups[k][1])) for k in order if k in groups and groups[k][1]}

    def error_vs_speed(self) -> list[tuple[str, float, float]]:
        """(passage, speed_kmh, error/noise) sorted by speed."""
        per = self.error_by("passage")
        speeds = {m.passage: m.speed_kmh for m in self.metrics}
        return sorted(((p, speeds[p], e) for p, e in per.items()), key=lambda x: x[1])

    @property
    def alignment(self) -> list[dict]:
        """Per passage: nominal and fitted entry time [s], offset [s], speed factor."""
        return [{"passage": f.passage.id, "entry_time_nominal_s": f.passage.train.entry_time_s,
                 "entry_time_fitted_s": f.tau, "offset_s": f.tau - f.passage.train.entry_time_s,
                 "speed_factor": f.speed_factor, "speed_kmh_nominal": f.passage.train.speed_kmh,
                 "speed_kmh_fitted": f.passage.train.speed_kmh * f.speed_factor} for f in self.fits]

    # ------------------------------------------------------------------ where it fails
    def localise(self, evidence: Callable[[Comparison], Evidence] | None = None) -> Localisation:
        """The :class:`tbi.compare.localise.Localisation` (windows, bands, sensors, speeds).

        ``evidence`` replaces :func:`tbi.compare.evidence.gather` as the source of the residual
        signatures; the default localisation is computed once and kept.
        """
        if evidence is not None:
            return localise(self, evidence)
        if self._localisation is None:
            self._localisation = localise(self)
        return self._localisation

    def report(self) -> str:
        """A readable text report (numbers and words)."""
        return text_report(self)

    def to_dict(self) -> dict:
        """Everything as JSON-serialisable data."""
        return comparison_dict(self)


def compare(model: Model, passages: Sequence[Passage] | Dataset, processing: Processing | None = None, *,
            sensors: Sequence[str] | None = None) -> Comparison:
    """Simulate every measured passage with ``model``, align it, and compute the metrics.

    Parameters
    ----------
    model : the :class:`Model`.
    passages : measured passages (or a prepared :class:`Dataset`).
    processing : band, windows, alignment options (default :class:`Processing`).
    sensors : compare only these sensor ids.

    Returns
    -------
    Comparison
    """
    t0 = time.perf_counter()
    data = passages if isinstance(passages, Dataset) else prepare_dataset(model, passages, processing, sensors)
    fits = evaluate(model, data)
    metrics = []
    for fit in fits:
        metrics += channel_metrics(fit, data.weights_sigma(fit.prepared), data.processing)
    return Comparison(model=model, data=data, fits=fits, metrics=metrics, elapsed_s=time.perf_counter() - t0)
