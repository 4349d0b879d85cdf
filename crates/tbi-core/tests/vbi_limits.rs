//! Limits of the coupled model: soft suspension and no unsprung mass → moving load (TLM);
//! stiff suspension → moving mass; low speed → quasi-static deflection and static contact
//! forces.

mod common;

use common::vbi::{moving_mass_reference, rel_error, SprungMass, SsBeam, G};
use tbi_core::coupling::{simulate_vbi, VbiOptions, VbiTrain};
use tbi_core::irregularity::IrregularityProfile;
use tbi_core::passage::{simulate_moving_loads, PassageOptions, Track};
use tbi_core::train::AxleTrain;
use tbi_core::vehicle::data_file::catalogue_train;
use tbi_core::vehicle::TrainParams;

fn vbi(
    beam: &SsBeam,
    train: &VbiTrain,
    speed: f64,
    opts: &VbiOptions,
) -> tbi_core::coupling::VbiResponse {
    let bridge = beam.bridge(0.25);
    let outputs = beam.outputs(&bridge, &[beam.length / 2.0]);
    simulate_vbi(
        &bridge,
        train,
        Track::new(0, 0),
        speed,
        &outputs,
        &IrregularityProfile::zero(),
        opts,
    )
    .unwrap()
}

/// Max |w_VBI − w_TLM| / max |w_TLM| at midspan for a sprung mass of body frequency `f_hz`
/// and wheel mass `m_w`, total weight 200 kN, 30 m/s.
fn distance_to_moving_load(f_hz: f64, wheel_mass: f64) -> f64 {
    let beam = SsBeam::span25(5.0, 3);
    let total = 200e3 / G;
    let body = total - wheel_mass;
    let k = body * (2.0 * std::f64::consts::PI * f_hz).powi(2);
    let sm = SprungMass {
        body_mass: body,
        wheel_mass,
        wheel_roll_inertia: 1.0,
        stiffness: k,
        damping: 0.1 * 2.0 * (k * body).sqrt(),
    };
    let opts = VbiOptions::default().with_tail_s(0.5);
    let r = vbi(&beam, &sm.train(), 30.0, &opts);
    let bridge = beam.bridge(0.25);
    let outputs = beam.outputs(&bridge, &[beam.length / 2.0]);
    let tlm_train = AxleTrain::new("load", vec![0.0], vec![200e3]).unwrap();
    let popts = PassageOptions::default().with_tail_s(0.5);
    let t = simulate_moving_loads(
        &bridge,
        &tlm_train,
        Track::new(0, 0),
        30.0,
        &outputs,
        &popts,
    )
    .unwrap();
    rel_error(&r.bridge.displacement, &t.displacement)
}

/// With the body on a 0.05 Hz suspension (100× below f₁) and a 1 kg wheelset, the contact
/// force is the weight to within k·w + m_w·ẅ ≈ 1e-4 of it, so the bridge sees a moving
/// load: the histories agree to 1e-3 (measured 2e-5 here; the bound leaves room for the
/// transient of the suspension, which decays slower than the run). A stiffer suspension and
/// a heavier wheelset move away from it monotonically (checked), so the agreement is not an
/// accident of one parameter set.
#[test]
fn soft_suspension_without_unsprung_mass_tends_to_the_moving_load() {
    let soft = distance_to_moving_load(0.05, 1.0);
    let medium = distance_to_moving_load(1.0, 500.0);
    let stiff = distance_to_moving_load(4.0, 2000.0);
    println!("distance to the moving load: {soft:.2e} {medium:.2e} {stiff:.2e}");
    assert!(soft < 1e-3, "soft suspension: {soft:.2e}");
    assert!(
        soft < medium && medium < stiff,
        "{soft:.2e} {medium:.2e} {stiff:.2e}"
    );
}

/// A 20 t body on an undamped 200 Hz suspension (40× f₁) over a 1 kg wheelset: the body
/// follows the rail path z_w(t) = ψ(vt)·q(t) and the system becomes a 20 t mass rolling
/// over the beam — the classical moving-mass model, whose contact point has the full
/// acceleration ψ·q̈ + 2v ψ′·q̇ + v² ψ″·q (reference: RK4, h = 5 µs). The suspension is
/// undamped because the engine, like seed 002, neglects Φ̇ in the wheelset velocity
/// (ẋ_w = Φ ξ̇): a dashpot would then see a velocity that is not the rate of the
/// displacement it spans, a force c·v ψ′·q that grows with c ∝ √k and has no counterpart in
/// a moving mass. The residual is set by the spring's compliance, (f₁/200 Hz)² ≈ 6e-4 of the
/// motion, and its free 200 Hz oscillation: bounds 1e-3 (displacement, of its peak) and 2e-3
/// (contact force on the bridge, of the weight); measured 8.5e-5 and 4.5e-4. A 20 Hz
/// suspension is farther from the moving mass (measured 5.8e-3 and 2.9e-2; checked).
#[test]
fn stiff_suspension_tends_to_the_moving_mass() {
    let beam = SsBeam::span25(5.0, 3);
    let speed = 50.0;
    let dt = 2e-4;
    let distance = |f_hz: f64| -> (f64, f64) {
        let body = 20e3;
        let sm = SprungMass {
            body_mass: body,
            wheel_mass: 1.0,
            wheel_roll_inertia: 1.0,
            stiffness: body * (2.0 * std::f64::consts::PI * f_hz).powi(2),
            damping: 0.0,
        };
        let opts = VbiOptions::default().with_dt(dt).with_tail_s(0.3);
        let r = vbi(&beam, &sm.train(), speed, &opts);
        let h = 5e-6;
        let every = (dt / h).round() as usize;
        let (w, f) = moving_mass_reference(&beam, body + 1.0, speed, h, every, r.n_steps());
        let weight = (body + 1.0) * G;
        let on_bridge = (beam.length / speed / dt) as usize;
        let worst_force = (1..on_bridge)
            .map(|i| (r.wheel_forces[2 * i] + r.wheel_forces[2 * i + 1] - f[i]).abs())
            .fold(0.0, f64::max);
        (rel_error(&r.bridge.displacement, &w), worst_force / weight)
    };
    let (ew, ef) = distance(200.0);
    let (ew20, ef20) = distance(20.0);
    println!(
        "moving mass: 200 Hz: displacement {ew:.2e}, force {ef:.2e}; 20 Hz: {ew20:.2e}, {ef20:.2e}"
    );
    assert!(ew < 1e-3, "displacement {ew:.2e}");
    assert!(ef < 2e-3, "contact force {ef:.2e} of the weight");
    assert!(ew20 > ew && ef20 > ef);
}

/// A short HSLM-A1 (power cars and end coaches) crawling at 2 m/s over a 25 m span (f₁ = 5 Hz): the midspan deflection follows
/// the quasi-static modal response Σ_j ψ_j(L/2) Σ_k (−P_k ψ_j(x_k))/ω_j² of the static axle
/// loads P_k, to 1 % of its peak (measured 4.3e-3: the bridge's free vibration under the
/// entering axles and the small redistribution of axle loads on the deflected rails). The peak itself is within 1 % of the beam's closed-form static
/// deflection (Σ_k P_k w(L/2; x_k)) with 9 modes (truncation 1/9⁴ of the first term).
/// Wheel forces of the wheelsets on the bridge equal the static axle loads to 0.5 %, and all
/// wheel forces add up to the train's weight to 1e-3: they differ only by the inertia forces
/// Σ m z̈ of bodies and wheelsets (measured 7.6e-5 of the weight at 2 m/s); a missing or wrong
/// term of the wheelset equations would show at the level of the axle-load check.
#[test]
fn crawling_train_gives_the_static_deflection_and_the_static_axle_loads() {
    let beam = SsBeam::span25(5.0, 9);
    // HSLM-A1's power cars and its two end coaches only (a 62 m train), to keep the run short.
    let mut params = catalogue_train("HSLM-A1").unwrap();
    if let TrainParams::Articulated(t) = &mut params {
        let last = t.section.cars.len() - 1;
        t.section.cars = vec![t.section.cars[0].clone(), t.section.cars[last].clone()];
    }
    let train = VbiTrain::from_params(&params).unwrap();
    let speed = 2.0;
    let opts = VbiOptions::default().with_dt(2e-3).with_tail_s(0.0);
    let bridge = beam.bridge(0.25);
    let outputs = beam.outputs(&bridge, &[beam.length / 2.0]);
    let r = simulate_vbi(
        &bridge,
        &train,
        Track::new(0, 0),
        speed,
        &outputs,
        &IrregularityProfile::zero(),
        &opts,
    )
    .unwrap();
    let loads = train.static_axle_loads();
    let d = train.axle_distances_from_front();
    let n_ws = train.n_wheelsets();
    let weight: f64 = loads.iter().sum();
    let (mut worst_w, mut peak_qs, mut peak_static, mut worst_force, mut worst_sum) =
        (0.0_f64, 0.0_f64, 0.0_f64, 0.0_f64, 0.0_f64);
    for n in (0..r.n_steps()).step_by(5) {
        let front = d[0] + speed * n as f64 * opts.dt;
        let (mut qs, mut exact) = (0.0, 0.0);
        for (k, &p) in loads.iter().enumerate() {
            let x = front - d[k];
            if (0.0..=beam.length).contains(&x) {
                for j in 1..=beam.n_modes {
                    qs -= p * beam.shape(j, x) * beam.shape(j, beam.length / 2.0)
                        / beam.omega(j).powi(2);
                }
                exact += beam.static_deflection(p, x, beam.length / 2.0);
            }
        }
        worst_w = worst_w.max((r.bridge.displacement[n] - qs).abs());
        peak_qs = peak_qs.max(qs.abs());
        peak_static = peak_static.max(exact.abs());
        let forces = &r.wheel_forces[n * 2 * n_ws..(n + 1) * 2 * n_ws];
        let total: f64 = forces.iter().sum();
        worst_sum = worst_sum.max((total - weight).abs() / weight);
        for k in 0..n_ws {
            let x = front - d[k];
            if (0.0..=beam.length).contains(&x) {
                let f = forces[2 * k] + forces[2 * k + 1];
                worst_force = worst_force.max((f - loads[k]).abs() / loads[k]);
            }
        }
    }
    println!(
        "quasi-static: {:.2e} of peak; peak vs closed form {:.2e}; axle force {:.2e}; sum {:.2e}",
        worst_w / peak_qs,
        (peak_qs - peak_static).abs() / peak_static,
        worst_force,
        worst_sum
    );
    assert!(
        worst_w < 1e-2 * peak_qs,
        "deflection off the quasi-static response by {:.2e}",
        worst_w / peak_qs
    );
    assert!((peak_qs - peak_static).abs() < 1e-2 * peak_static);
    assert!(
        worst_force < 5e-3,
        "axle force off the static load by {worst_force:.2e}"
    );
    assert!(
        worst_sum < 1e-3,
        "sum of wheel forces off the weight by {worst_sum:.2e}"
    );
}
