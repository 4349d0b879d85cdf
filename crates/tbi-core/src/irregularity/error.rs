//! Errors of the irregularity module: every bad user input ends here, never in a panic.

use super::psd::IrregularityComponent;

/// What can go wrong when building spectra, generating profiles or evaluating them.
///
/// Validation failures (`InvalidParameter`, `InvalidSample`, `LengthMismatch`,
/// `UnsupportedComponent`, `ComponentMismatch`) map to Python `ValueError`;
/// `OutOfRange` is a query outside the profile's x-range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IrregularityError {
    /// A scalar parameter is non-finite or outside its admissible range.
    #[error("invalid parameter `{name}` = {value}: {reason}")]
    InvalidParameter {
        /// Parameter name as it appears in the Rust API.
        name: &'static str,
        /// The rejected value.
        value: f64,
        /// Why it was rejected.
        reason: String,
    },
    /// One sample of a measured profile is invalid (non-finite, or x not increasing).
    #[error("invalid sample `{field}[{index}]` = {value}: {reason}")]
    InvalidSample {
        /// Array name (`x`, `z_left`, `z_right`, `alignment`).
        field: &'static str,
        /// Zero-based index of the offending sample.
        index: usize,
        /// The rejected value.
        value: f64,
        /// Why it was rejected.
        reason: String,
    },
    /// A sample array does not have as many values as the `x` array.
    #[error("sample array `{field}` has {found} values but `x` has {expected}")]
    LengthMismatch {
        /// Array name.
        field: &'static str,
        /// Length of `x`.
        expected: usize,
        /// Length of `field`.
        found: usize,
    },
    /// The spectrum family does not define the requested component.
    #[error("the {spectrum} spectrum has no {component} component")]
    UnsupportedComponent {
        /// Spectrum family name.
        spectrum: &'static str,
        /// Requested component.
        component: IrregularityComponent,
    },
    /// A spectrum was put in a slot meant for another component
    /// (e.g. an alignment PSD given as the vertical profile PSD).
    #[error("`{slot}` needs a {expected} spectrum, got a {found} spectrum")]
    ComponentMismatch {
        /// Slot name in [`TrackSpectra`](super::generate::TrackSpectra).
        slot: &'static str,
        /// Component the slot needs.
        expected: IrregularityComponent,
        /// Component that was given.
        found: IrregularityComponent,
    },
    /// A spectrum name that is not one of [`SPECTRUM_NAMES`](super::generate::SPECTRUM_NAMES).
    #[error("spectrum '{name}': expected one of {}", super::generate::SPECTRUM_NAMES.join(", "))]
    UnknownSpectrum {
        /// The name as given.
        name: String,
    },
    /// The profile was evaluated outside the x-range it was built for.
    #[error("x = {x} m is outside the irregularity profile's range [{x_min}, {x_max}] m")]
    OutOfRange {
        /// Queried position (m).
        x: f64,
        /// First position covered (m).
        x_min: f64,
        /// Last position covered (m).
        x_max: f64,
    },
}

/// Check that `value` is finite and strictly positive.
pub(crate) fn require_positive(name: &'static str, value: f64) -> Result<f64, IrregularityError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(IrregularityError::InvalidParameter {
            name,
            value,
            reason: "must be finite and > 0".to_string(),
        })
    }
}

/// Check that `value` is finite.
pub(crate) fn require_finite(name: &'static str, value: f64) -> Result<f64, IrregularityError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(IrregularityError::InvalidParameter {
            name,
            value,
            reason: "must be finite".to_string(),
        })
    }
}
