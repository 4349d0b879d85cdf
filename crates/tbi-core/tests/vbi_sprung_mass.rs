//! A sprung mass crossing a simply supported beam: the coupled Newmark engine against an
//! independent integration of the same modal equations (classical RK4 with a 25–50× finer
//! step, `common::vbi::sprung_mass_reference`), and the order of convergence in dt. The
//! reference is written with seed 002's kinematics (Φ̇ neglected), so the engine runs with
//! `ContactKinematics::Seed002`; the exact kinematics have their own independent reference
//! (Lagrange's equations, tests/test_vbi_kinematics.py).

mod common;

use common::vbi::{rel_error, sprung_mass_reference, SprungMass, SsBeam, G};
use tbi_core::coupling::{simulate_vbi, ContactKinematics, VbiOptions, VbiResponse};
use tbi_core::irregularity::IrregularityProfile;
use tbi_core::passage::Track;

const RK4_STEP: f64 = 2e-5;

fn run(beam: &SsBeam, sm: &SprungMass, speed: f64, dt: f64) -> VbiResponse {
    let bridge = beam.bridge(0.25);
    let outputs = beam.outputs(&bridge, &[beam.length / 2.0]);
    let opts = VbiOptions::default()
        .with_dt(dt)
        .with_tail_s(0.5)
        .with_kinematics(ContactKinematics::Seed002);
    simulate_vbi(
        &bridge,
        &sm.train(),
        Track::new(0, 0),
        speed,
        &outputs,
        &IrregularityProfile::zero(),
        &opts,
    )
    .unwrap()
}

/// Relative errors (max over the run / max of the reference) of: midspan displacement,
/// midspan acceleration, body acceleration, dynamic part of the contact force.
fn errors(beam: &SsBeam, sm: &SprungMass, speed: f64, dt: f64) -> [f64; 4] {
    let r = run(beam, sm, speed, dt);
    let n = r.n_steps();
    let every = (dt / RK4_STEP).round() as usize;
    let rf = sprung_mass_reference(beam, sm, speed, RK4_STEP, every, n);
    let weight = (sm.body_mass + sm.wheel_mass) * G;
    let dynamic: Vec<f64> = (0..n)
        .map(|i| r.wheel_forces[2 * i] + r.wheel_forces[2 * i + 1] - weight)
        .collect();
    let dynamic_ref: Vec<f64> = rf.force.iter().map(|f| f - weight).collect();
    [
        rel_error(&r.bridge.displacement, &rf.w_mid),
        rel_error(&r.bridge.acceleration, &rf.a_mid),
        rel_error(&r.car_body_acceleration, &rf.a_body),
        rel_error(&dynamic, &dynamic_ref),
    ]
}

/// 20 t on 1.6 MN/m (1.42 Hz, ζ = 0.056) over a 2 t wheelset, 40 m/s over a 25 m span
/// (f₁ = 5 Hz, 3 modes to 45 Hz).
///
/// Newmark's average-acceleration rule is second order: the errors against the converged
/// reference fall 4× per halving of dt. Measured (dt = 1 ms → 0.5 ms): displacement
/// 5.6e-4 → 1.4e-4, bridge acceleration 5.8e-2 → 1.5e-2 (the 45 Hz mode has (ωh)²/12 =
/// 0.67 % period error at 1 ms), body acceleration 7.0e-4 → 1.8e-4, dynamic contact force
/// 1.3e-2 → 3.3e-3. The bounds are twice the measured values at 0.5 ms, and the ratios must
/// lie in [3.5, 4.5]: a wrong coupling term would leave an error that does not shrink with dt.
#[test]
fn sprung_mass_matches_an_independent_rk4_integration_at_second_order() {
    let beam = SsBeam::span25(5.0, 3);
    let sm = SprungMass {
        body_mass: 20e3,
        wheel_mass: 2e3,
        wheel_roll_inertia: 1e3,
        stiffness: 1.6e6,
        damping: 2e4,
    };
    let coarse = errors(&beam, &sm, 40.0, 1e-3);
    let fine = errors(&beam, &sm, 40.0, 5e-4);
    let bounds = [3e-4, 3e-2, 4e-4, 7e-3];
    let names = [
        "displacement",
        "bridge acceleration",
        "body acceleration",
        "contact force",
    ];
    for k in 0..4 {
        assert!(
            fine[k] < bounds[k],
            "{}: error {:.2e} at dt = 0.5 ms",
            names[k],
            fine[k]
        );
        let ratio = coarse[k] / fine[k];
        assert!(
            (3.5..=4.5).contains(&ratio),
            "{}: error ratio {ratio:.2} between dt = 1 and 0.5 ms (second order: 4)",
            names[k]
        );
    }
}
