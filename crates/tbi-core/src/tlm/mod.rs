//! Moving loads (the TLM model): a train of constant axle loads crossing a modal bridge.
//!
//! Axle k (load P_k (N), a_k (m) behind the first axle) is at x_k(t) = x₀ + v t − a_k and
//! pushes each rail of the track down with its share of P_k. The bridge's modes are
//! uncoupled (unit modal mass):
//!
//! q̈_j + 2ζ_j ω_j q̇_j + ω_j² q_j = f_j(t),  f_j(t) = −Σ_k P_k (s ψ_j^left(x_k) + (1 − s) ψ_j^right(x_k)),
//!
//! s the left-rail share, ω_j (rad/s), ψ_j the mass-normalised shapes along the rails.
//!
//! **One engine.** [`step_passage`] steps every passage, generic over the force law
//! ([`ForceLaw`]) and over what it records ([`crate::record::Recorder`]):
//!
//! | entry | force law | recorder |
//! | --- | --- | --- |
//! | [`simulate_moving_loads`] (one passage) | [`StepForces`] | [`crate::record::HistoryRecorder`] |
//! | [`MovingLoadSweep`] (a sweep run) | [`LoadTable`] of the train | [`crate::record::PeakRecorder`] or [`crate::record::LowpassPeakRecorder`] |
//!
//! The two force laws give the same forces to rounding; the table costs about one passage to
//! build, so a single passage evaluates the axles step by step, and a sweep builds one table
//! per train and samples it at every speed.
//!
//! **Data flow of a passage.**
//! 1. The inputs are checked (track, speed, options, outputs: `run::validate`);
//!    [`crate::run::passage_steps`] gives n = ⌊((x_b − x₀ + L_train)/v + tail)/dt⌋ + 1 steps.
//! 2. [`ModalStepCoefficients`](crate::integrate::ModalStepCoefficients): per mode, the
//!    one-step map (q, q̇)ₙ₊₁ = A (q, q̇)ₙ + B (fₙ, fₙ₊₁) of the method (Newmark-β or the exact
//!    recurrence for loads linear between steps).
//! 3. Per block of [`crate::record::BLOCK_STEPS`] steps: the force law fills f `[step][mode]`
//!    (N/√kg); the [`ModalStepper`](crate::integrate::ModalStepper) advances q (m·√kg), q̇,
//!    q̈ = f − 2ζω q̇ − ω² q; the recorder takes the block.
//! 4. The recorder's output: the histories w = Ψ q (m), ẇ (m/s), ẅ (m/s²) at the output points
//!    (a [`crate::run::Response`]), or their peaks (a [`crate::sweep::RunRecord`]).

pub mod engine;
pub mod forces;
pub mod kernel;
pub mod load_table;

pub use engine::{simulate_moving_loads, step_passage};
pub use forces::{moving_load_forces, ForceLaw, LoadLine, StepForces};
pub use kernel::{quasi_static_peaks, MovingLoadSweep};
pub use load_table::{ForceSampler, LoadTable};

use crate::run::Track;
use crate::train::AxleTrain;

/// A train and the rails it runs on (each train may carry its own rail share).
#[derive(Debug, Clone)]
pub struct TrainOnTrack {
    pub train: AxleTrain,
    pub track: Track,
}
