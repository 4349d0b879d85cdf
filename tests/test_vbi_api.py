"""The VBI API: catalogue trains, tbi.simulate with model="vbi", results, errors."""

import numpy as np
import pytest

import tbi
from analytic import ss_beam_modes
from conftest import REPO
from tbi.errors import TrainFileError
from tbi.trains.vbi_train import shipped_vbi_file

L, M = 25.0, 15e3
EI = (2 * np.pi * 5.0) ** 2 * M * (L / np.pi) ** 4


@pytest.fixture(scope="module")
def beam():
    return tbi.Bridge.from_modes(ss_beam_modes(L, M, EI, 3, n_nodes=51))


def test_catalogue_trains_as_vbi_keep_the_tlm_axle_layout_and_loads():
    """HSLM-A1 … A10 as VBI trains: the axle layout of EN 1991-2 (the TLM positions, exactly)
    and static axle loads equal to P within 0.013 % (docs/vbi-matrices.md §6)."""
    for n in (1, 4, 10):
        tlm, vbi = tbi.trains.hslm_a(n), tbi.trains.hslm_a(n, model="vbi")
        assert isinstance(vbi, tbi.trains.VbiTrain) and vbi.model == "vbi"
        np.testing.assert_allclose(vbi.axle_positions_m, tlm.axle_positions_m, atol=1e-9)
        np.testing.assert_allclose(vbi.axle_loads_n, tlm.axle_loads_n, rtol=1.3e-4)
        assert vbi.n_wheelsets == tlm.n_axles and vbi.n_wheelset_dofs == 2 * tlm.n_axles
        assert len(vbi.dof_labels) == vbi.n_vehicle_dofs
        assert vbi.car_body_labels[0] == "P1.body" and vbi.car_body_labels[-1] == "P2.body"
    for builder in (tbi.trains.renfe_s100, tbi.trains.renfe_s102, tbi.trains.metro_type_a):
        t = builder(model="vbi")
        assert t.n_axles == builder().n_axles and t.max_frequency_hz > 1.0
    assert tbi.trains.get("hslm-a7", model="vbi").name == "HSLM-A7"
    with pytest.raises(ValueError, match="model"):
        tbi.trains.hslm_a(1, model="fem")


def test_a_vbi_train_runs_as_moving_loads_and_the_model_follows_the_train(beam):
    """model="tlm" with a VbiTrain is the AxleTrain of its static loads (identical results);
    without ``model`` a VbiTrain runs coupled. (The coupled model's limits — moving load for a
    soft suspension, moving mass for a stiff one, quasi-static at low speed — are checked
    against closed forms in crates/tbi-core/tests/vbi_limits.rs.)"""
    vbi = tbi.trains.hslm_a(1, model="vbi")
    a = tbi.simulate(beam, vbi, speed_kmh=200, outputs=[L / 2], model="tlm")
    b = tbi.simulate(beam, vbi.as_axle_train(), speed_kmh=200, outputs=[L / 2])
    np.testing.assert_array_equal(a.displacement, b.displacement)
    assert a.vehicle is None and a.meta["model"] == "tlm"
    c = tbi.simulate(beam, vbi, speed_kmh=200, outputs=[L / 2], record_vehicle=False)
    assert c.meta["model"] == "vbi" and c.vehicle.displacement is None
    assert c.t.size == a.t.size and not np.array_equal(c.displacement, a.displacement)


def test_result_fields_shapes_npz_and_indices(beam, tmp_path):
    vbi = tbi.trains.hslm_a(1, model="vbi")
    r = tbi.simulate(beam, vbi, speed_kmh=250, outputs=[L / 2], tail_s=0.1)
    nt = r.t.size
    v = r.vehicle
    assert v.car_body_acceleration.shape == (nt, len(vbi.car_body_labels))
    assert v.wheel_forces.shape == (nt, vbi.n_wheelsets, 2)
    assert v.static_wheel_loads.shape == (vbi.n_wheelsets, 2)
    assert v.displacement.shape == (nt, vbi.n_vehicle_dofs) and v.acceleration.shape == v.displacement.shape
    assert v.contact_forces().shape == (nt, 2 * vbi.n_wheelsets) and len(v.wheel_labels) == 2 * vbi.n_wheelsets
    np.testing.assert_allclose(v.static_wheel_loads.sum(axis=1), vbi.axle_loads_n, rtol=1e-12)
    # Smooth rails: every wheel starts at its static load.
    np.testing.assert_allclose(v.wheel_forces[0], v.static_wheel_loads, rtol=1e-9)
    # The raw series feed the indices directly.
    unloading = tbi.indices.wheel_unloading(v.contact_forces(), v.static_loads(), dt=r.dt)
    np.testing.assert_allclose(unloading.max_ratio, v.unloading_ratio().max(axis=0), rtol=1e-12)
    comfort = tbi.indices.car_body_comfort(v.car_body_acceleration, dt=r.dt)
    assert len(comfort.max_abs_acceleration) == len(vbi.car_body_labels)
    s = r.summary()
    assert s["model"] == "vbi" and len(s["vehicle"]["max_abs_car_body_acceleration_m_s2"]) == len(v.car_body_labels)
    path = r.to_npz(tmp_path / "vbi.npz")
    with np.load(path) as z:
        np.testing.assert_array_equal(z["vehicle_wheel_forces"], v.wheel_forces)
        assert list(z["vehicle_car_body_labels"]) == v.car_body_labels


def test_irregularity_run_records_the_seed_and_is_reproducible(beam):
    vbi = tbi.trains.hslm_a(1, model="vbi")
    irr = tbi.track.Irregularity("claus-schiehlen", seed=11)
    runs = [tbi.simulate(beam, vbi, speed_kmh=250, outputs=[L / 2], irregularity=irr, x_start=-15.0, tail_s=0.1,
                         record_vehicle=False) for _ in range(2)]
    np.testing.assert_array_equal(runs[0].vehicle.wheel_forces, runs[1].vehicle.wheel_forces)
    assert runs[0].meta["irregularity_seed"] == 11 and runs[0].meta["irregularity"]["spectrum"] == "claus-schiehlen"
    smooth = tbi.simulate(beam, vbi, speed_kmh=250, outputs=[L / 2], x_start=-15.0, tail_s=0.1, record_vehicle=False)
    # The irregularity loads the wheels: the wheel-force range grows.
    rng = lambda r: np.ptp(r.vehicle.wheel_forces)  # noqa: E731
    assert rng(runs[0]) > 2 * rng(smooth)
    other = tbi.simulate(beam, vbi, speed_kmh=250, outputs=[L / 2], x_start=-15.0, tail_s=0.1, record_vehicle=False,
                         irregularity=tbi.track.Irregularity("claus-schiehlen", seed=12))
    assert not np.array_equal(other.vehicle.wheel_forces, runs[0].vehicle.wheel_forces)


def test_bad_inputs_give_clear_errors_not_crashes(beam):
    vbi = tbi.trains.hslm_a(1, model="vbi")
    with pytest.raises(ValueError, match="needs a multibody train"):
        tbi.simulate(beam, tbi.trains.hslm_a(1), speed_kmh=200, model="vbi")
    with pytest.raises(ValueError, match="model='vbi'"):
        tbi.simulate(beam, tbi.trains.hslm_a(1), speed_kmh=200, irregularity=tbi.track.Irregularity())
    with pytest.raises(ValueError, match="Newmark only"):
        tbi.simulate(beam, vbi, speed_kmh=200, method="exact")
    with pytest.raises(ValueError, match="half_gauge"):
        tbi.simulate(beam, vbi, speed_kmh=200, half_gauge_m=float("nan"))
    with pytest.raises(ValueError, match="gamma, beta"):
        tbi.simulate(beam, vbi, speed_kmh=200, gamma=0.4)  # beta < 1/4 needs a step check, gamma < 1/2 never runs
    with pytest.raises(ValueError, match="dt"):
        tbi.simulate(beam, vbi, speed_kmh=200, dt=-1.0)
    # A custom train that is not a train: the matrix is named.
    with pytest.raises(ValueError, match="M_v"):
        tbi.trains.VbiTrain.from_matrices(
            "bad", mass_v=[[-1.0]], damping_v=[[0.0]], stiffness_v=[[1.0]], damping_vw=[[0.0, 0.0]],
            stiffness_vw=[[-1.0, 0.0]], mass_w=np.eye(2), damping_w=np.zeros((2, 2)), stiffness_w=np.diag([1.0, 0]),
            gravity_v=[-1.0], gravity_w=[-1.0, 0.0], axle_distances_m=[0.0])
    with pytest.raises(ValueError, match="wheelset DOFs"):
        tbi.trains.VbiTrain.from_matrices(
            "bad", mass_v=[[1.0]], damping_v=[[0.0]], stiffness_v=[[1.0]], damping_vw=[[0.0, 0.0]],
            stiffness_vw=[[-1.0, 0.0]], mass_w=np.eye(2), damping_w=np.zeros((2, 2)), stiffness_w=np.diag([1.0, 0]),
            gravity_v=[-1.0], gravity_w=[-1.0, 0.0], axle_distances_m=[0.0, 1.0])


def test_vbi_train_files_name_the_file_and_line(tmp_path):
    text = shipped_vbi_file("metro_type_a.toml")
    t = tbi.trains.VbiTrain.from_toml(text, file="metro.toml")
    assert t.name == "Metro-Type-A-8" and t.n_wheelsets == 32
    with pytest.raises(ValueError, match="pass name="):
        tbi.trains.VbiTrain.from_toml(shipped_vbi_file("hslm_a.toml"))
    assert tbi.trains.VbiTrain.from_toml(shipped_vbi_file("hslm_a.toml"), name="hslm-a2").name == "HSLM-A2"
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace("wheelset_mass_kg =", "wheelset_mas_kg ="))
    with pytest.raises(TrainFileError) as e:
        tbi.trains.load_vbi_train(bad)
    assert e.value.file == str(bad) and e.value.line is not None and "wheelset_mas" in str(e.value)
    negative = tmp_path / "neg.toml"
    negative.write_text(text.replace("body_mass_kg = 42510.0", "body_mass_kg = -1.0"))
    with pytest.raises(TrainFileError, match=r"cars\[0\]\.body\.mass"):
        tbi.trains.load_vbi_train(negative)


@pytest.mark.parametrize("builder", [tbi.trains.renfe_s100, tbi.trains.renfe_s102, tbi.trains.metro_type_a])
def test_real_trains_run_coupled_from_the_catalogue_entry_points(beam, builder):
    """tbi.trains.renfe_s100(model="vbi") etc. (and tbi.trains.get by name) run as coupled
    passages: every wheel starts at its static load, the static loads sum to the weight, and
    the car bodies respond."""
    train = builder(model="vbi")
    assert tbi.trains.get(builder.__name__.replace("_", "-"), model="vbi").name == train.name
    r = tbi.simulate(beam, train, speed_kmh=200, outputs=[L / 2], tail_s=0.1, record_vehicle=False)
    v = r.vehicle
    assert r.meta["model"] == "vbi" and v.car_body_labels == train.car_body_labels
    np.testing.assert_allclose(v.wheel_forces[0], v.static_wheel_loads, rtol=1e-9)
    assert v.static_wheel_loads.sum() == pytest.approx(train.total_load_n, rel=1e-12)
    assert 0 < v.comfort().max_abs_acceleration.max() < 1.0


@pytest.mark.parametrize("n, speed_kmh", [(1, 324.0), (4, 250.0)])
def test_one_millisecond_is_enough_for_the_deck_acceleration(n, speed_kmh):
    """The dt criterion of issue 6 on the bundled span (modes up to the EN 1990 cut-off, 4
    modes to 28.3 Hz), at a resonance (HSLM-A1, 324 km/h) and off it: max deck acceleration at
    dt = 1 ms within 1 % of dt = 0.5 ms (measured 0.08 %, 0.54 %), max deflection within 0.1 %
    (measured ≤ 0.04 %). The benchmark bridge (25 modes) is checked in benches/vbi_bench.py and
    crates/tbi-core/tests/vbi_benchmark_dt.rs."""
    import warnings

    bridge = tbi.Bridge.from_file(REPO / "examples" / "ss25" / "ss25.modes", damping=0.01).with_modes(cutoff="en1990")
    train = tbi.trains.hslm_a(n, model="vbi")
    runs = []
    for dt in (1e-3, 5e-4):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", tbi.TbiWarning)  # all modes up to the cut-off are kept
            runs.append(tbi.simulate(bridge, train, speed_kmh=speed_kmh, outputs="deck_axis", x_start=-15.0, dt=dt,
                                     record_vehicle=False))
    coarse, fine = runs
    assert coarse.max_abs_acceleration().max() == pytest.approx(fine.max_abs_acceleration().max(), rel=1e-2)
    assert coarse.max_abs_displacement().max() == pytest.approx(fine.max_abs_displacement().max(), rel=1e-3)
