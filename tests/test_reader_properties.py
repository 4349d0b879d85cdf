"""Property tests of every file reader: a mutated valid file reads, or fails with a tbi error.

Each reader gets a valid seed file (shipped with the repository or written here) and Hypothesis
mutates its bytes: flips, deletions, insertions, duplicated ranges, and numbers replaced by
extreme values (0, -1, 1e308, nan, 2**63, ...). The property: the reader returns, or raises a
`tbi.errors.TbiError` subclass; any other exception (KeyError, UnicodeDecodeError, a
pyo3 PanicException, MemoryError, ...) or a run longer than the per-input limit is a failure.

Budgets: derandomized and small by default (CI, reproducible); `TBI_FUZZ_EXAMPLES=N` runs N
inputs per reader with a random seed (`scripts/fuzz.sh`, long campaigns).
"""

from __future__ import annotations

import datetime as dt
import os
import re
from pathlib import Path

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from tbi.errors import TbiError  # noqa: E402
from time_limit import time_limit  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data"

_CAMPAIGN = int(os.environ.get("TBI_FUZZ_EXAMPLES", "0"))
# Per input: generous (a hang guard, not a speed test); a Python-level loop is interrupted.
INPUT_LIMIT_S = int(os.environ.get("TBI_FUZZ_INPUT_LIMIT_S", "20"))

BUDGET = settings(
    max_examples=_CAMPAIGN or 25,
    derandomize=not _CAMPAIGN,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture,
                           HealthCheck.data_too_large],
)

EXTREMES = [b"0", b"-1", b"-0", b"1e308", b"-1e308", b"1e-320", b"nan", b"inf", b"-inf", b"9223372036854775808",
            b"18446744073709551616", b"4294967296", b"1000000000", b"99999999999999999999", b"0.0", b"1e9", b"",
            b"\"\"", b"[]", b"{}", b"true"]
_NUMBER = re.compile(rb"-?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?")


@st.composite
def mutations(draw, seed: bytes):
    """``seed`` with 1–4 random edits."""
    data = bytearray(seed)
    for _ in range(draw(st.integers(1, 4))):
        kind = draw(st.sampled_from(["number", "number", "flip", "delete", "insert", "duplicate", "truncate"]))
        n = len(data)
        if kind == "number" and (numbers := list(_NUMBER.finditer(bytes(data)))):
            m = draw(st.sampled_from(numbers))
            data[m.start():m.end()] = draw(st.sampled_from(EXTREMES))
        elif kind == "flip" and n:
            i = draw(st.integers(0, n - 1))
            data[i] = draw(st.integers(0, 255))
        elif kind == "delete" and n:
            i = draw(st.integers(0, n - 1))
            del data[i:i + draw(st.integers(1, 64))]
        elif kind == "insert":
            i = draw(st.integers(0, n))
            data[i:i] = draw(st.binary(min_size=1, max_size=16))
        elif kind == "duplicate" and n:
            i = draw(st.integers(0, n - 1))
            data[i:i] = data[i:i + draw(st.integers(1, 256))]
        elif kind == "truncate" and n:
            del data[draw(st.integers(0, n - 1)):]
    return bytes(data)


def input_limit(seconds: int = INPUT_LIMIT_S):
    return time_limit(seconds, "hang: still reading")


def only_tbi_errors(read) -> None:
    """Runs ``read()``; passes on success or a TbiError, re-raises anything else."""
    with input_limit():
        try:
            read()
        except TbiError:
            pass


def reader_property(seed_files, target: str, read):
    """A property test: ``seed_files`` (name -> bytes) are written to a fresh folder, the file
    ``target`` is replaced by a mutation of its seed, and ``read(folder / target)`` must pass
    ``only_tbi_errors``."""

    @BUDGET
    @given(data=st.data())
    def prop(tmp_path_factory, data):
        seeds = seed_files()
        folder = tmp_path_factory.mktemp("fuzz")
        for name, content in seeds.items():
            (folder / name).write_bytes(content)
        (folder / target).write_bytes(data.draw(mutations(seeds[target]), label=target))
        only_tbi_errors(lambda: read(folder / target))

    return prop


def _files(*paths: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in paths}


# ------------------------------------------------------------------ seeds

def _ss25():
    ex = ROOT / "examples" / "ss25"
    return _files(ex / "scenario.toml", ex / "ss25.modes")


_SWEEP = b"""title = "property test"
[bridge]
modes = "ss25.modes"
damping = 0.01
[trains]
names = ["HSLM-A1", "HSLM-A2"]
[speeds]
start_kmh = 144.0
stop_kmh = 160.0
step_kmh = 4.0
[solver]
dt = 0.002
method = "exact"
[outputs]
points = ["deck_axis"]
[results]
dir = "out"
"""

_TRAIN = b"""format_version = 1
name = "Two-car test train"
source = "property test"

[[car]]
name = "motor car"
length_m = 22.8
axle_positions_m = [2.3, 4.8, 18.0, 20.5]
axle_loads_kn = [140, 140, 135, 135]

[[car]]
name = "trailer"
count = 3
length_m = 22.8
axle_positions_m = [2.3, 4.8, 18.0, 20.5]
mass_kg = 48000.0
"""

_PROFILE = b"# measured profile\nx_m,z_left_m,z_right_m\n0.0,0.001,-0.001\n0.5,0.0012,-0.0008\n1.0,0.0009,-0.0011\n" \
           b"1.5,0.0011,-0.0009\n2.0,0.001,-0.001\n"


def _passage_files():
    d = ROOT / "examples" / "diagnosis" / "measured"
    return _files(d / "P01.toml", d / "P01.csv")


def _uff_modes():
    from tbi.io import read_modes, write_uff

    path = Path(os.environ.get("TMPDIR", "/tmp")) / f"tbi-prop-{os.getpid()}.uff"
    write_uff(path, read_modes(ROOT / "examples" / "ss25" / "ss25.modes"), units="SI", missing="zero")
    try:
        return {"modes.uff": path.read_bytes()}
    finally:
        path.unlink()


def _passage_archive():
    pytest.importorskip("h5py")
    from tbi.measure import Passage, Sensor, TrainInfo, write_hdf5

    path = Path(os.environ.get("TMPDIR", "/tmp")) / f"tbi-prop-{os.getpid()}.h5"
    sensors = (Sensor("A1", "acceleration", "+Z", 10.0, 0.0, "m/s^2"), Sensor("D1", "displacement", "+Z", 12.5, 0.0, "mm"))
    p = Passage("P1", 200.0, np.random.default_rng(2).standard_normal((64, 2)), sensors,
                TrainInfo("ICE", 200.0, "+X", 0.05), t0_utc=dt.datetime(2024, 1, 1, tzinfo=dt.timezone.utc))
    write_hdf5(path, [p], overwrite=True)
    try:
        return {"a.h5": path.read_bytes()}
    finally:
        path.unlink()


def _uff_channels():
    pytest.importorskip("pyuff")
    from tbi.measure.uff58 import write_uff_channels

    path = Path(os.environ.get("TMPDIR", "/tmp")) / f"tbi-prop-{os.getpid()}.uff"
    write_uff_channels(path, ["A1", "A2"], np.random.default_rng(4).standard_normal((32, 2)), 100.0, overwrite=True,
                       quantities=["acceleration"] * 2, units=["m/s^2"] * 2, directions=["+Z"] * 2)
    try:
        return {"ch.uff": path.read_bytes()}
    finally:
        path.unlink()


# ------------------------------------------------------------------ one property per reader

def _scenario(path):
    from tbi.scenario import load_scenario

    sc = load_scenario(path)
    for b in sc.bridges:
        b.load()


test_scenario = reader_property(_ss25, "scenario.toml", _scenario)


def _sweep(path):
    from tbi.sweep.config import load_sweep_config
    from tbi.sweep.runner import make_plan

    make_plan(load_sweep_config(path))


test_sweep_config = reader_property(lambda: {**_ss25(), "sweep.toml": _SWEEP}, "sweep.toml", _sweep)


def _native_modes(path):
    from tbi.io import read_modes

    read_modes(path)


test_native_mode_file = reader_property(_ss25, "ss25.modes", _native_modes)


def _model(path):
    from tbi.model.file import read_model

    read_model(path)


test_model_file = reader_property(lambda: _files(ROOT / "examples" / "diagnosis" / "model.toml"), "model.toml", _model)


def _update_model(path):
    from tbi.update.model_file import load_model_file

    load_model_file(path)


test_update_model_file = reader_property(lambda: _files(DATA / "update" / "viaduct.toml"), "viaduct.toml",
                                         _update_model)


def _measured_modes(path):
    from tbi.update.measured_file import read_measured_modes

    read_measured_modes(path)


test_measured_modes = reader_property(lambda: _files(DATA / "update" / "viaduct_measured.toml"),
                                      "viaduct_measured.toml", _measured_modes)


def _axle_train(path):
    from tbi.trains.train_file import load_train

    load_train(path)


test_train_file = reader_property(lambda: {"train.toml": _TRAIN}, "train.toml", _axle_train)


def _vbi_train(path):
    from tbi.trains.vbi_train import load_vbi_train

    load_vbi_train(path)


test_vbi_train_file = reader_property(lambda: _files(ROOT / "python" / "tbi" / "trains" / "data" / "vbi" / "renfe_s102.toml"),
                                      "renfe_s102.toml", _vbi_train)


def _profile(path):
    from tbi.track import read_profile_csv

    read_profile_csv(path)


test_profile_csv = reader_property(lambda: {"profile.csv": _PROFILE}, "profile.csv", _profile)


def _passage(path):
    from tbi.measure import read_passage

    read_passage(path.parent / "P01.toml")


test_passage_toml = reader_property(_passage_files, "P01.toml", _passage)
test_passage_csv = reader_property(_passage_files, "P01.csv", _passage)


def _hdf5(path):
    from tbi.measure import read_hdf5

    read_hdf5(path)


test_passage_hdf5 = reader_property(_passage_archive, "a.h5", _hdf5)


def _uff58(path):
    from tbi.measure.uff58 import read_uff_channels

    read_uff_channels(path, ["A1", "A2"], 100.0)


test_uff58_channels = reader_property(_uff_channels, "ch.uff", _uff58)


def _uff55(path):
    pytest.importorskip("pyuff")
    from tbi.io import read_uff

    read_uff(path, units="SI")


test_uff55_modes = reader_property(_uff_modes, "modes.uff", _uff55)

_ABAQUS = DATA / "import" / "abaqus_si"


def _abaqus_dat(path):
    from tbi.io import read_abaqus_dat

    read_abaqus_dat(path, deck=path.parent / "beam.inp", units="SI")


def _abaqus_deck(path):
    from tbi.io import read_abaqus_deck

    read_abaqus_deck(path)


test_abaqus_dat = reader_property(lambda: _files(_ABAQUS / "beam.dat", _ABAQUS / "beam.inp"), "beam.dat", _abaqus_dat)
test_abaqus_deck = reader_property(lambda: _files(_ABAQUS / "beam.inp"), "beam.inp", _abaqus_deck)

_ANSYS = DATA / "import" / "ansys_mmts"
_ANSYS_FILES = ("prnsol_u.txt", "prnsol_rot.txt", "nlist.txt", "set_list.txt")


def _ansys(path):
    from tbi.io import read_ansys_listing

    d = path.parent
    read_ansys_listing(d / "prnsol_u.txt", rotations=d / "prnsol_rot.txt", coordinates=d / "nlist.txt",
                       set_list=d / "set_list.txt", units="mm-t-s")


for _name in _ANSYS_FILES:
    globals()[f"test_ansys_listing_{_name.split('.')[0]}"] = reader_property(
        lambda: _files(*(_ANSYS / n for n in _ANSYS_FILES)), _name, _ansys)


def test_mutations_change_the_seed():
    # The strategy must produce edits, or every property above passes on the seed alone.
    seed = b"nodes 3\n1 0 0 0\n2 1.5 0 0\n"
    seen = set()

    @settings(max_examples=50, derandomize=True, deadline=None, database=None)
    @given(mutations(seed))
    def collect(m):
        seen.add(m)

    collect()
    assert len(seen - {seed}) >= 40


def test_the_property_rejects_a_raw_exception():
    with pytest.raises(KeyError):
        only_tbi_errors(lambda: {}["missing"])
    only_tbi_errors(lambda: (_ for _ in ()).throw(TbiError("named")))

