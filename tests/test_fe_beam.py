"""Beam FE model (tbi.fe) against closed forms and independent computations.

Tolerances follow from the discretisation error of the elements (h = element length,
k = wavenumber of the mode):

* Hermite bending, consistent mass: relative frequency error ≈ (kh)⁴/1440 (ω² error
  (kh)⁴/720), e.g. 6.8e-6 for mode 5 of a 25 m span with h = 0.5 m.
* Linear torsion, consistent mass: the discrete system is solved exactly by
  ω_h² = (6c²/h²)(1 − cos kh)/(2 + cos kh), c² = GJ/Im; its error against the continuum is
  ≈ (kh)²/24 (4.1e-3 for mode 5 above).
* Static deflections from Hermite elements with consistent point loads are exact at nodes,
  so they are checked to round-off (1e-9).
"""

from __future__ import annotations

import dataclasses
import math
import re

import numpy as np
import pytest
from scipy.optimize import brentq

from tbi.fe import (BeamModel, OutputPoint, PointLoad, PointMass, Span, Support, Track, assemble,
                    en1991_max_frequency_hz, solve_eigenproblem)
from tbi.fe import elements
from tbi.io.modedata import ModeData

L = 25.0
EI = 59367881040.4323   # f1 = 5 Hz for m = 15 t/m (shared bench ss25)
M_LIN = 15000.0
GJ = 3.0e10
IM = 1.2e5               # torsion f1 = (1/2L)·√(GJ/Im) = 10 Hz
H = 0.5                  # default element size


def deck(**kw) -> Span:
    values = dict(length=L, EI=EI, GJ=GJ, m=M_LIN, Im=IM)
    values.update(kw)
    return Span(**values)


def f_bending_ss(n, length=L, ei=EI, m=M_LIN):
    """Simply supported Euler–Bernoulli beam: f_n = (n²π/2L²)·√(EI/m)."""
    return n**2 * math.pi / (2 * length**2) * math.sqrt(ei / m)


def f_torsion_fork(n, length=L):
    """St-Venant bar with fork supports: f_n = (n/2L)·√(GJ/Im)."""
    return n / (2 * length) * math.sqrt(GJ / IM)


def set_values(md: ModeData, name: str, component: str = "uz") -> np.ndarray:
    """(m, k) shape values of ``component`` at the nodes of set ``name``."""
    index = {int(i): j for j, i in enumerate(md.node_ids)}
    cols = [index[int(i)] for i in md.sets[name].node_ids]
    return md.shapes[component][:, cols]


def split_bending_torsion(md: ModeData) -> tuple[np.ndarray, np.ndarray]:
    """Indices of pure bending and pure torsion modes (a symmetric deck decouples them)."""
    uz = np.abs(set_values(md, "deck_axis", "uz")).max(axis=1)
    rx = np.abs(set_values(md, "deck_axis", "rx")).max(axis=1) * 1.0  # × 1 m
    bending = np.flatnonzero(uz > 1e6 * rx)
    torsion = np.flatnonzero(rx > 1e6 * uz)
    assert bending.size + torsion.size == md.n_modes, "modes should be pure bending or torsion"
    return bending, torsion


@pytest.fixture(scope="module")
def single_span() -> ModeData:
    model = BeamModel(spans=(deck(),), output_points=(OutputPoint("midspan", L / 2),))
    # Bending modes at 5n² Hz, torsion at ≈10n Hz: 20 modes hold bending modes 1–5.
    return model.solve(n_modes=20)


# -- elements ---------------------------------------------------------------------------------

def test_element_matrices_are_symmetric_with_rigid_body_null_space():
    h, ei, m = 0.7, 3.0e9, 8000.0
    k = elements.bending_stiffness(h, ei)
    mm = elements.bending_mass(h, m)
    assert np.allclose(k, k.T, rtol=0, atol=1e-6 * abs(k).max())
    assert np.allclose(mm, mm.T, rtol=0, atol=1e-12 * abs(mm).max())
    assert np.all(np.linalg.eigvalsh(mm) > 0)
    # Translation w = 1 and rotation w = −x·θ (θy = θ, since dw/dx = −θy) cost no strain energy.
    translation = np.array([1.0, 0.0, 1.0, 0.0])
    rotation = np.array([0.0, 1.0, -h, 1.0])
    assert np.allclose(k @ translation, 0, atol=1e-6 * abs(k).max())
    assert np.allclose(k @ rotation, 0, atol=1e-6 * abs(k).max())
    assert translation @ mm @ translation == pytest.approx(m * h, rel=1e-14)
    # Hermite shape functions interpolate that rotation exactly: w(s) = −s·h.
    assert elements.hermite_shape(0.3, h) @ rotation == pytest.approx(-0.3 * h, rel=1e-13)
    kt = elements.torsion_stiffness(h, 2.0e9)
    assert np.allclose(kt @ np.ones(2), 0)
    assert np.ones(2) @ elements.torsion_mass(h, 5.0e4) @ np.ones(2) == pytest.approx(5.0e4 * h)


# -- simply supported span --------------------------------------------------------------------

def test_simply_supported_bending_frequencies(single_span):
    bending, _ = split_bending_torsion(single_span)
    assert bending.size >= 5
    f = single_span.frequencies_hz[bending[:5]]
    expected = np.array([f_bending_ss(n) for n in range(1, 6)])
    # (kh)⁴/1440 ≤ 6.8e-6 for n ≤ 5, h = 0.5 m, L = 25 m.
    np.testing.assert_allclose(f, expected, rtol=1e-5)


def test_simply_supported_torsion_frequencies(single_span):
    _, torsion = split_bending_torsion(single_span)
    n = np.arange(1, torsion.size + 1)
    f = single_span.frequencies_hz[torsion]
    kh = n * math.pi / L * H
    c2 = GJ / IM
    f_discrete = np.sqrt(6 * c2 / H**2 * (1 - np.cos(kh)) / (2 + np.cos(kh))) / (2 * math.pi)
    # The FE system is the discrete one exactly: only eigensolver round-off remains.
    np.testing.assert_allclose(f, f_discrete, rtol=1e-9)
    # Against the continuum, the consistent-mass error is ≈ (kh)²/24 (positive): allow 1.1×.
    f_exact = f_torsion_fork(n)
    assert np.all(f >= f_exact)
    assert np.all((f - f_exact) / f_exact <= 1.1 * kh**2 / 24)


def test_first_mode_shape_at_midspan(single_span):
    phi_mid = set_values(single_span, "midspan")[0, 0]
    # Nodal amplitudes converge like the frequencies: (kh)⁴/720 = 2.2e-8 here; tolerance 1e-6.
    assert phi_mid == pytest.approx(math.sqrt(2 / (M_LIN * L)), rel=1e-6)
    # Deck axis follows sin(πx/L) with the same amplitude.
    x = single_span.coords[np.searchsorted(single_span.node_ids, single_span.sets["deck_axis"].node_ids), 0]
    np.testing.assert_allclose(set_values(single_span, "deck_axis")[0],
                               math.sqrt(2 / (M_LIN * L)) * np.sin(math.pi * x / L),
                               rtol=0, atol=1e-6 * phi_mid)
    # ry = θy = −dw/dx: at x = 0 the slope of mode 1 is +π/L·amplitude, so ry < 0.
    ry0 = set_values(single_span, "deck_axis", "ry")[0, 0]
    assert ry0 == pytest.approx(-math.pi / L * math.sqrt(2 / (M_LIN * L)), rel=1e-6)


def test_modes_are_mass_orthonormal_and_reproducible():
    model = BeamModel(spans=(deck(), deck(length=20.0, EI=3e10)),
                      tracks=(Track(eccentricity=1.8),),
                      point_masses=(PointMass(x=30.0, mass=2.0e4, y=2.5, Ix=1.0e4),))
    md = model.solve(n_modes=20)
    asm = assemble(model)
    # The deck-axis nodes carry every DOF (w = uz, θx = rx, θy = ry) in mesh order.
    psi = np.stack([set_values(md, "deck_axis", c) for c in ("uz", "rx", "ry")], axis=2)
    psi = psi.reshape(md.n_modes, -1).T
    np.testing.assert_allclose(psi.T @ (asm.M @ psi), np.eye(md.n_modes), rtol=0, atol=1e-10)
    omega2 = (2 * math.pi * md.frequencies_hz) ** 2
    np.testing.assert_allclose(psi.T @ (asm.K @ psi), np.diag(omega2), rtol=0, atol=1e-9 * omega2.max())
    assert np.all(np.diff(md.frequencies_hz) >= 0)
    again = model.solve(n_modes=20)
    for c in md.shapes:
        np.testing.assert_array_equal(md.shapes[c], again.shapes[c])
    # Sign rule: the first largest-|uz| entry of each mode is positive.
    for j in range(md.n_modes):
        uz = md.shapes["uz"][j]
        first = np.flatnonzero(np.abs(uz) >= (1 - 1e-6) * np.abs(uz).max())[0]
        assert uz[first] > 0


# -- continuous beam and bearings ------------------------------------------------------------

def test_two_span_continuous_beam():
    md = BeamModel(spans=(deck(), deck())).solve(n_modes=6)
    bending, _ = split_bending_torsion(md)
    f1, f2 = md.frequencies_hz[bending[:2]]
    # Mode 1: antisymmetric, each span moves as a simply supported span.
    assert f1 == pytest.approx(f_bending_ss(1), rel=1e-6)
    # Mode 2: symmetric, each span pinned–clamped: tan λL = tanh λL, λL = 3.9266.
    lam_l = brentq(lambda x: math.tan(x) - math.tanh(x), 3.8, 4.0, xtol=1e-14)
    assert lam_l == pytest.approx(3.9266, abs=1e-4)
    f2_exact = lam_l**2 / (2 * math.pi * L**2) * math.sqrt(EI / M_LIN)
    # kh = 3.93/L·h: (kh)⁴/1440 ≈ 2.6e-8 → 1e-6.
    assert f2 == pytest.approx(f2_exact, rel=1e-6)


def test_deck_joint_makes_independent_simply_supported_decks():
    model = BeamModel(spans=(deck(), deck()), supports=(Support(), Support(continuous=False), Support()))
    md = model.solve(n_modes=4)
    bending, _ = split_bending_torsion(md)
    np.testing.assert_allclose(md.frequencies_hz[bending[:2]], f_bending_ss(1), rtol=1e-6)
    x_axis = md.coords[np.searchsorted(md.node_ids, md.sets["deck_axis"].node_ids), 0]
    joint = np.flatnonzero(np.isclose(x_axis, L))
    assert joint.size == 2  # both deck ends on the axis
    # Rail lines must have strictly increasing x: one node at the joint, mean of the two ends.
    x_rail = md.coords[np.searchsorted(md.node_ids, md.sets["rail_left"].node_ids), 0]
    assert np.all(np.diff(x_rail) > 0)
    at_joint = int(np.flatnonzero(np.isclose(x_rail, L))[0])
    ry_axis = set_values(md, "deck_axis", "ry")
    np.testing.assert_allclose(set_values(md, "rail_left", "ry")[:, at_joint], ry_axis[:, joint].mean(axis=1),
                               rtol=1e-14, atol=0)
    assert np.all(np.abs(np.diff(ry_axis[bending[:2]][:, joint], axis=1)) > 0)  # a real kink
    # Equal decks give a repeated eigenvalue; the basis is made canonical: one mode per deck.
    w = set_values(md, "deck_axis")[bending[:2]]
    on_first_deck = x_axis <= L
    assert np.abs(w[0, ~on_first_deck]).max() < 1e-12 * np.abs(w[0]).max()
    assert np.abs(w[1, on_first_deck]).max() < 1e-12 * np.abs(w[1]).max()


def test_repeated_eigenvalue_basis_does_not_depend_on_the_solver_basis():
    from tbi.fe.modes import canonical_cluster_basis

    model = BeamModel(spans=(deck(), deck()), supports=(Support(), Support(continuous=False), Support()))
    asm = assemble(model)
    lam, vec = solve_eigenproblem(asm, n_modes=2)  # the 5 Hz pair, one per deck
    assert lam[1] - lam[0] <= 1e-9 * lam[1]  # one repeated eigenvalue within round-off
    angle = 0.7
    rotation = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
    again = canonical_cluster_basis(lam, vec @ rotation, asm.M)
    np.testing.assert_allclose(again, vec, rtol=0, atol=1e-10 * np.abs(vec).max())


def _spring_supported_beta(kz: float) -> float:
    """First (symmetric) mode of a simply supported beam on two vertical springs kz.

    w = A cos βξ + D cosh βξ, ξ = x − L/2, a = L/2; w''(a) = 0 and EI w'''(a) = kz w(a) give
    EI β³ (sin βa + cos βa tanh βa) = 2 kz cos βa.
    """
    a = L / 2

    def residual(beta):
        return EI * beta**3 * (math.sin(beta * a) + math.cos(beta * a) * math.tanh(beta * a)) \
            - 2 * kz * math.cos(beta * a)

    return brentq(residual, 1e-6 / L, math.pi / L, xtol=1e-15)


def test_elastic_bearings_lower_the_frequency_to_the_analytic_value():
    kz = 2.0e8  # about the midspan stiffness 48 EI/L³ = 1.8e8 N/m: a strong effect
    model = BeamModel(spans=(deck(),), supports=(Support(kz=kz), Support(kz=kz)))
    f1 = model.solve(n_modes=1).frequencies_hz[0]
    beta = _spring_supported_beta(kz)
    f_exact = beta**2 / (2 * math.pi) * math.sqrt(EI / M_LIN)
    assert f_exact < 0.9 * f_bending_ss(1)
    assert f1 == pytest.approx(f_exact, rel=1e-6)  # kh < π/L·h: Hermite error < 1e-8
    # Limit: very stiff bearings reproduce the rigid result.
    stiff = model.with_parameters({"support[0].kz": 1e15, "support[1].kz": 1e15})
    assert stiff.solve(n_modes=1).frequencies_hz[0] == pytest.approx(f_bending_ss(1), rel=1e-6)


def test_elastic_torsional_restraint():
    kt = 2.0e9  # N·m/rad, comparable to GJ/L = 1.2e9
    model = BeamModel(spans=(deck(),), supports=(Support(kt=kt), Support(kt=kt)))
    md = model.solve(n_modes=6)
    _, torsion = split_bending_torsion(md)
    # Symmetric torsion mode θ = cos kξ with GJ θ'(L) + kt θ(L) = 0: tan(kL/2) = kt/(GJ k).
    k = brentq(lambda k: math.tan(k * L / 2) - kt / (GJ * k), 1e-9, math.pi / L - 1e-12)
    f_exact = k / (2 * math.pi) * math.sqrt(GJ / IM)
    kh = k * H
    f = md.frequencies_hz[torsion[0]]
    assert f < f_torsion_fork(1)
    assert 0 <= (f - f_exact) / f_exact <= 1.1 * kh**2 / 24
    fork = model.with_parameters({"support[0].kt": math.inf, "support[1].kt": math.inf})
    assert fork.solve(n_modes=6).frequencies_hz[torsion[0]] == pytest.approx(
        BeamModel(spans=(deck(),)).solve(n_modes=6).frequencies_hz[torsion[0]], rel=1e-12)


def test_central_point_mass_against_frequency_equation():
    m0 = 0.2 * M_LIN * L
    md = BeamModel(spans=(deck(),), point_masses=(PointMass(x=L / 2, mass=m0),)).solve(n_modes=1)
    a = L / 2
    # Half beam pinned at 0, w'(a) = 0 and 2 EI w'''(a) = −m0 ω² w(a):
    # 4 cos βa = (m0 β/m)(sin βa − cos βa tanh βa).
    beta = brentq(lambda b: 4 * math.cos(b * a) - m0 * b / M_LIN
                  * (math.sin(b * a) - math.cos(b * a) * math.tanh(b * a)), 0.5 / L, math.pi / L)
    f_exact = beta**2 / (2 * math.pi) * math.sqrt(EI / M_LIN)
    assert f_exact < 0.9 * f_bending_ss(1)
    assert md.frequencies_hz[0] == pytest.approx(f_exact, rel=1e-6)


def test_added_mass_scales_the_frequency():
    base = BeamModel(spans=(deck(),))
    ballast = base.with_parameters({"span[0].added_mass": M_LIN, "span[0].added_radius": math.sqrt(IM / M_LIN)})
    md = ballast.solve(n_modes=6)
    bending, torsion = split_bending_torsion(md)
    # Doubling m and Im divides every frequency by √2.
    assert md.frequencies_hz[bending[0]] == pytest.approx(f_bending_ss(1) / math.sqrt(2), rel=1e-6)
    ref = base.solve(n_modes=6)
    _, torsion_ref = split_bending_torsion(ref)
    assert md.frequencies_hz[torsion[0]] == pytest.approx(ref.frequencies_hz[torsion_ref[0]] / math.sqrt(2),
                                                          rel=1e-9)


# -- static deflection ------------------------------------------------------------------------

def test_static_midspan_deflection_from_k_and_from_modes():
    p = -100e3
    exact = p * L**3 / (48 * EI)
    # Torsion made stiff (f_T1 = 500 Hz) so that the modes below 2 kHz are mostly bending.
    model = BeamModel(spans=(deck(GJ=GJ * 2500),), output_points=(OutputPoint("midspan", L / 2),))
    static = model.static_deflection([PointLoad(x=L / 2, fz=p)])
    assert static.in_set("midspan")[0] == pytest.approx(exact, rel=1e-9)  # nodally exact

    f_max = 2000.0
    md = model.solve(max_frequency_hz=f_max)
    phi = set_values(md, "midspan")[:, 0]
    omega2 = (2 * math.pi * md.frequencies_hz) ** 2
    modal = float(np.sum(phi * phi * p / omega2))
    # Missing tail of the series w = Σ_odd n 2P/(mL ω_n²) above f_max, from the closed form.
    n = np.arange(1, 200001, 2)
    tail_terms = 2 * p / (M_LIN * L * (2 * math.pi * f_bending_ss(n)) ** 2)
    tail = float(np.sum(tail_terms[f_bending_ss(n) > f_max]))
    # Included modes carry FE errors up to (kh)⁴/1440 ≈ 3 % for n = 19, weighted by 1/n⁴ (< 1e-5):
    # allow 1e-6 relative on top of the known tail.
    assert abs(modal + tail - exact) <= 1e-6 * abs(exact)
    assert abs(tail) > 1e-6 * abs(exact)  # the tail is really there: the check is not trivial


def test_static_eccentric_load_twists_the_deck():
    y = 2.0
    p = -50e3
    static = BeamModel(spans=(deck(),)).static_deflection([PointLoad(x=L / 2, fz=p, y=y)])
    mid = int(np.argmin(np.abs(static.coords[:, 0] - L / 2) + np.abs(static.coords[:, 1])))
    # Torsion of a bar with fork ends under a midspan torque T: θ = T L/(4 GJ).
    assert static.rx[mid] == pytest.approx(p * y * L / (4 * GJ), rel=1e-9)
    assert static.uz[mid] == pytest.approx(p * L**3 / (48 * EI), rel=1e-9)


# -- tracks and rails -------------------------------------------------------------------------

def test_eccentric_tracks_rail_kinematics_and_naming():
    b1 = 0.7175
    model = BeamModel(spans=(deck(), deck()), tracks=(Track(eccentricity=2.25), Track(eccentricity=-2.25)))
    md = model.solve(n_modes=8)
    assert set(md.sets) == {"deck_axis", "track1_rail_left", "track1_rail_right",
                            "track2_rail_left", "track2_rail_right"}
    w = set_values(md, "deck_axis", "uz")
    tx = set_values(md, "deck_axis", "rx")
    ty = set_values(md, "deck_axis", "ry")
    for t, e in ((1, 2.25), (2, -2.25)):
        for side, y in (("left", e + b1), ("right", e - b1)):
            name = f"track{t}_rail_{side}"
            s = md.sets[name]
            assert s.kind == "rail"
            coords = md.coords[np.searchsorted(md.node_ids, s.node_ids)]
            assert np.all(np.diff(coords[:, 0]) > 0)
            np.testing.assert_allclose(coords[:, 1], y, rtol=0, atol=1e-15)
            np.testing.assert_allclose(set_values(md, name, "uz"), w + y * tx, rtol=0, atol=1e-15)
            np.testing.assert_array_equal(set_values(md, name, "ry"), ty)
            np.testing.assert_array_equal(set_values(md, name, "rx"), tx)


def test_torsion_modes_move_the_two_rails_in_opposite_directions(single_span):
    _, torsion = split_bending_torsion(single_span)
    left = set_values(single_span, "rail_left")[torsion]
    right = set_values(single_span, "rail_right")[torsion]
    # w of a torsion mode is eigensolver round-off (~1e-12 of θx·b₁): allow 1e-10.
    np.testing.assert_allclose(left, -right, rtol=0, atol=1e-10 * np.abs(left).max())
    assert np.all(np.abs(left).max(axis=1) > 0.5 * 0.7175 * math.sqrt(2 / (IM * L)))
    # Torsion mode 2 (20.000 Hz) nearly coincides with bending mode 2 (20.000003 Hz), so the
    # axis keeps ~1e-12 of a bending amplitude √(2/mL) from round-off mixing: allow 1e-10.
    np.testing.assert_allclose(set_values(single_span, "deck_axis")[torsion], 0,
                               atol=1e-10 * math.sqrt(2 / (M_LIN * L)))


def test_eccentric_point_mass_couples_bending_and_torsion():
    model = BeamModel(spans=(deck(),), point_masses=(PointMass(x=10.0, mass=5e4, y=3.0),))
    md = model.solve(n_modes=4)
    uz = np.abs(set_values(md, "deck_axis", "uz")).max(axis=1)
    rx = np.abs(set_values(md, "deck_axis", "rx")).max(axis=1)
    assert np.all(uz > 1e-3 * uz.max()) and np.all(rx > 1e-3 * rx.max())
    # Mirroring the mass to −y mirrors the modes: same frequencies.
    mirror = model.with_parameters({"point_mass[0].y": -3.0}).solve(n_modes=4)
    np.testing.assert_allclose(mirror.frequencies_hz, md.frequencies_hz, rtol=1e-10)


# -- frequency limit, damping, parameters -----------------------------------------------------

def test_en1991_frequency_limit():
    assert en1991_max_frequency_hz([5.0, 20.0, 45.0]) == 45.0
    assert en1991_max_frequency_hz([25.0, 40.0, 50.0]) == 50.0
    assert en1991_max_frequency_hz([2.0, 3.0, 4.0]) == 30.0
    assert en1991_max_frequency_hz([25.0, 26.0, 27.0]) == 37.5
    model = BeamModel(spans=(deck(),))
    md = model.solve(max_frequency_hz="en1990", damping=0.01)
    limit = en1991_max_frequency_hz(md.frequencies_hz[:3])
    assert md.frequencies_hz[-1] <= limit
    assert model.solve(n_modes=md.n_modes + 1).frequencies_hz[-1] > limit
    np.testing.assert_array_equal(md.damping, np.full(md.n_modes, 0.01))
    per_mode = model.solve(n_modes=3, damping=[0.01, 0.02, 0.03]).damping
    np.testing.assert_array_equal(per_mode, [0.01, 0.02, 0.03])


def test_parameters_by_dotted_name():
    model = BeamModel(spans=(deck(), deck(length=20.0)), supports=(Support(kz=1e9), Support(), Support()))
    names = model.parameter_names()
    assert names[:7] == [f"span[0].{f}" for f in ("length", "EI", "GJ", "m", "Im", "added_mass", "added_radius")]
    assert "support[2].kt" in names and "track[0].eccentricity" in names
    assert model.get("span[1].length") == 20.0
    assert model.get("support[0].kz") == 1e9
    assert math.isinf(model.get("support[1].kz"))
    stiffer = model.with_parameters({"span[0].EI": 4 * EI, "span[1].EI": 4 * EI, "span[0].m": M_LIN})
    assert model.get("span[0].EI") == EI  # the original is untouched
    assert stiffer.spans[0] is not model.spans[0] and stiffer.tracks is model.tracks
    # K × 4 (EI and GJ of every span, rigid supports) → every frequency × 2.
    rigid = model.with_parameters({"support[0].kz": math.inf})
    f = rigid.solve(n_modes=6).frequencies_hz
    f4 = rigid.with_parameters({f"span[{i}].{p}": 4 * rigid.get(f"span[{i}].{p}")
                                for i in (0, 1) for p in ("EI", "GJ")}).solve(n_modes=6).frequencies_hz
    np.testing.assert_allclose(f4, 2 * f, rtol=1e-10)
    same = dataclasses.replace(model, name="copy")
    assert same.spans is model.spans


# -- bad input ---------------------------------------------------------------------------------

@pytest.mark.parametrize("make, field", [
    (lambda: Span(length=-1.0, EI=EI, GJ=GJ, m=M_LIN, Im=IM), "span.length"),
    (lambda: BeamModel(spans=(deck(),)).with_parameters({"span[0].EI": 0.0}), "span[0].EI"),
    (lambda: BeamModel(spans=(deck(),)).with_parameters({"span[0].m": float("nan")}), "span[0].m"),
    (lambda: BeamModel(spans=(deck(),), supports=(Support(),)), "supports"),
    (lambda: BeamModel(spans=()), "spans"),
    (lambda: Support(kz=0.0), "support.kz"),
    (lambda: Support(kt=-5.0), "support.kt"),
    (lambda: BeamModel(spans=(deck(),), output_points=(OutputPoint("p", 30.0),)), "output_point[0].x"),
    (lambda: BeamModel(spans=(deck(),), point_masses=(PointMass(x=-1.0, mass=10.0),)), "point_mass[0].x"),
    (lambda: PointMass(x=1.0, mass=0.0), "point_mass.mass"),
    (lambda: OutputPoint("deck_axis", 1.0), "output_point.name"),
    (lambda: OutputPoint("track2_rail_left", 1.0), "output_point.name"),
    (lambda: Track(half_gauge=0.0), "track.half_gauge"),
    (lambda: BeamModel(spans=(deck(),), element_size=0.0), "element_size"),
    (lambda: BeamModel(spans=(deck(), deck()), supports=(Support(), Support(continuous=False), Support()),
                       output_points=(OutputPoint("joint", L),)), "output_point[0].x"),
    (lambda: BeamModel(spans=(deck(),)).get("span[3].EI"), "span[3].EI"),
    (lambda: BeamModel(spans=(deck(),)).get("span[0].stiffness"), "span[0].stiffness"),
    (lambda: BeamModel(spans=(deck(),)).solve(n_modes=10_000), "n_modes"),
    (lambda: BeamModel(spans=(deck(),)).solve(n_modes=3, damping=[0.01, 0.02]), "damping"),
    (lambda: BeamModel(spans=(deck(),)).solve(n_modes=3, max_frequency_hz=30.0), "n_modes"),
    (lambda: BeamModel(spans=(deck(),)).solve(max_frequency_hz=-1.0), "max_frequency_hz"),
    (lambda: BeamModel(spans=(deck(),)).static_deflection([PointLoad(x=26.0, fz=1.0)]), "loads[0].x"),
])
def test_bad_input_names_the_field(make, field):
    with pytest.raises(ValueError, match=re.escape(f"field '{field}'")):
        make()
