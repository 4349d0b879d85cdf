//! The core's constants and code rules, exported so that Python uses them instead of copies.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::errors::guarded;

/// max(30 Hz, 1.5 f₁, f₃) of the given frequencies in Hz (any order): the EN 1990 A2 cut-off.
#[pyfunction]
fn en1990_cutoff_hz(py: Python<'_>, frequencies_hz: Vec<f64>) -> PyResult<f64> {
    guarded(py, || {
        if frequencies_hz.is_empty() || frequencies_hz.iter().any(|f| !f.is_finite()) {
            return Err(PyValueError::new_err(
                "frequencies_hz: give at least one finite frequency [Hz]",
            ));
        }
        let mut f = frequencies_hz;
        f.sort_by(f64::total_cmp);
        Ok(tbi_core::rules::en1990_cutoff_hz(f[0], f.get(2).copied()))
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add(
        "STANDARD_HALF_GAUGE_M",
        tbi_core::coupling::STANDARD_HALF_GAUGE,
    )?;
    m.add(
        "DEFAULT_DAMPING_RATIO",
        tbi_core::modal::DEFAULT_DAMPING_RATIO,
    )?;
    m.add(
        "INTEGRATION_METHODS",
        tbi_core::integrate::METHOD_NAMES.to_vec(),
    )?;
    m.add(
        "CONTACT_KINEMATICS",
        tbi_core::coupling::ContactKinematics::NAMES.to_vec(),
    )?;
    m.add_function(wrap_pyfunction!(en1990_cutoff_hz, m)?)?;
    Ok(())
}
