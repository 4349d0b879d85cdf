"""Multibody trains for vehicle–bridge interaction (the VBI model of seed 002 Sect. 3.2).

Car bodies and bogie frames are rigid bodies with bounce, roll and pitch, wheelsets have
bounce and roll, all on linear spring–dashpot suspensions; the matrices are the closed form
of seed 002 Appendix 2 (corrected, docs/vbi-matrices.md) built in the Rust core from the data
files in ``data/vbi/*.toml``. A :class:`VbiTrain` also carries ``axle_positions_m`` and
``axle_loads_n`` (its static axle loads on rigid rails), so the same object runs as moving
loads (``tbi.simulate(..., model="tlm")``) for comparisons.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .. import _core
from .._files.text import decode_utf8
from ..errors import TrainFileError
from .data_files import read_data_file

#: The shipped VBI data files, by TLM catalogue name.
SHIPPED: dict[str, str] = {
    **{f"HSLM-A{n}": f"HSLM-A{n}" for n in range(1, 11)},
    "RENFE-S100": "RENFE-S100",
    "RENFE-S102": "RENFE-S102",
    "METRO-TYPE-A": "Metro-Type-A-8",
}


class VbiTrain:
    """A multibody train.

    The first VBI run of a train at a given time step builds the train's blocks of the coupled
    system (its sparse matrices, the factor of its Newmark matrix, the condensed wheelset
    matrix); the train keeps them (for its last four steps), so later runs of the same object
    at that step (other speeds, bridges, damping or irregularities) skip that work.

    Attributes
    ----------
    name : str
    axle_positions_m : (n,) axle positions behind the first axle [m] (as an AxleTrain).
    axle_loads_n : (n,) static axle loads on rigid, level rails [N].
    axle_distances_m : (n,) axle distances behind the train's front reference point [m].
    n_vehicle_dofs, n_wheelset_dofs, n_wheelsets : DOF counts (x_v, x_w of seed 002 Eq. 5).
    dof_labels : labels of the x_v DOFs, e.g. ``"A3.body:pitch"``.
    car_body_labels, wheelset_labels, body_labels : labels of the bodies.
    max_frequency_hz : highest natural frequency on rigid track [Hz].
    source : where the train came from.
    """

    model = "vbi"
    rail_share = 0.5

    def __init__(self, core: "_core.VbiTrain", *, source: str = "") -> None:
        self._core = core
        self.source = source
        d = np.asarray(core.axle_distances_m, dtype=float)
        self.axle_distances_m = d
        positions = d - d[0]
        positions.setflags(write=False)
        loads = np.asarray(core.static_axle_loads_n, dtype=float)
        loads.setflags(write=False)
        self.axle_positions_m = positions
        self.axle_loads_n = loads

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_catalogue(cls, name_or_index: str | int) -> "VbiTrain":
        """A shipped train by its VBI name (``"HSLM-A3"``, ``"RENFE-S102"``, ``"Metro-Type-A-8"``)
        or catalogue index."""
        return cls(_core.VbiTrain.from_catalogue(name_or_index), source="tbi VBI catalogue (data/vbi)")

    @classmethod
    def from_toml(cls, text: str, *, file: str = "<string>", name: str | None = None) -> "VbiTrain":
        """The train of a VBI data file's text (``name`` picks one of several)."""
        return cls(_core.VbiTrain.from_toml(text, file, name), source=file)

    @classmethod
    def from_matrices(cls, name: str, *, mass_v, damping_v, stiffness_v, damping_vw, stiffness_vw, mass_w,
                      damping_w, stiffness_w, gravity_v, gravity_w, axle_distances_m, labels=None,
                      car_bodies=(0,)) -> "VbiTrain":
        """A train from its matrices (seed 002 Eq. 5; SI units): every x_v DOF a body with a
        bounce DOF; wheelset k on x_w DOFs 2k (z) and 2k+1 (θx) at ``axle_distances_m[k]``
        behind the front; ``car_bodies`` the x_v DOFs reported as car-body accelerations.
        For validation models (a sprung mass) and user-built vehicles."""
        def a2(m):
            return np.ascontiguousarray(np.atleast_2d(np.asarray(m, dtype=float)))

        def a1(v):
            return np.ascontiguousarray(np.atleast_1d(np.asarray(v, dtype=float)))

        n_v = a2(mass_v).shape[0]
        labels = list(labels) if labels is not None else [f"dof{i}" for i in range(n_v)]
        core = _core.VbiTrain.from_matrices(
            str(name), mass_v=a2(mass_v), damping_v=a2(damping_v), stiffness_v=a2(stiffness_v),
            damping_vw=a2(damping_vw), stiffness_vw=a2(stiffness_vw), mass_w=a2(mass_w), damping_w=a2(damping_w),
            stiffness_w=a2(stiffness_w), gravity_v=a1(gravity_v), gravity_w=a1(gravity_w),
            axle_distances_m=a1(axle_distances_m), labels=labels, car_bodies=[int(c) for c in car_bodies])
        return cls(core, source="matrices")

    # ------------------------------------------------------------------ properties
    @property
    def name(self) -> str:
        return self._core.name

    @property
    def n_axles(self) -> int:
        return int(self.axle_positions_m.size)

    @property
    def length_m(self) -> float:
        """First to last axle [m]."""
        return float(self.axle_positions_m[-1])

    @property
    def total_load_n(self) -> float:
        """Weight of the train [N] (sum of the static axle loads)."""
        return float(self.axle_loads_n.sum())

    @property
    def n_vehicle_dofs(self) -> int:
        return self._core.n_vehicle_dofs

    @property
    def n_wheelset_dofs(self) -> int:
        return self._core.n_wheelset_dofs

    @property
    def n_wheelsets(self) -> int:
        return self._core.n_wheelsets

    @property
    def dof_labels(self) -> list[str]:
        return list(self._core.dof_labels)

    @property
    def car_body_labels(self) -> list[str]:
        return list(self._core.car_body_labels)

    @property
    def wheelset_labels(self) -> list[str]:
        return list(self._core.wheelset_labels)

    @property
    def body_labels(self) -> list[str]:
        return list(self._core.body_labels)

    @property
    def max_frequency_hz(self) -> float:
        return float(self._core.max_frequency_hz)

    def static_wheel_loads(self, half_gauge: float = _core.STANDARD_HALF_GAUGE_M) -> np.ndarray:
        """(n_wheelsets, 2) static wheel loads P̄ (right, left) [N] on rigid, level rails."""
        return self._core.static_wheel_loads(float(half_gauge))

    def matrices(self) -> dict[str, np.ndarray]:
        """The blocks of seed 002 Eq. 5: mass_v, damping_v, stiffness_v, damping_vw,
        stiffness_vw, mass_w, damping_w, stiffness_w (SI), gravity_v, gravity_w [N, N·m]."""
        return dict(self._core.matrices())

    def as_axle_train(self):
        """The same train as moving axle loads (an :class:`~tbi.trains.AxleTrain`)."""
        from .axle_train import AxleTrain

        return AxleTrain(name=self.name, axle_positions_m=self.axle_positions_m, axle_loads_n=self.axle_loads_n,
                         source=f"static axle loads of the VBI model ({self.source})")

    def __repr__(self) -> str:
        return (f"VbiTrain({self.name!r}: {self.n_wheelsets} wheelsets, {self.n_vehicle_dofs} + "
                f"{self.n_wheelset_dofs} DOFs, {self.total_load_n / 1e3:.1f} kN)")


def vbi_catalogue_train(name: str) -> VbiTrain:
    """The shipped VBI train for a TLM catalogue name (``HSLM-A1``…, ``RENFE-S100``,
    ``RENFE-S102``, ``METRO-TYPE-A``), case-insensitive."""
    key = str(name).strip().upper()
    if key not in SHIPPED:
        raise ValueError(f"no VBI model of train {name!r}; VBI trains: {', '.join(SHIPPED)}")
    return VbiTrain.from_catalogue(SHIPPED[key])


def load_vbi_train(path: str | os.PathLike, *, name: str | None = None) -> VbiTrain:
    """A VBI train file (the layout of ``data/vbi/*.toml``, docs/vbi-matrices.md §5)."""
    path = Path(path)
    text = decode_utf8(path.read_bytes(), file=str(path), error_type=TrainFileError)
    return VbiTrain.from_toml(text, file=str(path), name=name)


def shipped_vbi_file(filename: str) -> str:
    """Text of a shipped VBI data file (``hslm_a.toml``, ``renfe_s100.toml``, …)."""
    return read_data_file(f"vbi/{filename}")[0]
