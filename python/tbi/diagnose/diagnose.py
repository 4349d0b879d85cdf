"""Learn which physical effect the model misses, add it, and repeat until nothing is left.

One *round* (:func:`diagnose_round`): for every candidate of the catalogue that the model does not
have yet — screen the comparison's evidence against the effect's predicted signature; fit the
effect's parameters on the *fitting* passages; score the fitted model on the *held-out* passages;
rank by held-out error reduction. A candidate is **accepted** when, on the held-out passages,

* it removes at least ``min_gain`` = 0.1 of the noise variance: E²_before − E²_after ≥ 0.1
  (E = rms residual / noise floor, so E² = 1 is pure noise), and at least 2 % of E²_before;
* at least one parameter lies more than 3 σ from its "no effect" value;
* and the effect is physically large enough to be a finding (:meth:`Effect.physical_size`: a
  frequency scale ≥ 0.5 % from 1, a damping change ≥ 0.1 % of critical, ..., each effect
  justifies its threshold) — a statistically certain but physically null change is not one.

If no candidate is accepted the answer is "the model agrees with the measurements within noise"
when the error is ≤ :data:`AGREES_WITHIN` × the noise floor, else "the model is still wrong … no
catalogue effect explains it" with where the residual sits (sensors, band, window, speed). :func:`diagnose` with ``apply=True``
applies the best accepted candidate, refits the parameters of *all* applied effects jointly on
all passages (this untangles two effects whose first fits were biased by each other), tries
replacing each earlier pick by its rivals of that round (:func:`_revisit` — greedy addition can
take a wrong first turn), compares again, records the revision in the :class:`Ledger`, and repeats.

Passages are split by speed order: every other passage is held out, so both halves span the
speed range.
"""

from __future__ import annotations

import logging
import math
import multiprocessing
import os
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from typing import Sequence

from ..compare.compare import Comparison, Dataset, compare, error_of, evaluate, prepare_dataset
from ..compare.evidence import Evidence, gather
from ..compare.localise import where_it_fails
from ..compare.processing import Processing
from ..measure.passage import Passage
from ..model.effect import Effect, PhysicalSize, Screening
from ..model.model import Model
from .catalogue import catalogue as full_catalogue
from .catalogue import get_effect
from .fit import FitResult, fit_effects
from .ledger import Ledger

log = logging.getLogger(__name__)

#: Acceptance thresholds (module docstring): held-out gain in noise variances, relative gain,
#: parameter significance in standard deviations.
MIN_GAIN = 0.1
MIN_RELATIVE_GAIN = 0.02
MIN_SIGNIFICANCE = 3.0
#: Error / noise up to which a model with nothing to add "agrees within noise" (the hidden-effect
#: tests end at ≤ 1.5 × noise on data from a richer truth); above it the model is still wrong.
AGREES_WITHIN = 1.5
#: Candidates within this fraction of the winner's held-out gain are its rivals, revisited later.
RIVAL_FRACTION = 0.5


@dataclass
class Candidate:
    """One candidate effect in one round.

    Attributes
    ----------
    effect : the effect.
    status : "accepted", "rejected", "unavailable" (see ``reason``), "in model" or "failed".
    reason : why unavailable / rejected / failed, in words.
    screening : the evidence match (score, words).
    fit : the fit on the fitting passages (None unless fitted).
    held_before, held_after : pooled error / noise on the held-out passages without / with it.
    """

    effect: Effect
    status: str
    reason: str = ""
    screening: Screening | None = None
    fit: FitResult | None = None
    held_before: float | None = None
    held_after: float | None = None
    size: PhysicalSize | None = None

    @property
    def name(self) -> str:
        return self.effect.name

    @property
    def gain(self) -> float | None:
        """Held-out reduction of E² (noise variances)."""
        if self.held_before is None or self.held_after is None:
            return None
        return self.held_before**2 - self.held_after**2

    @property
    def reduction(self) -> float | None:
        """Held-out error ratio before/after (> 1: better)."""
        if self.held_before is None or not self.held_after:
            return None
        return self.held_before / self.held_after

    @property
    def params(self) -> dict:
        return dict(self.fit.params[self.name]) if self.fit else {}

    @property
    def sigma(self) -> dict:
        return dict(self.fit.sigma[self.name]) if self.fit else {}

    def to_dict(self) -> dict:
        return {"effect": self.name, "title": self.effect.title, "status": self.status, "reason": self.reason,
                "screening": None if self.screening is None else {"score": self.screening.score,
                                                                  "evidence": self.screening.words},
                "params": self.params, "sigma": self.sigma,
                "significance": None if self.fit is None else self.fit.significance,
                "fit_error_before": None if self.fit is None else self.fit.error_before,
                "fit_error_after": None if self.fit is None else self.fit.error_after,
                "held_out_error_before": self.held_before, "held_out_error_after": self.held_after,
                "held_out_gain": self.gain, "held_out_reduction": self.reduction,
                "physical_size": None if self.size is None else {"ratio_to_threshold": self.size.ratio,
                                                                 "words": self.size.words},
                "nfev": None if self.fit is None else self.fit.nfev,
                "elapsed_s": None if self.fit is None else self.fit.elapsed_s,
                "signature": self.effect.signature}


@dataclass
class Round:
    """A ranked screening of the catalogue against one model revision."""

    model: Model
    comparison: Comparison
    evidence: Evidence
    candidates: list[Candidate]
    elapsed_s: float

    @property
    def ranked(self) -> list[Candidate]:
        """Fitted candidates by held-out gain (best first), then the others."""
        fitted = [c for c in self.candidates if c.gain is not None]
        rest = [c for c in self.candidates if c.gain is None]
        return sorted(fitted, key=lambda c: -(c.gain or 0.0)) + rest

    @property
    def best(self) -> Candidate | None:
        """The best accepted candidate, or None: no catalogue effect explains the residual."""
        acc = [c for c in self.ranked if c.status == "accepted"]
        return acc[0] if acc else None

    def verdict(self) -> str:
        e = self.comparison.error
        if self.best is not None:
            b = self.best
            return (f"{b.effect.title} explains the residual: held-out error {b.held_before:.3g} -> "
                    f"{b.held_after:.3g} × noise ({b.reduction:.3g}× lower)")
        null = [c for c in self.candidates if c.status == "rejected" and c.reason.startswith("physically null")]
        aside = ("; physically null fits rejected: " + ", ".join(f"{c.name} ({c.size.words})" for c in null
                                                                  if c.size is not None)) if null else ""
        if e <= AGREES_WITHIN:
            return (f"the model agrees with the measurements within noise (error {e:.3g} × the noise floor); "
                    f"nothing needs to be added{aside}")
        return (f"the model is still wrong: error {e:.3g} × the noise floor, and no catalogue effect explains it "
                f"(none removes ≥ {MIN_GAIN:g} noise variance on held-out passages with a parameter ≥ "
                f"{MIN_SIGNIFICANCE:g} σ from its null value and a physical size above its threshold); "
                f"where: {where_it_fails(self.comparison.localise())}{aside}")


@dataclass
class Diagnosis:
    """The result of :func:`diagnose`: rounds, ledger, final model."""

    rounds: list[Round]
    ledger: Ledger
    model: Model
    data: Dataset
    fit_passages: list[str]
    held_passages: list[str]
    elapsed_s: float
    found: list[str] = field(default_factory=list)
    final_comparison: Comparison | None = None

    def verdict(self) -> str:
        if not self.found:
            return self.rounds[0].verdict()
        return (f"found {', '.join(self.found)}; error {self.ledger.errors[0]:.3g} -> {self.ledger.errors[-1]:.3g} × "
                f"noise floor; then: {self.rounds[-1].verdict()}")


def split_passages(data: Dataset) -> tuple[list[int], list[int]]:
    """(fitting, held-out) indices: passages by speed, every other one held out."""
    order = sorted(range(len(data.passages)), key=lambda i: (data.passages[i].train.speed_kmh, data.passages[i].id))
    return sorted(order[0::2]), sorted(order[1::2])


def diagnose_round(model: Model, data: Dataset, comparison: Comparison, *,
                   effects: Sequence[Effect] | None = None, fit_idx: Sequence[int], held_idx: Sequence[int],
                   progress=None, workers: int | None = None) -> Round:
    """Screen, fit and rank every candidate against ``model`` (see module docstring).

    ``workers``: processes for the candidate fits (default: env ``TBI_WORKERS``, else 2 or the
    number of CPUs if fewer); the fits are independent, so they run in forked workers.
    """
    t0 = time.perf_counter()
    effects = list(effects if effects is not None else full_catalogue())
    evidence = gather(comparison)
    taus = [f.tau for f in comparison.fits]
    speeds = [f.speed_factor for f in comparison.fits]
    d_fit, d_held = data.subset(fit_idx), data.subset(held_idx)
    taus_fit = [taus[i] for i in fit_idx]
    taus_held = [taus[i] for i in held_idx]
    sp_fit = [speeds[i] for i in fit_idx]
    sp_held = [speeds[i] for i in held_idx]
    held_before = error_of([comparison.fits[i] for i in held_idx], d_held)
    fit_before = error_of([comparison.fits[i] for i in fit_idx], d_fit)
    in_model = {a.name for a in model.effects}
    out: list[Candidate] = []
    todo = []
    for k, effect in enumerate(effects):
        screening = None
        try:
            screening = effect.screen(evidence)
        except Exception as e:  # a user effect's screen must not stop the diagnosis
            log.warning("effect %s: screen failed: %s", effect.name, e)
        if effect.name in in_model:
            out.append(Candidate(effect, "in model", "already in the model (refitted jointly with each revision)",
                                 screening))
            continue
        reason = effect.available(model)
        if reason:
            out.append(Candidate(effect, "unavailable", f"not screened: {reason}", screening))
            continue
        out.append(Candidate(effect, "pending", "", screening))
        todo.append(len(out) - 1)

    global _JOB
    _JOB = dict(model=model, effects=[c.effect for c in out], d_fit=d_fit, d_held=d_held, taus_fit=taus_fit,
                taus_held=taus_held, sp_fit=sp_fit, sp_held=sp_held, fit_before=fit_before)
    # Expensive candidates (grids, several parameters) first, for load balance.
    todo.sort(key=lambda k: -_cost_hint(out[k].effect, model, d_fit))
    results = _run(todo, workers, progress)
    _JOB = None
    for k in todo:
        c = out[k]
        assert c is not None  # every pending candidate was appended above
        fit, after, error = results[k]
        if error is not None:
            c.status, c.reason = "failed", f"fit failed: {error}"
            continue
        c.fit, c.held_before, c.held_after = fit, held_before, after
        c.size = _physical_size(c, model, data.passages[held_idx[0]] if held_idx else data.passages[0])
        c.status, c.reason = _judge(c)
        log.info("%-18s held-out %.3f -> %.3f (gain %.3g), %s", c.name, held_before, after, c.gain, c.status)
    return Round(model, comparison, evidence, out, time.perf_counter() - t0)


_JOB: dict | None = None


def _job() -> dict:
    """The inputs of the current round's fits (:data:`_JOB`)."""
    if _JOB is None:
        raise RuntimeError("no diagnosis round is running")
    return _JOB


def _cost_hint(effect: Effect, model: Model, data: Dataset) -> float:
    sensor_ids = tuple(dict.fromkeys(s for pp in data.prepared for s in pp.sensor_ids))
    params = effect.parameters(model, sensor_ids)
    return sum(p.grid for p in params) + 10 * len(params) + (20 if "modify_train" in effect.hooks() else 0)


def _fit_one(k: int):
    """Fit candidate k of the current round (:data:`_JOB`) and score it on the held-out passages."""
    job = _job()
    effect = job["effects"][k]
    try:
        fit = fit_effects(job["model"], [effect], job["d_fit"], job["taus_fit"], speed_factors=job["sp_fit"],
                          error_before=job["fit_before"])
        fitted = job["model"].with_effect(effect, fit.params[effect.name])
        after = error_of(evaluate(fitted, job["d_held"], taus=job["taus_held"], coarse=True,
                                  speed_factors=job["sp_held"]), job["d_held"])
        return k, fit, after, None
    except Exception as e:  # reported per candidate; the others go on
        log.warning("effect %s: fit failed: %s", effect.name, e, exc_info=log.isEnabledFor(logging.DEBUG))
        return k, None, None, f"{type(e).__name__}: {e}"


def _run(todo: list[int], workers: int | None, progress) -> dict:
    """Fit the candidates, in ``workers`` forked processes when > 1 (serial fallback)."""
    if workers is None:
        workers = int(os.environ.get("TBI_WORKERS", min(2, os.cpu_count() or 1)))
    results = {}
    if workers > 1 and len(todo) > 1 and "fork" in multiprocessing.get_all_start_methods():
        try:
            ctx = multiprocessing.get_context("fork")
            with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
                for n, (k, fit, after, err) in enumerate(pool.map(_fit_one, todo)):
                    results[k] = (fit, after, err)
                    if progress:
                        progress(n + 1, len(todo), _job()["effects"][k].name)
            return results
        except (OSError, RuntimeError) as e:  # e.g. no fork in a restricted sandbox
            log.warning("parallel fits failed (%s); fitting serially", e)
    for n, k in enumerate(todo):
        k, fit, after, err = _fit_one(k)
        results[k] = (fit, after, err)
        if progress:
            progress(n + 1, len(todo), _job()["effects"][k].name)
    return results


def _physical_size(c: Candidate, model: Model, passage: Passage) -> PhysicalSize | None:
    """The fitted candidate's physical size (None: no threshold, or it could not be evaluated)."""
    if c.fit is None:
        return None
    try:
        return c.effect.physical_size(c.params, model, passage)
    except Exception as e:  # a user effect's size must not stop the diagnosis
        log.warning("effect %s: physical size failed: %s", c.name, e)
        return None


def _judge(c: Candidate) -> tuple[str, str]:
    g, before, fit, reduction = c.gain, c.held_before, c.fit, c.reduction
    if g is None or before is None or fit is None or reduction is None:
        raise ValueError(f"effect {c.name}: judged before it was fitted and scored")
    need = max(MIN_GAIN, MIN_RELATIVE_GAIN * before**2)
    if g < need:
        return "rejected", (f"held-out gain {g:.3g} noise variances < {need:.3g}" if g > 0 else
                            "does not lower the held-out error")
    if fit.significance < MIN_SIGNIFICANCE:
        return "rejected", f"parameters within {fit.significance:.2g} σ of 'no effect'"
    if c.size is not None and c.size.ratio < 1.0:
        return "rejected", f"physically null: {c.size.words}"
    if math.isinf(fit.significance):  # a model switch (VBI): no parameter value means "absent"
        return "accepted", f"held-out error × {1 / reduction:.3g} (a model switch: decided by the held-out gain)"
    return "accepted", f"held-out error × {1 / reduction:.3g}, parameters {fit.significance:.3g} σ from 'no effect'"


def refit_all(model: Model, data: Dataset, comparison: Comparison) -> tuple[Model, dict]:
    """Refit every applied effect's parameters jointly on all passages (local fit, no grid)."""
    effects = [a.effect for a in model.effects]
    taus = [f.tau for f in comparison.fits]
    speeds = [f.speed_factor for f in comparison.fits]
    fit = fit_effects(model, effects, data, taus, grid=False, speed_factors=speeds,
                      error_before=comparison.error)
    return model.with_effects(fit.applied(effects)), fit.sigma


def _revisit(current: Model, data: Dataset, cmp: Comparison, rivals: dict, exclude: str):
    """Try replacing an effect added in an earlier round by one of its rivals of that round.

    Greedy addition can take a wrong turn: two effects that both lower the frequencies (stiffness,
    added mass) may swap places in the first round while another missing effect (damping) biases
    the comparison. Once the other effect is in the model, each earlier pick is replaced in turn
    by every rival that came within ``RIVAL_FRACTION`` of its held-out gain, all parameters refitted
    jointly on all passages; the best replacement is kept if it lowers E² by the acceptance margin.

    Returns (model, comparison, sigma, old name, new name) or None.
    """
    best = None
    e2 = cmp.error**2
    for applied in current.effects:
        if applied.name == exclude or applied.name not in rivals:
            continue
        for rival in rivals[applied.name]:
            if rival.name in {a.name for a in current.effects} or rival.effect.available(current):
                continue
            others = [a for a in current.effects if a.name != applied.name]
            trial = current.with_effects(others).with_effect(rival.effect, rival.params)
            try:
                trial_cmp = compare(trial, data)
                refitted, sigma = refit_all(trial, data, trial_cmp)
                refitted_cmp = compare(refitted, data)
            except Exception as e:  # a failed trial is no replacement
                log.warning("replacing %s by %s failed: %s", applied.name, rival.name, e)
                continue
            gain = e2 - refitted_cmp.error**2
            log.info("replace %s by %s: E %.3f -> %.3f", applied.name, rival.name, cmp.error, refitted_cmp.error)
            if gain >= max(MIN_GAIN, MIN_RELATIVE_GAIN * e2) and (best is None or refitted_cmp.error < best[1].error):
                best = (refitted, refitted_cmp, sigma, applied.name, rival.name)
    return best


def diagnose(model: Model, passages, *, processing: Processing | None = None,
             effects: Sequence[Effect | str] | None = None, apply: bool = False, max_rounds: int = 4,
             progress=None, workers: int | None = None) -> Diagnosis:
    """Diagnose ``model`` against measured ``passages``.

    Parameters
    ----------
    model : the :class:`tbi.model.Model`.
    passages : measured passages (or a prepared :class:`Dataset`); at least 2.
    processing : comparison settings.
    effects : the candidates (effects or catalogue names); default the whole catalogue.
    apply : add the best accepted effect and repeat (up to ``max_rounds``) until none is accepted.
    progress : optional callable(round, k, n, effect name), called as candidates finish.
    workers : processes for the candidate fits (see :func:`diagnose_round`).

    Returns
    -------
    Diagnosis
    """
    t0 = time.perf_counter()
    effects = [get_effect(e) if isinstance(e, str) else e for e in (effects or full_catalogue())]
    data = passages if isinstance(passages, Dataset) else prepare_dataset(model, passages, processing)
    if len(data.passages) < 2:
        raise ValueError("diagnose needs at least 2 passages (half are held out to score the candidates)")
    fit_idx, held_idx = split_passages(data)
    ledger = Ledger(noise_floor=dict(data.sigma))
    current = model
    cmp = compare(current, data)
    ledger.add("model as given" if not model.effects else "model as given (with its effects)", current, cmp)
    rounds, found = [], []
    rivals: dict[str, list[Candidate]] = {}  # accepted effect -> the candidates that competed with it
    for r in range(max_rounds):
        rnd = diagnose_round(current, data, cmp, effects=effects, fit_idx=fit_idx, held_idx=held_idx, workers=workers,
                             progress=(lambda k, n, name, r=r: progress(r, k, n, name)) if progress else None)
        rounds.append(rnd)
        best = rnd.best
        if best is None or not apply:
            break
        candidate = current.with_effect(best.effect, best.params)
        cmp_c = compare(candidate, data)
        refitted, sigma = refit_all(candidate, data, cmp_c)
        cmp_r = compare(refitted, data)
        if cmp_r.error > cmp_c.error:  # the joint refit must not make things worse
            refitted, cmp_r, sigma = candidate, cmp_c, {best.name: best.sigma}
        current, cmp = refitted, cmp_r
        found.append(best.name)
        ledger.add(f"+ {best.effect.describe(current.effect_params(best.name) or {})}", current, cmp, sigma)
        best_gain = best.gain or 0.0  # the best candidate is fitted: it has a gain
        rivals[best.name] = [c for c in rnd.ranked if c is not best and c.fit is not None and c.gain is not None
                             and c.gain >= RIVAL_FRACTION * best_gain]
        swapped = _revisit(current, data, cmp, rivals, exclude=best.name)
        if swapped is not None:
            current, cmp, sigma, old, new = swapped
            found[found.index(old)] = new
            rivals[new] = rivals.pop(old)
            ledger.add(f"{old} replaced by {new}: {get_effect(new).describe(current.effect_params(new))}",
                       current, cmp, sigma)
    diag = Diagnosis(rounds=rounds, ledger=ledger, model=current, data=data,
                     fit_passages=[data.passages[i].id for i in fit_idx],
                     held_passages=[data.passages[i].id for i in held_idx], elapsed_s=time.perf_counter() - t0,
                     found=found, final_comparison=cmp)
    return diag
