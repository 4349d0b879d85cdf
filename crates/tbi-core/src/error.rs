//! Errors of tbi-core: one [`Error`] for every call. Every variant carries the data needed to
//! say what went wrong and where; the vehicle and irregularity modules keep their own detailed
//! errors, which arrive here whole as the [`Error::Vehicle`] and [`Error::Irregularity`] variants.

use std::path::PathBuf;

use crate::irregularity::IrregularityError;
use crate::vehicle::VehicleError;

/// Result alias used throughout tbi-core.
pub type Result<T> = std::result::Result<T, Error>;

/// Everything tbi-core can fail with. No function panics on user input.
///
/// `#[non_exhaustive]`: new kinds of failure may be added in a minor version, so a `match`
/// needs a wildcard arm.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A file that cannot be parsed; `line` is 1-based (0 = the file as a whole).
    #[error("{}, line {line}, field '{field}': {reason}", file.display())]
    Parse {
        file: PathBuf,
        line: usize,
        field: String,
        reason: String,
    },
    /// A parameter outside its valid range.
    #[error("invalid parameter '{name}' = {value}: {reason}")]
    InvalidParameter {
        name: String,
        value: String,
        reason: String,
    },
    /// The integration produced a non-finite state.
    #[error(
        "simulation diverged at step {step} (t = {time:.6} s): non-finite response in mode {mode}"
    )]
    NonFinite { step: usize, time: f64, mode: usize },
    /// Reading a file failed at the operating-system level.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A vehicle model that cannot be built, assembled or solved (its type is kept: a train
    /// data file error still names its file and line).
    #[error(transparent)]
    Vehicle(#[from] VehicleError),
    /// A track irregularity that cannot be built or evaluated.
    #[error(transparent)]
    Irregularity(#[from] IrregularityError),
}

impl Error {
    /// Shorthand for [`Error::InvalidParameter`].
    pub fn invalid(
        name: impl Into<String>,
        value: impl ToString,
        reason: impl Into<String>,
    ) -> Self {
        Error::InvalidParameter {
            name: name.into(),
            value: value.to_string(),
            reason: reason.into(),
        }
    }
}
