//! Mapping of tbi-core errors onto the Python exceptions of `tbi.errors`, and the guard that
//! keeps a Rust panic from ever reaching Python as a crash.

use std::panic::{catch_unwind, AssertUnwindSafe};

use pyo3::exceptions::{PyFileNotFoundError, PyOSError};
use pyo3::prelude::*;
use pyo3::wrap_pyfunction;
use tbi_core::Error;

/// Instantiates `tbi.errors.<class_name>(reason, **kwargs)`.
fn tbi_error(
    py: Python<'_>,
    class_name: &str,
    reason: String,
    kwargs: Vec<(&str, Py<PyAny>)>,
) -> PyErr {
    let build = || -> PyResult<PyErr> {
        let class = py.import("tbi.errors")?.getattr(class_name)?;
        let kw = pyo3::types::PyDict::new(py);
        for (k, v) in kwargs {
            kw.set_item(k, v)?;
        }
        Ok(PyErr::from_value(class.call((reason,), Some(&kw))?))
    };
    build().unwrap_or_else(|e| e)
}

/// `tbi.errors.SimulationError(message)`: a run that failed inside the binding or the core.
pub fn simulation_error(py: Python<'_>, message: String) -> PyErr {
    tbi_error(py, "SimulationError", message, vec![])
}

/// Converts a core error into the matching Python exception.
pub fn to_py(py: Python<'_>, err: Error) -> PyErr {
    match err {
        Error::Parse {
            file,
            line,
            field,
            reason,
        } => tbi_error(
            py,
            "ModeFileError",
            reason,
            vec![
                (
                    "file",
                    file.display()
                        .to_string()
                        .into_pyobject(py)
                        .unwrap()
                        .into_any()
                        .unbind(),
                ),
                ("line", line.into_pyobject(py).unwrap().into_any().unbind()),
                (
                    "field",
                    field.into_pyobject(py).unwrap().into_any().unbind(),
                ),
            ],
        ),
        // A ScenarioError is a ValueError, so callers catching ValueError still do.
        Error::InvalidParameter { ref name, .. } => {
            let e = tbi_error(py, "ScenarioError", err.to_string(), vec![]);
            // The message already names the parameter; the attribute lets code find it.
            let _ = e.value(py).setattr("field", name.as_str());
            e
        }
        Error::NonFinite { .. } => tbi_error(py, "SimulationError", err.to_string(), vec![]),
        Error::Io { ref source, .. } if source.kind() == std::io::ErrorKind::NotFound => {
            PyFileNotFoundError::new_err(err.to_string())
        }
        Error::Io { .. } => PyOSError::new_err(err.to_string()),
        Error::Vehicle(e) => vehicle_error_in(py, e),
        // Invalid parameters, irregularities and any later kind of bad input.
        other => input_error(py, other.to_string()),
    }
}

/// `tbi.errors.InputError` (a `ValueError`) with the core's message.
fn input_error(py: Python<'_>, reason: String) -> PyErr {
    tbi_error(py, "InputError", reason, vec![])
}

fn vehicle_error_in(py: Python<'_>, err: tbi_core::vehicle::VehicleError) -> PyErr {
    use tbi_core::vehicle::VehicleError;
    match err {
        VehicleError::DataFile { file, line, reason } => {
            let mut kwargs = vec![("file", file.into_pyobject(py).unwrap().into_any().unbind())];
            if let Some(l) = line {
                kwargs.push(("line", l.into_pyobject(py).unwrap().into_any().unbind()));
            }
            tbi_error(py, "TrainFileError", reason, kwargs)
        }
        other => input_error(py, other.to_string()),
    }
}

/// Converts a vehicle-model error: a data-file error becomes `tbi.errors.TrainFileError`
/// naming the file and line, anything else a `tbi.errors.InputError` with the core's message.
pub fn vehicle_error(err: tbi_core::vehicle::VehicleError) -> PyErr {
    Python::attach(|py| vehicle_error_in(py, err))
}

/// Irregularity errors are bad input: `tbi.errors.InputError` with the core's message.
pub fn irregularity_error(err: tbi_core::irregularity::IrregularityError) -> PyErr {
    Python::attach(|py| input_error(py, err.to_string()))
}

/// Runs `work` (holding the GIL) and turns a panic into `tbi.errors.SimulationError`. The
/// whole body of every `#[pyfunction]` and `#[pymethods]` entry is one `guarded(py, ...)` call,
/// so no panic in argument handling, the core or the conversion of results reaches Python as a
/// `PanicException` (tests/test_binding_guard.py checks every entry of the compiled module).
pub fn guarded<T>(py: Python<'_>, work: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(work)) {
        Ok(result) => result,
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(tbi_error(
                py,
                "SimulationError",
                format!("internal error in tbi-core (please report): {what}"),
                vec![],
            ))
        }
    }
}

/// Runs `work` without the GIL, catching panics: a panic becomes `tbi.errors.SimulationError`.
pub fn run_detached<T: Send>(
    py: Python<'_>,
    work: impl FnOnce() -> Result<T, Error> + Send,
) -> PyResult<T> {
    let outcome = py.detach(|| catch_unwind(AssertUnwindSafe(work)));
    match outcome {
        Ok(Ok(value)) => Ok(value),
        Ok(Err(err)) => Err(to_py(py, err)),
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(tbi_error(
                py,
                "SimulationError",
                format!("internal error in tbi-core (please report): {what}"),
                vec![],
            ))
        }
    }
}

/// Panics inside [`guarded`] (or [`run_detached`] when `detached`): the hook of the test that
/// a panic in a binding entry reaches Python as `tbi.errors.SimulationError`, not an abort.
#[pyfunction]
#[pyo3(name = "_panic_inside_guard")]
fn panic_inside_guard(py: Python<'_>, detached: bool) -> PyResult<()> {
    guarded(py, || {
        if detached {
            run_detached(py, || -> Result<(), Error> {
                panic!("deliberate panic (detached)")
            })
        } else {
            guarded(py, || -> PyResult<()> {
                panic!("deliberate panic (guarded)")
            })
        }
    })
}

/// Adds the test hook to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(panic_inside_guard, m)?)
}
