//! Sweeps: many runs (trains × speeds × irregularity realisations) over one bridge, in
//! parallel, each reduced to a small record of peaks as soon as it finishes.
//!
//! - [`run`]: the run ([`RunSpec`]), its record ([`RunRecord`]) and the [`RunKernel`]
//!   interface a model implements.
//! - [`moving_load`]: the moving-load (TLM) kernel [`MovingLoadSweep`] and the quasi-static
//!   peaks for dynamic amplification factors.
//! - [`batch`]: [`run_batch`], a rayon pool taking runs longest first and handing each record
//!   to a sink (the Python binding stores it at once), with cancellation and caught panics.
//! - [`modal_stepper`]: block-wise integration; with the block-wise projection of
//!   [`crate::record`] a run never holds the (steps × points) histories — what makes 75 output
//!   points cheap.
//! - [`load_table`]: a train's modal force as a piecewise cubic in its position, built once
//!   per train and sampled at every speed.
//! - [`lowpass`], [`peaks`]: re-exported from [`crate::record`].
//!
//! - [`vbi`]: the vehicle–bridge interaction kernel [`VbiSweep`]: multibody trains and one
//!   irregularity profile per realisation ([`RunSpec::realisation`]), adding the vehicle peaks
//!   (car-body acceleration, wheel unloading ΔP/P̄) to the record.

pub mod batch;
pub mod load_table;
pub mod modal_stepper;
pub mod moving_load;
pub mod run;
pub mod vbi;

pub use crate::record::{lowpass, peaks};
pub use batch::{run_batch, RunOutcome};
pub use lowpass::SosFilter;
pub use moving_load::{quasi_static_peaks, MovingLoadSweep, TrainOnTrack};
pub use run::{RunFailure, RunKernel, RunRecord, RunSpec, VehiclePeaks};
pub use vbi::VbiSweep;
