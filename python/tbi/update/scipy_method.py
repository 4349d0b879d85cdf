"""Default optimiser: scipy's bounded trust-region least squares on the same penalised objective.

F = g/g₀ + q Σ P_s (seed 000 Eqs. 11 and 13, fixed q) is a sum of squares, so it is
minimised with :func:`scipy.optimize.least_squares` (method ``"trf"``, trust-region
reflective, which handles the bounds of Eq. 7 exactly) on the residual vector

    r(u) = [ residuals of Eq. 11 / √g₀ ,  √q · state-variable violations ],

with ½‖r‖² = ½F. The residual structure gives a Gauss–Newton model of F, which is why this
needs far fewer iterations than the seed's conjugate directions. The search runs in the same
normalised variables u ∈ [0, 1]; the Jacobian is by forward differences (n_var solves), and
each Jacobian evaluation marks one accepted iterate for the history.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from ..errors import InputError
from .problem import UpdateProblem
from .result import IterationRecord, OptimiserRun


@dataclass(frozen=True)
class ScipyOptions:
    """Options of the scipy method.

    Attributes
    ----------
    ftol, xtol, gtol : tolerances of :func:`scipy.optimize.least_squares` (on F, on u, on
        the scaled gradient).
    max_nfev : at most this many residual evaluations (not counting the Jacobian's).
    jacobian_step : forward-difference step in normalised units u.
    """

    ftol: float = 1e-10
    xtol: float = 1e-10
    gtol: float = 1e-10
    max_nfev: int = 200
    jacobian_step: float = 1e-6

    def __post_init__(self) -> None:
        for name in ("ftol", "xtol", "gtol", "jacobian_step"):
            if not getattr(self, name) > 0:
                raise InputError(f"must be > 0, got {getattr(self, name)!r}", field=f"scipy.{name}")
        if self.max_nfev < 1:
            raise InputError(f"must be >= 1, got {self.max_nfev!r}", field="scipy.max_nfev")


def minimise_scipy(problem: UpdateProblem, x0: np.ndarray, options: ScipyOptions | None = None) -> OptimiserRun:
    """Minimise F = g/g₀ + q Σ P_s with :func:`scipy.optimize.least_squares` (trf, bounded).

    Parameters
    ----------
    problem : the updating problem.
    x0 : (n_var,) starting design vector, inside the bounds.
    options : :class:`ScipyOptions`.

    Returns
    -------
    OptimiserRun; ``iterations`` = accepted steps (Jacobian evaluations after the first).
    """
    opt = options or ScipyOptions()
    space = problem.space
    solves0 = problem.n_solves
    q = problem.settings.penalty_q
    g0 = problem.evaluate(x0).g
    history: list[IterationRecord] = []

    def record(u: np.ndarray) -> None:
        x = space.from_unit(u)
        history.append(IterationRecord(len(history), problem.evaluate(x).g, problem.penalised(x, q, g0), q,
                                       problem.n_solves - solves0, x))

    if g0 == 0.0:
        record(space.to_unit(x0))
        return OptimiserRun("scipy", np.asarray(x0, float), history, 0, problem.n_solves - solves0, True,
                            "the starting model already matches (g = 0)")

    def residuals(u: np.ndarray) -> np.ndarray:
        ev = problem.evaluate(space.from_unit(np.clip(u, 0.0, 1.0)))
        return np.concatenate([ev.residuals / np.sqrt(g0), np.sqrt(q) * ev.violations])

    def jacobian(u: np.ndarray) -> np.ndarray:
        record(u)
        r0 = residuals(u)
        jac = np.empty((r0.size, u.size))
        h = opt.jacobian_step
        for i in range(u.size):
            step = u.copy()
            # step inwards at the upper bound, so that every evaluation stays in the box
            step[i] = u[i] + h if u[i] + h <= 1.0 else u[i] - h
            jac[:, i] = (residuals(step) - r0) / (step[i] - u[i])
        return jac

    sol = least_squares(residuals, space.to_unit(x0), jac=jacobian, bounds=(0.0, 1.0), method="trf",
                        x_scale=1.0, ftol=opt.ftol, xtol=opt.xtol, gtol=opt.gtol, max_nfev=opt.max_nfev)
    u = np.clip(sol.x, 0.0, 1.0)
    if not np.array_equal(history[-1].x, space.from_unit(u)):
        record(u)
    return OptimiserRun("scipy", space.from_unit(u), history, len(history) - 1, problem.n_solves - solves0,
                        bool(sol.status > 0), str(sol.message))
