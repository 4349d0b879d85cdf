"""The tbi command: run a scenario end to end, refuse to overwrite, clear scenario errors."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tbi.cli import EXIT_FAIL, main

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "ss25"

SMALL = """title = "small"
[bridge]
modes = "ss25.modes"
damping = 0.01
[trains]
names = ["HSLM-A1", "HSLM-A8"]
[speeds]
values_kmh = [300.0, 324.0]
[solver]
dt = 0.001
method = "exact"
[outputs]
points = ["midspan", 12.5]
[check]
track = "slab"
"""


@pytest.fixture
def scenario(tmp_path):
    shutil.copy(EXAMPLE / "ss25.modes", tmp_path / "ss25.modes")
    p = tmp_path / "small.toml"
    p.write_text(SMALL)
    return p


def test_run_writes_summary_table_and_plot(scenario, tmp_path, capsys):
    # HSLM-A1 at 324 km/h gives 6.2 m/s² > 5 m/s²: the check FAILs, so the exit code says so.
    assert main(["run", str(scenario), "-q"]) == EXIT_FAIL
    out = tmp_path / "out"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["check"]["limit_m_s2"] == 5.0
    env = summary["envelope"]["max_acceleration_m_s2"]
    assert len(env) == 2 and all(np.isfinite(env))
    assert summary["check"]["verdict"] in ("PASS", "FAIL")
    assert summary["check"]["governing"]["train"] in ("HSLM-A1", "HSLM-A8")
    rows = (out / "max_response.csv").read_text().splitlines()
    assert len(rows) == 1 + 2 * 2
    assert (out / "envelope.png").stat().st_size > 10_000
    # The summary agrees with a direct API call.
    import tbi

    b = tbi.Bridge.from_file(tmp_path / "ss25.modes", damping=0.01)
    r = tbi.simulate(b, tbi.trains.hslm_a(8), speed_kmh=324.0, outputs=["midspan", 12.5], method="exact")
    assert summary["per_train"]["HSLM-A8"]["max_acceleration_m_s2"][1] == pytest.approx(
        r.max_abs_acceleration().max(), rel=1e-12)
    verdict = capsys.readouterr().out
    assert verdict.startswith(summary["check"]["verdict"]) and "m/s²" in verdict


def test_run_refuses_to_overwrite(scenario, tmp_path, capsys):
    assert main(["run", str(scenario), "-q"]) == EXIT_FAIL
    before = (tmp_path / "out" / "summary.json").read_text()
    assert main(["run", str(scenario), "-q"]) == 1
    assert "refusing to overwrite" in capsys.readouterr().err
    assert (tmp_path / "out" / "summary.json").read_text() == before
    assert main(["run", str(scenario), "-q", "--overwrite"]) == EXIT_FAIL


def test_single_run_writes_history(scenario, tmp_path):
    scenario.write_text(SMALL.replace('names = ["HSLM-A1", "HSLM-A8"]', 'names = ["HSLM-A1"]')
                        .replace("values_kmh = [300.0, 324.0]", "values_kmh = [300.0]"))
    assert main(["run", str(scenario), "-q"]) == 0
    with np.load(tmp_path / "out" / "history.npz") as h:
        assert h["acceleration"].shape[1] == 2
        assert json.loads(str(h["summary_json"]))["speed_kmh"] == pytest.approx(300.0)
    assert (tmp_path / "out" / "history.png").exists()


@pytest.mark.parametrize("edit,fragment", [
    (("dt = 0.001", "dt = -1"), "line 10, field 'solver.dt': must be positive"),
    (("method = \"exact\"", "method = \"rk4\""), "field 'solver.method'"),
    (("[check]", "[chek]"), "unknown table [chek]"),
    (("damping = 0.01", "damping = 1.5"), "field 'bridge.damping'"),
    (("names = [\"HSLM-A1\", \"HSLM-A8\"]", "names = [\"ICE-9\"]"), "no catalogue train matches 'ICE-9'"),
    (("values_kmh = [300.0, 324.0]", "values_kmh = [300.0, -3]"), "field 'speeds.values_kmh'"),
    (("modes = \"ss25.modes\"", "modes = \"missing.modes\""), "field 'bridge.modes': mode file not found"),
    (("title = \"small\"", "title = \"small"), "not valid TOML"),
])
def test_scenario_errors_name_file_line_field(scenario, capsys, edit, fragment):
    assert edit[0] in SMALL
    scenario.write_text(SMALL.replace(edit[0], edit[1]))
    assert main(["run", str(scenario), "-q"]) == 1
    err = capsys.readouterr().err
    assert "small.toml" in err or "missing.modes" in err
    assert fragment in err, err


def test_help_and_info_and_trains():
    exe = [sys.executable, "-m", "tbi.cli"]
    out = subprocess.run(exe + ["--help"], capture_output=True, text=True, check=True).stdout
    assert "tbi run" in out and "scenario" in out
    out = subprocess.run(exe + ["info", str(EXAMPLE / "ss25.modes")], capture_output=True, text=True, check=True).stdout
    assert "6 modes" in out and "rail_left: rail" in out
    out = subprocess.run(exe + ["trains"], capture_output=True, text=True, check=True).stdout
    assert "HSLM-A10" in out and "RENFE-S100" in out
