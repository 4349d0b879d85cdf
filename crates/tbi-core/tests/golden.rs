//! Golden outputs of the engines, committed before the engines were consolidated (issue 15):
//! every refactor of the stepping code must reproduce them.
//!
//! Cases (the benchmark deck of benches/data/bench_3x25.modes: 3 × 25 m, 25 modes, 75 deck
//! points, and one point at the middle of span 1):
//! - TLM single passages: HSLM-A10 at 300 km/h, average-acceleration Newmark and the exact
//!   recurrence, 75 points and 1 point;
//! - TLM sweep records (peaks) of four runs;
//! - VBI single passages: HSLM-A10 (articulated), RENFE-S102 (regular) and the metro
//!   (conventional), smooth and irregular rails (Claus–Schiehlen, seed 7), average
//!   acceleration and Fox–Goodwin (β = 1/12);
//! - VBI sweep records of five runs (stepped four at a time in lanes).
//!
//! The cases above were recorded with the contact kinematics of seed 002 (Φ̇ neglected) and
//! pin that option (`ContactKinematics::Seed002`). The default, exact kinematics, has its own
//! cases (`*_exact`), recorded when it was added (its proof: tests/test_vbi_kinematics.py,
//! crates/tbi-core/tests/vbi_kinematics.rs).
//!
//! Each case is reduced to its full history at one point (every 5th step), per-point peaks and
//! root-mean-square values, and the vehicle's car-body accelerations and wheel forces (peaks,
//! RMS and the first wheel's history). A value matches when it equals the committed one to
//! 1e-12 relative to the largest magnitude of its series (round-off of a reordered sum),
//! except the VBI sweep records: before issue 15 the lanes summed in another order than the
//! single run, which moves deck peaks by ≤ 1e-9 and vehicle peaks by ≤ 2e-6 (see
//! `records_equal_peaks_of_simulate_vbi`); they are held to those bounds.
//!
//! Bless (only when a change of the numbers is intended and explained in the commit):
//! `TBI_BLESS_GOLDEN=1 cargo test --release -p tbi-core --test golden`.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};

use tbi_core::coupling::{simulate_vbi, ContactKinematics, VbiOptions, VbiResponse, VbiTrain};
use tbi_core::integrate::Method;
use tbi_core::irregularity::{
    spectral_profile, IrregularityProfile, SpectralProfileOptions, TrackSpectra,
};
use tbi_core::modal::{ModalBridge, ModeFile, OutputPoints};
use tbi_core::passage::{simulate_moving_loads, PassageOptions, Response, Track};
use tbi_core::sweep::{run_batch, MovingLoadSweep, RunRecord, RunSpec, TrainOnTrack, VbiSweep};
use tbi_core::vehicle::data_file::catalogue_train;

/// Series name → values.
type Golden = BTreeMap<String, Vec<f64>>;

struct Deck {
    bridge: ModalBridge,
    deck: OutputPoints,
    one: OutputPoints,
    track: Track,
}

fn deck() -> Deck {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../benches/data");
    let file = ModeFile::read(root.join("bench_3x25.modes")).expect("benchmark mode file");
    let bridge = ModalBridge::from_mode_file(&file, 0.01, true).expect("bridge");
    let deck = OutputPoints::from_mode_file(&file, "deck").expect("outputs");
    let left = bridge.rail_index("track1_rail_left").unwrap();
    let one = OutputPoints::along_rail(&bridge.rails()[left], &[12.5]).expect("one point");
    let track = Track::new(left, bridge.rail_index("track1_rail_right").unwrap());
    Deck {
        bridge,
        deck,
        one,
        track,
    }
}

fn vbi_train(name: &str) -> VbiTrain {
    VbiTrain::from_params(&catalogue_train(name).unwrap()).unwrap()
}

fn rough() -> IrregularityProfile {
    spectral_profile(
        &TrackSpectra::claus_schiehlen(),
        &SpectralProfileOptions::new(-450.0, 600.0, 7),
    )
    .unwrap()
}

/// Peaks and RMS per channel of a `[step][channel]` series.
fn peaks_rms(series: &[f64], n: usize) -> (Vec<f64>, Vec<f64>) {
    let rows = series.len() / n;
    let peaks = Response::max_abs(series, n);
    let mut ss = vec![0.0; n];
    for row in series.chunks_exact(n) {
        for (s, v) in ss.iter_mut().zip(row) {
            *s += v * v;
        }
    }
    (peaks, ss.iter().map(|s| (s / rows as f64).sqrt()).collect())
}

/// Every 5th value of channel `c` of a `[step][channel]` series.
fn history(series: &[f64], n: usize, c: usize) -> Vec<f64> {
    series
        .chunks_exact(n)
        .step_by(5)
        .map(|row| row[c])
        .collect()
}

fn add_series(g: &mut Golden, name: &str, series: &[f64], n: usize, c: usize) {
    let (p, r) = peaks_rms(series, n);
    g.insert(format!("{name}.peak"), p);
    g.insert(format!("{name}.rms"), r);
    g.insert(format!("{name}.history[{c}]"), history(series, n, c));
}

fn add_response(g: &mut Golden, r: &Response) {
    let (n, c) = (r.n_points(), r.n_points() / 2);
    g.insert("n_steps".into(), vec![r.n_steps as f64]);
    add_series(g, "displacement", &r.displacement, n, c);
    add_series(g, "velocity", &r.velocity, n, c);
    add_series(g, "acceleration", &r.acceleration, n, c);
}

fn add_vbi(g: &mut Golden, r: &VbiResponse) {
    add_response(g, &r.bridge);
    let nb = r.car_body_labels.len();
    add_series(g, "car_body_acceleration", &r.car_body_acceleration, nb, 0);
    add_series(g, "wheel_forces", &r.wheel_forces, 2 * r.n_wheelsets(), 0);
}

fn add_records(g: &mut Golden, records: &[RunRecord]) {
    for (i, rec) in records.iter().enumerate() {
        g.insert(
            format!("run{i}.max_acceleration"),
            rec.max_acceleration.clone(),
        );
        g.insert(
            format!("run{i}.max_displacement"),
            rec.max_displacement.clone(),
        );
        g.insert(
            format!("run{i}.n_steps_t_exit"),
            vec![rec.n_steps as f64, rec.t_exit],
        );
        if let Some(v) = &rec.vehicle {
            g.insert(
                format!("run{i}.vehicle.max_car_body_acceleration"),
                v.max_car_body_acceleration.clone(),
            );
            g.insert(
                format!("run{i}.vehicle.max_wheel_unloading"),
                v.max_wheel_unloading.clone(),
            );
        }
    }
}

fn tlm(outputs: &str, method: Method) -> Golden {
    let d = deck();
    let axles = vbi_train("HSLM-A10").axle_train().unwrap();
    let points = if outputs == "deck" { &d.deck } else { &d.one };
    let opts = PassageOptions::default().with_method(method);
    let r = simulate_moving_loads(&d.bridge, &axles, d.track, 300.0 / 3.6, points, &opts).unwrap();
    let mut g = Golden::new();
    add_response(&mut g, &r);
    g
}

fn vbi(train: &str, irregular: bool, beta: f64, outputs: &str) -> Golden {
    vbi_with(train, irregular, beta, outputs, ContactKinematics::Seed002)
}

fn vbi_with(
    train: &str,
    irregular: bool,
    beta: f64,
    outputs: &str,
    kinematics: ContactKinematics,
) -> Golden {
    let d = deck();
    let points = if outputs == "deck" { &d.deck } else { &d.one };
    let profile = if irregular {
        rough()
    } else {
        IrregularityProfile::zero()
    };
    let opts = VbiOptions::default()
        .with_beta(beta)
        .with_x_start(Some(-15.0))
        .with_kinematics(kinematics);
    let r = simulate_vbi(
        &d.bridge,
        &vbi_train(train),
        d.track,
        250.0 / 3.6,
        points,
        &profile,
        &opts,
    )
    .unwrap();
    let mut g = Golden::new();
    add_vbi(&mut g, &r);
    g
}

fn runs(list: &[(usize, f64, usize)]) -> Vec<RunSpec> {
    list.iter()
        .map(|&(train, kmh, realisation)| RunSpec {
            train,
            speed: kmh / 3.6,
            realisation,
        })
        .collect()
}

fn collect(n: usize, f: impl FnOnce(&(dyn Fn(usize, RunRecord) + Sync))) -> Vec<RunRecord> {
    let got = Mutex::new(vec![None; n]);
    f(&|i, r| got.lock().unwrap()[i] = Some(r));
    got.into_inner()
        .unwrap()
        .into_iter()
        .map(|r| r.expect("every run recorded"))
        .collect()
}

fn tlm_sweep() -> Golden {
    let d = deck();
    let trains: Vec<TrainOnTrack> = ["HSLM-A1", "HSLM-A10"]
        .iter()
        .map(|n| TrainOnTrack {
            train: vbi_train(n).axle_train().unwrap(),
            track: d.track,
        })
        .collect();
    let opts = PassageOptions::default();
    let kernel = MovingLoadSweep::new(&d.bridge, &d.deck, &trains, &opts, None).unwrap();
    let list = runs(&[(0, 200.0, 0), (0, 324.0, 0), (1, 300.0, 0), (1, 420.0, 0)]);
    let cancel = AtomicBool::new(false);
    let records = collect(list.len(), |sink| {
        run_batch(&kernel, &list, Some(2), &cancel, &|i, r| {
            sink(i, r.unwrap())
        })
        .unwrap();
    });
    let mut g = Golden::new();
    add_records(&mut g, &records);
    g
}

fn vbi_sweep(kinematics: ContactKinematics) -> Golden {
    let d = deck();
    let trains = vec![
        Arc::new(vbi_train("HSLM-A1")),
        Arc::new(vbi_train("RENFE-S102")),
    ];
    let profiles = vec![Arc::new(IrregularityProfile::zero()), Arc::new(rough())];
    let opts = VbiOptions::default()
        .with_x_start(Some(-15.0))
        .with_kinematics(kinematics);
    let kernel =
        VbiSweep::new(&d.bridge, &d.deck, &trains, &profiles, d.track, &opts, None).unwrap();
    let list = runs(&[
        (0, 250.0, 0),
        (0, 324.0, 1),
        (0, 180.0, 1),
        (0, 300.0, 0),
        (0, 290.0, 1),
        (1, 236.0, 0),
        (1, 200.0, 1),
    ]);
    let cancel = AtomicBool::new(false);
    let records = collect(list.len(), |sink| {
        run_batch(&kernel, &list, Some(2), &cancel, &|i, r| {
            sink(i, r.unwrap())
        })
        .unwrap();
    });
    let mut g = Golden::new();
    add_records(&mut g, &records);
    g
}

fn golden_path(case: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(format!("{case}.txt"))
}

/// One line per series: `name v0 v1 …`, each value in Rust's shortest round-trip form.
fn write(case: &str, g: &Golden) {
    let mut text = String::new();
    for (name, values) in g {
        text.push_str(name);
        for v in values {
            text.push_str(&format!(" {v:?}"));
        }
        text.push('\n');
    }
    std::fs::create_dir_all(golden_path(case).parent().unwrap()).unwrap();
    std::fs::write(golden_path(case), text).unwrap();
}

fn read(case: &str) -> Golden {
    let path = golden_path(case);
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{}: {e} (bless with TBI_BLESS_GOLDEN=1)", path.display()));
    text.lines()
        .map(|line| {
            let mut it = line.split(' ');
            let name = it.next().unwrap().to_string();
            (name, it.map(|v| v.parse::<f64>().unwrap()).collect())
        })
        .collect()
}

/// Compares a case with its golden file; `tol(name)` is the relative tolerance of a series.
fn check(case: &str, got: Golden, tol: impl Fn(&str) -> f64) {
    if std::env::var_os("TBI_BLESS_GOLDEN").is_some() {
        write(case, &got);
        return;
    }
    let want = read(case);
    assert_eq!(
        got.keys().collect::<Vec<_>>(),
        want.keys().collect::<Vec<_>>(),
        "{case}: series"
    );
    let mut worst = 0.0_f64;
    let mut failures = Vec::new();
    for (name, w) in &want {
        let g = &got[name];
        assert_eq!(g.len(), w.len(), "{case}: {name}: length");
        let scale = w.iter().fold(0.0_f64, |m, v| m.max(v.abs())).max(1e-300);
        let diff = g
            .iter()
            .zip(w)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0_f64, f64::max)
            / scale;
        worst = worst.max(diff);
        if diff.is_nan() || diff > tol(name) {
            failures.push(format!("{name}: {diff:.2e} > {:.0e}", tol(name)));
        }
    }
    eprintln!("{case}: worst relative difference {worst:.2e}");
    assert!(failures.is_empty(), "{case}: {failures:?}");
}

const ROUND_OFF: f64 = 1e-12;

#[test]
fn tlm_newmark_75_points() {
    check(
        "tlm_newmark_75",
        tlm("deck", Method::AVERAGE_ACCELERATION),
        |_| ROUND_OFF,
    );
}

#[test]
fn tlm_exact_75_points() {
    check(
        "tlm_exact_75",
        tlm("deck", Method::PiecewiseLinearExact),
        |_| ROUND_OFF,
    );
}

#[test]
fn tlm_exact_1_point() {
    check(
        "tlm_exact_1",
        tlm("one", Method::PiecewiseLinearExact),
        |_| ROUND_OFF,
    );
}

#[test]
fn tlm_newmark_1_point() {
    check(
        "tlm_newmark_1",
        tlm("one", Method::AVERAGE_ACCELERATION),
        |_| ROUND_OFF,
    );
}

#[test]
fn tlm_sweep_records() {
    check("tlm_sweep", tlm_sweep(), |_| ROUND_OFF);
}

#[test]
fn vbi_articulated_smooth_75_points() {
    check(
        "vbi_hslm_a10_smooth_75",
        vbi("HSLM-A10", false, 0.25, "deck"),
        |_| ROUND_OFF,
    );
}

#[test]
fn vbi_articulated_irregular_75_points() {
    check(
        "vbi_hslm_a10_rough_75",
        vbi("HSLM-A10", true, 0.25, "deck"),
        |_| ROUND_OFF,
    );
}

#[test]
fn vbi_articulated_irregular_1_point_fox_goodwin() {
    check(
        "vbi_hslm_a10_rough_1_fg",
        vbi("HSLM-A10", true, 1.0 / 12.0, "one"),
        |_| ROUND_OFF,
    );
}

#[test]
fn vbi_regular_irregular_1_point() {
    check(
        "vbi_s102_rough_1",
        vbi("RENFE-S102", true, 0.25, "one"),
        |_| ROUND_OFF,
    );
}

#[test]
fn vbi_conventional_smooth_1_point() {
    check(
        "vbi_metro_smooth_1",
        vbi("Metro-Type-A-8", false, 0.25, "one"),
        |_| ROUND_OFF,
    );
}

#[test]
fn vbi_sweep_records() {
    check("vbi_sweep", vbi_sweep(ContactKinematics::Seed002), |name| {
        if name.contains("vehicle") {
            2e-6
        } else {
            1e-9
        }
    });
}

#[test]
fn vbi_articulated_smooth_75_points_exact() {
    check(
        "vbi_hslm_a10_smooth_75_exact",
        vbi_with("HSLM-A10", false, 0.25, "deck", ContactKinematics::Exact),
        |_| ROUND_OFF,
    );
}

#[test]
fn vbi_regular_irregular_1_point_exact() {
    check(
        "vbi_s102_rough_1_exact",
        vbi_with("RENFE-S102", true, 0.25, "one", ContactKinematics::Exact),
        |_| ROUND_OFF,
    );
}

#[test]
fn vbi_articulated_irregular_1_point_fox_goodwin_exact() {
    check(
        "vbi_hslm_a10_rough_1_fg_exact",
        vbi_with(
            "HSLM-A10",
            true,
            1.0 / 12.0,
            "one",
            ContactKinematics::Exact,
        ),
        |_| ROUND_OFF,
    );
}

/// The lane records of the exact option equal single runs bit for bit (the lanes are the
/// single-run stepper), so they are held to round-off.
#[test]
fn vbi_sweep_records_exact() {
    check(
        "vbi_sweep_exact",
        vbi_sweep(ContactKinematics::Exact),
        |_| ROUND_OFF,
    );
}
