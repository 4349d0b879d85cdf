//! Track irregularity excitation: a sprung mass on rigid track over a single-harmonic
//! profile responds with the base-excitation transfer function; an irregular run converges
//! in dt at second order.

mod common;

use std::f64::consts::PI;

use common::vbi::{SprungMass, SsBeam};
use tbi_core::coupling::{simulate_vbi, VbiOptions};
use tbi_core::irregularity::{measured_profile, IrregularityProfile, MeasuredSamples};
use tbi_core::passage::Track;

/// A harmonic profile η = A sin(2πx/λ) on both rails, sampled every `dx` (natural cubic
/// spline between samples: relative error ≈ (2π dx/λ)⁴/384 ≈ 1e-7 for dx = λ/100).
fn harmonic(amplitude: f64, wavelength: f64, x0: f64, x1: f64) -> IrregularityProfile {
    let dx = wavelength / 100.0;
    let n = ((x1 - x0) / dx).ceil() as usize + 1;
    let x: Vec<f64> = (0..n).map(|i| x0 + i as f64 * dx).collect();
    let z: Vec<f64> = x
        .iter()
        .map(|x| amplitude * (2.0 * PI * x / wavelength).sin())
        .collect();
    measured_profile(&MeasuredSamples {
        x: &x,
        z_left: &z,
        z_right: &z,
        alignment: None,
    })
    .unwrap()
}

/// The sprung mass (1 Hz, ζ = 0.2) runs 400 m on rigid track before a bridge, over a
/// 1 mm harmonic of wavelength 10 m at 20 m/s (2 Hz). Once the start transient has decayed
/// (e^{-ζω t} < 1e-8 after 15 s), the body acceleration amplitude is ω²|H(ω)|A with
/// |H|² = (k² + (cω)²)/((k − mω²)² + (cω)²) (base excitation). Newmark's error at 2 Hz and
/// 1 ms is (ωh)²/12 ≈ 1.3e-5 in phase; the amplitude is taken as the max over whole
/// periods, sampled every 1/500 of a period (error ≤ 2e-5); the spline of the samples adds
/// 1e-7. Bound 2e-4 (measured 2.3e-5).
#[test]
fn harmonic_irregularity_gives_the_base_excitation_transfer() {
    let sm = SprungMass {
        body_mass: 20e3,
        wheel_mass: 2e3,
        wheel_roll_inertia: 1e3,
        stiffness: 20e3 * (2.0 * PI).powi(2),
        damping: 0.2 * 2.0 * (20e3 * 20e3 * (2.0 * PI).powi(2)).sqrt(),
    };
    let (amplitude, wavelength, speed) = (1e-3, 10.0, 20.0);
    let beam = SsBeam::span25(5.0, 3);
    let bridge = beam.bridge(0.25);
    let outputs = beam.outputs(&bridge, &[12.5]);
    let opts = VbiOptions::default()
        .with_x_start(Some(-400.0))
        .with_tail_s(0.0);
    let profile = harmonic(amplitude, wavelength, -410.0, 100.0);
    let r = simulate_vbi(
        &bridge,
        &sm.train(),
        Track::new(0, 0),
        speed,
        &outputs,
        &profile,
        &opts,
    )
    .unwrap();
    let omega = 2.0 * PI * speed / wavelength;
    let (k, c, m) = (sm.stiffness, sm.damping, sm.body_mass);
    let h = ((k * k + (c * omega).powi(2))
        / ((k - m * omega * omega).powi(2) + (c * omega).powi(2)))
    .sqrt();
    let want = omega * omega * h * amplitude;
    // Window: t from 15 s to 19 s (x from −100 m to −20 m, still before the bridge).
    let (a, b) = ((15.0 / opts.dt) as usize, (19.0 / opts.dt) as usize);
    let got = r.car_body_acceleration[a..b]
        .iter()
        .fold(0.0_f64, |m, v| m.max(v.abs()));
    println!("body acceleration amplitude {got:.6e}, ω²|H|A = {want:.6e}, |H| = {h:.4}");
    assert!((got - want).abs() < 2e-4 * want, "{got} vs {want}");
    // The bridge has not been touched yet.
    assert!(r.bridge.displacement[..b].iter().all(|w| *w == 0.0));
}

/// HSLM-A1 over the 25 m span at 250 km/h with a Claus–Schiehlen profile: the error of the
/// midspan acceleration and of the wheel forces against a dt/4 run falls by ≈ 4 per halving
/// of dt (second-order Newmark, with the irregularity entering through smooth convective
/// terms). Ratio bounds [3, 5].
#[test]
fn irregular_run_converges_at_second_order_in_dt() {
    use tbi_core::coupling::VbiTrain;
    use tbi_core::irregularity::{spectral_profile, SpectralProfileOptions, TrackSpectra};
    use tbi_core::vehicle::data_file::catalogue_train;
    use tbi_core::vehicle::TrainParams;
    let mut params = catalogue_train("HSLM-A1").unwrap();
    if let TrainParams::Articulated(t) = &mut params {
        let last = t.section.cars.len() - 1;
        t.section.cars = vec![t.section.cars[0].clone(), t.section.cars[last].clone()];
    }
    let train = VbiTrain::from_params(&params).unwrap();
    let beam = SsBeam::span25(5.0, 3);
    let bridge = beam.bridge(0.25);
    let outputs = beam.outputs(&bridge, &[12.5]);
    let profile = spectral_profile(
        &TrackSpectra::claus_schiehlen(),
        &SpectralProfileOptions::new(-200.0, 200.0, 3),
    )
    .unwrap();
    let speed = 250.0 / 3.6;
    let run = |dt: f64| {
        let opts = VbiOptions::default()
            .with_dt(dt)
            .with_x_start(Some(-30.0))
            .with_tail_s(0.2);
        simulate_vbi(
            &bridge,
            &train,
            Track::new(0, 0),
            speed,
            &outputs,
            &profile,
            &opts,
        )
        .unwrap()
    };
    let dts = [1e-3, 5e-4, 2.5e-4, 1.25e-4];
    let runs: Vec<_> = dts.iter().map(|&dt| run(dt)).collect();
    let reference = &runs[3];
    let n_ws = train.n_wheelsets();
    let err = |i: usize| -> (f64, f64) {
        let stride = (dts[i] / dts[3]).round() as usize;
        let r = &runs[i];
        let (mut ea, mut sa, mut ef, mut sf) = (0.0_f64, 0.0_f64, 0.0_f64, 0.0_f64);
        for n in 0..r.n_steps() {
            let m = n * stride;
            if m >= reference.n_steps() {
                break;
            }
            ea = ea.max((r.bridge.acceleration[n] - reference.bridge.acceleration[m]).abs());
            sa = sa.max(reference.bridge.acceleration[m].abs());
            for w in 0..2 * n_ws {
                let (x, y) = (
                    r.wheel_forces[n * 2 * n_ws + w],
                    reference.wheel_forces[m * 2 * n_ws + w],
                );
                ef = ef.max((x - y).abs());
                sf = sf.max((y - reference.static_wheel_loads[w]).abs());
            }
        }
        (ea / sa, ef / sf)
    };
    let (e0, e1) = (err(0), err(1));
    println!(
        "dt = 1 ms: {:.2e} {:.2e}; 0.5 ms: {:.2e} {:.2e}; ratios {:.2} {:.2}",
        e0.0,
        e0.1,
        e1.0,
        e1.1,
        e0.0 / e1.0,
        e0.1 / e1.1
    );
    for (name, r) in [("acceleration", e0.0 / e1.0), ("wheel force", e0.1 / e1.1)] {
        assert!((3.0..=5.0).contains(&r), "{name}: error ratio {r:.2}");
    }
}
