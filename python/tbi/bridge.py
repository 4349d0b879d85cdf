"""The bridge as tbi simulates it: mass-normalised modes, damping, rail lines, output points."""

from __future__ import annotations

import logging
import os
from dataclasses import dataclass
from typing import Iterable, Sequence, Union

import numpy as np
import numpy.typing as npt

from . import _core
from .errors import ModeFileError
from .io.modedata import ModeData

log = logging.getLogger(__name__)

#: Damping ratio used when neither the mode file nor the caller gives one [-]: the lower
#: bound of EN 1991-2 Table 6.6 for prestressed concrete spans ≥ 20 m.
DEFAULT_DAMPING = _core.DEFAULT_DAMPING_RATIO

#: An output request: a node-set name, an x [m] on the track axis, or (rail name, x [m]).
OutputSpec = Union[str, float, tuple[str, float]]


@dataclass(frozen=True)
class Track:
    """The two rail lines a train runs on and the share of each axle load on the left one."""

    left: str
    right: str
    left_share: float = 0.5


class Bridge:
    """Mass-normalised modal model of a bridge.

    Build it with :meth:`from_file` or :meth:`from_modes`. Variants for sweeps, diagnosis and
    updating (:meth:`with_damping`, :meth:`with_frequency_scale`, :meth:`with_modes`) are cheap:
    they share the shapes and the rail lines in the Rust core.

    Parameters
    ----------
    modes : ModeData
        Modes in SI, mass-normalised.
    damping : float or (m,) array, optional
        Modal damping ratios ζ [-]; default: the file's, else :data:`DEFAULT_DAMPING`.
    use_rotations : bool
        Use the nodal rotations ry (slope = −ry) for the Hermite interpolation along the rails
        when the modes carry them (default True).
    """

    def __init__(self, modes: ModeData, *, damping: float | Sequence[float] | npt.NDArray[np.float64] | None = None,
                 use_rotations: bool = True) -> None:
        modes.validate()
        self._modes = modes
        self._use_rotations = use_rotations
        self._mode_index = np.arange(modes.n_modes)
        self._outputs_cache: dict[tuple, _core.OutputPoints] = {}
        zeta = self._resolve_damping(damping)
        # The core extracts the rail lines from the 'rail' sets (one extraction for every source
        # of modes); the slopes come from the rotations ry when they are used and present.
        rotations = use_rotations and "ry" in modes.shapes
        self._core = _core.ModalBridge.from_mode_data(
            np.ascontiguousarray(modes.frequencies_hz, dtype=float), zeta,
            node_ids=[int(n) for n in modes.node_ids], coords=np.ascontiguousarray(modes.coords, dtype=float),
            uz=np.ascontiguousarray(modes.shapes["uz"], dtype=float),
            ry=np.ascontiguousarray(modes.shapes["ry"], dtype=float) if rotations else None,
            rails=[(name, [int(n) for n in s.node_ids]) for name, s in modes.sets.items() if s.kind == "rail"],
            source=modes.source or "")

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_modes(cls, modes: ModeData, **kwargs) -> "Bridge":
        """Bridge from a :class:`ModeData` (e.g. from :mod:`tbi.fe` or an importer)."""
        return cls(modes, **kwargs)

    @classmethod
    def from_file(cls, path: str | os.PathLike, *, format: str = "auto", damping=None,
                  use_rotations: bool = True, **import_options) -> "Bridge":
        """Read a mode file.

        ``format``: "tbi" (native, see docs/formats.md), or one of the importers of
        :mod:`tbi.io` ("ansys", "abaqus", "calculix", "uff", "rst"); "auto" picks the native
        reader for ``.modes``/``.tbi`` files. Importer options (``units=...``, rail and
        point sets) are passed on.
        """
        from . import io as tbi_io

        modes = tbi_io.read(path, format=format, **import_options)
        return cls(modes, damping=damping, use_rotations=use_rotations)

    def _resolve_damping(self, damping) -> np.ndarray:
        m = self._modes.n_modes
        if damping is not None:
            zeta = np.broadcast_to(np.asarray(damping, dtype=float), (m,)).copy()
        elif self._modes.damping is not None:
            zeta = np.asarray(self._modes.damping, dtype=float).copy()
            missing = np.isnan(zeta)
            if missing.any():
                log.warning("%s: no damping for modes %s; using %.1f %%", self._modes.source or "modes",
                            (np.flatnonzero(missing) + 1).tolist(), 100 * DEFAULT_DAMPING)
                zeta[missing] = DEFAULT_DAMPING
        else:
            log.info("%s: no damping given; using %.1f %% (EN 1991-2 Table 6.6 lower bound)",
                     self._modes.source or "modes", 100 * DEFAULT_DAMPING)
            zeta = np.full(m, DEFAULT_DAMPING)
        return zeta

    def _variant(self, core, mode_index: np.ndarray) -> "Bridge":
        new = object.__new__(Bridge)
        new._modes = self._modes
        new._use_rotations = self._use_rotations
        new._mode_index = mode_index
        new._core = core
        # Output points depend on the mode selection only: share the cache when it is the same.
        same = np.array_equal(mode_index, self._mode_index)
        new._outputs_cache = self._outputs_cache if same else {}
        return new

    # ------------------------------------------------------------------ variants
    def with_damping(self, damping: float | Sequence[float]) -> "Bridge":
        """Same bridge with modal damping ratios ``damping`` [-] (scalar or one per mode)."""
        zeta = np.broadcast_to(np.asarray(damping, dtype=float), (self.n_modes,)).copy()
        return self._variant(self._core.with_damping(zeta), self._mode_index)

    def with_frequency_scale(self, scale: float) -> "Bridge":
        """Same bridge with every frequency × ``scale`` (stiffness × scale², shapes kept)."""
        return self.with_frequencies(self.frequencies_hz * float(scale))

    def with_frequencies(self, frequencies_hz: Sequence[float]) -> "Bridge":
        """Same shapes with other natural frequencies [Hz]."""
        f = np.ascontiguousarray(frequencies_hz, dtype=float)
        return self._variant(self._core.with_frequencies(f), self._mode_index)

    def with_modes(self, modes: Iterable[int] | None = None, *, max_frequency_hz: float | None = None,
                   cutoff: str | None = None) -> "Bridge":
        """Keep a subset of the modes: by 0-based index, up to ``max_frequency_hz``, or with
        ``cutoff="en1990"`` those up to max(30 Hz, 1.5 f₁, f₃) (``"en1991"``, the former
        spelling, is accepted with a DeprecationWarning)."""
        from .codes import cutoff_name

        f = self.frequencies_hz
        cutoff = cutoff_name(cutoff, "cutoff")  # type: ignore[assignment]
        if cutoff == "en1990":
            from .codes import mode_cutoff_hz

            max_frequency_hz = mode_cutoff_hz(f)
        elif cutoff is not None:
            raise ValueError(f"cutoff: {cutoff!r}, expected 'en1990'")
        if modes is not None:
            keep = np.asarray(list(modes), dtype=int)
        elif max_frequency_hz is not None:
            keep = np.flatnonzero(f <= max_frequency_hz * (1 + 1e-12))
        else:
            raise ValueError("with_modes: give modes, max_frequency_hz or cutoff")
        if keep.size == 0:
            raise ValueError("with_modes: no mode selected")
        if keep.min() < 0 or keep.max() >= self.n_modes:
            raise ValueError(f"with_modes: indices must be in [0, {self.n_modes})")
        return self._variant(self._core.select_modes(keep.tolist()), self._mode_index[keep])

    # ------------------------------------------------------------------ properties
    @property
    def modes(self) -> ModeData:
        """The full mode data this bridge was built from (all modes, before selection)."""
        return self._modes

    @property
    def mode_index(self) -> np.ndarray:
        """Indices of the retained modes in :attr:`modes`."""
        return self._mode_index.copy()

    @property
    def n_modes(self) -> int:
        return int(self._core.n_modes)

    @property
    def frequencies_hz(self) -> np.ndarray:
        """Natural frequencies [Hz] of the retained modes."""
        return self._core.frequencies_hz

    @property
    def damping(self) -> np.ndarray:
        """Modal damping ratios ζ [-]."""
        return self._core.damping

    @property
    def rail_names(self) -> list[str]:
        return list(self._core.rail_names)

    @property
    def point_sets(self) -> list[str]:
        """Names of the output-point sets of the mode data."""
        return [n for n, s in self._modes.sets.items() if s.kind == "points"]

    @property
    def source(self) -> str:
        return self._modes.source

    def default_track(self) -> Track:
        """The track: rails named rail_left/rail_right if present, else the two rail sets of the
        file, else the single rail set for both rails."""
        names = self.rail_names
        if "rail_left" in names and "rail_right" in names:
            return Track("rail_left", "rail_right")
        if len(names) == 1:
            return Track(names[0], names[0])
        if len(names) == 2:
            return Track(names[0], names[1])
        raise ValueError(f"the bridge has {len(names)} rail lines {names}: say which two carry the train "
                         "(track=Track(left, right))")

    def rail_extent(self, rail: str | None = None) -> tuple[float, float]:
        """(x_start, x_end) [m] of a rail line (default: the track's left rail)."""
        return self._core.rail_extent(rail or self.default_track().left)

    def rail_shapes(self, rail: str, x: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
        """Mode shapes ψ (len(x), m) and slopes dψ/dx along a rail line, as the loads see them."""
        return self._core.rail_shapes(rail, np.ascontiguousarray(x, dtype=float))

    # ------------------------------------------------------------------ outputs
    def output_points(self, outputs: OutputSpec | Sequence[OutputSpec] | None = None,
                      track: Track | None = None) -> _core.OutputPoints:
        """The core output-point object for ``outputs`` (cached).

        Each item is a node-set name (all its nodes, vertical component), an x [m] on the
        track axis (mean of the two rails at x), or ``(rail_name, x)``. ``None``: every
        'points' set of the modes, else midspan of the track axis.
        """
        if outputs is None:
            outputs = self.point_sets or [0.5 * sum(self.rail_extent())]
        if isinstance(outputs, (str, float, int, tuple)):
            outputs = [outputs]
        track = track or self.default_track()
        key = (tuple(o if not isinstance(o, list) else tuple(o) for o in outputs), track)
        hit = self._outputs_cache.get(key)
        if hit is not None:
            return hit
        labels, rows = [], []
        for item in outputs:
            lab, shp = self._output_rows(item, track)
            labels += lab
            rows.append(shp)
        points = _core.OutputPoints(labels, np.ascontiguousarray(np.vstack(rows)))
        self._outputs_cache[key] = points
        return points

    def output_coordinates(self, outputs: OutputSpec | Sequence[OutputSpec] | None = None,
                           track: Track | None = None) -> np.ndarray:
        """(n_points, 2) plan coordinates x, y [m] of the output points of ``outputs``, in the
        order of :meth:`output_points` labels: a node's coordinates, a rail point on its rail
        line, an x on the track axis midway between the two rails."""
        if outputs is None:
            outputs = self.point_sets or [0.5 * sum(self.rail_extent())]
        if isinstance(outputs, (str, float, int, tuple)):
            outputs = [outputs]
        track = track or self.default_track()
        md = self._modes
        index = {int(n): i for i, n in enumerate(md.node_ids)}

        def on_rail(rail: str, x: float) -> list[float]:
            idx = [index[int(n)] for n in md.sets[rail].node_ids]
            return [x, float(np.interp(x, md.coords[idx, 0], md.coords[idx, 1]))]

        rows: list[list[float]] = []
        for item in outputs:
            if isinstance(item, str):
                rows += [md.coords[index[int(n)], :2].tolist() for n in md.sets[item].node_ids]
            elif isinstance(item, tuple):
                rows.append(on_rail(str(item[0]), float(item[1])))
            else:
                x = float(item)
                rows.append([x, 0.5 * (on_rail(track.left, x)[1] + on_rail(track.right, x)[1])])
        return np.asarray(rows, dtype=float).reshape(-1, 2)

    def _output_rows(self, item, track: Track) -> tuple[list[str], np.ndarray]:
        md = self._modes
        if isinstance(item, str):
            if item not in md.sets:
                raise ModeFileError(f"no node set named {item!r} (the modes have: {', '.join(md.sets) or 'none'})",
                                    file=md.source or None, field=f"set {item}")
            index = {int(n): i for i, n in enumerate(md.node_ids)}
            idx = np.array([index[int(n)] for n in md.sets[item].node_ids])
            shp = md.shapes["uz"][np.ix_(self._mode_index, idx)].T
            return [f"{item}:{int(n)}" for n in md.sets[item].node_ids], shp
        if isinstance(item, tuple) and len(item) == 2 and isinstance(item[0], str):
            rail, x = item[0], float(item[1])
            self._check_on_rail(rail, x)
            return [f"{rail}@{x:g}"], self.rail_shapes(rail, [x])[0]
        if isinstance(item, (int, float, np.floating)):
            x = float(item)
            self._check_on_rail(track.left, x)
            self._check_on_rail(track.right, x)
            shp = 0.5 * (self.rail_shapes(track.left, [x])[0] + self.rail_shapes(track.right, [x])[0])
            return [f"x={x:g}"], shp
        raise ValueError(f"outputs: {item!r} is not a set name, an x [m] or (rail, x)")

    def _check_on_rail(self, rail: str, x: float) -> None:
        a, b = self._core.rail_extent(rail)
        if not (a <= x <= b):
            raise ValueError(f"outputs: x = {x} m is outside rail line {rail!r} [{a}, {b}] m")

    def modes_complete_to_hz(self) -> float | None:
        """The frequency [Hz] below which the retained modes are every mode of :attr:`modes`
        (the lowest frequency left out), or None if none was left out."""
        dropped = np.setdiff1d(np.arange(self._modes.n_modes), self._mode_index)
        return float(np.min(self._modes.frequencies_hz[dropped])) if dropped.size else None

    def code_warnings(self, warnings: Sequence[tuple[str, str]]) -> list[tuple[str, str]]:
        """The core's code-rule ``(code, message)`` warnings of a run on this bridge, less a
        ``modes-below-cutoff`` that the mode selection answers: the highest retained mode is
        below the EN 1990 cut-off, but the modes were cut from data that has a mode above the
        cut-off, and every mode up to the cut-off is kept (e.g. ``with_modes(cutoff="en1990")``)."""
        from .codes import mode_cutoff_hz

        complete_to = self.modes_complete_to_hz()
        answered = complete_to is not None and complete_to > mode_cutoff_hz(self.frequencies_hz)
        return [(str(c), str(m)) for c, m in warnings if not (answered and c == "modes-below-cutoff")]

    def __repr__(self) -> str:
        f = ", ".join(f"{v:.3g}" for v in self.frequencies_hz[:6])
        more = ", ..." if self.n_modes > 6 else ""
        return f"Bridge({self.n_modes} modes [{f}{more}] Hz, rails {self.rail_names}, source={self.source!r})"
