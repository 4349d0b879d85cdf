"""CSV data files of measured passages: one row per sample, one column per sensor.

The layout (docs/measurements.md) is what any DAQ or spreadsheet export gives::

    # comment lines start with '#'
    t_s,A1,A2,A3
    0.000,0.0012,-0.0003,0.0007
    0.002,0.0015,,0.0006          <- an empty cell is a missing sample (NaN)
    0.004,nan,-0.0001,0.0008

Delimiter ',' (';' or tab are detected from the header). The time column is optional; when
present its values must sit on the grid of the sampling rate (rows that are absent from the
grid become missing samples) and increase. Bad cells raise :class:`tbi.errors.InputError`
naming the file, line and column.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Sequence

import numpy as np

from ..errors import InputError

#: Names recognised as the time column when the sidecar does not name one.
TIME_COLUMN_NAMES = ("t_s", "time_s", "time", "t")
#: A time stamp more than this fraction of a sample off the grid k/fs is an error.
GRID_TOLERANCE = 0.25
_MISSING = {"", "nan", "NaN", "NAN", "NA", "na", "null"}


def _delimiter(header_line: str) -> str:
    for d in (",", ";", "\t"):
        if d in header_line:
            return d
    return ","


def read_csv_channels(path: str | Path, columns: Sequence[str], fs_hz: float, *,
                      time_column: str | None = None) -> tuple[np.ndarray, float | None]:
    """Read the named columns of a CSV data file.

    Parameters
    ----------
    path : the CSV file.
    columns : column names to read, in order (one per sensor).
    fs_hz : sampling rate [Hz], to check the time column and place missing rows.
    time_column : name of the time column [s]; default: the first of :data:`TIME_COLUMN_NAMES`
        present in the header, else no time column (row k is sample k).

    Returns
    -------
    data : (n_samples, len(columns)) float in the file's units, NaN for missing samples.
    t_first : time of the first sample on the time column [s], or None without one.
    """
    path = Path(path)
    try:
        lines = path.read_text(encoding="utf-8-sig").splitlines()
    except FileNotFoundError:
        raise InputError("data file not found", file=str(path)) from None
    except UnicodeDecodeError as e:
        raise InputError(f"not UTF-8 text ({e.reason})", file=str(path)) from None
    except OSError as e:  # a folder, no permission, ...
        raise InputError(f"cannot read the data file: {e.strerror or e}", file=str(path)) from None
    body = [(i + 1, line) for i, line in enumerate(lines) if line.strip() and not line.lstrip().startswith("#")]
    if not body:
        raise InputError("no header row (the file is empty or only comments)", file=str(path))
    header_lineno, header_line = body[0]
    delim = _delimiter(header_line)
    header = [h.strip() for h in next(csv.reader([header_line], delimiter=delim))]
    if len(set(header)) != len(header):
        dup = sorted({h for h in header if header.count(h) > 1})
        raise InputError(f"duplicate column names {dup}", file=str(path), line=header_lineno)
    if time_column is None:
        time_column = next((c for c in TIME_COLUMN_NAMES if c in header), None)
    elif time_column not in header:
        raise InputError(f"time column {time_column!r} not in the header ({', '.join(header)})",
                         file=str(path), line=header_lineno, field="time_column")
    missing = [c for c in columns if c not in header]
    if missing:
        raise InputError(f"column(s) {missing} not in the header ({', '.join(header)})",
                         file=str(path), line=header_lineno)
    want = [header.index(c) for c in columns]
    t_idx = header.index(time_column) if time_column else None

    rows = body[1:]
    if len(rows) < 2:
        raise InputError(f"needs at least 2 data rows, found {len(rows)}", file=str(path))
    values = np.empty((len(rows), len(want)))
    times = np.empty(len(rows)) if t_idx is not None else None
    for r, (lineno, line) in enumerate(rows):
        cells = next(csv.reader([line], delimiter=delim))
        if len(cells) != len(header):
            raise InputError(f"{len(cells)} cells, the header has {len(header)}", file=str(path), line=lineno)
        for j, c in enumerate(want):
            values[r, j] = _cell(cells[c], path, lineno, header[c])
        if times is not None and t_idx is not None:
            t = _cell(cells[t_idx], path, lineno, header[t_idx])
            if math.isnan(t):
                raise InputError("the time stamp is missing", file=str(path), line=lineno, field=header[t_idx])
            times[r] = t
    if times is None or t_idx is None:
        return values, None
    return _place_on_grid(values, times, fs_hz, path, [ln for ln, _ in rows], header[t_idx]), float(times[0])


def _cell(text: str, path: Path, lineno: int, column: str) -> float:
    s = text.strip()
    if s in _MISSING:
        return math.nan
    try:
        v = float(s)
    except ValueError:
        raise InputError(f"{text!r} is not a number", file=str(path), line=lineno, field=column) from None
    if math.isinf(v):
        raise InputError(f"{text!r} is infinite (write an empty cell or nan for a missing sample)",
                         file=str(path), line=lineno, field=column)
    return v


def _place_on_grid(values: np.ndarray, times: np.ndarray, fs_hz: float, path: Path, linenos: list[int],
                   column: str) -> np.ndarray:
    """Rows at their sample index k = round((t − t₀)·fs); absent indices become NaN rows."""
    k_float = (times - times[0]) * fs_hz
    # One gap longer than all the samples present is a typo in the time column, not a dropout:
    # placing it on the grid would make a record of mostly NaN (and its size is unbounded).
    missing = np.diff(k_float) - 1.0
    bad = np.flatnonzero(missing > times.size)
    if bad.size:
        i = int(bad[0]) + 1
        raise InputError(f"time {float(times[i])!r} s follows {float(times[i - 1])!r} s: a gap of {missing[i - 1]:.6g} missing "
                         f"samples at {fs_hz:g} Hz, more than the {times.size} samples in the file (a typo in the "
                         "time column?)", file=str(path), line=linenos[i], field=column)
    k = np.rint(k_float).astype(np.int64)
    off = np.abs(k_float - k)
    bad = np.flatnonzero(off > GRID_TOLERANCE)
    if bad.size:
        i = int(bad[0])
        raise InputError(f"time {times[i]!r} s is {off[i]:.2f} samples off the {fs_hz:g} Hz grid "
                         "(check fs_hz, or resample the export to a constant rate)",
                         file=str(path), line=linenos[i], field=column)
    step = np.diff(k)
    bad = np.flatnonzero(step <= 0)
    if bad.size:
        i = int(bad[0]) + 1
        raise InputError(f"time {times[i]!r} s does not increase (previous row {times[i - 1]!r} s)",
                         file=str(path), line=linenos[i], field=column)
    if k[-1] + 1 == k.size:
        return values
    out = np.full((int(k[-1]) + 1, values.shape[1]), np.nan)
    out[k] = values
    return out


def write_csv_channels(path: str | Path, columns: Sequence[str], data: np.ndarray, fs_hz: float, *,
                       t_first: float = 0.0, digits: int = 9, overwrite: bool = False) -> Path:
    """Write ``data`` (n_samples, n_columns) with a ``t_s`` column; NaN as an empty cell. An
    existing ``path`` raises ``FileExistsError`` unless ``overwrite=True``."""
    path = Path(path)
    if path.exists() and not overwrite:
        raise FileExistsError(f"{path}: exists; pass overwrite=True to replace it")
    n = data.shape[0]
    t = t_first + np.arange(n) / fs_hz
    with path.open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(["t_s", *columns])
        fmt = f"{{:.{digits}g}}"
        for i in range(n):
            w.writerow([f"{t[i]:.6f}", *("" if not np.isfinite(v) else fmt.format(v) for v in data[i])])
    return path
