//! What one run of a sweep is, what it reduces to, and the kernel interface a model implements.

use std::sync::atomic::AtomicBool;

use crate::error::{Error, Result};

/// One run of a sweep: a train at a speed, for one irregularity realisation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunSpec {
    /// Index of the train in the kernel's fleet.
    pub train: usize,
    /// Speed [m/s].
    pub speed: f64,
    /// Index of the track-irregularity realisation (0 for models without irregularities).
    pub realisation: usize,
}

/// The peaks one run reduces to, per output point of the deck.
#[non_exhaustive]
#[derive(Debug, Clone, PartialEq)]
pub struct RunRecord {
    /// max_t |a(t)| at each output point [m/s²] (after the low-pass, when one is set).
    pub max_acceleration: Vec<f64>,
    /// max_t |w(t)| at each output point \[m\].
    pub max_displacement: Vec<f64>,
    /// Time steps integrated.
    pub n_steps: usize,
    /// Time the last axle leaves the track \[s\].
    pub t_exit: f64,
    /// Peaks of the vehicles, for models that have them (VBI); None for moving loads.
    pub vehicle: Option<VehiclePeaks>,
}

/// The vehicle peaks of one VBI run.
#[non_exhaustive]
#[derive(Debug, Clone, PartialEq)]
pub struct VehiclePeaks {
    /// max_t |a| of each car body's vertical acceleration [m/s²], front to rear.
    pub max_car_body_acceleration: Vec<f64>,
    /// max_t (P̄ − P(t))/P̄ of each wheel, `[wheelset][side]` (side 0 = right rail) [-]:
    /// the wheel unloading ratio ΔP/P̄ of seed 001 Eq. 17 (≥ 1 means loss of contact).
    pub max_wheel_unloading: Vec<f64>,
    /// min_t P(t) of each wheel, `[wheelset][side]`, in N: the smallest wheel–rail contact force
    /// (≤ 0 means the wheel lifted off).
    pub min_wheel_force: Vec<f64>,
    /// The vertical acceleration of each car body at every step, `[step][body]` [m/s²], for
    /// indices of the whole record (Sperling's Wz); `None` unless the kernel was asked for it
    /// ([`super::VbiSweep::with_car_body_series`]): a plain sweep keeps only peaks.
    pub car_body_acceleration: Option<Vec<f64>>,
}

/// Why a run produced no record.
#[derive(Debug, thiserror::Error)]
pub enum RunFailure {
    /// The model reported an error (bad input, divergence).
    #[error(transparent)]
    Error(#[from] Error),
    /// A bug: the run panicked. The panic is caught so that it never takes the sweep down.
    #[error("internal error in tbi-core (please report): {0}")]
    Panic(String),
}

/// A model that turns a [`RunSpec`] into a [`RunRecord`]: moving loads
/// ([`super::MovingLoadSweep`]) now, vehicle–bridge interaction with irregularity realisations
/// through the same interface.
///
/// Implementations validate everything that does not depend on the run when they are built,
/// so that a batch fails early, and share their read-only data between threads (`Sync`).
pub trait RunKernel: Sync {
    /// Relative cost of a run (e.g. its number of time steps), for scheduling the longest
    /// runs first.
    fn cost(&self, run: &RunSpec) -> f64;

    /// Computes one run. Returns `Ok(None)` when `cancel` was raised before it finished.
    fn run(&self, run: &RunSpec, cancel: &AtomicBool) -> Result<Option<RunRecord>>;

    /// Called by [`super::run_batch`] once no run of `train` is left, so the kernel can drop
    /// what it cached for that train.
    fn done_with_train(&self, _train: usize) {}

    /// How many runs of one train [`RunKernel::run_group`] computes together (1: one at a
    /// time). [`super::run_batch`] groups runs of equal train and similar cost.
    fn group_size(&self) -> usize {
        1
    }

    /// Computes runs of one train together: one outcome per run, in order, or `None` when
    /// `cancel` was raised before they finished. By default one [`RunKernel::run`] each.
    fn run_group(&self, runs: &[RunSpec], cancel: &AtomicBool) -> Option<Vec<Result<RunRecord>>> {
        let mut out = Vec::with_capacity(runs.len());
        for run in runs {
            match self.run(run, cancel) {
                Ok(Some(record)) => out.push(Ok(record)),
                Ok(None) => return None,
                Err(e) => out.push(Err(e)),
            }
        }
        Some(out)
    }
}

/// Checks the parts of a run that every kernel needs: a known train and a usable speed.
pub(crate) fn check_run_spec(run: &RunSpec, n_trains: usize) -> Result<()> {
    if run.train >= n_trains {
        return Err(Error::invalid(
            "run train index",
            run.train,
            format!("the sweep has {n_trains} trains"),
        ));
    }
    if !(run.speed.is_finite() && run.speed > 0.0) {
        return Err(Error::invalid(
            "run speed",
            run.speed,
            "must be finite and positive [m/s]",
        ));
    }
    Ok(())
}
