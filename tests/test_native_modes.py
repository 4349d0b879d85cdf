"""The native mode file: round trip through the Python writer and the Rust reader, and a clear
error naming file, line and field for each kind of malformed file."""


import numpy as np
import pytest

import tbi
from analytic import ss_beam_modes
from tbi.errors import ModeFileError
from tbi.io import read_modes, write_modes


def test_round_trip_is_lossless(tmp_path):
    md = ss_beam_modes(25.0, 15000.0, 5.9e10, 4, n_nodes=21)
    md.damping = np.array([0.01, 0.02, np.nan, 0.015])
    md.sets["edge"] = tbi.NodeSet("nodes", np.array([1, 21]))
    path = write_modes(tmp_path / "b.modes", md)
    back = read_modes(path)
    assert np.array_equal(back.node_ids, md.node_ids)
    assert np.array_equal(back.coords, md.coords)
    assert np.array_equal(back.frequencies_hz, md.frequencies_hz)
    for c in md.shapes:
        assert np.array_equal(back.shapes[c], md.shapes[c])
    assert np.array_equal(back.damping[[0, 1, 3]], md.damping[[0, 1, 3]]) and np.isnan(back.damping[2])
    assert {k: (s.kind, list(s.node_ids)) for k, s in back.sets.items()} == \
        {k: (s.kind, list(s.node_ids)) for k, s in md.sets.items()}
    # The same simulation from the file and from memory.
    train = tbi.trains.hslm_a(1)
    a = tbi.simulate(tbi.Bridge.from_file(path), train, speed_kmh=250, outputs="midspan")
    b = tbi.simulate(tbi.Bridge(md), train, speed_kmh=250, outputs="midspan")
    assert np.array_equal(a.acceleration, b.acceleration)


def test_writer_never_overwrites_without_asking(tmp_path):
    md = ss_beam_modes(10.0, 1000.0, 1e9, 1, n_nodes=5)
    p = write_modes(tmp_path / "b.modes", md)
    before = p.read_text()
    with pytest.raises(FileExistsError):
        write_modes(p, ss_beam_modes(12.0, 1000.0, 1e9, 1, n_nodes=5))
    assert p.read_text() == before
    write_modes(p, ss_beam_modes(12.0, 1000.0, 1e9, 1, n_nodes=5), overwrite=True)
    assert p.read_text() != before


GOOD = """tbi-modes 1
units SI
nodes 3
1 0 0 0
2 12.5 0 0
3 25 0 0
modes 2 components uz ry
1 5.0 0.01
2 20.0 -
shape 1
1 0 -1e-3
2 1e-3 0
3 0 1e-3
shape 2
1 0 -2e-3
2 0 2e-3
3 0 -2e-3
set rail rail 3
1 2 3
set mid points 1
2
end
"""

# (description, text edit, expected line, expected field fragment, expected reason fragment)
MALFORMED = [
    ("duplicate node id", ("2 12.5 0 0", "1 12.5 0 0"), 5, "node id", "duplicate"),
    ("non-finite coordinate", ("3 25 0 0", "3 inf 0 0"), 6, "node x", "non-finite"),
    ("non-numeric value", ("2 1e-3 0", "2 abc 0"), 12, "shape 1 component 0", "not a number"),
    ("non-finite shape value", ("2 1e-3 0", "2 nan 0"), 12, "shape 1 component 0", "non-finite"),
    ("non-positive frequency", ("2 20.0 -", "2 0.0 -"), 9, "frequency_hz", "positive"),
    ("damping out of range", ("1 5.0 0.01", "1 5.0 1.5"), 8, "damping", "[0, 1)"),
    ("unordered rail nodes", ("set rail rail 3\n1 2 3", "set rail rail 3\n1 3 2"), 18, "set rail", "increasing x"),
    ("node count mismatch", ("nodes 3", "nodes 4"), 7, "node (id x y z)", "expected 4 columns"),
    ("mode count mismatch", ("modes 2", "modes 3"), 10, "mode (index frequency_hz damping)", "3 columns"),
    ("missing shape row", ("3 0 -2e-3\n", ""), 17, "shape 2", "fewer"),
    ("wrong column count", ("2 0 2e-3", "2 0 2e-3 5"), 16, "shape 2 row", "expected 3 columns"),
    ("unknown node in set", ("set mid points 1\n2", "set mid points 1\n9"), 21, "set mid id", "node 9"),
    ("unknown component", ("components uz ry", "components uz ryy"), 7, "modes components", "unknown component"),
    ("uz missing", ("components uz ry", "components ux ry"), 7, "modes components", "'uz' is required"),
    ("unsupported version", ("tbi-modes 1", "tbi-modes 7"), 1, "version", "not supported"),
    ("unsupported units", ("units SI", "units mm-t-s"), 2, "units", "only 'SI'"),
    ("truncated file", ("end\n", ""), 21, "set or end", "unexpected end of file"),
]


@pytest.mark.parametrize("what,edit,line,field,reason", MALFORMED, ids=[m[0] for m in MALFORMED])
def test_malformed_file_gives_a_clear_error(tmp_path, what, edit, line, field, reason):
    assert edit[0] in GOOD, what
    path = tmp_path / "bad.modes"
    path.write_text(GOOD.replace(edit[0], edit[1], 1))
    with pytest.raises(ModeFileError) as e:
        tbi.Bridge.from_file(path)
    msg = str(e.value)
    assert "bad.modes" in msg and f"line {line}" in msg, msg
    assert field in msg and reason in msg, msg
    assert e.value.line == line and field in e.value.field


def test_missing_output_set_names_the_set(tmp_path):
    path = tmp_path / "b.modes"
    path.write_text(GOOD)
    bridge = tbi.Bridge.from_file(path)
    with pytest.raises(ModeFileError, match=r"b\.modes.*set midspan.*no node set named 'midspan'"):
        tbi.simulate(bridge, tbi.trains.hslm_a(1), speed_kmh=200, outputs="midspan")


def test_missing_file_and_unknown_format(tmp_path):
    with pytest.raises(FileNotFoundError, match="nope.modes"):
        tbi.Bridge.from_file(tmp_path / "nope.modes")
    with pytest.raises(ValueError, match="cannot tell the format"):
        tbi.Bridge.from_file(tmp_path / "bridge.xyz")


def test_file_without_rail_set_is_refused(tmp_path):
    path = tmp_path / "b.modes"
    path.write_text(GOOD.replace("set rail rail 3", "set rail nodes 3"))
    with pytest.raises(ModeFileError, match=r"no 'rail' node set"):
        tbi.Bridge.from_file(path)
