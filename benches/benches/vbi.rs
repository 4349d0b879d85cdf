//! TLM vs VBI on the same problem, in one run: HSLM-A10 over the 3 × 25 m continuous double-track deck of
//! benches/data/bench_3x25.modes (25 modes, 75 deck points; track 1 at +2.25 m; the sweep
//! benchmark's bridge, made by benches/data/make_bench_bridge.py),
//! 300 km/h, dt = 1 ms, 1 s tail: 6563 steps. Both record the same bridge histories
//! (displacement, velocity, acceleration at the 75 points); the VBI run also records the
//! vehicle DOFs (87), the car-body accelerations (13) and the wheel forces (36 × 2).
//!
//!     cargo bench -p tbi-benches --bench vbi
//!
//! The ratio VBI/TLM is the figure of merit (issue 6: ≤ 3); `vbi_smooth` has smooth rails,
//! `vbi_irregular` a Claus–Schiehlen profile (every wheelset evaluates η, η′, η″ each step).

use std::path::PathBuf;

use criterion::{criterion_group, criterion_main, Criterion};
use tbi_core::coupling::{simulate_vbi, ContactKinematics, VbiOptions, VbiTrain};
use tbi_core::irregularity::{
    spectral_profile, IrregularityProfile, SpectralProfileOptions, TrackSpectra,
};
use tbi_core::modal::{ModalBridge, ModeFile, OutputPoints};
use tbi_core::passage::{simulate_moving_loads, PassageOptions, Track};
use tbi_core::vehicle::data_file::catalogue_train;

struct Problem {
    bridge: ModalBridge,
    outputs: OutputPoints,
    track: Track,
    train: VbiTrain,
    speed: f64,
}

fn problem() -> Problem {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/bench_3x25.modes");
    let file = ModeFile::read(&path).expect("benchmark mode file");
    let bridge = ModalBridge::from_mode_file(&file, 0.01, true).expect("bridge");
    let outputs = OutputPoints::from_mode_file(&file, "deck").expect("outputs");
    let track = Track::new(
        bridge.rail_index("track1_rail_left").unwrap(),
        bridge.rail_index("track1_rail_right").unwrap(),
    );
    let train = VbiTrain::from_params(&catalogue_train("HSLM-A10").unwrap()).unwrap();
    Problem {
        bridge,
        outputs,
        track,
        train,
        speed: 300.0 / 3.6,
    }
}

fn tlm_vs_vbi(c: &mut Criterion) {
    let p = problem();
    let axles = p.train.axle_train().unwrap();
    let mut group = c.benchmark_group("hslm_a10_3x25m_25modes_75pts_300kmh");
    group.sample_size(20);
    group.bench_function("tlm", |b| {
        b.iter(|| {
            simulate_moving_loads(
                &p.bridge,
                &axles,
                p.track,
                p.speed,
                &p.outputs,
                &PassageOptions::default(),
            )
            .unwrap()
        })
    });
    let smooth = IrregularityProfile::zero();
    group.bench_function("vbi_smooth", |b| {
        b.iter(|| {
            simulate_vbi(
                &p.bridge,
                &p.train,
                p.track,
                p.speed,
                &p.outputs,
                &smooth,
                &VbiOptions::default(),
            )
            .unwrap()
        })
    });
    // Seed 002's contact kinematics: the VBI passage before the exact kinematics became the
    // default (the same code path, bit for bit).
    let seed002 = VbiOptions::default().with_kinematics(ContactKinematics::Seed002);
    group.bench_function("vbi_smooth_seed002", |b| {
        b.iter(|| {
            simulate_vbi(
                &p.bridge, &p.train, p.track, p.speed, &p.outputs, &smooth, &seed002,
            )
            .unwrap()
        })
    });
    let profile = spectral_profile(
        &TrackSpectra::claus_schiehlen(),
        &SpectralProfileOptions::new(-450.0, 600.0, 7),
    )
    .unwrap();
    group.bench_function("vbi_irregular", |b| {
        b.iter(|| {
            simulate_vbi(
                &p.bridge,
                &p.train,
                p.track,
                p.speed,
                &p.outputs,
                &profile,
                &VbiOptions::default(),
            )
            .unwrap()
        })
    });
    group.finish();
}

criterion_group!(benches, tlm_vs_vbi);
criterion_main!(benches);
