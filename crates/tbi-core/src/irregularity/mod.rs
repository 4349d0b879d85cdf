//! Track irregularity profiles (issue 6, item 3).
//!
//! - [`psd`]: the irregularity spectra — Claus–Schiehlen (seed 002 Eq. 1), German low/high
//!   disturbance (seed 001 Eq. 3, Table 2), AAR classes 1–6 (seed 004 Eqs. 1–3, Table 6) —
//!   all returned as one-sided `G(Ω)` in m²/(rad/m), Ω in rad/m.
//! - [`generate`]: random profiles by spectral representation (seed 002 Eqs. 2–3) with
//!   seeded phases, the zero profile, and profiles from measured samples.
//! - [`profile`]: [`IrregularityProfile`], evaluated per wheel per time step for η, η', η''
//!   (convective terms η̇ = vη', η̈ = v²η'').
//!
//! ```
//! use tbi_core::irregularity::{spectral_profile, Rail, SpectralProfileOptions, TrackSpectra};
//!
//! let options = SpectralProfileOptions::new(-200.0, 300.0, 42);
//! let profile = spectral_profile(&TrackSpectra::claus_schiehlen(), &options)?;
//! let wheel = profile.wheelset(12.5)?;
//! let speed = 80.0; // m/s
//! let eta_dot = speed * wheel.right.slope;
//! let eta_ddot = speed * speed * wheel.right.curvature;
//! assert!(eta_dot.is_finite() && eta_ddot.is_finite());
//! assert_eq!(profile.seed(), Some(42));
//! assert!(profile.rail(Rail::Left, 400.0).is_err()); // outside [x_start, x_end]
//! # Ok::<(), tbi_core::irregularity::IrregularityError>(())
//! ```
//!
//! Conventions, formulas and measured accuracy: `docs/irregularity.md`.

pub mod band;
pub mod error;
pub mod generate;
mod hermite;
pub mod profile;
pub mod psd;
pub mod series;
mod spline;

#[cfg(test)]
mod statistics_tests;

pub use band::WavelengthBand;
pub use error::IrregularityError;
pub use generate::{
    measured_profile, random_phases, spectral_profile, zero_profile, MeasuredSamples,
    SpectralProfileOptions, TrackSpectra, SPECTRUM_NAMES,
};
pub use profile::{
    IrregularityProfile, IrregularitySample, ProfileMetadata, Rail, SpectralMetadata,
    WheelsetIrregularity,
};
pub use psd::{
    AarParameters, ClausSchiehlenParameters, GermanParameters, IrregularityComponent,
    SpectrumFamily, TrackPsd,
};
pub use series::SpectralSeries;
