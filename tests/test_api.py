"""The Python API: cheap model variants, warnings of the code rules, the low-pass, parameter
errors, and the GIL released during long runs."""

import threading
import time
from types import SimpleNamespace

import numpy as np
import pytest

import tbi
from analytic import ss_beam_modes
from tbi.signal import lowpass

L, M, EI = 25.0, 15000.0, 59367881040.4323


@pytest.fixture(scope="module")
def bridge():
    return tbi.Bridge(ss_beam_modes(L, M, EI, 3))


def test_variants_change_only_what_they_say(bridge):
    train = tbi.trains.hslm_a(1)
    base = tbi.simulate(bridge, train, speed_kmh=300, outputs="midspan")
    damped = bridge.with_damping(0.05)
    assert np.allclose(damped.damping, 0.05) and np.array_equal(damped.frequencies_hz, bridge.frequencies_hz)
    assert tbi.simulate(damped, train, speed_kmh=300, outputs="midspan").max_abs_acceleration()[0] < \
        base.max_abs_acceleration()[0]
    stiff = bridge.with_frequency_scale(1.1)
    assert np.allclose(stiff.frequencies_hz, 1.1 * bridge.frequencies_hz)
    # Stiffness x 1.21 with the same shapes: quasi-static deflection / 1.21 at crawling speed.
    one = SimpleNamespace(name="P", axle_positions_m=np.array([0.0]), axle_loads_n=np.array([1e5]))
    w0 = tbi.simulate(bridge, one, speed_kmh=2, outputs="midspan", dt=2e-3).max_abs_displacement()[0]
    w1 = tbi.simulate(stiff, one, speed_kmh=2, outputs="midspan", dt=2e-3).max_abs_displacement()[0]
    assert w0 / w1 == pytest.approx(1.21, rel=2e-3)
    first = bridge.with_modes([0])
    assert first.n_modes == 1 and first.mode_index.tolist() == [0]
    assert bridge.with_modes(cutoff="en1990").n_modes == 3
    assert bridge.with_modes(max_frequency_hz=25).n_modes == 2
    # The original is untouched.
    assert bridge.n_modes == 3 and np.allclose(bridge.damping, 0.01)


def test_variants_share_the_output_cache(bridge):
    pts = bridge.output_points("midspan")
    assert bridge.with_damping(0.02).output_points("midspan") is pts
    assert bridge.with_modes([0, 1]).output_points("midspan") is not pts


def test_code_rule_warnings(bridge):
    train = tbi.trains.hslm_a(1)
    with pytest.warns(tbi.TbiWarning, match="dt-too-large"):
        r = tbi.simulate(bridge, train, speed_kmh=300, outputs="midspan", dt=3e-3)
    assert r.warnings[0][0] == "dt-too-large"
    with pytest.warns(tbi.TbiWarning, match="modes-below-cutoff"):
        tbi.simulate(bridge.with_modes([0]), train, speed_kmh=300, outputs="midspan")


def test_lowpass_on_modal_accelerations_equals_filtering_the_outputs(bridge):
    r = tbi.simulate(bridge, tbi.trains.hslm_a(3), speed_kmh=280, outputs=["midspan", 6.25],
                     lowpass_hz="en1990")
    assert r.meta["lowpass_hz"] == pytest.approx(45.0, rel=1e-12)
    direct = lowpass(r.acceleration_raw, r.meta["lowpass_hz"], r.dt)
    assert np.allclose(r.acceleration, direct, rtol=0, atol=1e-12 * np.abs(direct).max())
    assert r.q is None  # the modal histories used internally are not returned unless asked


@pytest.mark.parametrize("kwargs,match", [
    (dict(speed_kmh=-10), "speed"),
    (dict(speed_kmh=100, speed_m_s=20), "exactly one"),
    (dict(speed_kmh=100, dt=0.0), "dt"),
    (dict(speed_kmh=100, method="rk4"), "method"),
    (dict(speed_kmh=100, gamma=0.4, beta=0.3), "gamma >= 1/2"),
    (dict(speed_kmh=100, dt=0.05, beta=1 / 12), "conditionally stable"),
    (dict(speed_kmh=100, outputs=99.0), "outside rail line"),
    (dict(speed_kmh=100, tail_s=-1), "tail_s"),
])
def test_bad_parameters_are_clear_errors(bridge, kwargs, match):
    with pytest.raises(ValueError, match=match):
        tbi.simulate(bridge, tbi.trains.hslm_a(1), **{"outputs": "midspan", **kwargs})


def test_left_rail_share_splits_the_load_between_the_rails():
    """Two rails with different shapes (the right one at half the left amplitude): the
    response is linear in the left-rail share, and all-on-the-right is half all-on-the-left."""
    md = ss_beam_modes(L, M, EI, 3)
    n = md.n_nodes
    right_ids = md.node_ids + 1000
    md.node_ids = np.concatenate([md.node_ids, right_ids])
    md.coords = np.vstack([md.coords + [0, 0.7175, 0], md.coords - [0, 0.7175, 0]])
    md.shapes = {c: np.hstack([v, 0.5 * v]) for c, v in md.shapes.items()}
    md.sets = {"left": tbi.NodeSet("rail", md.node_ids[:n]), "right": tbi.NodeSet("rail", right_ids),
               "midspan": md.sets["midspan"]}
    b = tbi.Bridge(md)
    one = SimpleNamespace(name="P", axle_positions_m=np.array([0.0]), axle_loads_n=np.array([1e5]))

    def run(share):
        return tbi.simulate(b, one, speed_kmh=100, outputs="midspan", track=tbi.Track("left", "right", share))

    left, right, half = run(1.0), run(0.0), run(0.5)
    assert np.allclose(right.displacement, 0.5 * left.displacement, rtol=0, atol=1e-15)
    assert np.allclose(half.displacement, 0.5 * (left.displacement + right.displacement), rtol=0, atol=1e-15)


def test_long_runs_release_the_gil(bridge):
    """A Python thread keeps running while simulate() works in Rust.

    The run is lengthened (more output points, then a slower train) until it lasts long
    enough to tell, so the test does not depend on how fast the machine or the engine is.
    A run that held the GIL would let the 1 ms ticker in at most at its start and end.
    """
    train = tbi.trains.hslm_a(1)
    ticks = []
    stop = threading.Event()

    def ticker():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    t = threading.Thread(target=ticker)
    t.start()
    try:
        n_points, speed_kmh = 1, 10.0
        for _ in range(8):
            t0 = time.perf_counter()
            outputs = np.linspace(1.0, 24.0, n_points)
            tbi.simulate(bridge, train, speed_kmh=speed_kmh, outputs=outputs, dt=2e-4, tail_s=0.0)
            t1 = time.perf_counter()
            if t1 - t0 > 0.1:
                break
            if n_points < 64:
                n_points *= 4
            else:
                speed_kmh /= 2
    finally:
        stop.set()
        t.join()
    during = [x for x in ticks if t0 < x < t1]
    assert t1 - t0 > 0.1, "the run is too short to tell"
    assert len(during) >= 10


def test_bridge_rails_are_extracted_by_the_core_as_from_the_arrays():
    """Bridge(modes) has the core extract its rail lines from the 'rail' sets of the mode data
    (ModalBridge.from_mode_data); they equal a ModalBridge built from rail arrays taken out of
    the same data by hand (values uz, slopes −ry), to the last bit; rail nodes out of order
    are refused with the set named."""
    import dataclasses

    from tbi import _core
    from tbi.errors import ModeFileError
    from tbi.io.modedata import NodeSet

    modes = ss_beam_modes(L, M, EI, 3)
    for name, s in modes.sets.items():
        if s.kind == "rail":
            idx = np.array([list(modes.node_ids).index(n) for n in s.node_ids])
            rails = [(name, modes.coords[idx, 0], np.ascontiguousarray(modes.shapes["uz"][:, idx].T),
                      np.ascontiguousarray(-modes.shapes["ry"][:, idx].T) if "ry" in modes.shapes else None)]
            by_hand = _core.ModalBridge(modes.frequencies_hz, np.full(modes.n_modes, 0.02), rails)
            bridge = tbi.Bridge(modes, damping=0.02)
            x = np.linspace(-1.0, L + 1.0, 101)
            for got, want in zip(bridge.rail_shapes(name, x), by_hand.rail_shapes(name, x)):
                np.testing.assert_array_equal(got, want)
            shuffled = dataclasses.replace(modes, sets={**modes.sets, name: NodeSet("rail", s.node_ids[::-1])})
            with pytest.raises(ModeFileError, match="strictly increasing x") as err:
                tbi.Bridge(shuffled)
            assert err.value.field == f"set {name}"
