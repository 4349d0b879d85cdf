"""Model updating from measured modal data: the entry point :func:`update_model`."""

from __future__ import annotations

import logging
from typing import Literal, Sequence

import numpy as np

from ..errors import InputError
from ..fe import BeamModel
from .measured import MeasuredModes
from .problem import UpdateProblem
from .result import UpdateResult
from .scipy_method import ScipyOptions, minimise_scipy
from .seed_method import SeedOptions, minimise_seed
from .settings import UpdateSettings
from .variables import DesignSpace, Variable

logger = logging.getLogger(__name__)

METHODS = ("scipy", "seed")


def update_model(model: BeamModel, measured: MeasuredModes, variables: Sequence[Variable] | DesignSpace, *,
                 method: Literal["scipy", "seed"] = "scipy", settings: UpdateSettings | None = None,
                 options: SeedOptions | ScipyOptions | None = None,
                 problem: UpdateProblem | None = None) -> UpdateResult:
    """Update the design variables of ``model`` so that its modes match ``measured``.

    Minimises the objective of seed 000 Eq. 11 (frequency errors and MAC of MAC-paired modes)
    with the state-variable limits of Eqs. 8 and 10 as penalties (Eqs. 13–15) inside the
    bounds of Eq. 7, by

    * ``method="scipy"`` (default): :func:`scipy.optimize.least_squares`, bounded trust-region
      reflective, on the residuals (see :mod:`tbi.update.scipy_method`); or
    * ``method="seed"``: the seed's steepest descent then conjugate directions with line
      searches, convergence by Eq. 18 (see :mod:`tbi.update.seed_method`).

    Parameters
    ----------
    model : the nominal FE model (factors are relative to it).
    measured : the measured modes; sensors are added to the model as output points.
    variables : the design variables (see :class:`Variable`).
    method : ``"scipy"`` or ``"seed"``.
    settings : limits, weights, pairing (:class:`UpdateSettings`).
    options : :class:`ScipyOptions` or :class:`SeedOptions` for the chosen method.
    problem : a ready :class:`UpdateProblem` of the same model, measurement, variables and
        settings (re-uses its evaluation cache, e.g. to run both methods).

    Returns
    -------
    UpdateResult with the updated model, before/after per mode, history and counts.

    Raises
    ------
    InputError
        Bad variables (inverted bounds, unknown or geometric parameters, a factor on an
        infinite or zero value), sensors outside the bridge, no pairable measured mode, or a
        method/options mismatch.
    """
    from .._threads import small_problem_threads

    with small_problem_threads():
        return _update_model(model, measured, variables, method, settings, options, problem)


def _update_model(model: BeamModel, measured: MeasuredModes, variables: Sequence[Variable] | DesignSpace,
                  method: Literal["scipy", "seed"], settings: UpdateSettings | None,
                  options: SeedOptions | ScipyOptions | None, problem: UpdateProblem | None) -> UpdateResult:
    if method not in METHODS:
        raise InputError(f"method must be one of {METHODS}, got {method!r}", field="update.method")
    if problem is None:
        problem = UpdateProblem(model, measured, variables, settings)
    elif problem.model is not model or problem.all_measured is not measured:
        raise InputError("the given problem belongs to another model or measurement", field="problem")
    x0 = problem.space.initial
    if method == "scipy":
        if options is not None and not isinstance(options, ScipyOptions):
            raise InputError("method 'scipy' takes ScipyOptions", field="options")
        run = minimise_scipy(problem, x0, options)
    else:
        if options is not None and not isinstance(options, SeedOptions):
            raise InputError("method 'seed' takes SeedOptions", field="options")
        run = minimise_seed(problem, x0, options)
    before, after = problem.evaluate(x0), problem.evaluate(run.x)
    space = problem.space
    result = UpdateResult(
        method=method, variable_names=space.names, x0=x0, x=run.x, factors=space.factors(run.x),
        lower=space.lower, upper=space.upper, parameters=space.parameter_values(run.x),
        model=problem.model_at(run.x), before=before, after=after, labels=problem.measured.labels,
        measured_frequencies_hz=problem.measured.frequencies_hz,
        unpaired=tuple(measured.labels[j] for j in range(measured.n_modes) if j not in set(problem.active)),
        e_f=problem.e_f, e_mac=problem.e_mac, history=run.history, iterations=run.iterations,
        n_solves=run.n_solves, converged=run.converged, message=run.message)
    if not result.converged:
        logger.warning("model update (%s) did not converge: %s", method, run.message)
    if not result.constraints_met:
        logger.warning("model update (%s): state variables violated at the end (max violation %.3g)",
                       method, float(np.max(after.violations)))
    if result.at_bound:
        logger.warning("model update (%s): variables on a bound: %s", method, ", ".join(result.at_bound))
    return result
