"""The package layering of pyproject.toml's [tool.importlinter] contracts holds (import-linter)."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "pyproject.toml"


def _lint(python_dir: Path, config: Path) -> subprocess.CompletedProcess:
    """lint-imports on the `tbi` package found in ``python_dir`` (its own process: a clean sys.path)."""
    env = {**os.environ, "PYTHONPATH": str(python_dir)}
    code = ("import sys; from importlinter.cli import lint_imports; "
            f"sys.exit(lint_imports(config_filename={str(config)!r}, no_cache=True, no_logo=True))")
    return subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300, check=False)


def test_import_contracts_are_kept():
    run = _lint(ROOT / "python", CONFIG)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "0 broken" in run.stdout


def test_an_upward_import_breaks_a_contract(tmp_path):
    # The same sources with one import from the model layer up into the diagnosis.
    shutil.copytree(ROOT / "python" / "tbi", tmp_path / "tbi", ignore=shutil.ignore_patterns("*.so", "__pycache__"))
    registry = tmp_path / "tbi" / "model" / "registry.py"
    registry.write_text(registry.read_text() + "\nfrom ..diagnose import catalogue  # noqa\n")
    shutil.copy(CONFIG, tmp_path / "pyproject.toml")
    run = _lint(tmp_path, tmp_path / "pyproject.toml")
    assert run.returncode != 0 and "BROKEN" in run.stdout, run.stdout + run.stderr
    assert "tbi.model.registry -> tbi.diagnose.catalogue" in run.stdout


def test_a_vbi_import_of_the_sweep_breaks_the_engine_stack(tmp_path):
    # The cycle simulate <-> vbi <-> sweep closed again by a function-local import, as it once was.
    shutil.copytree(ROOT / "python" / "tbi", tmp_path / "tbi", ignore=shutil.ignore_patterns("*.so", "__pycache__"))
    vbi = tmp_path / "tbi" / "vbi.py"
    vbi.write_text(vbi.read_text() + "\n\ndef _late():\n    from .sweep import SpeedSweep  # noqa\n")
    shutil.copy(CONFIG, tmp_path / "pyproject.toml")
    run = _lint(tmp_path, tmp_path / "pyproject.toml")
    assert run.returncode != 0 and "BROKEN" in run.stdout, run.stdout + run.stderr
    assert "tbi.vbi -> tbi.sweep" in run.stdout
