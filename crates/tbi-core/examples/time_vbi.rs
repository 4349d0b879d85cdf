//! Times one VBI passage and the TLM passage of the same train, from a native mode file:
//! `cargo run --release --example time_vbi -- FILE SET TRAIN [REPEATS]`
//! (e.g. benches/data/bench_3x25.modes deck HSLM-A10). Prints median times.
//! `TBI_KINEMATICS=seed002` runs the VBI passage with seed 002's contact kinematics (default:
//! exact); `TBI_VEHICLE=1` keeps the vehicle DOF histories.
use std::time::Instant;

use tbi_core::coupling::{simulate_vbi, ContactKinematics, VbiOptions, VbiTrain};
use tbi_core::irregularity::IrregularityProfile;
use tbi_core::modal::{ModalBridge, ModeFile, OutputPoints};
use tbi_core::passage::{simulate_moving_loads, PassageOptions, Track};
use tbi_core::vehicle::data_file::catalogue_train;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let file = ModeFile::read(&args[1])?;
    let bridge = ModalBridge::from_mode_file(&file, 0.01, true)?;
    let outputs = OutputPoints::from_mode_file(&file, &args[2])?;
    let track = Track::new(
        bridge.rail_index("track1_rail_left")?,
        bridge.rail_index("track1_rail_right")?,
    );
    let train = VbiTrain::from_params(&catalogue_train(&args[3])?)?;
    let repeats: usize = args.get(4).map_or(Ok(5), |s| s.parse())?;
    // Optional 5th argument: "tlm" or "vbi" runs only that model (for `perf stat`).
    let only = args.get(5).map(String::as_str);
    structure(&train, &bridge);
    let axles = train.axle_train()?;
    let speed = 300.0 / 3.6;
    let kinematics =
        ContactKinematics::from_name(&std::env::var("TBI_KINEMATICS").unwrap_or("exact".into()))?;
    let (mut tlm, mut vbi) = (Vec::new(), Vec::new());
    let mut steps = 0;
    for _ in 0..repeats {
        if only != Some("vbi") {
            let t0 = Instant::now();
            let r = simulate_moving_loads(
                &bridge,
                &axles,
                track,
                speed,
                &outputs,
                &PassageOptions::default(),
            )?;
            tlm.push(t0.elapsed().as_secs_f64() * 1e3);
            steps = r.n_steps;
        }
        if only != Some("tlm") {
            let t0 = Instant::now();
            let vopts = VbiOptions::default()
                .with_record_vehicle(std::env::var("TBI_VEHICLE").is_ok())
                .with_kinematics(kinematics);
            let r = simulate_vbi(
                &bridge,
                &train,
                track,
                speed,
                &outputs,
                &IrregularityProfile::zero(),
                &vopts,
            )?;
            vbi.push(t0.elapsed().as_secs_f64() * 1e3);
            steps = r.n_steps();
        }
    }
    let med = |v: Vec<f64>| if v.is_empty() { f64::NAN } else { median(v) };
    let least = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
    let (tmin, vmin) = (least(&tlm), least(&vbi));
    let (t, v) = (med(tlm), med(vbi));
    println!("{steps} steps, {} modes, {} points: median TLM {t:.2} ms, VBI {v:.2} ms, ratio {:.2}; min TLM {tmin:.2} ms, VBI {vmin:.2} ms, ratio {:.2}", bridge.n_modes(), outputs.len(), v / t, vmin / tmin);
    Ok(())
}

#[allow(dead_code)]
fn structure(train: &VbiTrain, bridge: &ModalBridge) {
    let ops = tbi_core::coupling::CoupledOperators::new(
        train,
        bridge,
        tbi_core::coupling::NewmarkConstants::new(1e-3, 0.5, 0.25).unwrap(),
    )
    .unwrap();
    println!("{:?}", ops.nnz_summary());
}
