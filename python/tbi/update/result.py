"""Results of a model update: the optimiser's run, the updated model, before/after per mode."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from ..fe import BeamModel
    from .problem import Evaluation


@dataclass(frozen=True)
class IterationRecord:
    """State after one optimiser iteration (iteration 0 = the starting point).

    Attributes
    ----------
    iteration : iteration number (a line search of the seed method; an accepted trust-region
        step of the scipy method).
    g : objective of seed 000 Eq. 11 at the iterate.
    F : penalised objective F = g/g₀ + q Σ P_s (Eqs. 13–15) with the q in force.
    q : the penalty weight q_k.
    n_solves : FE eigen-solves used so far.
    x : (n_var,) the iterate.
    """

    iteration: int
    g: float
    F: float
    q: float
    n_solves: int
    x: np.ndarray


@dataclass(frozen=True)
class OptimiserRun:
    """What an optimiser returns: final x, history, counts, whether and why it stopped."""

    method: str
    x: np.ndarray
    history: list[IterationRecord]
    iterations: int
    n_solves: int
    converged: bool
    message: str


@dataclass(frozen=True)
class UpdateResult:
    """Outcome of :func:`tbi.update.update_model`.

    Attributes
    ----------
    method : ``"scipy"`` or ``"seed"``.
    variable_names : (n_var,) labels of the design variables.
    x0, x : (n_var,) starting and final design vectors.
    factors : (n_var,) the final x as factors of the nominal values.
    lower, upper : (n_var,) bounds.
    parameters : FE parameter name -> updated value [parameter units].
    model : the updated BeamModel (the nominal model's tracks and output points).
    before, after : :class:`~tbi.update.problem.Evaluation` at x0 and x.
    labels : (n,) labels of the measured modes used (paired).
    measured_frequencies_hz : (n,) f′ of those modes [Hz].
    unpaired : labels of measured modes left out (no model mode with MAC ≥ the pairing limit).
    e_f, e_mac : (n,) the state-variable limits per mode.
    history : per-iteration records.
    iterations, n_solves : counts.
    converged : the optimiser's convergence test was met (Eq. 18 for the seed method).
    message : why it stopped.
    """

    method: str
    variable_names: list[str]
    x0: np.ndarray
    x: np.ndarray
    factors: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    parameters: dict[str, float]
    model: BeamModel
    before: Evaluation
    after: Evaluation
    labels: tuple[str, ...]
    measured_frequencies_hz: np.ndarray
    unpaired: tuple[str, ...]
    e_f: np.ndarray
    e_mac: np.ndarray
    history: list[IterationRecord] = field(repr=False)
    iterations: int = 0
    n_solves: int = 0
    converged: bool = False
    message: str = ""

    @property
    def constraints_met(self) -> bool:
        """Every state variable within its limit at the end (seed 000 Eqs. 8 and 10)."""
        return self.after.feasible

    @property
    def at_bound(self) -> list[str]:
        """Names of the variables that ended on a bound (the truth may lie beyond it)."""
        span = self.upper - self.lower
        hit = (self.x - self.lower <= 1e-6 * span) | (self.upper - self.x <= 1e-6 * span)
        return [n for n, h in zip(self.variable_names, hit) if h]

    def table(self) -> list[dict]:
        """Before/after per measured mode (seed 000 Figs. 7–8): frequencies, errors, MAC.

        Returns
        -------
        list of dicts with keys ``mode``, ``f_measured_hz``, ``fe_mode_before``, ``f_before_hz``,
        ``error_before_pct``, ``mac_before``, ``fe_mode_after``, ``f_after_hz``,
        ``error_after_pct``, ``mac_after``, ``e_f_pct``, ``e_mac`` (FE modes numbered from 1).
        """
        rows = []
        for j, label in enumerate(self.labels):
            rows.append({
                "mode": label,
                "f_measured_hz": float(self.measured_frequencies_hz[j]),
                "fe_mode_before": int(self.before.pairs[j]) + 1,
                "f_before_hz": float(self.before.frequencies_hz[j]),
                "error_before_pct": 100.0 * float(self.before.freq_error[j]),
                "mac_before": float(self.before.mac[j]),
                "fe_mode_after": int(self.after.pairs[j]) + 1,
                "f_after_hz": float(self.after.frequencies_hz[j]),
                "error_after_pct": 100.0 * float(self.after.freq_error[j]),
                "mac_after": float(self.after.mac[j]),
                "e_f_pct": 100.0 * float(self.e_f[j]),
                "e_mac": float(self.e_mac[j]),
            })
        return rows

    def variables_table(self) -> list[dict]:
        """Per variable: name, bounds, start and final value, factor."""
        return [{"variable": n, "lower": float(lo), "upper": float(hi), "initial": float(a), "final": float(b),
                 "factor": float(f)}
                for n, lo, hi, a, b, f in zip(self.variable_names, self.lower, self.upper, self.x0, self.x,
                                              self.factors)]

    def summary(self) -> str:
        """A few lines of text: method, objective before/after, variables, per-mode table."""
        lines = [f"model update ({self.method}): g {self.before.g:.4g} -> {self.after.g:.4g} in "
                 f"{self.iterations} iterations, {self.n_solves} FE solves; "
                 f"{'converged' if self.converged else 'NOT converged'} ({self.message}); state variables "
                 f"{'met' if self.constraints_met else 'VIOLATED'}"]
        for r in self.variables_table():
            lines.append(f"  {r['variable']:<24s} {r['initial']:.4g} -> {r['final']:.4g}  "
                         f"[{r['lower']:.4g}, {r['upper']:.4g}]")
        lines.append("  mode  f'[Hz]   FE  f_before  err%    MAC    FE  f_after  err%    MAC")
        for r in self.table():
            lines.append(f"  {r['mode']:<5s} {r['f_measured_hz']:7.3f}  {r['fe_mode_before']:3d} "
                         f"{r['f_before_hz']:8.3f} {r['error_before_pct']:+6.2f} {r['mac_before']:6.3f}  "
                         f"{r['fe_mode_after']:3d} {r['f_after_hz']:8.3f} {r['error_after_pct']:+6.2f} "
                         f"{r['mac_after']:6.3f}")
        if self.unpaired:
            lines.append(f"  unpaired measured modes (left out): {', '.join(self.unpaired)}")
        if self.at_bound:
            lines.append(f"  at a bound: {', '.join(self.at_bound)}")
        return "\n".join(lines)

    def to_dict(self) -> dict:
        """JSON-ready summary (no model object; parameters by name)."""
        return {
            "method": self.method, "iterations": self.iterations, "n_solves": self.n_solves,
            "converged": self.converged, "message": self.message,
            "constraints_met": self.constraints_met, "g_before": self.before.g, "g_after": self.after.g,
            "variables": self.variables_table(), "parameters": self.parameters, "modes": self.table(),
            "unpaired": list(self.unpaired), "at_bound": self.at_bound,
            "history": [{"iteration": h.iteration, "g": h.g, "F": h.F, "q": h.q, "n_solves": h.n_solves}
                        for h in self.history],
        }
