//! Binding of tbi_core::coupling: multibody trains (catalogue, TOML, matrices) and one VBI
//! passage.

use std::sync::Arc;

use nalgebra::{DMatrix, DVector};
use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use tbi_core::coupling::{simulate_vbi, VbiTrain};
use tbi_core::irregularity::IrregularityProfile;
use tbi_core::passage::Track;
use tbi_core::vehicle::data_file::{catalogue, catalogue_entry, catalogue_train, train_in_file};
use tbi_core::vehicle::{DofKind, VehicleMatrices};

use crate::errors::{guarded, run_detached, to_py, vehicle_error};
use crate::irregularity::PyIrregularityProfile;
use crate::modal::{PyModalBridge, PyOutputPoints};
use crate::options::vbi_options;
use crate::output::PyVbiOutput;

/// A multibody train (seed 002 Eq. 5) ready for coupling.
#[pyclass(name = "VbiTrain", module = "tbi._core", frozen)]
pub struct PyVbiTrain {
    pub inner: Arc<VbiTrain>,
}

impl PyVbiTrain {
    fn wrap(train: VbiTrain) -> Self {
        Self {
            inner: Arc::new(train),
        }
    }

    fn catalogue_entry(key: &Bound<'_, PyAny>) -> PyResult<Self> {
        let params = if let Ok(i) = key.extract::<usize>() {
            catalogue_entry(i)
        } else {
            catalogue_train(&key.extract::<String>()?)
        }
        .map_err(vehicle_error)?;
        Ok(Self::wrap(
            VbiTrain::from_params(&params).map_err(vehicle_error)?,
        ))
    }

    fn toml_entry(text: &str, file: &str, name: Option<&str>) -> PyResult<Self> {
        let params = train_in_file(file, text, name).map_err(vehicle_error)?;
        Ok(Self::wrap(
            VbiTrain::from_params(&params).map_err(vehicle_error)?,
        ))
    }
}

fn matrix(a: &PyReadonlyArray2<f64>) -> DMatrix<f64> {
    let a = a.as_array();
    DMatrix::from_fn(a.nrows(), a.ncols(), |i, j| a[(i, j)])
}

fn to_numpy2<'py>(py: Python<'py>, m: &DMatrix<f64>) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn(m.shape(), |(i, j)| m[(i, j)]).into_pyarray(py)
}

#[pymethods]
impl PyVbiTrain {
    /// Names of the shipped VBI trains, in catalogue order.
    #[staticmethod]
    fn catalogue_names(py: Python<'_>) -> PyResult<Vec<String>> {
        guarded(py, || {
            Ok(catalogue()
                .map_err(vehicle_error)?
                .iter()
                .map(|t| t.name().to_string())
                .collect())
        })
    }

    /// A shipped train by name (case-insensitive) or by catalogue index.
    #[staticmethod]
    fn from_catalogue(py: Python<'_>, key: &Bound<'_, PyAny>) -> PyResult<Self> {
        guarded(py, || Self::catalogue_entry(key))
    }

    /// The train(s) of a VBI train file's text; `name` picks one of several (HSLM-A file).
    #[staticmethod]
    #[pyo3(signature = (text, file="<string>", name=None))]
    fn from_toml(py: Python<'_>, text: &str, file: &str, name: Option<&str>) -> PyResult<Self> {
        guarded(py, || Self::toml_entry(text, file, name))
    }

    /// A train from its matrices (`VbiTrain::from_matrices`): x_v DOFs labelled `labels`,
    /// wheelset k on x_w DOFs 2k (z), 2k+1 (θx) at `axle_distances_m[k]` behind the front.
    #[staticmethod]
    #[pyo3(signature = (name, *, mass_v, damping_v, stiffness_v, damping_vw, stiffness_vw,
                        mass_w, damping_w, stiffness_w, gravity_v, gravity_w, axle_distances_m,
                        labels, car_bodies))]
    #[allow(clippy::too_many_arguments)]
    fn from_matrices(
        py: Python<'_>,
        name: String,
        mass_v: PyReadonlyArray2<f64>,
        damping_v: PyReadonlyArray2<f64>,
        stiffness_v: PyReadonlyArray2<f64>,
        damping_vw: PyReadonlyArray2<f64>,
        stiffness_vw: PyReadonlyArray2<f64>,
        mass_w: PyReadonlyArray2<f64>,
        damping_w: PyReadonlyArray2<f64>,
        stiffness_w: PyReadonlyArray2<f64>,
        gravity_v: PyReadonlyArray1<f64>,
        gravity_w: PyReadonlyArray1<f64>,
        axle_distances_m: PyReadonlyArray1<f64>,
        labels: Vec<String>,
        car_bodies: Vec<usize>,
    ) -> PyResult<Self> {
        guarded(py, || {
            let m = VehicleMatrices {
                mass_v: matrix(&mass_v),
                damping_v: matrix(&damping_v),
                stiffness_v: matrix(&stiffness_v),
                damping_vw: matrix(&damping_vw),
                stiffness_vw: matrix(&stiffness_vw),
                mass_w: matrix(&mass_w),
                damping_w: matrix(&damping_w),
                stiffness_w: matrix(&stiffness_w),
                gravity_v: DVector::from_column_slice(&gravity_v.as_array().to_vec()),
                gravity_w: DVector::from_column_slice(&gravity_w.as_array().to_vec()),
            };
            let d = axle_distances_m.as_array().to_vec();
            Ok(Self::wrap(
                VbiTrain::from_matrices(name, m, &d, labels, &car_bodies).map_err(vehicle_error)?,
            ))
        })
    }

    #[getter]
    fn name(&self, py: Python<'_>) -> PyResult<String> {
        guarded(py, || Ok(self.inner.name().to_string()))
    }

    /// Axle distances behind the train's front reference point [m].
    #[getter]
    fn axle_distances_m<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        guarded(py, || {
            Ok(Array1::from(self.inner.axle_distances_from_front()).into_pyarray(py))
        })
    }

    /// Static axle loads on rigid, level rails [N].
    #[getter]
    fn static_axle_loads_n<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        guarded(py, || {
            Ok(Array1::from(self.inner.static_axle_loads()).into_pyarray(py))
        })
    }

    /// (n_wheelsets, 2) static wheel loads (right, left) [N] for contact points ∓half_gauge.
    #[pyo3(signature = (half_gauge=tbi_core::coupling::STANDARD_HALF_GAUGE))]
    fn static_wheel_loads<'py>(
        &self,
        py: Python<'py>,
        half_gauge: f64,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guarded(py, || {
            if !(half_gauge.is_finite() && half_gauge > 0.0) {
                return Err(PyValueError::new_err(format!(
                    "half_gauge = {half_gauge}: must be finite and positive [m]"
                )));
            }
            let w = self.inner.static_wheel_loads(half_gauge);
            Ok(
                Array2::from_shape_fn((w.len(), 2), |(k, s)| if s == 0 { w[k].0 } else { w[k].1 })
                    .into_pyarray(py),
            )
        })
    }

    #[getter]
    fn n_vehicle_dofs(&self, py: Python<'_>) -> PyResult<usize> {
        guarded(py, || Ok(self.inner.n_vehicle_dofs()))
    }

    #[getter]
    fn n_wheelset_dofs(&self, py: Python<'_>) -> PyResult<usize> {
        guarded(py, || Ok(self.inner.n_wheelset_dofs()))
    }

    #[getter]
    fn n_wheelsets(&self, py: Python<'_>) -> PyResult<usize> {
        guarded(py, || Ok(self.inner.n_wheelsets()))
    }

    /// Highest natural frequency on rigid track [Hz].
    #[getter]
    fn max_frequency_hz(&self, py: Python<'_>) -> PyResult<f64> {
        guarded(py, || Ok(self.inner.max_frequency_hz()))
    }

    /// Labels of all bodies (vehicle bodies in x_v order, then wheelsets).
    #[getter]
    fn body_labels(&self, py: Python<'_>) -> PyResult<Vec<String>> {
        guarded(py, || Ok(self.inner.body_labels()))
    }

    /// Labels of the car bodies, front to rear.
    #[getter]
    fn car_body_labels(&self, py: Python<'_>) -> PyResult<Vec<String>> {
        guarded(py, || {
            let map = self.inner.dof_map();
            Ok(self
                .inner
                .car_bodies()
                .into_iter()
                .map(|b| map.bodies[b].label.clone())
                .collect())
        })
    }

    /// Labels of the wheelsets, front to rear.
    #[getter]
    fn wheelset_labels(&self, py: Python<'_>) -> PyResult<Vec<String>> {
        guarded(py, || {
            let map = self.inner.dof_map();
            Ok(map
                .wheelsets
                .iter()
                .map(|w| map.bodies[w.body].label.clone())
                .collect())
        })
    }

    /// One label per x_v DOF, e.g. `A3.body:pitch`.
    #[getter]
    fn dof_labels(&self, py: Python<'_>) -> PyResult<Vec<String>> {
        guarded(py, || {
            let map = self.inner.dof_map();
            Ok(map.dofs[..map.n_vehicle_dofs]
                .iter()
                .map(|d| {
                    let kind = match d.kind {
                        DofKind::Bounce => "z",
                        DofKind::Roll => "roll",
                        DofKind::Pitch => "pitch",
                    };
                    format!("{}:{kind}", map.bodies[d.body].label)
                })
                .collect())
        })
    }

    /// The blocks of seed 002 Eq. 5 as arrays (M_v, C_v, K_v, C_vw, K_vw, M_w, C_w, K_w, P_v, P_w).
    fn matrices<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        guarded(py, || {
            let m = self.inner.matrices();
            let d = PyDict::new(py);
            for (k, v) in [
                ("mass_v", &m.mass_v),
                ("damping_v", &m.damping_v),
                ("stiffness_v", &m.stiffness_v),
                ("damping_vw", &m.damping_vw),
                ("stiffness_vw", &m.stiffness_vw),
                ("mass_w", &m.mass_w),
                ("damping_w", &m.damping_w),
                ("stiffness_w", &m.stiffness_w),
            ] {
                d.set_item(k, to_numpy2(py, v))?;
            }
            d.set_item(
                "gravity_v",
                Array1::from(m.gravity_v.as_slice().to_vec()).into_pyarray(py),
            )?;
            d.set_item(
                "gravity_w",
                Array1::from(m.gravity_w.as_slice().to_vec()).into_pyarray(py),
            )?;
            Ok(d)
        })
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        guarded(py, || {
            Ok(format!(
                "VbiTrain('{}', {} wheelsets, {} + {} DOFs)",
                self.inner.name(),
                self.inner.n_wheelsets(),
                self.inner.n_vehicle_dofs(),
                self.inner.n_wheelset_dofs()
            ))
        })
    }
}

/// Simulates one VBI passage: the bridge and vehicle responses.
#[pyfunction(name = "simulate_vbi")]
#[pyo3(signature = (bridge, outputs, train, *, left_rail, right_rail, speed, dt, gamma, beta, tail_s,
                    x_start, half_gauge, record_modal, record_vehicle, irregularity=None,
                    kinematics="exact"))]
#[allow(clippy::too_many_arguments)]
fn simulate_vbi_py<'py>(
    py: Python<'py>,
    bridge: &PyModalBridge,
    outputs: &PyOutputPoints,
    train: &PyVbiTrain,
    left_rail: &str,
    right_rail: &str,
    speed: f64,
    dt: f64,
    gamma: f64,
    beta: f64,
    tail_s: f64,
    x_start: Option<f64>,
    half_gauge: f64,
    record_modal: bool,
    record_vehicle: bool,
    irregularity: Option<&PyIrregularityProfile>,
    kinematics: &str,
) -> PyResult<PyVbiOutput> {
    guarded(py, || {
        let b = &bridge.inner;
        let left = b.rail_index(left_rail).map_err(|e| to_py(py, e))?;
        let right = b.rail_index(right_rail).map_err(|e| to_py(py, e))?;
        let opts = vbi_options(py, dt, gamma, beta, tail_s, x_start, half_gauge, kinematics)?
            .with_record_modal(record_modal)
            .with_record_vehicle(record_vehicle);
        let profile: Arc<IrregularityProfile> = irregularity
            .map(|p| p.inner.clone())
            .unwrap_or_else(|| Arc::new(IrregularityProfile::zero()));
        let (t, out) = (train.inner.clone(), &outputs.inner);
        let r = run_detached(py, || {
            simulate_vbi(b, &t, Track::new(left, right), speed, out, &profile, &opts)
        })?;

        PyVbiOutput::from_response(py, r, opts.kinematics)
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyVbiTrain>()?;
    m.add_function(wrap_pyfunction!(simulate_vbi_py, m)?)
}
