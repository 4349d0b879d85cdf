//! Sweeps: many runs (trains × speeds × irregularity realisations) over one bridge, in
//! parallel, each reduced to a small record of peaks as soon as it finishes.
//!
//! - [`run`]: the run ([`RunSpec`]), its record ([`RunRecord`]) and the [`RunKernel`]
//!   interface a model implements.
//! - [`MovingLoadSweep`], [`quasi_static_peaks`]: the moving-load (TLM) kernel and the
//!   quasi-static peaks for dynamic amplification factors, from [`crate::tlm`].
//! - [`batch`]: [`run_batch`], a rayon pool taking runs longest first and handing each record
//!   to a sink (the Python binding stores it at once), with cancellation and caught panics.
//! - Runs record peaks through [`crate::record`] block by block, so a run never holds the
//!   (steps × points) histories — what makes 75 output points cheap.
//! - [`load_table`], [`lowpass`], [`peaks`]: re-exported from [`crate::tlm`] and
//!   [`crate::record`].
//!
//! - [`vbi`]: the vehicle–bridge interaction kernel [`VbiSweep`]: multibody trains and one
//!   irregularity profile per realisation ([`RunSpec::realisation`]), adding the vehicle peaks
//!   (car-body acceleration, wheel unloading ΔP/P̄) to the record.

pub mod batch;
pub mod run;
pub mod vbi;

pub use crate::record::{lowpass, peaks};
pub use crate::tlm::load_table;
pub use crate::tlm::{quasi_static_peaks, MovingLoadSweep, TrainOnTrack};
pub use batch::{run_batch, RunOutcome};
pub use lowpass::SosFilter;
pub use run::{RunFailure, RunKernel, RunRecord, RunSpec, VehiclePeaks};
pub use vbi::VbiSweep;
