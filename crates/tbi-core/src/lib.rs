#![doc = include_str!("../README.md")]
//!
//! ## Modules
//!
//! The pieces, in data-flow order:
//! - [`modal`]: mass-normalised bridge modes — the native mode-file reader, rail lines with
//!   mode shapes interpolated at any position, output points, and the [`modal::ModalBridge`]
//!   that a simulation integrates (cheap to copy with changed damping or frequencies).
//! - [`train`]: moving-load trains (axle positions and loads).
//! - [`vehicle`]: multibody trains (articulated, regular, conventional) with closed-form
//!   M, C, K and gravity vectors (seed 002 Appendix 2), cross-checked by a generic assembly.
//! - [`irregularity`]: track irregularity spectra and seeded random rail profiles.
//! - [`integrate`]: time integration of the uncoupled modal equations (Newmark-β and the exact
//!   recurrence for piecewise-linear loads).
//! - [`record`]: what a passage keeps of the bridge's modal state — full histories at the
//!   output points, their peaks, or the peaks after the EN 1990 low-pass — for every engine.
//! - [`run`]: what every passage shares — the track (rail pair), options, time steps, input
//!   checks and the response at the output points.
//! - [`tlm`]: the moving-load engine (one passage and the sweep kernel); [`passage`] keeps its
//!   names at their old paths.
//! - [`coupling`]: one passage of a multibody train coupled to the bridge (VBI, seed 002 Eq. 8).
//! - [`limits`]: the speed, step and memory limits of one run, checked before the first step.
//! - [`rules`]: code rules for the mode cut-off and the time step, and the warnings they raise.
//!
//! Units are SI (m, kg, s, N, rad); frequencies are Hz at the edges and rad/s inside.
//! Axes: x along the track (the train runs towards +x), y transverse, z up.

// Input-derived data never reaches an unwrap or expect: a malformed file must give an Error,
// not a panic. Each remaining allow names the invariant (not from input) it relies on.
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used))]

#[macro_use]
mod builders;

pub mod coupling;
pub mod error;
pub mod integrate;
pub mod irregularity;
pub mod limits;
pub mod modal;
pub mod passage;
pub mod record;
pub mod rules;
pub mod run;
pub mod sweep;
pub mod tlm;
pub mod train;
pub mod vehicle;

#[cfg(test)]
mod test_support;

pub use error::{Error, Result};

// The facade: what an embedding tool needs (see the crate README).
pub use coupling::{
    simulate_vbi, ContactKinematics, VbiOptions, VbiResponse, VbiTrain, VehicleHistory,
};
pub use integrate::Method;
pub use irregularity::{
    spectral_profile, IrregularityProfile, SpectralProfileOptions, TrackSpectra,
};
pub use modal::{ModalBridge, ModeFile, OutputPoints, RailLine};
pub use passage::{simulate_moving_loads, PassageOptions, Response, Track};
pub use sweep::{run_batch, MovingLoadSweep, RunKernel, RunRecord, RunSpec, VbiSweep};
pub use train::AxleTrain;
pub use vehicle::data_file::catalogue_train;
