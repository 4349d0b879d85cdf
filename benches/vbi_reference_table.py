"""tbi's modal VBI engine against the direct all-DOF reference (tests/reference/direct_vbi.py) on
the bundled 25 m span: HSLM-A1 at 324 km/h, HSLM-A4 at 378 km/h, RENFE-S102 at 236 km/h (smooth
rails) and HSLM-A4 on an irregular profile. Prints one table row per case and quantity, and the
convergence of the deviations as modes are added.

    python benches/vbi_reference_table.py                       # tbi's default VBI options
    python benches/vbi_reference_table.py --option kinematics=seed002   # extra tbi.simulate options
    python benches/vbi_reference_table.py --bands 30 60 120 240 480 --cases A4

The numbers and their definitions: tests/reference/vbi_cases.py; the tests that hold them:
tests/test_vbi_direct_reference.py; the reference's proofs: docs/vbi-coupling.md §4.
"""

from __future__ import annotations

import argparse
import ast
import sys
import tempfile
import time
from dataclasses import asdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from reference.vbi_cases import CASES, IRREGULAR_CASE, run_reference, run_tbi  # noqa: E402

QUANTITIES = {
    "acc_max": ("max deck a, 30 Hz [m/s²]", 1.0),
    "acc_quarter": ("a at L/4, 30 Hz [m/s²]", 1.0),
    "acc_mid": ("a at L/2, 30 Hz [m/s²]", 1.0),
    "w_quarter": ("w at L/4 [mm]", 1e3),
    "w_mid": ("w at L/2 [mm]", 1e3),
    "dyn_contact": ("dyn. contact force, wheelset 1, 30 Hz [kN]", 1e-3),
    "dyn_contact_unfiltered": ("the same unfiltered (information) [kN]", 1e-3),
}


def parse_option(text: str):
    name, _, value = text.partition("=")
    try:
        return name, ast.literal_eval(value)
    except (ValueError, SyntaxError):
        return name, value


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--option", action="append", default=[], help="tbi.simulate option name=value")
    ap.add_argument("--max-frequency", type=float, default=200.0, help="modes up to this [Hz] (default 200)")
    ap.add_argument("--bands", type=float, nargs="*", default=[30, 60, 120, 240, 480],
                    help="mode bands [Hz] of the convergence table (empty: skip)")
    ap.add_argument("--cases", nargs="*", default=None, help="substrings of the case labels to run")
    ap.add_argument("--no-irregular", action="store_true")
    args = ap.parse_args()
    options = dict(parse_option(o) for o in args.option)
    cases = list(CASES) + ([] if args.no_irregular else [IRREGULAR_CASE])
    if args.cases:
        cases = [c for c in cases if any(s in c.label for s in args.cases)]
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        print(f"tbi options: {options or 'defaults'}; tbi modes ≤ {args.max_frequency:g} Hz; dt = 0.5 ms\n")
        print("| case | quantity | reference | tbi | tbi − ref |")
        print("| --- | --- | --- | --- | --- |")
        refs = {}
        for case in cases:
            t0 = time.perf_counter()
            ref = run_reference(case, workdir=work)
            t_ref = time.perf_counter() - t0
            refs[case.label] = ref
            mine = run_tbi(case, max_frequency_hz=args.max_frequency, workdir=work, **options)
            rel = mine.relative_to(ref)
            for key, (label, scale) in QUANTITIES.items():
                print(f"| {case.label} | {label} | {asdict(ref)[key] * scale:.4f} | {asdict(mine)[key] * scale:.4f} "
                      f"| {rel[key] * 100:+.2f} % |")
            print(f"| {case.label} | reference run time [s] | {t_ref:.1f} | | |", flush=True)
        if args.bands:
            print("\nConvergence in modes (tbi − reference, %): max deck a / w at L/2 / dynamic contact force")
            print("| case | " + " | ".join(f"≤ {b:g} Hz" for b in args.bands) + " |")
            print("| --- |" + " --- |" * len(args.bands))
            for case in cases:
                cells = []
                for band in args.bands:
                    rel = run_tbi(case, max_frequency_hz=band, workdir=work, **options).relative_to(refs[case.label])
                    cells.append(f"{rel['acc_max'] * 100:+.2f} / {rel['w_mid'] * 100:+.2f} / "
                                 f"{rel['dyn_contact'] * 100:+.1f}")
                print(f"| {case.label} | " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
