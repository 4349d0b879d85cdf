"""``tbi diagnose MODEL MEASURED``: which physical effect is missing; with --apply, add it and repeat."""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

from .compare import add_common, load_model_arg, plots_wanted, processing_from

HELP = "find the physical effect the model misses (and with --apply add it until nothing is left)"
DESCRIPTION = """\
Compare the model with the measured passages, screen the residual's signatures, fit every
candidate effect of the catalogue (bounded parameters) on half of the passages and score it on
the other half, and rank the candidates by held-out error reduction, with the fitted parameters,
their uncertainty and the evidence in words. A candidate is accepted when it removes at least
0.1 noise variance on the held-out passages with a parameter at least 3 sigma from 'no effect'
and a physical size above its threshold (e.g. a stiffness 0.5 % from 1). Without one the answer
is "the model agrees with the measurements within noise" (error <= 1.5 x the floor) or "the
model is still wrong ... no catalogue effect explains it", with where the residual sits.

--apply  adds the best accepted effect, refits all added effects jointly, compares again, and
         repeats until nothing more is found; the ledger of revisions and the revised model file
         are written (with --out, or --write-model).
--plugin FILE.py  imports FILE.py first; it may call tbi.diagnose.register_effect(MyEffect())
         to add your own effect to the catalogue (docs/diagnosis.md, "Writing an effect").
"""


def _import_plugin(path: str) -> None:
    p = Path(path)
    if not p.exists():
        raise FileNotFoundError(f"{p}: plugin file not found")
    spec = importlib.util.spec_from_file_location(f"tbi_plugin_{p.stem}", p)
    if spec is None or spec.loader is None:
        raise ImportError(f"{p}: not a Python source file")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)


def run(args) -> int:
    from ..diagnose.catalogue import catalogue, get_effect
    from ..diagnose.diagnose import diagnose
    from ..diagnose.report import diagnosis_dict, text_report, write_diagnosis_outputs
    from ..measure import load_passages
    from ..model.file import write_model

    if args.fe_update and not args.apply:
        raise ValueError("--fe-update needs --apply (it resolves the effects that --apply adds)")
    for plugin in args.plugin or []:
        _import_plugin(plugin)
    model = load_model_arg(args.model)
    passages = load_passages(args.measured)
    effects = [get_effect(e.strip()) for e in args.effects.split(",")] if args.effects else catalogue()
    sensors = [s.strip() for s in args.sensors.split(",")] if args.sensors else None

    from .._progress import Progress

    rounds: dict[int, Progress] = {}

    def progress(r, k, n, name):
        # One bar (terminal, notebook) or rate-limited lines with ETA (a log) per round.
        if r not in rounds:
            rounds[r] = Progress(n, desc=f"round {r + 1}", unit="candidate", enabled=not args.quiet)
        bar = rounds[r]
        bar.update(k - bar.done, note=f"{name} fitted")
        if k == n:
            bar.close()

    from ..compare.compare import prepare_dataset

    data = prepare_dataset(model, passages, processing_from(args), sensors)
    diag = diagnose(model, data, effects=effects, apply=args.apply, max_rounds=args.max_rounds,
                    progress=progress, workers=args.workers)
    if args.fe_update:
        from ..diagnose.fe_resolution import resolve_in_fe

        resolve_in_fe(diag)
    if args.json:
        print(json.dumps(diagnosis_dict(diag), indent=1))
    else:
        print(text_report(diag))
    written = []
    if args.out:
        files = write_diagnosis_outputs(diag, args.out, overwrite=args.overwrite, plots=plots_wanted(args))
        written += [Path(p).name for p in files.values()]
    target = args.write_model or (Path(args.out) / "model_revised.toml" if args.out and args.apply else None)
    if target is not None:
        modes_file = None if diag.model.is_fe else str(Path(args.model).resolve())
        write_model(diag.model, target, overwrite=args.overwrite, modes_file=modes_file,
                    comment=f"revised by tbi diagnose --apply from {args.model}: {diag.verdict()}")
        written.append(str(target))
    if written:
        print("written: " + ", ".join(written), file=sys.stderr)
    return 0


def register(subparsers, common: list) -> None:
    import argparse

    p = subparsers.add_parser("diagnose", help=HELP, description=DESCRIPTION, parents=common,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    add_common(p)
    p.add_argument("--apply", action="store_true", help="add the best accepted effect and repeat until none is left")
    p.add_argument("--effects", help="comma-separated candidate names (default: the whole catalogue)")
    p.add_argument("--max-rounds", type=int, default=4, help="rounds with --apply (default 4)")
    p.add_argument("--workers", type=int, default=None, help="processes for the candidate fits (default 2)")
    p.add_argument("--write-model", help="write the revised model file here")
    p.add_argument("--fe-update", action="store_true",
                   help="resolve the added stiffness / added-mass effects into the FE model's E / density "
                        "(tbi.update) and add that revision to the ledger (beam FE models)")
    p.add_argument("--plugin", action="append", metavar="FILE.py", help="import a file that registers user effects")
    p.set_defaults(func=run)
