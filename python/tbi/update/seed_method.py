"""The updating algorithm of seed 000 §2.3: penalty function, steepest descent, conjugate directions.

The constrained problem (Eq. 12) is turned into the unconstrained F(x, q) = g(x)/g₀ +
q Σ P_s(s) (Eqs. 13–15, :meth:`UpdateProblem.penalised`, g₀ = g(x⁰)). For each penalty
weight q_k an inner loop minimises F: the first direction is the steepest descent
d⁽⁰⁾ = −∇F (Eq. 16), the following ones conjugate directions d⁽ʲ⁾ = −∇F⁽ʲ⁾ + β⁽ʲ⁻¹⁾ d⁽ʲ⁻¹⁾
with the Polak–Ribière β of Eq. 17, and along each direction a line search takes the α that
minimises F (Eq. 16). The inner loop has converged when Eq. 18 holds,
|g⁽ʲ⁾ − g⁽ʲ⁻¹⁾| ≤ e_g and |g⁽ʲ⁾ − g⁽ᵇ⁾| ≤ e_g (g⁽ᵇ⁾ the best value before). If the state
variables are then still violated, q grows (q_{k+1} = growth · q_k) and the inner loop runs
again from the current point.

Details the seed leaves open, chosen here (docs/updating.md):

* The search runs in normalised variables u = (x − x_lower)/(x_upper − x_lower) ∈ [0, 1], so
  that a stiffness and a mass factor weigh alike; ∇F by central differences (one-sided at a
  bound), 2·n_var solves.
* Bounds (the DV penalty P_x of Eq. 13) are kept exactly: the line search is limited to the
  box, and gradient components pushing out at a bound are dropped (projected gradient).
* β is clipped at 0 (Polak–Ribière "+"), the direction is reset to steepest descent every
  n_var iterations and whenever it is not a descent direction — the usual safeguards of
  nonlinear conjugate gradients; without them the method can stall on this non-quadratic F.
* The line search is scipy's bounded Brent search on α ∈ [0, α_max], α_max the step to the
  box or to a change of ``max_step`` in u, whichever is smaller.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar

from ..errors import InputError
from .problem import UpdateProblem
from .result import IterationRecord, OptimiserRun

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class SeedOptions:
    """Options of the seed-000 method.

    Attributes
    ----------
    e_g : objective tolerance of Eq. 18, relative to g₀ (the absolute tolerance is e_g·g₀).
    q_growth : factor by which q grows between outer loops while state variables are violated.
    max_outer : at most this many penalty weights q_k.
    max_iterations : at most this many line searches in all.
    gradient_step : finite-difference step in normalised units u.
    max_step : largest change of any u in one line search (keeps the pairing stable).
    line_search_tol : line-search tolerance on α, relative to α_max.
    """

    e_g: float = 1e-8
    q_growth: float = 10.0
    max_outer: int = 5
    max_iterations: int = 200
    gradient_step: float = 1e-5
    max_step: float = 0.5
    line_search_tol: float = 1e-4

    def __post_init__(self) -> None:
        for name in ("e_g", "gradient_step", "max_step", "line_search_tol"):
            if not getattr(self, name) > 0:
                raise InputError(f"must be > 0, got {getattr(self, name)!r}", field=f"seed.{name}")
        if not self.q_growth > 1:
            raise InputError(f"must be > 1, got {self.q_growth!r}", field="seed.q_growth")
        for name in ("max_outer", "max_iterations"):
            if getattr(self, name) < 1:
                raise InputError(f"must be >= 1, got {getattr(self, name)!r}", field=f"seed.{name}")


def _gradient(fun, u: np.ndarray, h: float) -> np.ndarray:
    """∇fun(u) by central differences, one-sided where u ± h would leave [0, 1]."""
    grad = np.empty_like(u)
    for i in range(u.size):
        lo, hi = u.copy(), u.copy()
        lo[i] = max(0.0, u[i] - h)
        hi[i] = min(1.0, u[i] + h)
        grad[i] = (fun(hi) - fun(lo)) / (hi[i] - lo[i])
    return grad


def _project(vec: np.ndarray, u: np.ndarray, *, is_direction: bool) -> np.ndarray:
    """Drop the components that point out of the box at an active bound.

    For a gradient, a component is dropped at u = 0 if it is positive (descent would go
    below 0) and at u = 1 if negative; for a direction, the other way round.
    """
    out = vec.copy()
    sign = 1.0 if is_direction else -1.0
    out[(u <= 0.0) & (sign * vec < 0)] = 0.0
    out[(u >= 1.0) & (sign * vec > 0)] = 0.0
    return out


def _max_alpha(u: np.ndarray, d: np.ndarray, max_step: float) -> float:
    """Largest α with u + α d inside [0, 1] and max|α d| ≤ max_step."""
    with np.errstate(divide="ignore"):
        to_box = np.where(d > 0, (1.0 - u) / d, np.where(d < 0, -u / d, np.inf))
    return float(min(np.min(to_box), max_step / np.max(np.abs(d))))


def minimise_seed(problem: UpdateProblem, x0: np.ndarray, options: SeedOptions | None = None) -> OptimiserRun:
    """Minimise the penalised objective of seed 000 Eqs. 13–18 from ``x0``.

    Parameters
    ----------
    problem : the updating problem.
    x0 : (n_var,) starting design vector, inside the bounds.
    options : :class:`SeedOptions`.

    Returns
    -------
    OptimiserRun with the final x, one history record per line search (iteration), the FE
    solve count and whether Eq. 18 (and the state-variable limits) were met.
    """
    opt = options or SeedOptions()
    space = problem.space
    solves0 = problem.n_solves
    g0 = problem.evaluate(x0).g
    q = problem.settings.penalty_q
    u = space.to_unit(x0)
    history = [IterationRecord(0, g0, problem.penalised(x0, q, g0 or 1.0), q, problem.n_solves - solves0,
                               np.asarray(x0, float))]
    if g0 == 0.0:
        return OptimiserRun("seed", np.asarray(x0, float), history, 0, problem.n_solves - solves0, True,
                            "the starting model already matches (g = 0)")
    tol_g = opt.e_g * g0
    iteration = 0
    inner_done = False
    message = "iteration limit reached"

    def g_at(v: np.ndarray) -> float:
        return problem.evaluate(space.from_unit(v)).g

    for outer in range(opt.max_outer):
        def F(v: np.ndarray, q=q) -> float:
            return problem.penalised(space.from_unit(np.clip(v, 0.0, 1.0)), q, g0)

        pg = _project(_gradient(F, u, opt.gradient_step), u, is_direction=False)
        d = -pg
        steps_since_restart = 0
        g_prev = g_at(u)
        g_best = g_prev
        inner_done = False
        message = "iteration limit reached"
        while iteration < opt.max_iterations:
            if not np.any(d):
                inner_done, message = True, "projected gradient is zero"
                break
            alpha_max = _max_alpha(u, d, opt.max_step)
            f_here = F(u)
            search = minimize_scalar(lambda a, u=u, d=d: F(u + a * d), bounds=(0.0, alpha_max), method="bounded",
                                     options={"xatol": opt.line_search_tol * alpha_max, "maxiter": 100})
            if not search.fun < f_here:
                if steps_since_restart == 0:
                    inner_done, message = True, "no descent along the steepest-descent direction"
                    break
                d, steps_since_restart = -pg, 0  # conjugate direction gave nothing: restart
                continue
            u = np.clip(u + search.x * d, 0.0, 1.0)
            iteration += 1
            g_now = g_at(u)
            history.append(IterationRecord(iteration, g_now, F(u), q, problem.n_solves - solves0,
                                           space.from_unit(u)))
            # Eq. 18: no change from the last iteration nor from the best one so far.
            if abs(g_now - g_prev) <= tol_g and abs(g_now - g_best) <= tol_g:
                inner_done, message = True, f"Eq. 18 met (|Δg| <= {tol_g:.3g})"
                break
            g_best, g_prev = min(g_best, g_now), g_now
            pg_new = _project(_gradient(F, u, opt.gradient_step), u, is_direction=False)
            steps_since_restart += 1
            if steps_since_restart >= space.size:
                d, steps_since_restart = -pg_new, 0
            else:
                beta = max(0.0, float((pg_new - pg) @ pg_new) / float(pg @ pg))  # Eq. 17, PR+
                d = _project(-pg_new + beta * d, u, is_direction=True)
                if not d @ pg_new < 0:
                    d, steps_since_restart = -pg_new, 0
            pg = pg_new
        if not inner_done or problem.evaluate(space.from_unit(u)).feasible:
            break
        if outer == opt.max_outer - 1:
            message += f"; state variables still violated at the last q = {q:g}"
            break
        logger.info("state variables violated after q = %g: raising q", q)
        q *= opt.q_growth
    converged = inner_done
    return OptimiserRun("seed", space.from_unit(u), history, iteration, problem.n_solves - solves0, converged,
                        message)
