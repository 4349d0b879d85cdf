//! The peaks of one finished run of a sweep batch ([`PyRunRecord`]) and the summary of a batch
//! ([`PyBatchSummary`]), as read-only Python objects with typed getters.

use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use tbi_core::sweep::RunRecord;

use crate::errors::{guarded, simulation_error};

fn array1(py: Python<'_>, values: Vec<f64>) -> Py<PyArray1<f64>> {
    Array1::from(values).into_pyarray(py).unbind()
}

/// The peaks of one run: per output point, and per car body and wheel for a VBI run.
#[pyclass(name = "RunRecord", module = "tbi._core", frozen)]
pub struct PyRunRecord {
    /// (n_points,) max |a| at each output point [m/s²] (after the low-pass, when one is set).
    #[pyo3(get)]
    max_acceleration: Py<PyArray1<f64>>,
    /// (n_points,) max |w| at each output point [m].
    #[pyo3(get)]
    max_displacement: Py<PyArray1<f64>>,
    /// Time steps integrated.
    #[pyo3(get)]
    n_steps: usize,
    /// Time the last axle leaves the track [s].
    #[pyo3(get)]
    t_exit: f64,
    /// VBI: (n_car_bodies,) max |a| of each car body [m/s²]; None for moving loads.
    #[pyo3(get)]
    max_car_body_acceleration: Option<Py<PyArray1<f64>>>,
    /// VBI: (2 n_wheelsets,) max (P̄ − P)/P̄ of each wheel [-], [wheelset][right, left].
    #[pyo3(get)]
    max_wheel_unloading: Option<Py<PyArray1<f64>>>,
    /// VBI: (2 n_wheelsets,) min P of each wheel [N], [wheelset][right, left].
    #[pyo3(get)]
    min_wheel_force: Option<Py<PyArray1<f64>>>,
    /// VBI with `car_body_series`: (n_steps, n_car_bodies) car-body accelerations [m/s²].
    #[pyo3(get)]
    car_body_acceleration: Option<Py<PyArray2<f64>>>,
}

impl PyRunRecord {
    pub fn from_record(py: Python<'_>, rec: RunRecord) -> PyResult<Self> {
        let (mut body, mut unloading, mut min_force, mut series) = (None, None, None, None);
        if let Some(v) = rec.vehicle {
            let n_bodies = v.max_car_body_acceleration.len();
            if let Some(a) = v.car_body_acceleration {
                let n = a.len();
                let rows = n / n_bodies.max(1);
                let history = Array2::from_shape_vec((rows, n_bodies), a).map_err(|_| {
                    simulation_error(
                        py,
                        format!(
                            "internal error in tbi-py (please report): car_body_acceleration has \
                             {n} values for {n_bodies} car bodies"
                        ),
                    )
                })?;
                series = Some(history.into_pyarray(py).unbind());
            }
            body = Some(array1(py, v.max_car_body_acceleration));
            unloading = Some(array1(py, v.max_wheel_unloading));
            min_force = Some(array1(py, v.min_wheel_force));
        }
        Ok(Self {
            max_acceleration: array1(py, rec.max_acceleration),
            max_displacement: array1(py, rec.max_displacement),
            n_steps: rec.n_steps,
            t_exit: rec.t_exit,
            max_car_body_acceleration: body,
            max_wheel_unloading: unloading,
            min_wheel_force: min_force,
            car_body_acceleration: series,
        })
    }
}

#[pymethods]
impl PyRunRecord {
    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        guarded(py, || {
            Ok(format!(
                "RunRecord({} steps, t_exit = {} s{})",
                self.n_steps,
                self.t_exit,
                if self.max_car_body_acceleration.is_some() {
                    ", with vehicle peaks"
                } else {
                    ""
                }
            ))
        })
    }
}

/// What a batch did: the number of records delivered and the code-rule warnings of its kernel.
#[pyclass(name = "BatchSummary", module = "tbi._core", frozen)]
pub struct PyBatchSummary {
    /// Records delivered to `on_record`.
    #[pyo3(get)]
    completed: usize,
    /// Code-rule warnings (code, message) of the moving-load kernel (time step and cut-off
    /// against the modes); empty for a VBI batch.
    #[pyo3(get)]
    warnings: Vec<(String, String)>,
}

impl PyBatchSummary {
    pub fn new(completed: usize, warnings: Vec<(String, String)>) -> Self {
        Self {
            completed,
            warnings,
        }
    }
}

#[pymethods]
impl PyBatchSummary {
    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        guarded(py, || {
            Ok(format!(
                "BatchSummary(completed={}, {} warning(s))",
                self.completed,
                self.warnings.len()
            ))
        })
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyRunRecord>()?;
    m.add_class::<PyBatchSummary>()
}
