"""``tbi update MODEL MEASURED_MODES``: update a beam model file to measured modes (docs/updating.md)."""

from __future__ import annotations

import csv
import json
import logging
import warnings
from typing import Literal, cast
from pathlib import Path

from ..errors import TbiError

logger = logging.getLogger(__name__)

DESCRIPTION = """\
Update the design variables of a beam-model file (TOML: spans, supports, tracks, [[variable]]
bounds, [update] settings) so that its modes match measured modes (TOML/CSV layout, or UFF 55),
by seed 000's objective (frequency error + MAC of MAC-paired modes, Eq. 11) with the state-
variable limits of Eqs. 8 and 10.

Writes to --out: updated_model.toml, updated.modes (the updated model's mode file),
modes_before_after.csv, variables.csv, sensitivity.csv, summary.json, objective_history.png,
modes_before_after.png. See docs/updating.md for both file layouts.
"""

OUTPUT_FILES = ("updated_model.toml", "updated.modes", "modes_before_after.csv", "variables.csv",
                "sensitivity.csv", "summary.json", "objective_history.png", "modes_before_after.png")


def register(subparsers, common: list) -> None:
    """Add the ``update`` subcommand."""
    import argparse

    p = subparsers.add_parser("update", help="update a beam model to measured modes (frequencies + MAC)",
                              description=DESCRIPTION, formatter_class=argparse.RawDescriptionHelpFormatter,
                              parents=common)
    p.add_argument("model", help="beam-model TOML file with [[variable]] tables")
    p.add_argument("measured", help="measured modes: .toml (tbi.measured-modes/1) or .uff/.unv (UFF 2411+55)")
    p.add_argument("--out", help="results folder (default: <model>_update beside the model file)")
    p.add_argument("--method", choices=("scipy", "seed", "both"),
                   help="optimiser (default: [update].method of the model file, else scipy); "
                        "'both' runs both, compares them and writes the scipy result")
    p.add_argument("--units", default="SI", help="unit system of a UFF file (default SI)")
    p.add_argument("--overwrite", action="store_true", help="replace existing result files")
    p.set_defaults(func=run_update)


def _read_measured(path: Path, units: str):
    from ..update import read_measured_modes, read_measured_uff

    suffix = path.suffix.lower()
    if suffix == ".toml":
        return read_measured_modes(path)
    if suffix in (".uff", ".unv"):
        return read_measured_uff(path, units=units)
    raise TbiError(f"{path}: cannot tell the format from the suffix {suffix!r}; use .toml or .uff/.unv")


def _write_csv(path: Path, rows: list[dict]) -> None:
    with path.open("w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def run_update(args) -> int:
    """Handler of ``tbi update``; returns the exit code (0 also when constraints are not met)."""
    from ..io import write_modes
    from ..update import UpdateProblem, eigenvalue_sensitivities, load_model_file, plots, update_model, write_model_file

    model_path = Path(args.model)
    spec = load_model_file(model_path)
    if not spec.variables:
        raise TbiError(f"{model_path}: no [[variable]] tables: nothing to update (see docs/updating.md)")
    measured = _read_measured(Path(args.measured), args.units)
    out = Path(args.out) if args.out else model_path.parent / f"{model_path.stem}_update"
    files = {name: out / name for name in OUTPUT_FILES}
    existing = [str(p) for p in files.values() if p.exists()]
    if existing and not args.overwrite:
        raise TbiError("refusing to overwrite existing results: " + ", ".join(existing)
                       + " (use --overwrite, or choose another --out)")
    method = args.method or spec.method
    # argparse and the model file allow only "scipy", "seed" or "both".
    methods: tuple[Literal["scipy", "seed"], ...] = (
        ("scipy", "seed") if method == "both" else (cast(Literal["scipy", "seed"], method),))

    problem = UpdateProblem(spec.model, measured, spec.variables, spec.settings)
    results = [update_model(spec.model, measured, spec.variables, method=m, problem=problem) for m in methods]
    main = results[0]
    sens = eigenvalue_sensitivities(problem.space, n_modes=problem.n_model_modes)

    out.mkdir(parents=True, exist_ok=True)
    provenance = {"updated_from": str(model_path), "measured": str(args.measured), "method": main.method,
                  "g_before": main.before.g, "g_after": main.after.g, "converged": main.converged,
                  "constraints_met": main.constraints_met}
    provenance.update({f"factor: {n}": float(f) for n, f in zip(main.variable_names, main.factors)})
    write_model_file(files["updated_model.toml"], main.model, modes=spec.modes, provenance=provenance,
                     overwrite=True)
    write_modes(files["updated.modes"], main.model.solve(**spec.modes), overwrite=True)
    _write_csv(files["modes_before_after.csv"], main.table())
    _write_csv(files["variables.csv"], main.variables_table())
    _write_csv(files["sensitivity.csv"], sens.table())
    summary = {"model": str(model_path), "measured": str(args.measured), "result": main.to_dict(),
               "sensitivity_ranking": sens.ranking(problem.pairs_at_start()),
               "comparison": [{"method": r.method, "iterations": r.iterations, "n_solves": r.n_solves,
                               "g_before": r.before.g, "g_after": r.after.g, "converged": r.converged,
                               "constraints_met": r.constraints_met} for r in results]}
    files["summary.json"].write_text(json.dumps(summary, indent=2), encoding="utf-8")
    from .._plotting import INSTALL_HINT, matplotlib_available

    if matplotlib_available():
        plots.objective_history(results, files["objective_history.png"], overwrite=True)
        plots.before_after(main, files["modes_before_after.png"], overwrite=True)
    else:
        warnings.warn(f"plots skipped: matplotlib is not installed ({INSTALL_HINT})", stacklevel=2)

    if args.json:
        print(json.dumps({"out": str(out), **summary}, indent=1))
        return 0
    for r in results:
        print(r.summary())
    print(f"results in {out}")
    return 0
