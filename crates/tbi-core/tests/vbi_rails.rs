//! The two rails: a track on one rail line (2D bridge models) takes the z-only path of the
//! coupling; it must give what two identical rail lines give through the z + θx path.

mod common;

use common::vbi::{rel_error, SsBeam};
use tbi_core::coupling::{simulate_vbi, VbiOptions, VbiTrain};
use tbi_core::irregularity::{spectral_profile, SpectralProfileOptions, TrackSpectra};
use tbi_core::modal::ModalBridge;
use tbi_core::passage::Track;
use tbi_core::vehicle::data_file::catalogue_train;
use tbi_core::vehicle::TrainParams;

/// HSLM-A1 (power cars and end coaches) at 250 km/h with a Claus–Schiehlen profile (the
/// rails differ by the cross-level, so the wheelsets roll): deck displacement and wheel
/// forces agree to 1e-9 of their peaks (round-off of two algebraically equal paths; measured
/// 8e-14, 9e-13), car-body accelerations to 1e-6 (measured 1.1e-8: Newmark's acceleration is
/// a difference a0 (x_{n+1} − x_n) with a0 = 4·10⁶ s⁻² on bodies sagging ~0.1 m, so each step
/// carries ~1e-10 m/s² of round-off against peaks of ~0.05 m/s²).
#[test]
fn one_rail_line_equals_two_identical_rail_lines() {
    let beam = SsBeam::span25(5.0, 4);
    let one = beam.bridge(0.25);
    let rail = (*one.rails()[0]).clone();
    let two = ModalBridge::new(
        one.frequencies_hz().to_vec(),
        one.damping().to_vec(),
        vec![rail.clone(), rail],
    )
    .unwrap();
    let mut params = catalogue_train("HSLM-A1").unwrap();
    if let TrainParams::Articulated(t) = &mut params {
        let last = t.section.cars.len() - 1;
        t.section.cars = vec![t.section.cars[0].clone(), t.section.cars[last].clone()];
    }
    let train = VbiTrain::from_params(&params).unwrap();
    let profile = spectral_profile(
        &TrackSpectra::claus_schiehlen(),
        &SpectralProfileOptions::new(-150.0, 150.0, 9),
    )
    .unwrap();
    let opts = VbiOptions::default()
        .with_x_start(Some(-20.0))
        .with_tail_s(0.2);
    let out_one = beam.outputs(&one, &[12.5]);
    let out_two = beam.outputs(&two, &[12.5]);
    let speed = 250.0 / 3.6;
    let a = simulate_vbi(
        &one,
        &train,
        Track::new(0, 0),
        speed,
        &out_one,
        &profile,
        &opts,
    )
    .unwrap();
    let b = simulate_vbi(
        &two,
        &train,
        Track::new(0, 1),
        speed,
        &out_two,
        &profile,
        &opts,
    )
    .unwrap();
    let e = [
        rel_error(&a.bridge.displacement, &b.bridge.displacement),
        rel_error(&a.wheel_forces, &b.wheel_forces),
        rel_error(&a.car_body_acceleration, &b.car_body_acceleration),
    ];
    println!(
        "one vs two rail lines: {:.1e} {:.1e} {:.1e}",
        e[0], e[1], e[2]
    );
    assert!(e[0] < 1e-9 && e[1] < 1e-9 && e[2] < 1e-6, "{e:?}");
    // The cross-level makes the two wheels of a wheelset carry different loads.
    let n_ws = train.n_wheelsets();
    let worst_split = (0..a.n_steps())
        .flat_map(|n| (0..n_ws).map(move |k| (n, k)))
        .map(|(n, k)| {
            (a.wheel_forces[(n * n_ws + k) * 2] - a.wheel_forces[(n * n_ws + k) * 2 + 1]).abs()
        })
        .fold(0.0, f64::max);
    assert!(
        worst_split > 100.0,
        "right and left wheel forces should differ: {worst_split} N"
    );
}
