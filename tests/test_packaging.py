"""What a wheel ships and a fresh install does: the bundled example, licences, metadata, and
an ``import tbi`` that does not load scipy."""

import os
import subprocess
import sys
import tomllib
from pathlib import Path

from tbi.cli import EXIT_ERROR, EXIT_OK, main

REPO = Path(__file__).resolve().parents[1]
PACKAGE = REPO / "python" / "tbi"


def test_the_bundled_example_is_the_repository_example():
    for name in ("scenario.toml", "ss25.modes"):
        assert (PACKAGE / "examples" / "ss25" / name).read_bytes() == (REPO / "examples" / "ss25" / name).read_bytes()


def test_tbi_example_copies_and_never_overwrites(tmp_path, capsys):
    target = tmp_path / "mine"
    assert main(["example", "ss25", str(target)]) == EXIT_OK
    assert (target / "scenario.toml").read_bytes() == (PACKAGE / "examples" / "ss25" / "scenario.toml").read_bytes()
    assert f"tbi run {target / 'scenario.toml'}" in capsys.readouterr().out
    (target / "scenario.toml").write_text("edited")
    assert main(["example", "ss25", str(target)]) == EXIT_ERROR
    assert "refusing to overwrite" in capsys.readouterr().err
    assert (target / "scenario.toml").read_text() == "edited"


def test_licences_and_metadata():
    assert "MIT License" in (REPO / "LICENSE-MIT").read_text()
    assert "Apache License" in (REPO / "LICENSE-APACHE").read_text()
    meta = tomllib.loads((REPO / "pyproject.toml").read_text())
    classifiers = meta["project"]["classifiers"]
    assert "License :: OSI Approved :: MIT License" in classifiers
    assert "License :: OSI Approved :: Apache Software License" in classifiers
    assert meta["tool"]["maturin"]["compatibility"] == "manylinux_2_28"
    assert any(d.startswith("threadpoolctl") for d in meta["project"]["dependencies"])


def _modules_after(code: str) -> set[str]:
    env = {**os.environ, "PYTHONPATH": str(REPO / "python")}
    out = subprocess.run([sys.executable, "-c", code + "\nimport sys\nprint(' '.join(sys.modules))"],
                         capture_output=True, text=True, env=env, check=True).stdout
    return set(out.split())


def test_import_tbi_and_version_do_not_import_scipy():
    assert not any(m == "scipy" or m.startswith("scipy.") for m in _modules_after("import tbi"))
    loaded = _modules_after("from tbi.cli import build_parser\nbuild_parser()")
    assert not any(m == "scipy" or m.startswith("scipy.") for m in loaded)


def test_blas_threads_are_capped_inside_small_problems(monkeypatch):
    import pytest
    from threadpoolctl import threadpool_info

    from tbi._threads import small_problem_threads

    with small_problem_threads():
        blas = [p for p in threadpool_info() if p["user_api"] == "blas"]
        assert all(p["num_threads"] == 1 for p in blas)
    monkeypatch.setenv("TBI_BLAS_THREADS", "zero")
    with pytest.raises(ValueError, match="TBI_BLAS_THREADS"):
        with small_problem_threads():
            pass
