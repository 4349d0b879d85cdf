"""One contract for every ``tbi`` command: global options before or after the command, --json
everywhere, exit code 3 on a FAIL check, 130 on Ctrl-C without a traceback, one-line errors
naming file/line/field, progress lines with ETA when stderr is not a terminal, and results
written without matplotlib (the plots skipped with one warning)."""

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tbi.cli import EXIT_ERROR, EXIT_FAIL, EXIT_INTERRUPTED, EXIT_OK, build_parser, main

REPO = Path(__file__).resolve().parents[1]
EXAMPLE = REPO / "examples" / "ss25"
PYTHON = str(REPO / "python")

SCENARIO = """title = "contract"
[bridge]
modes = "ss25.modes"
damping = 0.01
[trains]
names = ["HSLM-A1"]
[speeds]
values_kmh = [{speeds}]
[solver]
dt = 0.001
method = "exact"
[outputs]
points = ["midspan"]
[check]
track = "slab"
"""

#: A sys.meta_path finder that makes every matplotlib import fail, as on a plain `pip install tbi`.
HIDE_MATPLOTLIB = """
import sys
class _NoMatplotlib:
    def find_spec(self, name, path=None, target=None):
        if name == "matplotlib" or name.startswith("matplotlib."):
            raise ImportError(f"No module named {name!r}", name=name)
        return None
sys.meta_path.insert(0, _NoMatplotlib())
"""


def scenario(tmp_path: Path, speeds: str) -> Path:
    shutil.copy(EXAMPLE / "ss25.modes", tmp_path / "ss25.modes")
    path = tmp_path / "scenario.toml"
    path.write_text(SCENARIO.format(speeds=speeds))
    return path


def env() -> dict:
    return {**os.environ, "PYTHONPATH": PYTHON, "OPENBLAS_NUM_THREADS": "1"}


def run_cli(args: list[str], prelude: str = "", **kw) -> subprocess.CompletedProcess:
    code = prelude + "\nimport sys\nfrom tbi.cli import main\nsys.exit(main(sys.argv[1:]))\n"
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, env=env(), **kw)


# ---------------------------------------------------------------- options and JSON

@pytest.mark.parametrize("argv", [["-q", "--json", "trains"], ["trains", "-q", "--json"], ["--json", "trains", "-v"]])
def test_global_options_before_or_after_the_command(argv, capsys):
    assert main(argv) == EXIT_OK
    rows = json.loads(capsys.readouterr().out)
    assert any(r["name"] == "HSLM-A1" and r["n_axles"] == 50 for r in rows)


def test_every_command_takes_the_global_options():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    for name, p in sub.choices.items():
        options = {s for a in p._actions for s in a.option_strings}
        assert {"--json", "-v", "--verbose", "-q", "--quiet"} <= options, name


def test_json_of_run_info_and_example(tmp_path, capsys):
    path = scenario(tmp_path, "150.0")
    assert main(["--json", "run", str(path)]) == EXIT_OK
    summary = json.loads(capsys.readouterr().out)
    assert summary["check"]["verdict"] == "PASS"
    assert summary["output_xy_m"] == [[12.5, 0.0]]
    assert main(["info", str(EXAMPLE / "ss25.modes"), "--json"]) == EXIT_OK
    info = json.loads(capsys.readouterr().out)
    assert info["n_modes"] == 6 and any(s["name"] == "rail_left" for s in info["sets"])
    assert main(["example", "ss25", str(tmp_path / "ex"), "--json"]) == EXIT_OK
    assert json.loads(capsys.readouterr().out)["files"] == ["scenario.toml", "ss25.modes"]


def test_sweep_json_and_exit_code(tmp_path, capsys):
    path = scenario(tmp_path, "150.0, 324.0")
    assert main(["sweep", str(path), "--json", "--out", str(tmp_path / "sw")]) == EXIT_FAIL
    out = json.loads(capsys.readouterr().out)
    assert out["checks"]["ss25"]["verdict"] == "FAIL" and out["runs"]["total"] == 2


# ---------------------------------------------------------------- exit codes

def test_exit_code_says_pass_or_fail(tmp_path, capsys):
    # HSLM-A1 on the 25 m span: 1.5 m/s² at 150 km/h, 6.2 m/s² at its resonance 324 km/h (slab: 5 m/s²).
    assert main(["run", str(scenario(tmp_path, "150.0")), "-q", "--out", str(tmp_path / "a")]) == EXIT_OK
    assert capsys.readouterr().out.startswith("PASS")
    assert main(["run", str(scenario(tmp_path, "324.0")), "-q", "--out", str(tmp_path / "b")]) == EXIT_FAIL
    assert capsys.readouterr().out.startswith("FAIL")
    assert (tmp_path / "b" / "summary.json").exists()  # FAIL is a result: everything is written


def test_the_exit_codes_are_documented():
    text = build_parser().description
    assert "3 a check FAILed" in text and "130 interrupted" in text


# ---------------------------------------------------------------- errors

def test_errors_are_one_line_with_file_and_field(tmp_path):
    path = scenario(tmp_path, "150.0")
    cases = [
        (["run", str(tmp_path)], f"{tmp_path}: cannot read the file"),
        (["run", str(tmp_path / "nothere.toml")], "nothere.toml: cannot read the file"),
        (["info", str(tmp_path / "missing.modes")], "missing.modes: no such file"),
        (["info", str(tmp_path)], "a folder, not a mode file"),
    ]
    path.write_text(SCENARIO.format(speeds="150.0").replace('"ss25.modes"', '"ss26.modes"'))
    cases.append((["run", str(path)], "line 3, field 'bridge.modes': mode file not found"))
    for argv, fragment in cases:
        r = run_cli(argv)
        assert r.returncode == EXIT_ERROR, (argv, r.stderr)
        assert "Traceback" not in r.stderr and "os error" not in r.stderr
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and fragment in lines[0], (argv, r.stderr)


# ---------------------------------------------------------------- without matplotlib

def test_run_and_sweep_without_matplotlib_write_results_and_warn_once(tmp_path):
    path = scenario(tmp_path, "150.0, 324.0")
    r = run_cli(["run", str(path), "-q"], prelude=HIDE_MATPLOTLIB)
    assert r.returncode == EXIT_FAIL, r.stderr
    assert "Traceback" not in r.stderr
    assert r.stderr.count("plots skipped: matplotlib is not installed") == 1
    assert r.stdout.startswith("FAIL: max deck acceleration")
    out = tmp_path / "out"
    assert sorted(p.name for p in out.iterdir()) == ["max_response.csv", "summary.json"]
    assert json.loads((out / "summary.json").read_text())["files"] == {"summary": "summary.json",
                                                                       "table": "max_response.csv"}
    r = run_cli(["sweep", str(path), "-q", "--out", str(tmp_path / "sw")], prelude=HIDE_MATPLOTLIB)
    assert r.returncode == EXIT_FAIL, r.stderr
    assert "Traceback" not in r.stderr and r.stderr.count("plots skipped") == 1
    written = {p.name for p in (tmp_path / "sw").iterdir()}
    assert {"verdicts.csv", "verdicts.json", "report.md", "summary.json", "max_response.csv"} <= written
    assert "plots" not in written
    assert "Plots not drawn" in (tmp_path / "sw" / "report.md").read_text()


def test_a_plot_without_matplotlib_is_a_clear_error(tmp_path):
    code = HIDE_MATPLOTLIB + """
import tbi, tbi.plot
from tbi._plotting import PlotDependencyError
b = tbi.Bridge.from_file(sys.argv[1], damping=0.01)
r = tbi.simulate(b, tbi.trains.hslm_a(1), speed_kmh=200.0, outputs="midspan")
try:
    tbi.plot.history(r)
except PlotDependencyError as e:
    assert isinstance(e, ImportError) and "pip install 'tbi[plot]'" in str(e)
    print("ok")
"""
    r = subprocess.run([sys.executable, "-c", code, str(EXAMPLE / "ss25.modes")], capture_output=True, text=True,
                       env=env())
    assert r.stdout.strip() == "ok", r.stderr


# ---------------------------------------------------------------- Ctrl-C and progress

def test_ctrl_c_on_run_exits_130_with_one_line_and_nothing_written(tmp_path):
    # 10 trains × 3061 speeds: about a minute of work, interrupted after its first progress line.
    shutil.copy(EXAMPLE / "ss25.modes", tmp_path / "ss25.modes")
    text = (EXAMPLE / "scenario.toml").read_text().replace("step_kmh = 3.6", "step_kmh = 0.1")
    path = tmp_path / "long.toml"
    path.write_text(text)
    proc = subprocess.Popen([sys.executable, "-m", "tbi.cli", "run", str(path)], stderr=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True, env=env())
    lines = []
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        line = proc.stderr.readline()
        if not line:
            break
        lines.append(line)
        if "ETA" in line:  # a progress line, written although stderr is a pipe
            break
    assert any("ETA" in ln for ln in lines), "".join(lines)
    assert "sweep: " in lines[-1] and "%" in lines[-1]
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == EXIT_INTERRUPTED
    assert "Traceback" not in err and "KeyboardInterrupt" not in err
    tail = [ln for ln in err.strip().splitlines() if not ln.startswith("sweep: ")]
    assert tail == [f"tbi run: interrupted before any result was written ({tmp_path / 'out'} unchanged)"]
    assert not (tmp_path / "out").exists()
    assert out == ""


def test_progress_lines_are_rate_limited_with_eta():
    import io

    from tbi._progress import Progress

    stream = io.StringIO()
    bar = Progress(200, desc="sweep", stream=stream, interval_s=3600.0, step=0.1)
    for _ in range(200):
        bar.update()
    bar.close()
    lines = stream.getvalue().splitlines()
    assert len(lines) == 10  # every 10 % (the time limit is never reached)
    assert lines[0].startswith("sweep: 20/200 runs (10 %)") and "ETA" in lines[0]
    assert lines[-1].startswith("sweep: 200/200 runs (100 %)") and "ETA" not in lines[-1]
    stream = io.StringIO()
    bar = Progress(1000, stream=stream, interval_s=0.0, step=1.0)
    for _ in range(3):
        bar.update()
    assert len(stream.getvalue().splitlines()) == 3  # the time limit alone (0 s here) writes a line


def test_progress_uses_tqdm_auto_in_a_notebook_kernel(monkeypatch):
    import io

    pytest.importorskip("tqdm")
    from tbi._progress import Progress

    monkeypatch.setitem(sys.modules, "ipykernel", type(sys)("ipykernel"))
    bar = Progress(5, stream=io.StringIO())
    import tqdm.auto

    assert isinstance(bar._bar, tqdm.auto.tqdm)
    bar.close()
