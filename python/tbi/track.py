"""Track irregularities for vehicle–bridge interaction (VBI) runs.

An :class:`Irregularity` says how the vertical profile of the two rails is made:

* from a spectrum (random phases, seeded): ``Irregularity("claus-schiehlen", seed=3)``,
  band of wavelengths ``band_m`` (default 3–25 m, EN 13848-5 D1, as seed 002 Sect. 3.3);
  spectra "claus-schiehlen" (seed 002 Eq. 1), "german-low", "german-high" (seed 001 Eq. 3),
  "aar-1" … "aar-6" (seed 004 Eqs. 1–3). The rails follow seed 002 Eq. 3:
  η_right = r_V + r_C/2, η_left = r_V − r_C/2;
* from a measured profile file: ``Irregularity.from_file("profile.csv")``.

The profile is built by :meth:`Irregularity.profile` over the x-range a run needs (the
simulation does that); the same seed gives the same rails wherever the range starts, because
each harmonic is a cosine of the absolute position. Conventions and accuracy:
docs/irregularity.md.

Measured profile file (CSV, UTF-8)::

    # anything after '#' is a comment
    x_m,z_left_m,z_right_m
    -20.0,0.0001,-0.0002
    -19.75,0.00012,-0.00019
    ...

x [m] along the track (strictly increasing, at least two rows), z_left and z_right the
vertical irregularity [m, +z up] of the left rail (y = +b₁, rail r₂ of seed 002) and of the
right rail (y = −b₁, r₁); between samples a natural cubic spline (η, η′, η″ continuous).
"""

from __future__ import annotations

import csv
import dataclasses
import functools
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import _core
from ._files.text import decode_utf8
from .errors import InputError

#: Spectrum names an :class:`Irregularity` accepts.
SPECTRA: tuple[str, ...] = tuple(_core.IRREGULARITY_SPECTRA)

#: Column names of a measured profile file, in this order.
PROFILE_COLUMNS = ("x_m", "z_left_m", "z_right_m")

#: Default band of wavelengths [m] (EN 13848-5 D1; seed 002 Sect. 3.3).
DEFAULT_BAND_M = (3.0, 25.0)


@dataclass(frozen=True)
class Irregularity:
    """How the rails' vertical irregularity of a VBI run is made.

    Parameters
    ----------
    spectrum : one of :data:`SPECTRA`, or None with ``file``.
    seed : seed of the random phases (ChaCha8); part of the result's metadata.
    band_m : (shortest, longest) wavelength [m] of the harmonics.
    harmonics : number of harmonics per component (default 1000: the profile repeats only
        after 3.4 km in the D1 band).
    grid_spacing_m : interpolation grid [m] (default 0.25 m; at most band_m[0]/4).
    file : a measured profile CSV (see the module docstring) instead of a spectrum.
    amplitude : factor on the profile (1: as generated or measured; e.g. a fitted track-quality
        factor, :mod:`tbi.diagnose`); 0 gives smooth rails.
    """

    spectrum: str | None = "claus-schiehlen"
    seed: int = 0
    band_m: tuple[float, float] = DEFAULT_BAND_M
    harmonics: int | None = None
    grid_spacing_m: float | None = None
    file: str | os.PathLike | None = None
    amplitude: float = 1.0

    def __post_init__(self) -> None:
        if (self.spectrum is None) == (self.file is None):
            raise ValueError("Irregularity: give a spectrum name or a measured profile file, not both "
                             f"(spectrum={self.spectrum!r}, file={self.file!r})")
        if self.spectrum is not None and self.spectrum.lower() not in SPECTRA:
            raise ValueError(f"Irregularity spectrum {self.spectrum!r}: expected one of {', '.join(SPECTRA)}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise ValueError(f"Irregularity seed must be a whole number >= 0, got {self.seed!r}")
        band = tuple(float(b) for b in self.band_m)
        if len(band) != 2 or not all(math.isfinite(b) and b > 0 for b in band) or band[0] >= band[1]:
            raise ValueError(f"Irregularity band_m must be (shortest, longest) wavelength [m], got {self.band_m!r}")
        if isinstance(self.amplitude, bool) or not math.isfinite(float(self.amplitude)) or self.amplitude < 0:
            raise ValueError(f"Irregularity amplitude must be a finite number >= 0, got {self.amplitude!r}")

    @classmethod
    def from_file(cls, path: str | os.PathLike) -> "Irregularity":
        """A measured profile (CSV with columns x_m, z_left_m, z_right_m)."""
        return cls(spectrum=None, file=path)

    def profile(self, x_start: float, x_end: float) -> "_core.IrregularityProfile":
        """The core profile over [x_start, x_end] [m] (a measured file must cover it).

        Profiles are cached by (irregularity, range, file state): a fit or a sweep that runs
        the same passage many times builds its profile once (profiles are immutable)."""
        unscaled = dataclasses.replace(self, amplitude=1.0)
        stamp = _file_stamp(self.file)
        if self.amplitude == 1.0:
            return _cached_profile(unscaled, float(x_start), float(x_end), stamp)
        # Scaled: the profile resampled every 5 cm into a natural cubic spline. The shortest
        # wavelength is ≥ 1 m in every shipped band, so the spline's error (~(h/λ)⁴) is below
        # 1e-6 of the profile (3e-4 in η″).
        x, z_left, z_right = _cached_samples(unscaled, float(x_start), float(x_end), stamp)
        k = float(self.amplitude)
        return _core.IrregularityProfile.measured(x, k * z_left, k * z_right)

    def _unscaled_profile(self, x_start: float, x_end: float) -> "_core.IrregularityProfile":
        if self.file is not None:
            x, z_left, z_right = read_profile_csv(self.file)
            prof = _core.IrregularityProfile.measured(x, z_left, z_right)
            a, b = prof.x_range
            if a > x_start or b < x_end:
                raise InputError(f"the profile covers [{a:g}, {b:g}] m but the run needs [{x_start:.3f}, {x_end:.3f}] m "
                                 "(the last axle at the start to the first axle at the end)",
                                 file=str(self.file), field="x_m")
            return prof
        assert self.spectrum is not None  # no file: validated to name a spectrum
        return _core.IrregularityProfile.spectral(self.spectrum.lower(), float(x_start), float(x_end), int(self.seed),
                                                  band_m=(float(self.band_m[0]), float(self.band_m[1])),
                                                  harmonics=self.harmonics, grid_spacing=self.grid_spacing_m)

    def describe(self) -> dict:
        """JSON-friendly description for result metadata."""
        scale = {} if self.amplitude == 1.0 else {"amplitude": float(self.amplitude)}
        if self.file is not None:
            return {"kind": "measured", "file": str(self.file), **scale}
        assert self.spectrum is not None  # no file: validated to name a spectrum
        return {**scale, "kind": "spectral", "spectrum": self.spectrum.lower(), "seed": int(self.seed),
                "band_m": [float(b) for b in self.band_m], "harmonics": self.harmonics,
                "grid_spacing_m": self.grid_spacing_m}


def _file_stamp(path) -> tuple | None:
    """(mtime, size) of a profile file, so that an edited file is read again."""
    if path is None:
        return None
    try:
        st = os.stat(path)
    except OSError:
        return None  # the read reports the missing file
    return (st.st_mtime_ns, st.st_size)


@functools.lru_cache(maxsize=128)
def _cached_profile(irr: Irregularity, x_start: float, x_end: float, stamp) -> "_core.IrregularityProfile":
    return irr._unscaled_profile(x_start, x_end)


@functools.lru_cache(maxsize=128)
def _cached_samples(irr: Irregularity, x_start: float, x_end: float, stamp):
    base = _cached_profile(irr, x_start, x_end, stamp)
    a, b = base.x_range
    lo, hi = max(a, x_start - 1.0), min(b, x_end + 1.0)
    x = np.linspace(lo, hi, max(2, int(np.ceil((hi - lo) / 0.05)) + 1))
    right, left = base.evaluate(x)
    for arr in (x, left, right):
        arr.flags.writeable = False
    return x, np.asarray(left)[:, 0], np.asarray(right)[:, 0]


def read_profile_csv(path: str | os.PathLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Read a measured profile file: (x, z_left, z_right) [m].

    Raises
    ------
    FileNotFoundError
        No such file.
    tbi.errors.InputError
        A missing or wrong header, a row without three numbers, a non-finite value or an x
        that does not increase: the message names the file, the line and the column.
    """
    path = Path(path)
    text = decode_utf8(path.read_bytes(), file=str(path))
    rows: list[tuple[int, list[str]]] = []
    for number, line in enumerate(text.splitlines(), start=1):
        content = line.split("#", 1)[0].strip()
        if content:
            rows.append((number, next(csv.reader([content]))))
    if not rows:
        raise InputError("empty profile file", file=str(path))
    header_line, header = rows[0]
    if tuple(h.strip() for h in header) != PROFILE_COLUMNS:
        raise InputError(f"the header must be {','.join(PROFILE_COLUMNS)}, got {','.join(header)}",
                         file=str(path), line=header_line, field="header")
    values: list[list[float]] = []
    for number, cells in rows[1:]:
        if len(cells) != 3:
            raise InputError(f"expected 3 values, got {len(cells)}", file=str(path), line=number)
        row = []
        for name, cell in zip(PROFILE_COLUMNS, cells):
            try:
                v = float(cell)
            except ValueError:
                raise InputError(f"not a number: {cell.strip()!r}", file=str(path), line=number, field=name) from None
            if not math.isfinite(v):
                raise InputError(f"not finite: {cell.strip()!r}", file=str(path), line=number, field=name)
            row.append(v)
        if values and row[0] <= values[-1][0]:
            raise InputError(f"x must increase strictly (previous {values[-1][0]!r}, here {row[0]!r})",
                             file=str(path), line=number, field="x_m")
        values.append(row)
    if len(values) < 2:
        raise InputError("a measured profile needs at least 2 samples", file=str(path))
    a = np.array(values)
    return np.ascontiguousarray(a[:, 0]), np.ascontiguousarray(a[:, 1]), np.ascontiguousarray(a[:, 2])
