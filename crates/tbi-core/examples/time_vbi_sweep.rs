//! Times the VBI sweep kernel (runs stepped four at a time in SIMD lanes) from a native mode
//! file: `cargo run --release --example time_vbi_sweep -- FILE SET TRAIN [REPEATS]`
//! (e.g. benches/data/bench_3x25.modes deck HSLM-A10). One thread, eight speeds
//! (200–340 km/h) on smooth rails; prints the process CPU time per run-step (median over
//! the repeats).
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};

use tbi_core::coupling::{VbiOptions, VbiTrain};
use tbi_core::irregularity::IrregularityProfile;
use tbi_core::modal::{ModalBridge, ModeFile, OutputPoints};
use tbi_core::passage::Track;
use tbi_core::sweep::{run_batch, RunSpec, VbiSweep};
use tbi_core::vehicle::data_file::catalogue_train;

/// User + system CPU time of the process [s] (all threads), from /proc/self/stat.
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // Fields after the parenthesised command name; utime and stime are fields 14 and 15.
    let rest = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<f64> = rest
        .split_whitespace()
        .map(|s| s.parse().unwrap_or(0.0))
        .collect();
    (f[11] + f[12]) / 100.0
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
    let trains = vec![Arc::new(VbiTrain::from_params(&catalogue_train(
        &args[3],
    )?)?)];
    let repeats: usize = args.get(4).map_or(Ok(3), |s| s.parse())?;
    let profiles = vec![Arc::new(IrregularityProfile::zero())];
    let opts = VbiOptions::default();
    let runs: Vec<RunSpec> = (0..8)
        .map(|i| RunSpec {
            train: 0,
            speed: (200.0 + 20.0 * i as f64) / 3.6,
            realisation: 0,
        })
        .collect();
    let mut per_step = Vec::new();
    let mut steps = 0;
    for _ in 0..repeats {
        // A new kernel each time: the operators are built inside the timed part, as in a sweep.
        let kernel = VbiSweep::new(&bridge, &outputs, &trains, &profiles, track, &opts, None)?;
        let total = Mutex::new(0usize);
        let cancel = AtomicBool::new(false);
        let t0 = cpu_seconds();
        run_batch(&kernel, &runs, Some(1), &cancel, &|_, r| {
            if let Ok(rec) = r {
                *total.lock().unwrap() += rec.n_steps;
            }
        })?;
        let cpu = cpu_seconds() - t0;
        steps = total.into_inner().unwrap();
        per_step.push(cpu / steps as f64 * 1e6);
    }
    per_step.sort_by(f64::total_cmp);
    println!(
        "{} runs, {steps} run-steps: CPU per run-step median {:.3} µs (min {:.3}, max {:.3})",
        runs.len(),
        per_step[per_step.len() / 2],
        per_step[0],
        per_step[per_step.len() - 1]
    );
    Ok(())
}
