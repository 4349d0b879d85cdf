//! The frequency bound of the conditionally stable Newmark check (coupling::frequency_bound)
//! against the true highest frequency of the frozen coupled system, from a dense generalized
//! eigensolve of (K, M) on y = [x_v; ξ] at several train positions.

mod common;

use std::path::PathBuf;

use common::vbi::{SprungMass, SsBeam};

use nalgebra::DMatrix;
use tbi_core::coupling::{CoupledFrequencyBound, VbiTrain, STANDARD_HALF_GAUGE};
use tbi_core::modal::{ModalBridge, ModeFile};
use tbi_core::passage::Track;
use tbi_core::vehicle::data_file::catalogue_train;

/// √λ_max of K v = λ M v with the wheelsets condensed, x_w = Φ ξ (Φ = T Ψ, seed 002 Eq. 6),
/// the front axle at `front` [m].
fn coupled_omega_max(train: &VbiTrain, bridge: &ModalBridge, track: Track, front: f64) -> f64 {
    let m = train.matrices();
    let (n_v, n_w, n_m) = (m.n_vehicle_dofs(), m.n_wheelset_dofs(), bridge.n_modes());
    let (xa, xb) = track.extent(bridge);
    let rails = bridge.rails();
    let inv_lv = 0.5 / STANDARD_HALF_GAUGE;
    let mut phi = DMatrix::zeros(n_w, n_m);
    for w in &train.dof_map().wheelsets {
        let x = front - w.distance_from_front;
        if !(xa..=xb).contains(&x) {
            continue;
        }
        let shape = |r: usize| {
            let rail = &rails[r];
            if (rail.x_start()..=rail.x_end()).contains(&x) {
                rail.shape_at(x)
            } else {
                vec![0.0; n_m]
            }
        };
        let (right, left) = (shape(track.right), shape(track.left));
        for j in 0..n_m {
            phi[(w.bounce_dof, j)] = 0.5 * (right[j] + left[j]);
            phi[(w.roll_dof, j)] = inv_lv * (left[j] - right[j]);
        }
    }
    let n = n_v + n_m;
    let mut jac = DMatrix::zeros(n_v + n_w, n);
    jac.view_mut((0, 0), (n_v, n_v)).fill_with_identity();
    jac.view_mut((n_v, n_v), (n_w, n_m)).copy_from(&phi);
    let mut k = jac.transpose() * m.full_stiffness() * &jac;
    let mut mass = jac.transpose() * m.full_mass() * &jac;
    for (j, w) in bridge.omegas().iter().enumerate() {
        k[(n_v + j, n_v + j)] += w * w;
        mass[(n_v + j, n_v + j)] += 1.0;
    }
    let l = mass.cholesky().unwrap().l();
    let l_inv = l.clone().try_inverse().unwrap();
    let a = &l_inv * k * l_inv.transpose();
    let a = (&a + a.transpose()) * 0.5;
    a.symmetric_eigenvalues().max().sqrt()
}

/// HSLM-A10 on the benchmark deck (3 × 25 m, 25 modes to 52.6 Hz, track 1): the bound is
/// above the true Ω_max at every position (1 to 10 of the 36 wheelsets on the deck) and within 1.6×
/// of the largest. Measured: bound 331.5 rad/s (the bridge part; vehicle part 65.3), true
/// 328.5–330.7 rad/s (the 52.6 Hz mode lowered by the wheelset mass): ratio 1.002–1.009.
#[test]
fn the_bound_covers_the_coupled_frequencies_of_hslm_on_the_benchmark() {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../benches/data/bench_3x25.modes");
    let file = ModeFile::read(&path).unwrap();
    let bridge = ModalBridge::from_mode_file(&file, 0.01, true).unwrap();
    let track = Track::new(
        bridge.rail_index("track1_rail_left").unwrap(),
        bridge.rail_index("track1_rail_right").unwrap(),
    );
    let train = VbiTrain::from_params(&catalogue_train("HSLM-A10").unwrap()).unwrap();
    let bound = CoupledFrequencyBound::new(&train, &bridge, track, STANDARD_HALF_GAUGE).unwrap();
    let (xa, _) = track.extent(&bridge);
    let mut worst = 0.0_f64;
    for front in [1.0, 7.3, 12.5, 25.0, 37.5, 52.1, 75.0, 90.0, 120.0, 200.0] {
        let w = coupled_omega_max(&train, &bridge, track, xa + front);
        println!(
            "front at {front:6.1} m: Ω_max = {w:8.1} rad/s ({:6.1} Hz); bound {:8.1} rad/s, ratio {:.3}",
            w / (2.0 * std::f64::consts::PI),
            bound.omega_max,
            bound.omega_max / w
        );
        assert!(
            w <= bound.omega_max,
            "front {front} m: {w} > bound {}",
            bound.omega_max
        );
        worst = worst.max(w);
    }
    println!("{bound:?}; largest true Ω_max {worst:.1} rad/s");
    assert!(
        bound.omega_max <= 1.6 * worst,
        "bound {} vs {worst}",
        bound.omega_max
    );
}

/// Sprung masses on a 25 m span (15 t/m): (a) 20 t on 40 MN/m (7.1 Hz on rigid track), f₁ =
/// 4 Hz, 3 modes to 36 Hz: the bridge dominates; (b) 100 t on 200 MN/m (7.1 Hz), one mode at
/// 3 Hz: the body–bridge mode √(k (1/m_s + 1/m_bridge)) dominates and both parts of the bound
/// matter. 2 t wheelsets, undamped. The bound is above the true Ω_max at every position and
/// within 1.6× of the largest. Measured: (a) 228.4 vs 225.5–226.2 rad/s (ratio ≤ 1.013);
/// (b) 63.2 (the vehicle part √2 √(k/m_s)) vs 44.7–56.4 rad/s (1.12 at midspan, √2 off the
/// bridge).
#[test]
fn the_bound_covers_the_coupled_frequencies_of_stiff_sprung_masses() {
    for (body_mass, stiffness, f1, n_modes) in [(20e3, 40e6, 4.0, 3), (100e3, 200e6, 3.0, 1)] {
        let beam = SsBeam::span25(f1, n_modes);
        let bridge = beam.bridge(0.5);
        let track = Track::new(0, 0);
        let train = SprungMass {
            body_mass,
            wheel_mass: 2e3,
            wheel_roll_inertia: 1e3,
            stiffness,
            damping: 0.0,
        }
        .train();
        let bound =
            CoupledFrequencyBound::new(&train, &bridge, track, STANDARD_HALF_GAUGE).unwrap();
        let mut worst = 0.0_f64;
        for x in [0.0, 3.1, 6.25, 9.0, 12.5, 17.0, 20.0, 24.9, 25.0, 30.0] {
            let w = coupled_omega_max(&train, &bridge, track, x);
            println!(
                "wheel at {x:5.1} m: Ω_max = {w:7.1} rad/s; bound {:7.1} rad/s, ratio {:.3}",
                bound.omega_max,
                bound.omega_max / w
            );
            assert!(
                w <= bound.omega_max,
                "x = {x} m: {w} > bound {}",
                bound.omega_max
            );
            worst = worst.max(w);
        }
        println!("{bound:?}; largest true Ω_max {worst:.1} rad/s");
        assert!(
            bound.omega_max <= 1.6 * worst,
            "bound {} vs {worst}",
            bound.omega_max
        );
    }
}
