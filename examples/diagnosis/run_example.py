"""The worked example of README.md: compare, see where it fails, diagnose, add, watch the error fall.

    OPENBLAS_NUM_THREADS=1 python examples/diagnosis/run_example.py [--out DIR]

The same as the two commands

    tbi compare  examples/diagnosis/model.toml examples/diagnosis/measured --out out/compare
    tbi diagnose examples/diagnosis/model.toml examples/diagnosis/measured --apply --fe-update --out out/diagnose

and it copies the pictures used by README.md into images/.
"""

import argparse
import shutil
from pathlib import Path

from tbi.compare import compare
from tbi.model import read_model, write_model
from tbi.compare.report import write_compare_outputs
from tbi.diagnose import diagnose
from tbi.diagnose.fe_resolution import resolve_in_fe
from tbi.diagnose.report import text_report, write_diagnosis_outputs
from tbi.measure import load_passages

HERE = Path(__file__).parent

if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(HERE / "out"))
    args = ap.parse_args()
    out = Path(args.out)
    model = read_model(HERE / "model.toml")
    passages = load_passages(HERE / "measured")

    cmp = compare(model, passages)
    print(cmp.report())
    write_compare_outputs(cmp, out / "compare", overwrite=True)

    diag = diagnose(model, passages, apply=True)
    resolve_in_fe(diag)  # the added mass found -> the decks' density in the FE model (tbi.update)
    print(text_report(diag, with_comparison=False))
    files = write_diagnosis_outputs(diag, out / "diagnose", overwrite=True)
    write_model(diag.model, out / "diagnose" / "model_revised.toml", overwrite=True,
                comment=f"revised by run_example.py: {diag.verdict()}")

    images = HERE / "images"
    images.mkdir(exist_ok=True)
    worst = max(cmp.error_by("passage").items(), key=lambda kv: kv[1])[0]
    n = len(diag.ledger.revisions) - 1
    for src, dst in ((out / "compare" / f"overlay_{worst}.png", "1_overlay_first.png"),
                     (out / "compare" / "spectra.png", "2_spectra_first.png"),
                     (out / "compare" / "error_per_sensor.png", "3_error_per_sensor_first.png"),
                     (out / "compare" / "error_vs_speed.png", "4_error_vs_speed_first.png"),
                     (out / "diagnose" / f"overlay_{worst}_rev{n}.png", "5_overlay_final.png"),
                     (out / "diagnose" / "ledger.png", "6_ledger.png")):
        if src.exists():
            shutil.copy(src, images / dst)
    print(f"pictures in {images}")
