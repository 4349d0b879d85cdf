//! The exact contact kinematics (`ContactKinematics::Exact`, the default) against the seed 002
//! option: equal where the mode shapes do not change along the rail, different where they do,
//! and second order in dt. The independent check against Lagrange's equations of a sprung
//! mass on a beam is tests/test_vbi_kinematics.py.

mod common;

use common::vbi::SsBeam;
use tbi_core::coupling::{simulate_vbi, ContactKinematics, VbiOptions, VbiResponse, VbiTrain};
use tbi_core::irregularity::IrregularityProfile;
use tbi_core::modal::{ModalBridge, OutputPoints, RailLine};
use tbi_core::passage::Track;
use tbi_core::vehicle::data_file::catalogue_train;
use tbi_core::vehicle::TrainParams;

/// HSLM-A1 shortened to its first and last car (a few seconds of run).
fn short_hslm_a1() -> VbiTrain {
    let mut params = catalogue_train("HSLM-A1").unwrap();
    if let TrainParams::Articulated(t) = &mut params {
        let last = t.section.cars.len() - 1;
        t.section.cars = vec![t.section.cars[0].clone(), t.section.cars[last].clone()];
    }
    VbiTrain::from_params(&params).unwrap()
}

fn run(
    bridge: &ModalBridge,
    train: &VbiTrain,
    outputs: &OutputPoints,
    speed: f64,
    dt: f64,
    kinematics: ContactKinematics,
) -> VbiResponse {
    let opts = VbiOptions::default()
        .with_dt(dt)
        .with_tail_s(0.2)
        .with_kinematics(kinematics);
    simulate_vbi(
        bridge,
        train,
        Track::new(0, 0),
        speed,
        outputs,
        &IrregularityProfile::zero(),
        &opts,
    )
    .unwrap()
}

fn max_rel_diff(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    a.iter()
        .zip(b)
        .fold(0.0_f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

/// Mode shapes constant along the rail (Φ′ = Φ″ = 0 exactly: equal nodal values, zero
/// slopes, so the Hermite derivative weights sum to zero): the convective terms vanish and the
/// exact option gives the seed 002 run to 1e-12 of each series's peak, while on
/// the sine modes of a beam the two differ by far more.
#[test]
fn exact_kinematics_reduce_to_seed002_where_the_shapes_do_not_change_along_the_rail() {
    let x: Vec<f64> = (0..=50).map(|i| i as f64 * 0.5).collect();
    let nm = 2;
    let values: Vec<f64> = x.iter().flat_map(|_| [4e-3, -2e-3]).collect();
    let slopes = vec![0.0; values.len()];
    let rail = RailLine::new("flat", x, values, Some(slopes), nm).unwrap();
    let flat = ModalBridge::new(vec![4.0, 9.0], vec![0.02; 2], vec![rail]).unwrap();
    let train = short_hslm_a1();
    let outputs = OutputPoints::along_rail(&flat.rails()[0], &[12.5]).unwrap();
    let speed = 300.0 / 3.6;
    let old = run(
        &flat,
        &train,
        &outputs,
        speed,
        1e-3,
        ContactKinematics::Seed002,
    );
    let new = run(
        &flat,
        &train,
        &outputs,
        speed,
        1e-3,
        ContactKinematics::Exact,
    );
    for (name, a, b) in [
        (
            "deck acceleration",
            &new.bridge.acceleration,
            &old.bridge.acceleration,
        ),
        (
            "deflection",
            &new.bridge.displacement,
            &old.bridge.displacement,
        ),
        ("wheel forces", &new.wheel_forces, &old.wheel_forces),
        (
            "car bodies",
            &new.car_body_acceleration,
            &old.car_body_acceleration,
        ),
    ] {
        let d = max_rel_diff(a, b);
        assert!(d <= 1e-12, "{name}: {d:.2e}");
    }

    let beam = SsBeam::span25(5.0, 3);
    let bridge = beam.bridge(0.25);
    let outputs = beam.outputs(&bridge, &[12.5]);
    let old = run(
        &bridge,
        &train,
        &outputs,
        speed,
        1e-3,
        ContactKinematics::Seed002,
    );
    let new = run(
        &bridge,
        &train,
        &outputs,
        speed,
        1e-3,
        ContactKinematics::Exact,
    );
    let d = max_rel_diff(&new.bridge.displacement, &old.bridge.displacement);
    assert!(
        d > 1e-3,
        "the convective terms change the deflection ({d:.2e})"
    );
}

/// HSLM-A1 (first and last car) over the 25 m span at 324 km/h with the exact kinematics: the
/// error of the deflection, midspan acceleration and wheel forces against a dt/8 run falls
/// by ≈ 4 per halving of dt (second order, the convective terms from the Newmark predictor
/// included). Ratio bounds [3, 5].
#[test]
fn exact_kinematics_converge_at_second_order_in_dt() {
    let train = short_hslm_a1();
    let beam = SsBeam::span25(5.0, 3);
    let bridge = beam.bridge(0.25);
    let outputs = beam.outputs(&bridge, &[12.5]);
    let speed = 324.0 / 3.6;
    let dts = [1e-3, 5e-4, 1.25e-4];
    let runs: Vec<_> = dts
        .iter()
        .map(|&dt| {
            run(
                &bridge,
                &train,
                &outputs,
                speed,
                dt,
                ContactKinematics::Exact,
            )
        })
        .collect();
    let reference = &runs[2];
    let n_w = 2 * train.n_wheelsets();
    let err = |i: usize| -> [f64; 3] {
        let stride = (dts[i] / dts[2]).round() as usize;
        let r = &runs[i];
        let (mut e, mut s) = ([0.0_f64; 3], [0.0_f64; 3]);
        for n in 0..r.n_steps() {
            let m = n * stride;
            if m >= reference.n_steps() {
                break;
            }
            let pairs = [
                (
                    r.bridge.displacement[n],
                    reference.bridge.displacement[m],
                    0.0,
                ),
                (
                    r.bridge.acceleration[n],
                    reference.bridge.acceleration[m],
                    0.0,
                ),
            ];
            for (k, (x, y, y0)) in pairs.into_iter().enumerate() {
                e[k] = e[k].max((x - y).abs());
                s[k] = s[k].max((y - y0).abs());
            }
            for w in 0..n_w {
                let (x, y) = (
                    r.wheel_forces[n * n_w + w],
                    reference.wheel_forces[m * n_w + w],
                );
                e[2] = e[2].max((x - y).abs());
                s[2] = s[2].max((y - reference.static_wheel_loads[w]).abs());
            }
        }
        [e[0] / s[0], e[1] / s[1], e[2] / s[2]]
    };
    let (coarse, fine) = (err(0), err(1));
    println!("dt = 1 ms: {coarse:?}; 0.5 ms: {fine:?}");
    for (k, name) in ["deflection", "acceleration", "wheel forces"]
        .iter()
        .enumerate()
    {
        // Against a dt/8 reference the 0.5 ms error carries 1/16 of itself from the
        // reference: the ratio of a second-order scheme is ≈ 4 (1 − 1/64)/(1 − 1/16) ≈ 4.2.
        let ratio = coarse[k] / fine[k];
        assert!(
            (3.0..=5.0).contains(&ratio),
            "{name}: error ratio {ratio:.2}"
        );
    }
}
