//! One moving-load (TLM) passage: HSLM-A1 over the shared 25 m benchmark span.
//!
//! Measures tbi-core alone (no Python): forces + integration + recording, per method and per
//! number of output points. Steps × modes × axles are printed once so the numbers can be read
//! as cost per step. The group `tlm_force_law` times the two force laws of the engine for one
//! passage (3 modes): the step-by-step evaluation of a single passage against building and
//! sampling the load table of a sweep. Run: `cargo bench -p tbi-benches --bench passage`.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use std::f64::consts::PI;
use tbi_core::integrate::Method;
use tbi_core::modal::{ModalBridge, OutputPoints, RailLine};
use tbi_core::passage::{passage_steps, simulate_moving_loads, PassageOptions, Track};
use tbi_core::tlm::{ForceLaw, LoadTable, StepForces, TrainOnTrack};
use tbi_core::train::AxleTrain;

const L: f64 = 25.0;
const M: f64 = 15000.0;

/// Exact simply supported modes (f = 5 n² Hz) sampled at 101 nodes, with slopes.
fn bench_bridge(n_modes: usize) -> ModalBridge {
    let n = 101;
    let x: Vec<f64> = (0..n).map(|i| L * i as f64 / (n - 1) as f64).collect();
    let amp = (2.0 / (M * L)).sqrt();
    let mut values = Vec::new();
    let mut slopes = Vec::new();
    for &xi in &x {
        for j in 1..=n_modes {
            let k = j as f64 * PI / L;
            values.push(amp * (k * xi).sin());
            slopes.push(amp * k * (k * xi).cos());
        }
    }
    let rail = RailLine::new("rail", x, values, Some(slopes), n_modes).unwrap();
    let f: Vec<f64> = (1..=n_modes).map(|j| 5.0 * (j * j) as f64).collect();
    ModalBridge::new(f, vec![0.01; n_modes], vec![rail]).unwrap()
}

/// HSLM-A1 axle positions by the EN 1991-2 layout rule (N = 18, D = 18 m, d = 2 m).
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

fn passage(c: &mut Criterion) {
    let train = hslm_a1();
    let mut group = c.benchmark_group("tlm_passage_ss25_hslm_a1_300kmh");
    for &n_modes in &[3usize, 25] {
        let bridge = bench_bridge(n_modes);
        for &n_points in &[1usize, 75] {
            let xs: Vec<f64> = (0..n_points)
                .map(|i| L * (i as f64 + 0.5) / n_points as f64)
                .collect();
            let outputs = OutputPoints::along_rail(&bridge.rails()[0], &xs).unwrap();
            for (label, method) in [
                ("newmark", Method::AVERAGE_ACCELERATION),
                ("exact", Method::PiecewiseLinearExact),
            ] {
                let opts = PassageOptions::default().with_method(method);
                let r = simulate_moving_loads(
                    &bridge,
                    &train,
                    Track::new(0, 0),
                    300.0 / 3.6,
                    &outputs,
                    &opts,
                )
                .unwrap();
                let id = format!(
                    "{label}/{n_modes}modes/{n_points}points/{}steps/{}axles",
                    r.n_steps,
                    train.n_axles()
                );
                group.bench_function(BenchmarkId::from_parameter(id), |b| {
                    b.iter(|| {
                        simulate_moving_loads(
                            &bridge,
                            &train,
                            Track::new(0, 0),
                            300.0 / 3.6,
                            &outputs,
                            &opts,
                        )
                        .unwrap()
                    })
                });
            }
        }
    }
    group.finish();
}

fn force_law(c: &mut Criterion) {
    let (train, bridge, track) = (hslm_a1(), bench_bridge(3), Track::new(0, 0));
    let (speed, dt) = (300.0 / 3.6, 1e-3);
    let (n, _) = passage_steps(&train, 0.0, L, speed, &PassageOptions::default());
    let mut out = vec![0.0; n * bridge.n_modes()];
    let on_track = TrainOnTrack {
        train: train.clone(),
        track,
    };
    let mut group = c.benchmark_group("tlm_force_law_ss25_hslm_a1_300kmh_3modes");
    group.bench_function("step_forces", |b| {
        b.iter(|| StepForces::new(&bridge, &train, track, speed, 0.0, dt).fill(0, &mut out))
    });
    group.bench_function("load_table_build_and_sample", |b| {
        b.iter(|| {
            let table = LoadTable::new(&bridge, &on_track);
            table.sampler(&train, speed, 0.0, dt).fill(0, &mut out)
        })
    });
    let table = LoadTable::new(&bridge, &on_track);
    group.bench_function("load_table_sample", |b| {
        b.iter(|| table.sampler(&train, speed, 0.0, dt).fill(0, &mut out))
    });
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30);
    targets = passage, force_law
}
criterion_main!(benches);
