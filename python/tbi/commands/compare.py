"""``tbi compare MODEL MEASURED``: the model against measured passages, and where it fails."""

from __future__ import annotations

import json
import math
import sys
import warnings
from pathlib import Path

from ..errors import InputError

HELP = "compare a model with measured passages (errors, alignment, where it fails)"
DESCRIPTION = """\
Simulate every measured passage with the model (same train, speed, direction, sensors; same
filter and sampling), fit the entry time (and with --fit-speed a speed correction), and report
per passage x sensor the NRMSE, the error relative to the noise floor, the peak and EN 1990
max-acceleration errors, errors per time window and frequency band, error against speed, and in
words where the model fails.

MODEL     a model file (format "tbi.model/1", docs/diagnosis.md; or a "tbi.beam-model/1" file of
          tbi update), or a mode file (any tbi.io format) used with 1 % damping
MEASURED  passage sidecars (.toml), HDF5 archives (.h5) or folders of them (docs/measurements.md)
"""


def load_model_arg(path: str):
    """A Model from a model file (.toml) or a mode file."""
    from ..model.file import read_model
    from ..model.model import Model

    p = Path(path)
    if p.suffix.lower() == ".toml":
        return read_model(p)
    from .. import io as tbi_io

    return Model(modes=tbi_io.read(p), name=p.stem)


def add_common(parser) -> None:
    parser.add_argument("model", help="model file (.toml) or mode file")
    parser.add_argument("measured", nargs="+", help="passage sidecar(s), HDF5 archive(s) or folder(s)")
    parser.add_argument("--out", help="write report.md, JSON and plots into this folder")
    parser.add_argument("--band", nargs=2, type=float, metavar=("LOW", "HIGH"),
                        help="comparison band [Hz] (default: 0 and the EN 1990 cut-off max(30, 1.5 f1, f3))")
    parser.add_argument("--sensors", help="comma-separated sensor ids to compare (default: all simulated)")
    parser.add_argument("--fit-speed", action="store_true", help="also fit a speed correction per passage")
    parser.add_argument("--max-offset", type=float, default=0.5, metavar="S",
                        help="search the entry time within ± S seconds of the sidecar's (default 0.5)")
    parser.add_argument("--noise", action="append", metavar="KEY=SIGMA", default=[],
                        help="known noise floor [SI] within the comparison band of a sensor id or a quantity "
                             "(e.g. acceleration=0.0016); repeatable; wins over the estimate")
    parser.add_argument("--no-plots", action="store_true", help="with --out: skip the plots")
    parser.add_argument("--overwrite", action="store_true", help="replace existing output files")


def plots_wanted(args) -> bool:
    """Plots unless ``--no-plots``; without matplotlib, none and one warning (the tables are written)."""
    from .._plotting import INSTALL_HINT, matplotlib_available

    if args.no_plots:
        return False
    if not matplotlib_available():
        warnings.warn(f"plots skipped: matplotlib is not installed ({INSTALL_HINT})", stacklevel=2)
        return False
    return True


def processing_from(args):
    from ..compare.processing import Processing

    return Processing(band_hz=tuple(args.band) if args.band else None, fit_speed=args.fit_speed,
                      max_offset_s=args.max_offset, noise=noise_levels(getattr(args, "noise", None) or []) or None)


def noise_levels(items: list[str]) -> dict[str, float]:
    """``["acceleration=0.0016", "A3=0.002"]`` -> {key: σ}; a clear error for anything else."""
    out: dict[str, float] = {}
    for item in items:
        key, sep, value = item.partition("=")
        try:
            sigma = float(value)
        except ValueError:
            sigma = math.nan
        if not sep or not key.strip() or not (math.isfinite(sigma) and sigma > 0):
            raise InputError(f"--noise {item!r}: expected KEY=SIGMA with a sensor id or quantity and a positive "
                             "number, e.g. acceleration=0.0016", field="--noise")
        out[key.strip()] = sigma
    return out


def run(args) -> int:
    from ..compare.compare import compare
    from ..compare.report import comparison_dict, write_compare_outputs
    from ..measure import load_passages

    model = load_model_arg(args.model)
    passages = load_passages(args.measured)
    sensors = [s.strip() for s in args.sensors.split(",")] if args.sensors else None
    cmp = compare(model, passages, processing_from(args), sensors=sensors)
    if args.json:
        print(json.dumps(comparison_dict(cmp), indent=1))
    else:
        print(cmp.report())
    if args.out:
        files = write_compare_outputs(cmp, args.out, overwrite=args.overwrite, plots=plots_wanted(args))
        print(f"results in {args.out}: " + ", ".join(Path(p).name for p in files.values()), file=sys.stderr)
    return 0


def register(subparsers, common: list) -> None:
    import argparse

    p = subparsers.add_parser("compare", help=HELP, description=DESCRIPTION, parents=common,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    add_common(p)
    p.set_defaults(func=run)
