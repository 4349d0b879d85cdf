"""The updating problem: design vector x ↦ FE modes ↦ paired errors, objective, state variables.

For a design vector x (seed 000 Eq. 7) the model is rebuilt, its lowest modes are solved,
the vertical shapes are read at the sensor positions (which are FE output points, so nodes
sit there), each measured mode is paired with a model mode by MAC (Eq. 9), and

* the objective, Eq. 11,  g(x) = Σᵢ αᵢ ((fᵢ − f′ᵢ)/f′ᵢ)² + Σᵢ βᵢ ((1 − √MACᵢ)/MACᵢ)²
  (+ Σᵢ γᵢ ((aᵢ² − μ′ᵢ)/μ′ᵢ)² for measured modes with a modal mass μ′ᵢ, see below),
* the state variables, Eqs. 8 and 10,  |fᵢ − f′ᵢ|/f′ᵢ ≤ e_f,ᵢ  and  MACᵢ ≥ e_mac,ᵢ,

are evaluated. The modal-mass term (not in seed 000) compares scaled shapes: with the model
mode ψ mass-normalised and the measured vector φ′ ≈ a ψ on the sensors, the model's modal
mass of φ′ is a²; it is what distinguishes a mass change from a stiffness change when only
frequencies would not (:func:`tbi.update.resolve_effect`).
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from ..errors import InputError
from ..fe import BeamModel, OutputPoint, assemble, solve_eigenproblem
from ..fe.output import build_layout
from .correlation import mac_matrix, pair_modes, scale_factor
from .measured import MeasuredModes
from .settings import UpdateSettings
from .variables import DesignSpace, Variable

logger = logging.getLogger(__name__)

#: Up to this many free DOFs the eigenproblem is solved densely (LAPACK ``sygvx`` for the
#: lowest k pairs): ~5 ms for 240 DOFs against ~40 ms for ARPACK shift-invert, which matters
#: when an update needs hundreds of solves. Larger models use tbi.fe's sparse solver.
DENSE_LIMIT = 1500

#: Node-set name of the sensors in the evaluation model.
SENSOR_SET = "sensors"

#: A state variable counts as met when its violation is at most this fraction of its limit:
#: an exterior penalty approaches a limit from outside and reaches it only as q → ∞.
FEASIBILITY_TOLERANCE = 0.01

#: MAC values are floored here in Eq. 11 so that a zero MAC gives a large, finite term.
_MAC_FLOOR = 1e-6


def node_rows(node_ids: np.ndarray, wanted: np.ndarray) -> np.ndarray:
    """Row index of each id of ``wanted`` in ``node_ids``."""
    where = {int(n): i for i, n in enumerate(node_ids)}
    return np.array([where[int(n)] for n in wanted], int)


def lowest_modes(asm, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Lowest ``k`` eigenpairs of an :class:`tbi.fe.Assembly`.

    Returns
    -------
    omega2 : (k,) ascending ω² [rad²/s²].
    vectors : (n_dofs, k) full-length, mass-normalised (ψᵀMψ = 1).
    """
    K, M = asm.free_matrices()
    n = K.shape[0]
    if k >= n:
        raise InputError(f"{k} model modes requested but the mesh has {n} free DOFs; lower "
                         "n_model_modes or refine the mesh", field="update.n_model_modes")
    if n > DENSE_LIMIT:
        return solve_eigenproblem(asm, n_modes=k)
    lam, vec = sla.eigh(K.toarray(), M.toarray(), subset_by_index=[0, k - 1], driver="gvx")
    return lam, asm.expand(vec)


def with_sensors(model: BeamModel, sensors, *, file: str | None = None) -> BeamModel:
    """``model`` with the sensors added as output points of the set ``"sensors"``.

    Nodes are then placed at the sensors, so their uz is exact, and the mesh is the one
    the update works on. Output points of ``model`` already named ``"sensors"`` (an earlier
    update's) are replaced. Raises :class:`InputError` naming the sensor if one lies outside
    the bridge or at a deck joint.
    """
    points = [p for p in model.output_points if p.name != SENSOR_SET]
    total, tol = model.total_length, model.position_tolerance
    supports = model.supports
    assert supports is not None  # a BeamModel holds a tuple after __post_init__
    joints = [x for i, x in enumerate(model.support_positions)
              if 0 < i < len(model.spans) and not supports[i].continuous]
    for i, s in enumerate(sensors):
        where = f"sensor[{i}] '{s.name}'.x"
        if s.x < -tol or s.x > total + tol:
            raise InputError(f"x = {s.x} m lies outside the bridge [0, {total}] m", file=file, field=where)
        if any(abs(s.x - xj) <= tol for xj in joints):
            raise InputError(f"x = {s.x} m is at a deck joint of the model (two deck ends); move the "
                             "sensor onto one deck", file=file, field=where)
        points.append(OutputPoint(SENSOR_SET, float(s.x), float(s.y)))
    return dataclasses.replace(model, output_points=tuple(points))


def evaluation_model(model: BeamModel, sensors, *, file: str | None = None) -> BeamModel:
    """:func:`with_sensors` without rail lines (they add no nodes, only output work)."""
    return dataclasses.replace(with_sensors(model, sensors, file=file), tracks=())


@dataclass(frozen=True)
class Evaluation:
    """Model against measurement at one design vector (active measured modes only).

    Attributes
    ----------
    x : (n_var,) design vector.
    pairs : (n,) index (0-based) of the model mode paired with each measured mode.
    frequencies_hz : (n,) model frequency f of each pair [Hz].
    freq_error : (n,) relative frequency error (f − f′)/f′ [-] (signed).
    mac : (n,) MAC of each pair [-].
    modal_mass : (n,) a², the model's modal mass of the measured vector [kg]; NaN if unscaled.
    residuals : (r,) the terms whose squares sum to g: √α·Δf/f′, √β·(1−√MAC)/MAC, √γ·Δμ/μ′.
    g : objective, Eq. 11 (+ modal-mass term).
    violations : (2n,) state-variable violations, max(0, |Δf/f′|/e_f − 1) and
        max(0, 1 − MAC/e_mac) per mode [-]; all zero = feasible.
    model_frequencies_hz : (k,) all computed model frequencies [Hz].
    """

    x: np.ndarray
    pairs: np.ndarray
    frequencies_hz: np.ndarray
    freq_error: np.ndarray
    mac: np.ndarray
    modal_mass: np.ndarray
    residuals: np.ndarray
    g: float
    violations: np.ndarray
    model_frequencies_hz: np.ndarray

    @property
    def feasible(self) -> bool:
        """Whether every state variable is within its limit (Eqs. 8 and 10), to
        :data:`FEASIBILITY_TOLERANCE` (1 % of the limit)."""
        return bool(np.all(self.violations <= FEASIBILITY_TOLERANCE))


class UpdateProblem:
    """Objective and state variables of updating ``model`` to ``measured`` over ``variables``.

    Parameters
    ----------
    model : the nominal FE model (its tracks and output points are not needed here).
    measured : the measured modes (sensors inside the bridge, not at a deck joint).
    variables : the design variables (or a ready :class:`DesignSpace` of ``model``).
    settings : limits and weights (default :class:`UpdateSettings`).

    Raises
    ------
    InputError
        A sensor outside the bridge or at a joint, too many modes for the mesh, or no
        measured mode that pairs with a model mode (best MAC below ``min_pairing_mac``).
    """

    def __init__(self, model: BeamModel, measured: MeasuredModes,
                 variables: DesignSpace | Sequence[Variable],
                 settings: UpdateSettings | None = None) -> None:
        self.settings = settings or UpdateSettings()
        space = variables if isinstance(variables, DesignSpace) else DesignSpace(model, tuple(variables))
        if space.model is not model:
            raise InputError("the DesignSpace was built for another model", field="variables")
        self.model = model
        # The update works on the model with nodes at the sensors; the updated model keeps them.
        self.space = DesignSpace(with_sensors(model, measured.sensors, file=measured.file), space.variables)
        self.all_measured = measured
        self.n_solves = 0
        self._cache: dict[bytes, Evaluation] = {}
        self._eval_model = evaluation_model(model, measured.sensors, file=measured.file)
        asm0 = self._eval_model.assemble()
        layout = build_layout(self._eval_model, asm0.mesh)
        rows = node_rows(layout.node_ids, layout.sets[SENSOR_SET].node_ids)
        self._sensor_map = layout.maps["uz"][rows]  # (s, n_dofs): uz at the sensors
        n_free = int(asm0.free.size)
        wanted = self.settings.n_model_modes or 2 * measured.n_modes + 4
        self.n_model_modes = min(wanted, n_free - 1)
        if self.n_model_modes < measured.n_modes:
            raise InputError(f"{measured.n_modes} measured modes but only {self.n_model_modes} model modes "
                             "(mesh too coarse or n_model_modes too small)", field="update.n_model_modes")
        self.active, self.best_mac0 = self._active_modes()
        self.measured = measured.select(self.active)
        s = self.settings
        self.e_f = self.measured.per_mode("e_f", s.e_f)
        self.e_mac = self.measured.per_mode("e_mac", s.e_mac)
        self.alpha = self.measured.per_mode("alpha", s.alpha)
        self.beta = self.measured.per_mode("beta", s.beta)
        mm = self.measured.modal_mass
        self.scaled = np.zeros(self.measured.n_modes, bool) if mm is None else ~np.isnan(mm)

    # -- set-up ------------------------------------------------------------------------------
    def _active_modes(self) -> tuple[np.ndarray, np.ndarray]:
        """Measured modes that pair with a model mode at the starting point (MAC ≥ limit)."""
        shapes, _ = self._shapes(self.space.initial)
        mac = mac_matrix(self.all_measured.shapes, shapes)
        pairs = pair_modes(mac)
        best = mac[np.arange(mac.shape[0]), pairs]
        ok = best >= self.settings.min_pairing_mac
        labels = self.all_measured.labels
        if not np.any(ok):
            raise InputError(
                f"no measured mode pairs with a model mode: best MAC per mode "
                f"{', '.join(f'{labels[j]}: {best[j]:.2f}' for j in range(best.size))} < "
                f"min_pairing_mac = {self.settings.min_pairing_mac} (wrong sensor positions or "
                "signs of y, shapes not vertical, or a model far from the structure?)",
                file=self.all_measured.file, field="mode")
        for j in np.flatnonzero(~ok):
            logger.warning("measured mode %s left out: best MAC %.2f with the starting model is below %.2f",
                           labels[j], best[j], self.settings.min_pairing_mac)
        return np.flatnonzero(ok), best

    def pairs_at_start(self) -> np.ndarray:
        """(n,) model mode paired with each active measured mode at the starting point."""
        return self.evaluate(self.space.initial).pairs

    # -- evaluation --------------------------------------------------------------------------
    def model_at(self, x) -> BeamModel:
        """The model at design vector ``x``: the user's model (tracks, output points) with the
        sensors as output points (set ``"sensors"``), i.e. on the mesh the update used."""
        return self.space.apply(x)

    def _shapes(self, x) -> tuple[np.ndarray, np.ndarray]:
        """(k, s) model uz at the sensors and (k,) ω² at design vector ``x``."""
        model = self._eval_model.with_parameters(self.space.parameter_values(x))
        omega2, vectors = lowest_modes(assemble(model), self.n_model_modes)
        self.n_solves += 1
        return np.asarray(self._sensor_map @ vectors).T, omega2

    def evaluate(self, x) -> Evaluation:
        """Pairs, errors, objective g (Eq. 11) and state variables at ``x`` (cached)."""
        x = np.asarray(x, float)
        key = x.tobytes()
        if key in self._cache:
            return self._cache[key]
        shapes, omega2 = self._shapes(x)
        meas = self.measured
        mac_all = mac_matrix(meas.shapes, shapes)
        pairs = pair_modes(mac_all)
        n = meas.n_modes
        mac = mac_all[np.arange(n), pairs]
        f_all = np.sqrt(omega2) / (2 * np.pi)
        f = f_all[pairs]
        ferr = (f - meas.frequencies_hz) / meas.frequencies_hz
        mac_floor = np.maximum(mac, _MAC_FLOOR)
        terms = [np.sqrt(self.alpha) * ferr, np.sqrt(self.beta) * (1 - np.sqrt(mac_floor)) / mac_floor]
        modal_mass = np.full(n, np.nan)
        if np.any(self.scaled):
            gamma = np.full(n, self.settings.gamma)
            for j in np.flatnonzero(self.scaled):
                modal_mass[j] = scale_factor(meas.shapes[j], shapes[pairs[j]]) ** 2
            assert meas.modal_mass is not None  # scaled modes exist only where a modal mass was measured
            target = meas.modal_mass[self.scaled]
            terms.append(np.sqrt(gamma[self.scaled]) * (modal_mass[self.scaled] - target) / target)
        residuals = np.concatenate(terms)
        violations = np.concatenate([np.maximum(0.0, np.abs(ferr) / self.e_f - 1.0),
                                     np.maximum(0.0, 1.0 - mac / self.e_mac)])
        ev = Evaluation(x=x.copy(), pairs=pairs, frequencies_hz=f, freq_error=ferr, mac=mac,
                        modal_mass=modal_mass, residuals=residuals, g=float(residuals @ residuals),
                        violations=violations, model_frequencies_hz=f_all)
        self._cache[key] = ev
        return ev

    def penalised(self, x, q: float, g0: float) -> float:
        """Unconstrained objective of seed 000 Eqs. 13–15: F = g/g₀ + q Σ P_s(s).

        The state-variable penalty is exterior and quadratic, P_s = max(0, violation)², with
        the violation relative to the limit (see :class:`Evaluation`). The design-variable
        penalty P_x of Eq. 13 is not needed: the optimisers never leave the bounds.
        """
        ev = self.evaluate(x)
        return ev.g / g0 + q * float(ev.violations @ ev.violations)
