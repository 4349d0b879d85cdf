"""Model files (TOML, format ``tbi.model/1``): what ``tbi compare MODEL`` and ``tbi diagnose MODEL`` read.

A model file describes the bridge either as a beam FE model (``[structure]``, the fields of
:mod:`tbi.fe`, docs/fe-model.md) or as a mode file (``[modes]``), plus damping, mode cut-off,
solver settings, the trains by measured name, and the effects added by ``tbi diagnose --apply``::

    format = "tbi.model/1"
    name = "2 x 20 m viaduct, design model"

    [structure]                      # or: [structure] file = "beam.toml" (a tbi.beam-model/1 file of
                                     #     tbi update), or: [modes] file = "bridge.modes" (format, units)
    element_size = 0.25
    [[structure.span]]
    length = 20.0
    EI = 2.354e10
    GJ = 2.028e10
    m = 12000.0
    Im = 75000.0
    [[structure.span]]
    # ...
    [[structure.support]]            # len(span) + 1 of them; default rigid, fork, continuous
    [[structure.support]]
    continuous = false               # a deck joint
    [[structure.support]]
    [[structure.track]]
    eccentricity = 0.0

    [dynamics]
    damping = 0.01                   # ζ, scalar or one per mode; or instead a rule of the frequency:
                                     # damping_rule = { zeta0 = 0.01, reference_hz = 30.0, exponent = 1.0 }
                                     # (ζ(f) = ζ₀·max(1, (f/f_ref)^p))
    max_frequency_hz = 60.0          # optional; default 2 × the EN 1990 cut-off

    [solver]
    dt = 0.001                       # optional; default min(1 ms, half the sample interval)
    method = "exact"

    [trains]                         # optional: measured train name -> catalogue name or train file
    "S-100" = "RENFE-S100"

    [track]                          # optional: the track's vertical profile, for the irregularity
    profile = "track_profile.csv"    # candidate (VBI): a measured profile (tbi.track layout), or
                                     # irregularity = "german-low", seed = 7, band_m = [3, 25]

    [noise]                          # optional: known noise floors [SI] within the comparison band,
    acceleration = 0.0016            # by quantity or by sensor id (an id wins); else estimated
    A3 = 0.002

    [[effect]]                       # optional, in order; written by tbi diagnose --apply
    name = "damping"
    zeta = 0.021

This layout is defined here because no shared BeamModel file format existed when it was
written; if ``tbi.update`` defines one, the ``[structure]`` table should follow it.
"""

from __future__ import annotations

import math
from pathlib import Path

from .. import io as tbi_io
from .. import trains as tr
from .._files.toml import TomlFile, dumps
from ..bridge import DEFAULT_DAMPING
from ..simulate import METHODS
from ..vbi import STANDARD_HALF_GAUGE_M
from ..errors import InputError
from ..fe import BeamModel, PointMass, Span, Support, Track
from ..track import SPECTRA, Irregularity
from ..update.model_file import load_model_file
from .damping import DampingRule
from .model import Model
from .structure import JointSpring, Structure

FORMAT = "tbi.model/1"
#: The beam-model file of tbi.update (docs/updating.md), accepted as a model and in [structure] file.
BEAM_MODEL_FORMAT = "tbi.beam-model/1"

_TOP = {"format", "name", "structure", "modes", "dynamics", "solver", "trains", "track", "noise", "effect"}
# [track]: the track's vertical irregularity (a measured profile file, or a spectrum + seed), for the
# irregularity candidate of tbi diagnose (VBI runs).
_TRACK_TABLE = {"profile", "irregularity", "seed", "band_m", "harmonics", "grid_spacing_m", "amplitude"}
_STRUCTURE = {"element_size", "min_elements_per_span", "span", "support", "track", "point_mass", "joint_spring", "name"}
# [structure] file = "beam.toml" reads a tbi.beam-model/1 file (tbi update) instead of the tables.
_SPAN = ("length", "EI", "GJ", "m", "Im", "added_mass", "added_radius")
_SUPPORT = ("kz", "kt", "continuous")
_TRACK = ("eccentricity", "half_gauge")
_POINT_MASS = ("x", "mass", "y", "Ix")
_JOINT = ("support", "k_rot", "k_vert")


def read_model(path: str | Path) -> Model:
    """Read a model file into a :class:`Model` (effects applied).

    A beam-model file of ``tbi update`` (format ``tbi.beam-model/1``, docs/updating.md) is accepted
    too: its BeamModel with the damping of its ``[modes]`` table.
    """
    f = TomlFile(path)
    doc = f.data
    fmt = f.get_string(doc, "format")
    if fmt == BEAM_MODEL_FORMAT:
        return _from_beam_model_file(f)
    f.check_keys(doc, _TOP)
    if fmt != FORMAT:
        raise f.error(f"{fmt!r}: expected {FORMAT!r} (or a {BEAM_MODEL_FORMAT!r} beam-model file)", "format")
    name = f.get_string(doc, "name", default=f.path.stem)
    has_s, has_m = "structure" in doc, "modes" in doc
    if has_s == has_m:
        raise f.error("give exactly one of [structure] (a beam FE model) or [modes] (a mode file)",
                      "structure" if has_s else None)
    structure = _structure(f, f.table(doc, "structure")) if has_s else None
    modes = _modes(f, f.table(doc, "modes")) if has_m else None

    dyn = f.table(doc, "dynamics")
    f.check_keys(dyn, {"damping", "damping_rule", "max_frequency_hz"}, table="dynamics")
    damping = dyn.get("damping", DEFAULT_DAMPING)
    values = damping if isinstance(damping, list) else [damping]
    if not values or not all(isinstance(z, (int, float)) and not isinstance(z, bool) and 0 <= z < 1 for z in values):
        raise f.error(f"damping ratio(s) must be numbers in [0, 1), got {damping!r}", "damping", "dynamics")
    if "damping_rule" in dyn:
        if "damping" in dyn:
            raise f.error("give damping or damping_rule, not both", "damping_rule", "dynamics")
        damping = _damping_rule(f, f.table(dyn, "damping_rule", table="dynamics"))
    fmax = f.get_number(dyn, "max_frequency_hz", table="dynamics", default=None, above=0.0)

    sol = f.table(doc, "solver")
    f.check_keys(sol, {"dt", "method"}, table="solver")
    dt = f.get_number(sol, "dt", table="solver", default=None, above=0.0)
    method = f.get_string(sol, "method", table="solver", default="exact", choices=METHODS)

    trains, refs = {}, {}
    for key, value in f.table(doc, "trains").items():
        if not isinstance(value, str):
            raise f.error(f"must be a catalogue name or a train file, got {value!r}", key, "trains")
        trains[key] = _train(f, key, value)
        refs[key] = value if value in _catalogue_names() else str((f.path.parent / value).resolve())

    irregularity = _track_irregularity(f, f.table(doc, "track"))
    noise_table = f.table(doc, "noise")
    noise = {key: f.get_number(noise_table, key, table="noise", above=0.0) for key in noise_table}
    try:
        model = Model(structure=structure, modes=modes, damping=damping, max_frequency_hz=fmax, trains=trains,
                      dt=dt, method=method, name=name, track_irregularity=irregularity, noise_levels=noise)
    except (ValueError, InputError) as e:
        raise f.error(str(e)) from None
    model.train_refs = refs
    for i, eff in enumerate(f.tables(doc, "effect")):
        ename = f.get_string(eff, "name", table="effect", index=i)
        params = {k: v for k, v in eff.items() if k != "name"}
        for k, v in params.items():
            f.get_number(params, k, table="effect", index=i, allow_inf=True)
        try:
            model = model.with_effect(ename, params)
        except (KeyError, ValueError) as e:
            raise f.error(str(e).strip("'\""), "name", "effect", i) from None
    return model


def _damping_rule(f: TomlFile, t: dict) -> DampingRule:
    """[dynamics.damping_rule] zeta0, reference_hz (30), exponent (1): ζ(f) = ζ₀·max(1, (f/f_ref)^p)."""
    table = "dynamics.damping_rule"
    f.check_keys(t, {"zeta0", "reference_hz", "exponent"}, table=table)
    zeta0 = f.get_number(t, "zeta0", table=table, non_negative=True)
    reference = f.get_number(t, "reference_hz", table=table, default=30.0, above=0.0)
    exponent = f.get_number(t, "exponent", table=table, default=1.0, non_negative=True)
    try:
        return DampingRule(zeta0, reference, exponent)
    except ValueError as e:
        raise f.error(str(e), "zeta0", table) from None


def _track_irregularity(f: TomlFile, t: dict):
    """[track] profile = "file.csv" | irregularity = "<spectrum>" (seed, band_m); amplitude."""
    if not t:
        return None
    f.check_keys(t, _TRACK_TABLE, table="track")
    amplitude = f.get_number(t, "amplitude", table="track", default=1.0, non_negative=True)
    if ("profile" in t) == ("irregularity" in t):
        raise f.error('give profile = "file.csv" (a measured profile) or irregularity = "<spectrum>", one of them',
                      next(iter(t)), "track")
    if "profile" in t:
        for key in ("seed", "band_m", "harmonics", "grid_spacing_m"):
            if key in t:
                raise f.error("only with irregularity = \"<spectrum>\"", key, "track")
        path = (f.path.parent / f.get_string(t, "profile", table="track")).resolve()
        if not path.is_file():
            raise f.error(f"no such profile file: {path}", "profile", "track")
        return Irregularity(spectrum=None, file=path, amplitude=amplitude)
    name = f.get_string(t, "irregularity", table="track").lower()
    if name not in SPECTRA:
        raise f.error(f"{name!r} is not one of {', '.join(SPECTRA)}", "irregularity", "track")
    seed = f.get_integer(t, "seed", table="track", default=0)
    if seed < 0:
        raise f.error(f"must be >= 0, got {seed}", "seed", "track")
    band = f.get_numbers(t, "band_m", table="track", length=(2,), default=[3.0, 25.0])
    if not 0 < band[0] < band[1]:
        raise f.error(f"expected [shortest, longest] wavelength in m, got {band!r}", "band_m", "track")
    harmonics = f.get_integer(t, "harmonics", table="track", default=None)
    if harmonics is not None and harmonics < 1:
        raise f.error(f"must be >= 1, got {harmonics}", "harmonics", "track")
    spacing = f.get_number(t, "grid_spacing_m", table="track", default=None, above=0.0)
    return Irregularity(name, seed=seed, band_m=(band[0], band[1]), harmonics=harmonics, grid_spacing_m=spacing,
                        amplitude=amplitude)


def _track_table(irr) -> dict | None:
    if irr is None:
        return None
    t: dict = {}
    if irr.file is not None:
        t["profile"] = str(Path(irr.file).resolve())
    else:
        t.update(irregularity=irr.spectrum.lower(), seed=int(irr.seed), band_m=[float(b) for b in irr.band_m])
        if irr.harmonics is not None:
            t["harmonics"] = int(irr.harmonics)
        if irr.grid_spacing_m is not None:
            t["grid_spacing_m"] = float(irr.grid_spacing_m)
    if irr.amplitude != 1.0:
        t["amplitude"] = float(irr.amplitude)
    return t


def _beam_model_file(path: Path):
    return load_model_file(path)


def _from_beam_model_file(f: TomlFile) -> Model:
    mf = _beam_model_file(f.path)
    damping = mf.modes.get("damping", DEFAULT_DAMPING) if isinstance(mf.modes, dict) else DEFAULT_DAMPING
    return Model(structure=mf.model, damping=damping if damping is not None else DEFAULT_DAMPING,
                 name=f.get_string(f.data, "name", default=f.path.stem))


def _structure(f: TomlFile, s: dict) -> Structure:
    if "file" in s:
        f.check_keys(s, {"file", "joint_spring"}, table="structure")
        path = (f.path.parent / f.get_string(s, "file", table="structure")).resolve()
        beam = _beam_model_file(path).model
        return Structure(beam, tuple(_joint_springs(f, s)))
    f.check_keys(s, _STRUCTURE, table="structure")
    spans = []
    for i, t in enumerate(f.tables(s, "span")):
        f.check_keys(t, set(_SPAN), table="structure.span", index=i)
        kw = {k: f.get_number(t, k, table="structure.span", index=i, **({"default": 0.0} if k.startswith("added") else {}))
              for k in _SPAN}
        spans.append(_build(f, Span, kw, "structure.span", i))
    if not spans:
        raise f.error("at least one [[structure.span]] is needed", None, "structure")
    supports = []
    for i, t in enumerate(f.tables(s, "support")):
        f.check_keys(t, set(_SUPPORT), table="structure.support", index=i)
        cont = t.get("continuous", True)
        if not isinstance(cont, bool):
            raise f.error(f"must be true or false, got {cont!r}", "continuous", "structure.support", i)
        kw = {"kz": f.get_number(t, "kz", table="structure.support", index=i, default=math.inf, above=0.0,
                             allow_inf=True),
              "kt": f.get_number(t, "kt", table="structure.support", index=i, default=math.inf, above=0.0,
                             allow_inf=True),
              "continuous": cont}
        supports.append(_build(f, Support, kw, "structure.support", i))
    tracks = []
    for i, t in enumerate(f.tables(s, "track")):
        f.check_keys(t, set(_TRACK), table="structure.track", index=i)
        kw = {"eccentricity": f.get_number(t, "eccentricity", table="structure.track", index=i, default=0.0),
              "half_gauge": f.get_number(t, "half_gauge", table="structure.track", index=i, default=STANDARD_HALF_GAUGE_M, above=0.0)}
        tracks.append(_build(f, Track, kw, "structure.track", i))
    masses = []
    for i, t in enumerate(f.tables(s, "point_mass")):
        f.check_keys(t, set(_POINT_MASS), table="structure.point_mass", index=i)
        kw = {k: f.get_number(t, k, table="structure.point_mass", index=i, **({} if k in ("x", "mass") else {"default": 0.0}))
              for k in _POINT_MASS}
        masses.append(_build(f, PointMass, kw, "structure.point_mass", i))
    kw = {"spans": tuple(spans), "tracks": tuple(tracks) or (Track(),), "point_masses": tuple(masses),
          "name": f.get_string(s, "name", table="structure", default="beam model")}
    if supports:
        kw["supports"] = tuple(supports)
    if "element_size" in s:
        kw["element_size"] = f.get_number(s, "element_size", table="structure", above=0.0)
    if "min_elements_per_span" in s:
        kw["min_elements_per_span"] = f.get_integer(s, "min_elements_per_span", table="structure")
    try:
        beam = BeamModel(**kw)
    except InputError as e:
        raise f.error(e.reason, e.field, "structure") from None
    return Structure(beam, tuple(_joint_springs(f, s, beam)))


def _joint_springs(f: TomlFile, s: dict, beam: BeamModel | None = None) -> list[JointSpring]:
    springs = []
    for i, t in enumerate(f.tables(s, "joint_spring")):
        f.check_keys(t, set(_JOINT), table="structure.joint_spring", index=i)
        springs.append(_build(f, JointSpring, {"support": f.get_integer(t, "support", table="structure.joint_spring", index=i),
                                               "k_rot": f.get_number(t, "k_rot", table="structure.joint_spring", index=i,
                                                                 default=0.0, non_negative=True),
                                               "k_vert": f.get_number(t, "k_vert", table="structure.joint_spring", index=i,
                                                                  default=0.0, non_negative=True)},
                              "structure.joint_spring", i))
    if beam is not None:
        joints = Structure(beam).joints()
        for i, sp in enumerate(springs):
            if sp.support not in joints:
                raise f.error(f"support {sp.support} is not a deck joint (joints: {joints})", "support",
                              "structure.joint_spring", i)
    return springs


def _build(f: TomlFile, cls, kw: dict, table: str, index: int):
    try:
        return cls(**kw)
    except InputError as e:
        key = (e.field or "").split(".")[-1] or None
        raise f.error(e.reason, key, table, index) from None


def _modes(f: TomlFile, m: dict):
    path = (f.path.parent / f.get_string(m, "file", table="modes")).resolve()
    fmt = f.get_string(m, "format", table="modes", default="auto")
    options = {k: v for k, v in m.items() if k not in ("file", "format")}
    try:
        return tbi_io.read(path, format=fmt, **options)
    except TypeError as e:
        raise f.error(f"import options not understood: {e}", None, "modes") from None


def _catalogue_names() -> tuple[str, ...]:
    return tr.catalogue()


def _train(f: TomlFile, key: str, value: str):
    """A [trains] entry: a catalogue name, an axle-list train file (docs/trains.md) or a multibody
    (VBI) train file (docs/vbi-matrices.md §5, told apart by its ``kind`` key)."""
    if value in tr.catalogue():
        return tr.get(value)
    path = (f.path.parent / value).resolve()
    if not path.is_file():
        raise f.error(f"{value!r} is neither a catalogue train ({', '.join(tr.catalogue())}) nor a file", key, "trains")
    try:
        if "kind" in TomlFile(path).data:
            return tr.load_vbi_train(path)
        return tr.load_train(path)
    except InputError:
        raise
    except (ValueError, OSError) as e:
        raise f.error(f"train file {path}: {e}", key, "trains") from None


# ---------------------------------------------------------------------------------------- writing
def _fields(item, keys) -> dict:
    return {k: float(getattr(item, k)) for k in keys}


def model_text(model: Model, *, modes_file: str | None = None, comment: str = "") -> str:
    """The model file text of ``model`` (its effects as [[effect]] tables).

    A mode-file model needs ``modes_file`` (the path to write in ``[modes] file``).
    """
    doc: dict = {"format": FORMAT, "name": model.name}
    if model.structure is not None:
        beam = model.structure.beam
        assert beam.supports is not None  # a BeamModel holds a tuple after __post_init__
        structure: dict = {"name": beam.name, "element_size": float(beam.element_size),
                           "min_elements_per_span": int(beam.min_elements_per_span),
                           "span": [_fields(s, _SPAN) for s in beam.spans],
                           "support": [{"kz": float(s.kz), "kt": float(s.kt), "continuous": bool(s.continuous)}
                                       for s in beam.supports],
                           "track": [_fields(t, _TRACK) for t in beam.tracks],
                           "point_mass": [_fields(pm, _POINT_MASS) for pm in beam.point_masses],
                           "joint_spring": [{"support": int(js.support), "k_rot": float(js.k_rot),
                                             "k_vert": float(js.k_vert)} for js in model.structure.joint_springs]}
        doc["structure"] = {k: v for k, v in structure.items() if v != []}
    else:
        if modes_file is None:
            raise ValueError("model_text: a mode-file model needs modes_file=")
        doc["modes"] = {"file": modes_file}
    z = model.damping
    if isinstance(z, DampingRule):
        doc["dynamics"] = {"damping_rule": {"zeta0": float(z.zeta0), "reference_hz": float(z.reference_hz),
                                            "exponent": float(z.exponent)},
                           "max_frequency_hz": float(model.max_frequency_hz)}
    else:
        doc["dynamics"] = {"damping": float(z) if isinstance(z, float) else [float(v) for v in z],
                           "max_frequency_hz": float(model.max_frequency_hz)}
    doc["solver"] = {"method": model.method}
    if model.dt is not None:
        doc["solver"]["dt"] = float(model.dt)
    if model.trains:
        refs = getattr(model, "train_refs", {})
        trains = {}
        for k, t in model.trains.items():
            if k not in refs and t.name not in _catalogue_names():
                raise ValueError(f"model_text: train {k!r} is not a catalogue train and its file is unknown; "
                                 "give it in the model file's [trains] table")
            trains[k] = refs.get(k, t.name)
        doc["trains"] = trains
    track = _track_table(getattr(model, "track_irregularity", None))
    if track is not None:
        doc["track"] = track
    if model.noise_levels:
        doc["noise"] = dict(model.noise_levels)
    if model.effects:
        doc["effect"] = [{"name": a.name, **{k: float(v) for k, v in a.params.items()}} for a in model.effects]
    return dumps(doc, comment=comment or None)


def write_model(model: Model, path: str | Path, *, overwrite: bool = False, modes_file: str | None = None,
                comment: str = "") -> Path:
    """Write ``model`` as a model file (see :func:`model_text`)."""
    path = Path(path)
    if path.exists() and not overwrite:
        raise FileExistsError(f"{path}: exists; pass overwrite=True to replace it")
    path.write_text(model_text(model, modes_file=modes_file, comment=comment), encoding="utf-8")
    return path


__all__ = ["BEAM_MODEL_FORMAT", "FORMAT", "model_text", "read_model", "write_model"]
