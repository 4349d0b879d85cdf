"""`tbi run` and `tbi sweep` never replace each other's results without --overwrite, and names
taken from input files never put a result outside the results folder."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from tbi.cli import main

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "ss25"

TRAIN = """format_version = 1
name = "{name}"

[[car]]
name = "car"
length_m = 20.0
axle_positions_m = [2.5, 17.5]
axle_loads_kn = [150, 150]
"""


@pytest.fixture
def scenario(tmp_path):
    """The bundled example cut to one train at three speeds (a fraction of a second)."""
    shutil.copy(EXAMPLE / "ss25.modes", tmp_path)
    text = (EXAMPLE / "scenario.toml").read_text()
    text = text.replace('names = ["HSLM-A*"]', 'names = ["HSLM-A1"]').replace("stop_kmh = 450.0", "stop_kmh = 151.2")
    path = tmp_path / "scenario.toml"
    path.write_text(text)
    return path


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_sweep_refuses_a_folder_of_run_results(scenario, capsys):
    out = scenario.parent / "out"
    assert main(["run", str(scenario), "--out", str(out), "-q"]) == 0
    before = _snapshot(out)
    capsys.readouterr()
    assert main(["sweep", str(scenario), "--out", str(out)]) != 0
    err = capsys.readouterr().err
    assert "not a sweep's" in err and "summary.json" in err and "--overwrite" in err, err
    assert _snapshot(out) == before
    assert main(["sweep", str(scenario), "--out", str(out), "--overwrite"]) == 0
    assert (out / "manifest.json").exists()


def test_run_refuses_a_folder_of_sweep_results(scenario, capsys):
    out = scenario.parent / "out"
    assert main(["sweep", str(scenario), "--out", str(out)]) == 0
    before = _snapshot(out)
    capsys.readouterr()
    assert main(["run", str(scenario), "--out", str(out), "-q"]) != 0
    assert "refusing to overwrite" in capsys.readouterr().err
    assert _snapshot(out) == before


def test_run_refuses_an_unfinished_sweep(scenario, capsys):
    # An interrupted sweep has its manifest and some records but no report yet.
    out = scenario.parent / "out"
    assert main(["sweep", str(scenario), "--out", str(out)]) == 0
    for p in out.iterdir():
        if p.name not in ("manifest.json", "records"):
            shutil.rmtree(p) if p.is_dir() else p.unlink()
    before = _snapshot(out)
    capsys.readouterr()
    assert main(["run", str(scenario), "--out", str(out), "-q"]) != 0
    assert "manifest.json" in capsys.readouterr().err
    assert _snapshot(out) == before


@pytest.mark.parametrize("command", ["run", "sweep"])
def test_a_train_name_cannot_put_results_outside_the_folder(scenario, command, capsys):
    root = scenario.parent
    (root / "train.toml").write_text(TRAIN.format(name="../../escaped/x"))
    text = scenario.read_text().replace('names = ["HSLM-A1"]', 'files = ["train.toml"]')
    scenario.write_text(text)
    out = root / "deep" / "out"
    code = main([command, str(scenario), "--out", str(out), "-q"] if command == "run" else
                [command, str(scenario), "--out", str(out)])
    assert code == 0, capsys.readouterr().err
    outside = [p for p in root.rglob("*") if p.is_file() and out not in p.parents
               and p.name not in ("ss25.modes", "scenario.toml", "train.toml")]
    assert outside == []
    assert not (root / "escaped").exists()
