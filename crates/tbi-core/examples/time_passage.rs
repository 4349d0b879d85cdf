//! Times one moving-load passage from a native mode file: `cargo run --release --example time_passage -- FILE SET`.
use std::time::Instant;
use tbi_core::modal::{ModalBridge, ModeFile, OutputPoints};
use tbi_core::passage::{simulate_moving_loads, PassageOptions, Track};
use tbi_core::train::AxleTrain;

fn main() -> tbi_core::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let file = ModeFile::read(&args[1])?;
    let bridge = ModalBridge::from_mode_file(&file, 0.01, true)?;
    let outputs = OutputPoints::from_mode_file(&file, &args[2])?;
    let track = Track::new(
        bridge.rail_index("rail_left")?,
        bridge.rail_index("rail_right")?,
    );
    let positions: Vec<f64> = (0..40).map(|i| i as f64 * 9.0).collect();
    let train = AxleTrain::new("t", positions, vec![190e3; 40])?;
    let opts = PassageOptions::default();
    let speed = 300.0 / 3.6;
    let (x0, x1) = track.extent(&bridge);
    let (n, _) = tbi_core::passage::passage_steps(&train, x0, x1, speed, &opts);
    let t0 = Instant::now();
    let f = tbi_core::passage::moving_load_forces(&bridge, &train, track, speed, x0, opts.dt, n);
    println!(
        "forces {:.2} ms ({} steps, {} modes)",
        t0.elapsed().as_secs_f64() * 1e3,
        f.len() / bridge.n_modes(),
        bridge.n_modes()
    );
    for _ in 0..3 {
        let t0 = Instant::now();
        let r = simulate_moving_loads(&bridge, &train, track, 300.0 / 3.6, &outputs, &opts)?;
        println!(
            "{} steps x {} points: {:.2} ms",
            r.n_steps,
            r.n_points(),
            t0.elapsed().as_secs_f64() * 1e3
        );
    }
    Ok(())
}
