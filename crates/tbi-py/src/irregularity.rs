//! Binding of tbi_core::irregularity: rail irregularity profiles (spectral, measured, zero).

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Arc;

use crate::errors::guarded;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2, PyReadonlyArray1};
use pyo3::prelude::*;
use tbi_core::irregularity::{
    measured_profile, spectral_profile, IrregularityProfile, MeasuredSamples, ProfileMetadata,
    SpectralProfileOptions, TrackSpectra, WavelengthBand, SPECTRUM_NAMES,
};

use crate::errors::irregularity_error;

/// Spectrum family, wavelength band (min, max) [m] and number of harmonics.
type SpectralInfo = (String, (f64, f64), usize);

/// (right, left) arrays of one evaluation.
type RailPair<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>);

/// Vertical irregularity of the right and left rail along the track.
#[pyclass(name = "IrregularityProfile", module = "tbi._core", frozen)]
pub struct PyIrregularityProfile {
    pub inner: Arc<IrregularityProfile>,
}

#[pymethods]
impl PyIrregularityProfile {
    /// Random profile by spectral representation (seed 002 Eqs. 2–3) over [x_start, x_end] m.
    #[staticmethod]
    #[pyo3(signature = (spectrum, x_start, x_end, seed, band_m=(3.0, 25.0), harmonics=None, grid_spacing=None))]
    #[allow(clippy::too_many_arguments)]
    fn spectral(
        py: Python<'_>,
        spectrum: &str,
        x_start: f64,
        x_end: f64,
        seed: u64,
        band_m: (f64, f64),
        harmonics: Option<usize>,
        grid_spacing: Option<f64>,
    ) -> PyResult<Self> {
        guarded(py, || {
            let spectra = TrackSpectra::from_name(spectrum).map_err(irregularity_error)?;
            let mut opts = SpectralProfileOptions::new(x_start, x_end, seed);
            opts.band = WavelengthBand::new(band_m.0, band_m.1).map_err(irregularity_error)?;
            if let Some(n) = harmonics {
                opts.harmonics = n;
            }
            if let Some(h) = grid_spacing {
                opts.grid_spacing = h;
            }
            // Generated without the GIL; a panic is carried out of `detach` and reported by
            // the enclosing `guarded` with the GIL held, as tbi.errors.SimulationError.
            let profile = py
                .detach(|| catch_unwind(AssertUnwindSafe(|| spectral_profile(&spectra, &opts))))
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
                .map_err(irregularity_error)?;
            Ok(Self {
                inner: Arc::new(profile),
            })
        })
    }

    /// Profile through measured samples (natural cubic splines); x strictly increasing [m],
    /// z_left, z_right [m, +z up].
    #[staticmethod]
    fn measured(
        py: Python<'_>,
        x: PyReadonlyArray1<f64>,
        z_left: PyReadonlyArray1<f64>,
        z_right: PyReadonlyArray1<f64>,
    ) -> PyResult<Self> {
        guarded(py, || {
            let (x, l, r) = (
                x.as_array().to_vec(),
                z_left.as_array().to_vec(),
                z_right.as_array().to_vec(),
            );
            let samples = MeasuredSamples {
                x: &x,
                z_left: &l,
                z_right: &r,
                alignment: None,
            };
            let profile = measured_profile(&samples).map_err(irregularity_error)?;
            Ok(Self {
                inner: Arc::new(profile),
            })
        })
    }

    /// Smooth rails (η ≡ 0).
    #[staticmethod]
    fn zero(py: Python<'_>) -> PyResult<Self> {
        guarded(py, || {
            Ok(Self {
                inner: Arc::new(IrregularityProfile::zero()),
            })
        })
    }

    /// (right, left), each (n, 3): η [m], η′ [m/m], η″ [1/m] at the positions x [m].
    fn evaluate<'py>(&self, py: Python<'py>, x: PyReadonlyArray1<f64>) -> PyResult<RailPair<'py>> {
        guarded(py, || {
            let x = x.as_array();
            let n = x.len();
            let (mut right, mut left) = (Vec::with_capacity(3 * n), Vec::with_capacity(3 * n));
            for &xi in x.iter() {
                let s = self.inner.wheelset(xi).map_err(irregularity_error)?;
                right.extend([s.right.value, s.right.slope, s.right.curvature]);
                left.extend([s.left.value, s.left.slope, s.left.curvature]);
            }
            let to = |v: Vec<f64>| Array2::from_shape_vec((n, 3), v).expect("shape");
            Ok((to(right).into_pyarray(py), to(left).into_pyarray(py)))
        })
    }

    /// (x_min, x_max) [m]; (-inf, inf) for the zero profile.
    #[getter]
    fn x_range(&self, py: Python<'_>) -> PyResult<(f64, f64)> {
        guarded(py, || Ok(self.inner.x_range()))
    }

    /// Seed of a spectral profile, else None.
    #[getter]
    fn seed(&self, py: Python<'_>) -> PyResult<Option<u64>> {
        guarded(py, || Ok(self.inner.seed()))
    }

    /// "zero", "spectral" or "measured".
    #[getter]
    fn kind(&self, py: Python<'_>) -> PyResult<&'static str> {
        guarded(py, || {
            Ok(match self.inner.metadata() {
                ProfileMetadata::Zero => "zero",
                ProfileMetadata::Spectral(_) => "spectral",
                ProfileMetadata::Measured { .. } => "measured",
            })
        })
    }

    /// Spectrum family, wavelength band [m] and number of harmonics of a spectral profile.
    #[getter]
    fn spectral_info(&self, py: Python<'_>) -> PyResult<Option<SpectralInfo>> {
        guarded(py, || {
            Ok(match self.inner.metadata() {
                ProfileMetadata::Spectral(m) => Some((
                    m.vertical_psd.family().name().to_string(),
                    (m.band.min_wavelength(), m.band.max_wavelength()),
                    m.harmonics,
                )),
                _ => None,
            })
        })
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyIrregularityProfile>()?;
    m.add("IRREGULARITY_SPECTRA", SPECTRUM_NAMES.to_vec())?;
    Ok(())
}
