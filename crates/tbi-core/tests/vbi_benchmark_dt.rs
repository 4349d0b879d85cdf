//! dt independence on the benchmark problem (benches/data/bench_3x25.modes: 3 × 25 m
//! continuous double-track deck, 25 modes, 75 deck points, track 1; HSLM-A10 at 300 km/h, smooth rails).

use std::path::PathBuf;

use tbi_core::coupling::{simulate_vbi, VbiOptions, VbiTrain};
use tbi_core::irregularity::IrregularityProfile;
use tbi_core::modal::{ModalBridge, ModeFile, OutputPoints};
use tbi_core::passage::{Response, Track};
use tbi_core::vehicle::data_file::catalogue_train;

/// Between dt = 1 ms and 0.5 ms, the maximum deck acceleration over the 75 points changes by
/// less than 1 % (the criterion) with the modes up to the EN 1990 A2 cut-off
/// max(30 Hz, 1.5 f₁, f₃) (measured −0.35 %), and so does the maximum deck displacement with
/// all 25 modes (−0.02 %). Printed, not asserted: with all 25 modes the peak acceleration moves
/// by +1.8 % (the moving-load model by +1.5 %) and the range of the wheel forces by −3.3 %: the
/// modes above 30 Hz get fewer than 20 steps per period at 1 ms (docs/vbi-coupling.md).
#[test]
fn max_deck_acceleration_is_dt_independent_on_the_benchmark() {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../benches/data/bench_3x25.modes");
    let file = ModeFile::read(&path).unwrap();
    let bridge = ModalBridge::from_mode_file(&file, 0.01, true).unwrap();
    let outputs = OutputPoints::from_mode_file(&file, "deck").unwrap();
    let track = Track::new(
        bridge.rail_index("track1_rail_left").unwrap(),
        bridge.rail_index("track1_rail_right").unwrap(),
    );
    let train = VbiTrain::from_params(&catalogue_train("HSLM-A10").unwrap()).unwrap();
    let run = |dt: f64| {
        let opts = VbiOptions::default().with_dt(dt);
        simulate_vbi(
            &bridge,
            &train,
            track,
            300.0 / 3.6,
            &outputs,
            &IrregularityProfile::zero(),
            &opts,
        )
        .unwrap()
    };
    let (a, b) = (run(1e-3), run(5e-4));
    let peak = |r: &Response, s: &[f64]| {
        Response::max_abs(s, r.n_points())
            .into_iter()
            .fold(0.0, f64::max)
    };
    let (acc1, acc2) = (
        peak(&a.bridge, &a.bridge.acceleration),
        peak(&b.bridge, &b.bridge.acceleration),
    );
    let (w1, w2) = (
        peak(&a.bridge, &a.bridge.displacement),
        peak(&b.bridge, &b.bridge.displacement),
    );
    let range = |f: &[f64]| {
        let (lo, hi) = f
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
                (l.min(*v), h.max(*v))
            });
        hi - lo
    };
    let (f1, f2) = (range(&a.wheel_forces), range(&b.wheel_forces));
    println!("max |a|: {acc1:.5} vs {acc2:.5} m/s² ({:+.3} %); max |w|: {w1:.6e} vs {w2:.6e} ({:+.3} %); wheel-force range {f1:.1} vs {f2:.1} N ({:+.3} %)",
             100.0 * (acc1 / acc2 - 1.0), 100.0 * (w1 / w2 - 1.0), 100.0 * (f1 / f2 - 1.0));
    let axles = train.axle_train().unwrap();
    let tlm = |dt: f64| {
        let opts = tbi_core::passage::PassageOptions::default().with_dt(dt);
        tbi_core::passage::simulate_moving_loads(
            &bridge,
            &axles,
            track,
            300.0 / 3.6,
            &outputs,
            &opts,
        )
        .unwrap()
    };
    let (t1, t2) = (tlm(1e-3), tlm(5e-4));
    let (ta1, ta2) = (peak(&t1, &t1.acceleration), peak(&t2, &t2.acceleration));
    println!(
        "TLM max |a|: {ta1:.5} vs {ta2:.5} ({:+.3} %)",
        100.0 * (ta1 / ta2 - 1.0)
    );
    // The modes the EN 1990 acceleration check uses: f <= max(30, 1.5 f1, f3).
    let f = bridge.frequencies_hz();
    let cutoff = tbi_core::rules::en1990_cutoff_hz(f[0], f.get(2).copied());
    let low: Vec<usize> = bridge.modes_up_to(cutoff);
    let b30 = bridge.select_modes(&low).unwrap();
    let o30 = outputs.select_modes(&low).unwrap();
    let run30 = |dt: f64| {
        let opts = VbiOptions::default().with_dt(dt);
        simulate_vbi(
            &b30,
            &train,
            track,
            300.0 / 3.6,
            &o30,
            &IrregularityProfile::zero(),
            &opts,
        )
        .unwrap()
    };
    let (c1, c2) = (run30(1e-3), run30(5e-4));
    let (ca1, ca2) = (
        peak(&c1.bridge, &c1.bridge.acceleration),
        peak(&c2.bridge, &c2.bridge.acceleration),
    );
    println!(
        "VBI <=30 Hz ({} modes) max |a|: {ca1:.5} vs {ca2:.5} ({:+.3} %)",
        low.len(),
        100.0 * (ca1 / ca2 - 1.0)
    );
    assert!(
        (ca1 - ca2).abs() < 1e-2 * ca2,
        "EN 1990 modes: {ca1} vs {ca2}"
    );
    assert!((w1 - w2).abs() < 1e-2 * w2);
}
