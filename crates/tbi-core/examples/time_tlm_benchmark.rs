//! Times one moving-load passage of the shared benchmark (HSLM-A1 at 300 km/h over the 25 m
//! span, 3 modes, 1 point), and the two force laws for it — the step-by-step evaluation against
//! building and sampling a load table:
//! `cargo run --release --example time_tlm_benchmark [exact|newmark] [repeats]`.
//! Also a small binary for `valgrind --tool=callgrind`.
use std::f64::consts::PI;
use std::time::Instant;

use tbi_core::integrate::Method;
use tbi_core::modal::{ModalBridge, OutputPoints, RailLine};
use tbi_core::passage::{passage_steps, simulate_moving_loads, PassageOptions, Track};
use tbi_core::tlm::{ForceLaw, LoadTable, StepForces, TrainOnTrack};
use tbi_core::train::AxleTrain;

fn bridge() -> ModalBridge {
    let (l, m, n, nm) = (25.0, 15000.0, 101, 3);
    let x: Vec<f64> = (0..n).map(|i| l * i as f64 / (n - 1) as f64).collect();
    let amp = (2.0_f64 / (m * l)).sqrt();
    let (mut values, mut slopes) = (Vec::new(), Vec::new());
    for &xi in &x {
        for j in 1..=nm {
            let k = j as f64 * PI / l;
            values.push(amp * (k * xi).sin());
            slopes.push(amp * k * (k * xi).cos());
        }
    }
    let rail = RailLine::new("rail", x, values, Some(slopes), nm).unwrap();
    ModalBridge::new(vec![5.0, 20.0, 45.0], vec![0.01; nm], vec![rail]).unwrap()
}

fn hslm_a1() -> AxleTrain {
    let (n, d_coach, d) = (18, 18.0, 2.0);
    let mut p = vec![0.0, 3.0, 14.0, 17.0, 20.525, 20.525 + d];
    let c0 = 17.0 + 3.525 / 2.0;
    for i in 1..=n + 1 {
        let c = c0 + i as f64 * d_coach;
        p.extend([c - d / 2.0, c + d / 2.0]);
    }
    let total = c0 + (n + 2) as f64 * d_coach + 3.525 / 2.0 + 17.0;
    let front: Vec<f64> = p[..6].to_vec();
    p.extend(front.iter().rev().map(|a| total - a));
    AxleTrain::new("HSLM-A1", p.clone(), vec![170e3; p.len()]).unwrap()
}

fn main() {
    let method = match std::env::args().nth(1).as_deref() {
        Some("newmark") => Method::AVERAGE_ACCELERATION,
        _ => Method::PiecewiseLinearExact,
    };
    let reps: usize = std::env::args()
        .nth(2)
        .and_then(|s| s.parse().ok())
        .unwrap_or(2000);
    let (bridge, train) = (bridge(), hslm_a1());
    let outputs = OutputPoints::along_rail(&bridge.rails()[0], &[12.5]).unwrap();
    let opts = PassageOptions::default().with_method(method);
    let track = Track::new(0, 0);
    let speed = 300.0 / 3.6;
    let mut times = Vec::with_capacity(reps);
    let mut peak = 0.0_f64;
    for _ in 0..reps {
        let t0 = Instant::now();
        let r = simulate_moving_loads(&bridge, &train, track, speed, &outputs, &opts).unwrap();
        times.push(t0.elapsed().as_secs_f64());
        peak = r.acceleration.iter().fold(0.0, |m, v| m.max(v.abs()));
    }
    report("simulate_moving_loads", &mut times);
    println!("  max |a| {peak:.6} m/s²");

    // The force laws alone, for the same run.
    let (n, _) = passage_steps(&train, 0.0, 25.0, speed, &opts);
    let mut out = vec![0.0; n * bridge.n_modes()];
    let on_track = TrainOnTrack {
        train: train.clone(),
        track,
    };
    let (mut step, mut table) = (Vec::new(), Vec::new());
    for _ in 0..reps {
        let t0 = Instant::now();
        StepForces::new(&bridge, &train, track, speed, 0.0, opts.dt).fill(0, &mut out);
        step.push(t0.elapsed().as_secs_f64());
        let t0 = Instant::now();
        let lt = LoadTable::new(&bridge, &on_track);
        lt.sampler(&train, speed, 0.0, opts.dt).fill(0, &mut out);
        table.push(t0.elapsed().as_secs_f64());
    }
    report(&format!("forces, step by step ({n} steps)"), &mut step);
    report("forces, load table built and sampled", &mut table);
}

fn report(what: &str, times: &mut [f64]) {
    times.sort_by(f64::total_cmp);
    println!(
        "{what}: median {:.3} ms, min {:.3} ms over {}",
        times[times.len() / 2] * 1e3,
        times[0] * 1e3,
        times.len()
    );
}
