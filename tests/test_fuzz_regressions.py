"""Regression tests of the bad inputs found by fuzzing tbi's readers (tests/data/fuzz/<case>/).

Each case folder holds the minimal input and its case.json (command, where it failed, what
happened). Every case must end in a named tbi error — never an abort, a panic, a hang, a raw
Python exception, a silent wrong result or a file written outside the output folder.
"""

from __future__ import annotations

import json
import multiprocessing
import shutil
import time
from pathlib import Path

import numpy as np
import pytest
import tbi
from tbi.cli import main
from time_limit import time_limit
from tbi.errors import (
    InputError,
    ModeFileError,
    ScenarioError,
    SimulationError,
    TbiError,
    TrainFileError,
)

FUZZ = Path(__file__).parent / "data" / "fuzz"


@pytest.fixture
def case(tmp_path):
    """A writable copy of a case folder: ``case("name")`` returns (folder, case.json)."""

    def copy(name: str) -> tuple[Path, dict]:
        folder = tmp_path / name
        shutil.copytree(FUZZ / name, folder)
        return folder, json.loads((folder / "case.json").read_text())

    return copy


def deadline(seconds: int):
    """Fails the test if the block runs longer than ``seconds`` (Python-level hangs only)."""
    return time_limit(seconds)


def _child(fn, conn):
    try:
        fn()
        conn.send(("returned", ""))
    except BaseException as e:
        conn.send((type(e).__name__, str(e)))


def run_in_child(fn, timeout_s: float) -> tuple[str, str, float]:
    """Runs ``fn`` in a forked child: (exception class name or "returned", message, seconds).

    A hang in C code cannot be interrupted in-process; the child is killed after ``timeout_s``.
    """
    ctx = multiprocessing.get_context("fork")
    parent, child = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_child, args=(fn, child), daemon=True)
    start = time.monotonic()
    proc.start()
    child.close()
    done = parent.poll(timeout_s)
    elapsed = time.monotonic() - start
    if not done:
        proc.kill()
    proc.join()
    if not done:
        pytest.fail(f"hang: no result after {timeout_s} s (exit code {proc.exitcode})")
    name, message = parent.recv()
    return name, message, elapsed


def run_cli(folder: Path, spec: dict, capsys, cwd: Path | None = None, monkeypatch=None) -> tuple[int, str]:
    argv = [a.replace("{D}", str(folder)) for a in spec["argv"]]
    if cwd is not None:
        monkeypatch.chdir(cwd)
    code = main(argv)
    return code, capsys.readouterr().err


# ---------------------------------------------------------------- native mode files (Rust)

@pytest.mark.parametrize("name, line, field", [
    ("native-mode-count-huge", 7, "modes count"),
    ("native-node-count-usize-max", 3, "nodes count"),
    ("native-set-count-huge", 20, "set count"),
])
def test_native_counts_beyond_the_file(case, name, line, field):
    folder, _ = case(name)
    with pytest.raises(ModeFileError) as err:
        tbi.io.read_modes(folder / "bridge.modes")
    e = err.value
    assert (e.line, e.field) == (line, field), str(e)
    assert e.file.endswith("bridge.modes") and "only" in str(e)


# ---------------------------------------------------------------- VBI and TLM train files

def test_vbi_train_huge_car_count(case):
    folder, _ = case("vbi-train-n-cars-huge")
    with pytest.raises(TrainFileError) as err:
        tbi.trains.load_vbi_train(folder / "train.toml")
    e = err.value
    assert e.line == 31 and "n_cars" in str(e) and "at most 1000" in str(e), str(e)


def test_train_file_huge_car_count(case):
    folder, _ = case("train-car-count-huge")
    with deadline(30), pytest.raises(TrainFileError) as err:
        tbi.trains.load_train(folder / "train.toml")
    e = err.value
    assert (e.line, e.field) == (13, "car[1].count"), str(e)


# ---------------------------------------------------------------- ABAQUS, ANSYS, UFF

def test_abaqus_label_beyond_int64(case):
    folder, _ = case("abaqus-deck-huge-label")
    with pytest.raises(ModeFileError) as err:
        tbi.io.read_abaqus_deck(folder / "beam.inp")
    e = err.value
    assert (e.line, e.field) == (5, "node label") and "64-bit" in str(e), str(e)
    with pytest.raises(ModeFileError):
        tbi.io.read_abaqus_dat(folder / "beam.dat", units="SI", deck=folder / "beam.inp")


def test_info_ansys_without_its_options(case, capsys):
    folder, spec = case("info-format-ansys")
    code, err = run_cli(folder, spec, capsys)
    assert code == 1
    assert "field 'format'" in err and "units, coordinates" in err and "Traceback" not in err, err


def test_read_names_missing_import_options(case):
    folder, _ = case("info-format-ansys")
    with pytest.raises(ModeFileError, match="units, coordinates"):
        tbi.io.read(folder / "prnsol_u.txt", format="ansys")
    with pytest.raises(ModeFileError, match="needs the import option.* units"):
        tbi.io.read(folder / "prnsol_u.txt", format="abaqus")


def test_uff_truncated_node_record(case):
    pytest.importorskip("pyuff")
    folder, _ = case("uff55-node-count-mismatch")
    with pytest.raises(ModeFileError) as err:
        tbi.io.read_uff(folder / "modes.uff", units="SI")
    assert err.value.field == "2411" and "cut short" in str(err.value), str(err.value)


def test_uff_zero_unit_factor(case):
    pytest.importorskip("pyuff")
    folder, _ = case("uff55-zero-unit-factor")
    with pytest.raises(ModeFileError) as err:
        tbi.io.read_uff(folder / "modes.uff", units="SI")
    e = err.value
    assert (e.line, e.field) == (4, "164 length") and "positive" in str(e), str(e)


# ---------------------------------------------------------------- measured passages

def _read_corrupt_archive():
    tbi.measure.read_hdf5(FUZZ / "hdf5-corrupt-hang" / "passages.h5")


def test_corrupt_hdf5_fails_fast():
    pytest.importorskip("h5py")
    name, message, elapsed = run_in_child(_read_corrupt_archive, timeout_s=60)
    assert name == "InputError" and "corrupt HDF5" in message, (name, message)
    # The reader gives up after 1 s; the rest is fork and process start-up under load.
    assert elapsed < 5.0, elapsed


def test_passage_data_is_a_folder(case):
    folder, _ = case("passage-data-is-directory")
    (folder / "x.csv").mkdir()
    with pytest.raises(InputError) as err:
        tbi.measure.read_passage(folder / "daq_export.toml")
    assert err.value.file.endswith("x.csv") and "cannot read" in str(err.value), str(err.value)


def test_passage_time_typo(case):
    folder, _ = case("passage-time-typo")
    with pytest.raises(InputError) as err:
        tbi.measure.read_passage(folder / "daq_export.toml")
    e = err.value
    assert (e.line, e.field) == (303, "time_s") and "gap" in str(e), str(e)


def test_passage_id_cannot_escape_the_output_folder(case, capsys):
    folder, spec = case("compare-id-path-traversal")
    code, err = run_cli(folder, spec, capsys)
    assert code == 1 and "P01.toml, line 2, field 'id'" in err and "path separator" in err, err
    for rel in spec["absent"]:
        assert not (folder / rel).exists(), rel
    assert not list(folder.parent.rglob("escaped*"))


@pytest.mark.parametrize("bad", ["../x", "a/b", "..", ".hidden", "a\\b", "tab\there"])
def test_unsafe_ids_are_refused_everywhere(bad, tmp_path):
    from tbi.measure import Passage, Sensor, TrainInfo, write_passage

    sensor = Sensor(id="A1", quantity="acceleration", direction="+Z", x_m=1.0)
    train = TrainInfo(name="T", speed_kmh=100.0)
    with pytest.raises(ValueError, match="passage id"):
        Passage(id=bad, fs_hz=100.0, data=np.zeros((4, 1)), sensors=(sensor,), train=train)
    with pytest.raises(ValueError, match="sensor id"):
        Sensor(id=bad, quantity="acceleration", direction="+Z", x_m=1.0)
    good = Passage(id="ok", fs_hz=100.0, data=np.zeros((4, 1)), sensors=(sensor,), train=train)
    good.id = bad  # a passage mutated after construction is still refused by the writer
    with pytest.raises(InputError, match="passage id"):
        write_passage(good, tmp_path / "out")
    assert not any(tmp_path.rglob("*.toml"))


# ---------------------------------------------------------------- run limits (core, via Python)

def _simulate(folder: Path):
    p = json.loads((folder / "params.json").read_text())
    bridge = tbi.Bridge.from_file(folder / "bridge.modes")
    train = tbi.trains.from_axles("fuzz", p.pop("positions"), p.pop("loads"))
    outputs = p.pop("outputs")
    return tbi.simulate(bridge, train, outputs=outputs, **{k: v for k, v in p.items() if v is not None})


def test_simulate_tiny_dt_is_refused_before_any_step(case):
    folder, _ = case("simulate-dt-tiny")
    start = time.monotonic()
    with pytest.raises(ScenarioError) as err:
        _simulate(folder)
    assert time.monotonic() - start < 30
    e = err.value
    assert e.field == "dt" and "steps" in str(e) and "GiB" in str(e), str(e)
    assert "TBI_ALLOW_LARGE_RUNS" in str(e)


def test_simulate_absurd_speed_is_refused(case):
    folder, _ = case("simulate-speed-absurd")
    with pytest.raises(ScenarioError) as err:
        _simulate(folder)
    assert err.value.field == "dt" and "between two steps" in str(err.value), str(err.value)


def test_run_absurd_speed_does_not_pass(case, capsys):
    folder, spec = case("run-speed-absurd-pass")
    code, err = run_cli(folder, spec, capsys)
    assert code == 1 and "between two steps" in err, err
    assert not (folder / spec["nonzero_summary"]).exists()


def test_absurd_speed_with_a_fine_step_is_refused(case):
    folder, _ = case("simulate-speed-absurd")
    p = json.loads((folder / "params.json").read_text())
    p["dt"] = 1e-9
    p["tail_s"] = 0.0
    (folder / "params.json").write_text(json.dumps(p))
    with pytest.raises(ScenarioError) as err:
        _simulate(folder)
    assert err.value.field == "speed" and "km/h" in str(err.value), str(err.value)


# ---------------------------------------------------------------- binding guard

@pytest.mark.parametrize("detached", [False, True])
def test_a_panic_in_a_binding_entry_is_an_exception(detached):
    from tbi import _core

    with pytest.raises(SimulationError, match="internal error in tbi-core.*deliberate panic"):
        _core._panic_inside_guard(detached)
    # The interpreter is still usable afterwards.
    assert tbi.io.read_modes is not None


# ---------------------------------------------------------------- scenario and sweep files

def test_scenario_ansys_without_units(case):
    from tbi.scenario import load_scenario

    folder, _ = case("scenario-ansys-without-units")
    with pytest.raises(InputError, match="units"):
        load_scenario(folder / "scenario.toml").bridges[0].load()


@pytest.mark.parametrize("name, field", [
    ("scenario-files-not-strings", "files"),
    ("scenario-modes-not-a-string", "modes"),
    ("scenario-speed-inf", "values_kmh"),
])
def test_scenario_wrong_types(case, name, field):
    from tbi.scenario import load_scenario

    folder, _ = case(name)
    with pytest.raises(ScenarioError) as err:
        load_scenario(folder / "scenario.toml")
    e = err.value
    assert e.file and e.file.endswith("scenario.toml") and e.line is not None and field in (e.field or ""), str(e)


def test_scenario_not_utf8(case):
    from tbi.scenario import load_scenario

    folder, _ = case("scenario-not-utf8")
    with pytest.raises(ScenarioError) as err:
        load_scenario(folder / "scenario.toml")
    assert err.value.file.endswith("scenario.toml") and "UTF-8" in str(err.value)


def test_sweep_not_utf8(case):
    from tbi.sweep.config import load_sweep_config

    folder, _ = case("sweep-not-utf8")
    with pytest.raises(TbiError) as err:
        load_sweep_config(folder / "sweep.toml")
    assert err.value.file.endswith("sweep.toml") and "UTF-8" in str(err.value)


def test_scenario_import_paths_are_relative_to_the_scenario(case, capsys, monkeypatch, tmp_path):
    folder, spec = case("scenario-import-paths-from-cwd")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    code, err = run_cli(folder, spec, capsys, cwd=elsewhere, monkeypatch=monkeypatch)
    assert spec["expect_message_not"] not in err, (code, err)
