"""Sweep configuration and scenario files (TOML), the one reader of ``tbi sweep`` and ``tbi run``:
one bridge or a folder of bridges, a fleet, speeds, solver, outputs, irregularity, checks,
execution. Layout: docs/sweeps.md; a scenario (docs/formats.md, "Scenario files") is the same
schema, and its own spellings are read too: ``[trains] model`` for ``[solver] model``,
``[track] irregularity/seed/band_m/profile`` for the ``[irregularity]`` table, ``[track]
approach_m`` (the first axle starts that far before the track) for ``[solver] x_start``,
``[track] half_gauge_m`` and ``[results] histories``. Paths are relative to the file; errors
name the file, the line and the field.
"""

from __future__ import annotations

import dataclasses
import fnmatch
import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .._files.toml import TomlFile
from ..codes import COMFORT_LEVELS
from ..errors import ScenarioError
from ..track import DEFAULT_BAND_M, SPECTRA, Irregularity
from .engine import SolverOptions
from .result import STATISTICS

BRIDGE_KEYS = {"modes", "format", "units", "damping", "max_frequency_hz", "cutoff"}
KNOWN = {
    "": {"title"},
    "bridge": BRIDGE_KEYS,
    "inventory": {"folder", "pattern", "format", "units", "damping", "max_frequency_hz", "cutoff"},
    "track": {"left", "right", "irregularity", "seed", "band_m", "profile", "approach_m", "half_gauge_m"},
    "trains": {"names", "files", "model"},
    "speeds": {"values_kmh", "start_kmh", "stop_kmh", "step_kmh"},
    "solver": {"model", "dt", "method", "tail_s", "gamma", "beta", "x_start", "half_gauge_m"},
    "outputs": {"points", "lowpass_hz"},
    "irregularity": {"realisations", "seed", "spectrum", "band_m", "harmonics", "grid_spacing_m", "file"},
    "check": {"track", "limit_m_s2", "statistic", "comfort"},
    "execution": {"threads", "chunk_runs"},
    "results": {"dir", "histories"},
}
MODELS = ("tlm", "vbi")
#: The scenario spellings of the irregularity, in [track].
TRACK_IRREGULARITY_KEYS = ("irregularity", "seed", "band_m", "profile")

# A speed range longer than this is a typo (1e6 speeds of one train are hours of runs).
MAX_SPEEDS = 100_000


def _finite_number(v) -> bool:
    """An int or float (not a bool) that is finite as a float (TOML integers can exceed it)."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return False
    try:
        return math.isfinite(float(v))
    except OverflowError:
        return False


@dataclass
class BridgeSource:
    """One bridge of the sweep: where its modes are and how to read and trim them."""

    name: str
    path: Path
    format: str = "auto"
    import_options: dict = field(default_factory=dict)
    damping: float | list[float] | None = None
    max_frequency_hz: float | None = None
    cutoff: str | None = None

    def load(self):
        """The :class:`tbi.Bridge`, with the damping and mode selection asked for."""
        from ..bridge import Bridge

        b = Bridge.from_file(self.path, format=self.format, damping=self.damping, **self.import_options)
        if self.max_frequency_hz is not None or self.cutoff is not None:
            b = b.with_modes(max_frequency_hz=self.max_frequency_hz, cutoff=self.cutoff)
        return b


@dataclass
class SweepConfig:
    """A parsed, validated sweep configuration. Units as in the field names; paths absolute."""

    path: Path
    title: str
    bridges: list[BridgeSource]
    inventory: bool
    train_names: list[str]
    train_files: list[Path]
    speeds_kmh: np.ndarray
    solver: SolverOptions
    model: str = "tlm"
    track_rails: tuple[str, str] | None = None
    points: list = field(default_factory=list)
    realisations: int = 1
    seed: int = 0
    irregularity: Irregularity | None = None
    half_gauge_m: float | None = None
    track_type: str = "ballasted"
    limit_m_s2: float | None = None
    statistic: str = "max"
    comfort: str = "very good"
    threads: int | None = None
    chunk_runs: int = 16
    results_dir: Path | None = None
    #: The first axle starts this far before the start of the track [m] (``[track] approach_m``),
    #: instead of an absolute ``x_start``; None: not given.
    approach_m: float | None = None
    #: ``tbi run``: also write the history of the first train at the first speed.
    histories: bool = False

    def solver_for(self, bridge) -> SolverOptions:
        """The solver options on ``bridge``: ``x_start`` from ``approach_m`` when given."""
        if self.approach_m is None:
            return self.solver
        return dataclasses.replace(self.solver, x_start=float(bridge.rail_extent()[0]) - self.approach_m)

    def trains(self):
        """The fleet: catalogue names (with * wildcards, e.g. "HSLM-A*") then train files;
        moving-load trains for model "tlm", multibody trains (tbi.trains.VbiTrain: the VBI
        catalogue, VBI data files) for "vbi"."""
        from .. import trains as tr

        out = []
        catalogue = tr.catalogue()
        for pattern in self.train_names:
            matches = [n for n in catalogue if fnmatch.fnmatch(n.upper(), pattern.upper())]
            if not matches:
                raise ScenarioError(f"no catalogue train matches {pattern!r} (known: {', '.join(catalogue)})",
                                    file=str(self.path), field="trains.names")
            out += [tr.get(n, model=self.model) for n in _natural_sorted(matches)]
        for p in self.train_files:
            if self.model == "vbi":
                try:
                    out.append(tr.load_vbi_train(p))
                except FileNotFoundError:
                    raise ScenarioError(f"VBI train file not found: {p}", file=str(self.path),
                                        field="trains.files") from None
                except ValueError as e:
                    raise ScenarioError(f"VBI train file {p}: {e}", file=str(self.path), field="trains.files") from None
            else:
                out.append(tr.load_train(p))
        names = [t.name for t in out]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ScenarioError(f"train(s) {', '.join(dup)} listed twice", file=str(self.path), field="trains")
        return out

    def limit(self) -> float:
        from ..codes import acceleration_limit

        return self.limit_m_s2 if self.limit_m_s2 is not None else acceleration_limit(self.track_type)


def _natural_sorted(names):
    return sorted(names, key=lambda s: [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", s)])


#: Importer options that name files (tbi.io.read_ansys_listing, read_abaqus_dat).
IMPORT_PATH_OPTIONS = frozenset({"coordinates", "set_list", "rotations", "deck"})


def _string_list(r: "_Reader", doc: dict, table: str, key: str) -> list[str]:
    """``doc[key]`` as a list of strings (one string is a list of one)."""
    v = doc.get(key, [])
    v = [v] if isinstance(v, str) else v
    if not isinstance(v, list) or not all(isinstance(x, str) for x in v):
        raise r.error(f"must be a string or a list of strings, got {v!r}", table, key)
    return v


class _Reader:
    """Checks of the values of one file, each error naming its file, line and field."""

    def __init__(self, toml: TomlFile):
        self.toml = toml
        self.path = toml.path

    def error(self, reason: str, table: str, key: str | None) -> ScenarioError:
        name = f"{table}.{key}" if table and key else (key or table)
        return ScenarioError(reason, file=str(self.path), line=self.toml.lines.line(key, table), field=name)

    def number(self, doc: dict, table: str, key: str, *, positive=True, default=None):
        if key not in doc:
            return default
        v = doc[key]
        if not _finite_number(v):
            raise self.error(f"must be a finite number, got {v!r}", table, key)
        if positive and v <= 0:
            raise self.error(f"must be positive, got {v!r}", table, key)
        return float(v)

    def integer(self, doc: dict, table: str, key: str, *, minimum: int, default=None):
        if key not in doc:
            return default
        v = doc[key]
        if isinstance(v, bool) or not isinstance(v, int) or v < minimum:
            raise self.error(f"must be an integer >= {minimum}, got {v!r}", table, key)
        return int(v)

    def choice(self, doc: dict, table: str, key: str, options, default):
        v = doc.get(key, default)
        if v not in options:
            raise self.error(f"expected one of {', '.join(map(repr, options))}, got {v!r}", table, key)
        return v

    def bridge_options(self, doc: dict, table: str) -> dict:
        imports = {k[len("import_"):]: v for k, v in doc.items() if k.startswith("import_")}
        for name in IMPORT_PATH_OPTIONS & imports.keys():
            # Files named in the file are relative to it, wherever tbi is run from.
            value = imports[name]
            if not isinstance(value, str):
                raise self.error(f"must be a file name (a string), got {value!r}", table, f"import_{name}")
            imports[name] = self.path.parent / value
        out: dict = {"format": str(doc.get("format", "auto")), "import_options": imports}
        if "units" in doc:
            out["import_options"]["units"] = doc["units"]
        if "damping" in doc:
            d = doc["damping"]
            vals = d if isinstance(d, list) else [d]
            if not vals or not all(isinstance(z, (int, float)) and not isinstance(z, bool) and 0 <= z < 1 for z in vals):
                raise self.error(f"damping ratio(s) must be in [0, 1), got {d!r}", table, "damping")
            out["damping"] = d
        out["max_frequency_hz"] = self.number(doc, table, "max_frequency_hz")
        if "cutoff" in doc:
            if doc["cutoff"] != "en1990":
                raise self.error(f"expected \"en1990\", got {doc['cutoff']!r}", table, "cutoff")
            out["cutoff"] = "en1990"
        return out


def load_sweep_config(path: str | os.PathLike) -> SweepConfig:
    """Read and validate a sweep configuration or scenario file."""
    path = Path(path).resolve()
    toml = TomlFile(path, ScenarioError)
    doc = toml.data
    r = _Reader(toml)
    base = path.parent
    for table, value in doc.items():
        if isinstance(value, dict):
            if table not in KNOWN:
                raise r.error(f"unknown table [{table}] (known: {', '.join(k for k in KNOWN if k)})", table, None)
            for key in value:
                if key not in KNOWN[table] and not (table in ("bridge", "inventory") and key.startswith("import_")):
                    raise r.error(f"unknown key (known: {', '.join(sorted(KNOWN[table]))})", table, key)
        elif table not in KNOWN[""]:
            raise r.error("unknown top-level key", "", table)

    bridges = _bridges(r, doc, base)
    trains = doc.get("trains", {})
    names, files = _string_list(r, trains, "trains", "names"), _string_list(r, trains, "trains", "files")
    if not names and not files:
        raise r.error("a sweep needs [trains] names = [...] and/or files = [...]", "trains", "names")

    solver = doc.get("solver", {})
    model = _model(r, trains, solver)
    if model == "vbi" and solver.get("method", "newmark") != "newmark":
        raise r.error(f"expected \"newmark\" (the coupled VBI model is integrated by Newmark only), got "
                      f"{solver['method']!r}", "solver", "method")
    track = doc.get("track", {})
    half_gauge_m = _half_gauge(r, solver, track, model)
    tail = r.number(solver, "solver", "tail_s", positive=False, default=1.0)
    if tail < 0:
        raise r.error("must be >= 0 [s]", "solver", "tail_s")
    outputs = doc.get("outputs", {})
    lowpass = outputs.get("lowpass_hz")
    if lowpass is not None and lowpass != "en1990" and (isinstance(lowpass, bool) or not isinstance(lowpass, (int, float))
                                                        or lowpass <= 0):
        raise r.error(f"expected a frequency [Hz] or \"en1990\", got {lowpass!r}", "outputs", "lowpass_hz")
    approach = r.number(track, "track", "approach_m", positive=False)
    if approach is not None and approach < 0:
        raise r.error("must be >= 0 [m]", "track", "approach_m")
    if approach is not None and "x_start" in solver:
        raise r.error("give [solver] x_start or [track] approach_m, not both", "track", "approach_m")
    fields = dict(dt=r.number(solver, "solver", "dt", default=1e-3),
                  method=r.choice(solver, "solver", "method", ("newmark", "exact"), "newmark"),
                  gamma=r.number(solver, "solver", "gamma", default=0.5),
                  beta=r.number(solver, "solver", "beta", default=0.25), tail_s=tail,
                  x_start=r.number(solver, "solver", "x_start", positive=False), lowpass_hz=lowpass)
    try:
        options = SolverOptions(**fields)
    except ValueError as e:
        raise r.error(str(e), "solver", None) from None
    points = outputs.get("points", [])
    points = [points] if isinstance(points, (str, int, float)) else points
    rails = [k for k in ("left", "right") if k in track]
    if len(rails) == 1:
        raise r.error("give both left and right rail set names", "track", "left" if "left" not in track else "right")
    irr = doc.get("irregularity", {})
    check = doc.get("check", {})
    execution = doc.get("execution", {})
    results = doc.get("results", {})

    cfg = SweepConfig(
        path=path, title=str(doc.get("title", path.stem)), bridges=bridges, inventory="inventory" in doc,
        train_names=[str(n) for n in names], train_files=[(base / f).resolve() for f in files],
        speeds_kmh=_speeds(r, doc.get("speeds", {})), solver=options, model=model,
        track_rails=(str(track["left"]), str(track["right"])) if rails else None,
        points=[tuple(p) if isinstance(p, list) else p for p in points],
        realisations=r.integer(irr, "irregularity", "realisations", minimum=1, default=1),
        seed=r.integer(irr, "irregularity", "seed", minimum=0, default=0),
        irregularity=_track_irregularity(r, track, irr, model, base),
        half_gauge_m=half_gauge_m,
        track_type=r.choice(check, "check", "track", ("ballasted", "slab"), "ballasted"),
        limit_m_s2=r.number(check, "check", "limit_m_s2"),
        # Over irregularity realisations the check takes the 95 % quantile unless told otherwise
        # (moving loads have one realisation: every statistic but std is that run's value).
        statistic=r.choice(check, "check", "statistic", STATISTICS, "q95" if model == "vbi" else "max"),
        comfort=r.choice(check, "check", "comfort", tuple(COMFORT_LEVELS), "very good"),
        threads=r.integer(execution, "execution", "threads", minimum=1),
        chunk_runs=r.integer(execution, "execution", "chunk_runs", minimum=1, default=16),
        results_dir=(base / results["dir"]).resolve() if "dir" in results else None,
        approach_m=approach,
        histories=_boolean(r, results, "results", "histories"),
    )
    if cfg.model == "tlm" and cfg.realisations != 1:
        raise r.error("moving loads (model \"tlm\") do not see track irregularities: one realisation only",
                      "irregularity", "realisations")
    if cfg.realisations > 1 and (cfg.irregularity is None or cfg.irregularity.file is not None):
        raise r.error("several realisations need a spectrum (smooth rails and a measured profile are one "
                      "realisation)", "irregularity", "realisations")
    return cfg


def _model(r: _Reader, trains: dict, solver: dict) -> str:
    """``[solver] model`` (sweeps) or ``[trains] model`` (scenarios); both must agree."""
    for table, doc in (("trains", trains), ("solver", solver)):
        if "model" in doc and doc["model"] not in MODELS:
            raise r.error(f"expected \"tlm\" or \"vbi\", got {doc['model']!r}", table, "model")
    if "model" in trains and "model" in solver and trains["model"] != solver["model"]:
        raise r.error(f"[solver] model = {solver['model']!r} and [trains] model = {trains['model']!r} differ",
                      "trains", "model")
    return str(trains.get("model", solver.get("model", "tlm")))


def _half_gauge(r: _Reader, solver: dict, track: dict, model: str) -> float | None:
    """l_v/2 [m] from ``[solver] half_gauge_m`` or ``[track] half_gauge_m`` (VBI only)."""
    given = [t for t, d in (("solver", solver), ("track", track)) if "half_gauge_m" in d]
    if not given:
        return None
    if model == "tlm":
        raise r.error("moving loads (model \"tlm\") have no wheelsets: half_gauge_m is for model \"vbi\"",
                      given[0], "half_gauge_m")
    if len(given) == 2:
        raise r.error("give half_gauge_m in [solver] or in [track], not both", "track", "half_gauge_m")
    return r.number(solver if given[0] == "solver" else track, given[0], "half_gauge_m")


def _boolean(r: _Reader, doc: dict, table: str, key: str) -> bool:
    v = doc.get(key, False)
    if not isinstance(v, bool):
        raise r.error(f"expected true or false, got {v!r}", table, key)
    return v


def _track_irregularity(r: _Reader, track: dict, irr: dict, model: str, base: Path) -> Irregularity | None:
    """The irregularity from the ``[irregularity]`` table or from the scenario keys of
    ``[track]`` (irregularity = a spectrum name or "none", seed, band_m, or profile = a
    measured CSV), never both."""
    scenario_keys = [k for k in TRACK_IRREGULARITY_KEYS if k in track]
    if not scenario_keys:
        return _irregularity(r, irr, model, base)
    if model == "tlm":
        raise r.error("track irregularities act through the wheelsets: set model = \"vbi\" ([trains] or [solver])",
                      "track", scenario_keys[0])
    if irr:
        raise r.error("give the irregularity in [irregularity] or in [track], not both", "track", scenario_keys[0])
    name = track.get("irregularity")
    profile = track.get("profile")
    if name is not None and profile is not None and str(name).lower() != "none":
        raise r.error("give irregularity = \"<spectrum>\" or profile = \"file.csv\", not both", "track", "profile")
    if profile is not None:
        if not isinstance(profile, str):
            raise r.error(f"expected a file name, got {profile!r}", "track", "profile")
        return Irregularity.from_file((base / profile).resolve())
    if name is not None and str(name).lower() != "none":
        if not isinstance(name, str) or name.lower() not in SPECTRA:
            raise r.error(f"expected \"none\" or one of {', '.join(SPECTRA)}, got {name!r}", "track", "irregularity")
        seed = r.integer(track, "track", "seed", minimum=0, default=0)
        band = track.get("band_m", list(DEFAULT_BAND_M))
        if (not isinstance(band, list) or len(band) != 2
                or not all(isinstance(b, (int, float)) and not isinstance(b, bool) and b > 0 for b in band)
                or band[0] >= band[1]):
            raise r.error(f"expected [shortest, longest] wavelength in m, got {band!r}", "track", "band_m")
        return Irregularity(name.lower(), seed=seed, band_m=(float(band[0]), float(band[1])))
    for key in ("seed", "band_m"):
        if key in track:
            raise r.error("needs irregularity = \"<spectrum>\"", "track", key)
    return None


def _irregularity(r: _Reader, irr: dict, model: str, base: Path) -> Irregularity | None:
    """The track irregularity of a VBI sweep: a spectrum (seeded; realisation k has seed + k),
    a measured profile file, or None for smooth rails."""
    shaping = [k for k in ("spectrum", "band_m", "harmonics", "grid_spacing_m", "file") if k in irr]
    if model == "tlm":
        if shaping:
            raise r.error("moving loads (model \"tlm\") do not see track irregularities: set [solver] "
                          "model = \"vbi\"", "irregularity", shaping[0])
        return None
    if "file" in irr:
        extra = [k for k in ("spectrum", "band_m", "harmonics", "seed") if k in irr]
        if extra:
            raise r.error("a measured profile (file) takes no spectrum options", "irregularity", extra[0])
        f = irr["file"]
        if not isinstance(f, str):
            raise r.error(f"expected a file name, got {f!r}", "irregularity", "file")
        p = (base / f).resolve()
        if not p.is_file():
            raise r.error(f"profile file not found: {p}", "irregularity", "file")
        return Irregularity.from_file(p)
    if "spectrum" not in irr:
        if shaping:
            raise r.error("give spectrum = \"...\" (or file = \"...\") for an irregularity", "irregularity",
                          shaping[0])
        return None  # smooth rails
    spectrum = irr["spectrum"]
    if not isinstance(spectrum, str) or spectrum.lower() not in SPECTRA:
        raise r.error(f"expected one of {', '.join(SPECTRA)}, got {spectrum!r}", "irregularity", "spectrum")
    kw: dict = {}
    if "band_m" in irr:
        band = irr["band_m"]
        ok = (isinstance(band, list) and len(band) == 2
              and all(not isinstance(b, bool) and isinstance(b, (int, float)) and np.isfinite(b) and b > 0
                      for b in band) and band[0] < band[1])
        if not ok:
            raise r.error(f"expected [shortest, longest] wavelength [m], got {band!r}", "irregularity", "band_m")
        kw["band_m"] = (float(band[0]), float(band[1]))
    kw["harmonics"] = r.integer(irr, "irregularity", "harmonics", minimum=1)
    kw["grid_spacing_m"] = r.number(irr, "irregularity", "grid_spacing_m")
    shortest = kw.get("band_m", DEFAULT_BAND_M)[0]
    if kw["grid_spacing_m"] is not None and kw["grid_spacing_m"] > shortest / 4:
        raise r.error(f"must be at most a quarter of the shortest wavelength ({shortest:g} m / 4), got "
                      f"{kw['grid_spacing_m']!r}", "irregularity", "grid_spacing_m")
    seed = r.integer(irr, "irregularity", "seed", minimum=0, default=0)
    try:
        return Irregularity(spectrum=spectrum.lower(), seed=seed, **kw)
    except ValueError as e:
        raise r.error(str(e), "irregularity", None) from None


def _bridges(r: _Reader, doc: dict, base: Path) -> list[BridgeSource]:
    if ("bridge" in doc) == ("inventory" in doc):
        raise r.error("give either [bridge] modes = \"file\" or [inventory] folder = \"dir\"", "bridge", None)
    if "bridge" in doc:
        b = doc["bridge"]
        if "modes" not in b:
            raise r.error("a sweep needs [bridge] modes = \"file\"", "bridge", "modes")
        if not isinstance(b["modes"], str):
            raise r.error(f"must be a file name (a string), got {b['modes']!r}", "bridge", "modes")
        p = (base / b["modes"]).resolve()
        if not p.is_file():
            raise r.error(f"no such file: {p}", "bridge", "modes")
        return [BridgeSource(name=p.stem, path=p, **r.bridge_options(b, "bridge"))]
    inv = doc["inventory"]
    if "folder" not in inv:
        raise r.error("an inventory needs folder = \"dir\" (of mode files)", "inventory", "folder")
    if not isinstance(inv["folder"], str):
        raise r.error(f"must be a folder name (a string), got {inv['folder']!r}", "inventory", "folder")
    folder = (base / inv["folder"]).resolve()
    if not folder.is_dir():
        raise r.error(f"{folder} is not a folder", "inventory", "folder")
    pattern = str(inv.get("pattern", "*.modes"))
    files = sorted(p for p in folder.glob(pattern) if p.is_file())
    if not files:
        raise r.error(f"no file matches {pattern!r} in {folder}", "inventory", "pattern")
    stems = [p.stem for p in files]
    dup = sorted({s for s in stems if stems.count(s) > 1})
    if dup:
        raise r.error(f"bridge names (file stems) must be unique: {', '.join(dup)}", "inventory", "pattern")
    options = r.bridge_options(inv, "inventory")
    return [BridgeSource(name=p.stem, path=p, **options) for p in files]


def _speeds(r: _Reader, speeds: dict) -> np.ndarray:
    if "values_kmh" in speeds:
        vals = speeds["values_kmh"]
        if not isinstance(vals, list) or not vals:
            raise r.error("must be a non-empty list of speeds [km/h]", "speeds", "values_kmh")
        for i, v in enumerate(vals):
            if not (_finite_number(v) and v > 0):
                raise r.error(f"speed #{i + 1} must be a positive number [km/h], got {v!r}", "speeds", "values_kmh")
        out = np.array(vals, dtype=float)
    elif {"start_kmh", "stop_kmh", "step_kmh"} <= speeds.keys():
        a = r.number(speeds, "speeds", "start_kmh")
        b = r.number(speeds, "speeds", "stop_kmh")
        s = r.number(speeds, "speeds", "step_kmh")
        if b < a:
            raise r.error(f"stop_kmh = {b} is below start_kmh = {a}", "speeds", "stop_kmh")
        n = int(np.floor((b - a) / s + 1e-9)) + 1
        if n > MAX_SPEEDS:
            raise r.error(f"{n} speeds from {a:g} to {b:g} km/h by {s:g}: more than the limit of {MAX_SPEEDS}",
                          "speeds", "step_kmh")
        out = np.round(a + s * np.arange(n), 9)
    else:
        raise r.error("give values_kmh = [...] or start_kmh, stop_kmh and step_kmh", "speeds", None)
    if np.unique(out).size != out.size:
        raise r.error("speeds must be distinct", "speeds", None)
    return out
