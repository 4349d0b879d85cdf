"""Inventory: a folder of bridges × a fleet → one verdict table per bridge; the ``tbi sweep``
command end to end; configuration errors that name the file, line and field."""

import csv
import json
from pathlib import Path

import numpy as np
import pytest

import tbi
from tbi.cli import main
from tbi.errors import ScenarioError
from tbi.fe import BeamModel, OutputPoint, Span
from tbi.io import write_modes
from tbi.sweep import sweep_speeds
from tbi.sweep.config import load_sweep_config
from tbi.trains import hslm_a

#: Simply supported spans of the bundled example's section, EI scaled so that f₁ differs.
SPANS = {"short_stiff": (15.0, 2.0), "ss25": (25.0, 1.0), "ss25_soft": (25.0, 0.64)}
EI_SS25 = 59367881040.4323  # f₁ = 5 Hz at 25 m (examples/ss25)


@pytest.fixture(scope="module")
def inventory(tmp_path_factory):
    folder = tmp_path_factory.mktemp("bridges")
    for name, (length, ei_scale) in SPANS.items():
        deck = Span(length=length, EI=EI_SS25 * ei_scale, GJ=3.0e10, m=15000.0, Im=15000.0 * 4.0)
        model = BeamModel(spans=(deck,), output_points=(OutputPoint("midspan", length / 2),
                                                        OutputPoint("midspan", length / 4)))
        write_modes(folder / f"{name}.modes", model.solve(max_frequency_hz=50.0, damping=0.01))
    (folder / "notes.txt").write_text("not a mode file")
    return folder


def config_text(folder: Path) -> str:
    return f"""
title = "inventory"
[inventory]
folder = "{folder}"
damping = 0.015
[trains]
names = ["HSLM-A1", "HSLM-A6"]
[speeds]
start_kmh = 160
stop_kmh = 400
step_kmh = 20
[solver]
method = "exact"
[outputs]
points = ["midspan"]
lowpass_hz = "en1990"
[check]
track = "slab"
"""


def test_inventory_gives_one_verdict_per_bridge(tmp_path, inventory, capsys):
    cfg = tmp_path / "inv.toml"
    cfg.write_text(config_text(inventory))
    out = tmp_path / "out"
    assert main(["sweep", str(cfg), "--out", str(out), "-q"]) == 3  # two bridges FAIL
    printed = capsys.readouterr().out
    rows = list(csv.DictReader((out / "verdicts.csv").open()))
    assert [r["bridge"] for r in rows] == sorted(SPANS)
    for r in rows:
        assert r["bridge"] in printed and r["verdict"] in printed
    # Each row equals the in-memory sweep of that bridge alone.
    for r in rows:
        bridge = tbi.Bridge.from_file(inventory / f"{r['bridge']}.modes", damping=0.015)
        sw = sweep_speeds(bridge, [hslm_a(1), hslm_a(6)], np.arange(160.0, 401.0, 20.0), outputs="midspan",
                          method="exact", lowpass_hz="en1990")
        c = sw.check(5.0)
        assert r["verdict"] == c["verdict"]
        assert float(r["max_acceleration_m_s2"]) == c["governing"]["max_acceleration_m_s2"]
        assert (r["governing_train"], float(r["governing_speed_kmh"]), r["governing_point"]) == (
            c["governing"]["train"], c["governing"]["speed_kmh"], c["governing"]["point"])
    verdicts = json.loads((out / "verdicts.json").read_text())
    assert {v["bridge"] for v in verdicts} == set(SPANS)
    report = (out / "report.md").read_text()
    for name in SPANS:
        assert f"| {name} |" in report
        assert (out / "plots" / f"{name}_vlim.png").stat().st_size > 10_000
        assert (out / f"peaks_{name}.npz").exists()
        points = list(csv.DictReader((out / f"points_{name}.csv").open()))
        assert len(points) == 2 and all(p["point"].startswith("midspan:") for p in points)
        top = max(float(p["max_acceleration_m_s2"]) for p in points)
        assert top == next(float(r["max_acceleration_m_s2"]) for r in rows if r["bridge"] == name)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["runs"]["total"] == 3 * 2 * 13
    # Resonance speeds v = f₁·D/j of the governing train (D = 18 m for HSLM-A1, 23 m for A6).
    b = summary["bridges"]["ss25"]
    gov = b["check"]["governing"]["train"]
    d = {"HSLM-A1": 18.0, "HSLM-A6": 23.0}[gov]
    f1 = b["frequencies_hz"][0]
    assert b["resonance_speeds_kmh"][f"f1·D/j ({gov})"] == pytest.approx([3.6 * f1 * d / j for j in (1, 2, 3, 4)])


@pytest.mark.parametrize("edit,field,line", [
    (lambda t: t.replace('step_kmh = 20', 'step_kmh = -20'), "speeds.step_kmh", 11),
    (lambda t: t.replace('method = "exact"', 'method = "rk4"'), "solver.method", 13),
    (lambda t: t.replace('[check]', '[check]\nstatistic = "median"'), "check.statistic", 18),
    (lambda t: t.replace('damping = 0.015', 'damping = 1.5'), "inventory.damping", 5),
    (lambda t: t.replace('[solver]', '[solver]\nmodel = "vbi"'), "solver.method", 14),  # VBI: Newmark only
    (lambda t: t.replace('[solver]', '[solver]\nwilson = 1.4'), "solver.wilson", 13),
    (lambda t: t.replace('folder = ', 'pattern = "*.none"\nfolder = '), "inventory.pattern", 4),
])
def test_config_errors_name_file_line_and_field(tmp_path, inventory, edit, field, line):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(edit(config_text(inventory)))
    with pytest.raises(ScenarioError) as e:
        load_sweep_config(cfg)
    assert e.value.field == field
    assert e.value.file == str(cfg)
    assert e.value.line == line


def test_bridge_and_inventory_are_exclusive(tmp_path, inventory):
    cfg = tmp_path / "both.toml"
    cfg.write_text(config_text(inventory) + f'\n[bridge]\nmodes = "{inventory / "ss25.modes"}"\n')
    with pytest.raises(ScenarioError, match="either"):
        load_sweep_config(cfg)
