//! The results of one passage as read-only Python objects with typed getters: the bridge
//! response of a moving-load or VBI passage ([`PyPassageOutput`]) and the VBI passage with its
//! vehicle response ([`PyVbiOutput`]). The arrays are built once, when the result is made.

use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyArray2, PyArray3};
use pyo3::prelude::*;
use tbi_core::coupling::{ContactKinematics, VbiResponse};
use tbi_core::passage::Response;

use crate::errors::{guarded, simulation_error};

/// `values` laid out `[row][column]` as a (rows, cols) array; a length that does not match is
/// an internal error (a `SimulationError`), never a panic.
fn array2(
    py: Python<'_>,
    values: Vec<f64>,
    rows: usize,
    cols: usize,
    what: &str,
) -> PyResult<Py<PyArray2<f64>>> {
    let n = values.len();
    Array2::from_shape_vec((rows, cols), values)
        .map(|a| a.into_pyarray(py).unbind())
        .map_err(|_| {
            simulation_error(
                py,
                format!("internal error in tbi-py (please report): {what} has {n} values, not {rows} x {cols}"),
            )
        })
}

/// The bridge response of one passage at the output points: histories (n_steps, n_points) and,
/// when recorded, the modal histories (n_steps, n_modes).
#[pyclass(name = "PassageOutput", module = "tbi._core", frozen)]
pub struct PyPassageOutput {
    /// Time step [s].
    #[pyo3(get)]
    dt: f64,
    /// Number of recorded steps, t = 0, dt, …
    #[pyo3(get)]
    n_steps: usize,
    /// Time at which the last axle leaves the bridge [s].
    #[pyo3(get)]
    t_exit: f64,
    /// One label per output point.
    #[pyo3(get)]
    labels: Vec<String>,
    /// Vertical displacement [m], velocity [m/s] and acceleration [m/s²] of the output points.
    #[pyo3(get)]
    displacement: Py<PyArray2<f64>>,
    #[pyo3(get)]
    velocity: Py<PyArray2<f64>>,
    #[pyo3(get)]
    acceleration: Py<PyArray2<f64>>,
    /// Modal coordinates q and their first two derivatives, or None when not recorded.
    #[pyo3(get)]
    q: Option<Py<PyArray2<f64>>>,
    #[pyo3(get)]
    qd: Option<Py<PyArray2<f64>>>,
    #[pyo3(get)]
    qdd: Option<Py<PyArray2<f64>>>,
    /// Code-rule warnings as (code, message).
    #[pyo3(get)]
    warnings: Vec<(String, String)>,
}

impl PyPassageOutput {
    pub fn from_response(py: Python<'_>, r: Response) -> PyResult<Self> {
        let (nt, np) = (r.n_steps, r.n_points());
        let (q, qd, qdd) = match r.modal {
            Some(m) => {
                let nm = m.n_modes;
                (
                    Some(array2(py, m.q, nt, nm, "q")?),
                    Some(array2(py, m.qd, nt, nm, "qd")?),
                    Some(array2(py, m.qdd, nt, nm, "qdd")?),
                )
            }
            None => (None, None, None),
        };
        Ok(Self {
            dt: r.dt,
            n_steps: nt,
            t_exit: r.t_exit,
            displacement: array2(py, r.displacement, nt, np, "displacement")?,
            velocity: array2(py, r.velocity, nt, np, "velocity")?,
            acceleration: array2(py, r.acceleration, nt, np, "acceleration")?,
            labels: r.labels,
            q,
            qd,
            qdd,
            warnings: r
                .warnings
                .iter()
                .map(|w| (w.code.to_string(), w.message.clone()))
                .collect(),
        })
    }
}

impl PyPassageOutput {
    fn describe(&self) -> String {
        format!(
            "PassageOutput({} steps of {} s, {} points)",
            self.n_steps,
            self.dt,
            self.labels.len()
        )
    }
}

#[pymethods]
impl PyPassageOutput {
    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        guarded(py, || Ok(self.describe()))
    }
}

/// One VBI passage: the bridge response and the vehicle's.
#[pyclass(name = "VbiOutput", module = "tbi._core", frozen)]
pub struct PyVbiOutput {
    /// The bridge response at the output points.
    #[pyo3(get)]
    bridge: Py<PyPassageOutput>,
    /// Labels of the car bodies, front to rear.
    #[pyo3(get)]
    car_body_labels: Vec<String>,
    /// (n_steps, n_car_bodies) vertical acceleration of each car body's reference point [m/s²].
    #[pyo3(get)]
    car_body_acceleration: Py<PyArray2<f64>>,
    /// Labels of the wheelsets, front to rear.
    #[pyo3(get)]
    wheelset_labels: Vec<String>,
    /// (n_steps, n_wheelsets, 2) wheel–rail contact forces [N], [right, left]; positive: the
    /// rail pushes the wheel up.
    #[pyo3(get)]
    wheel_forces: Py<PyArray3<f64>>,
    /// (n_wheelsets, 2) static wheel loads on rigid, level rails [N], [right, left].
    #[pyo3(get)]
    static_wheel_loads: Py<PyArray2<f64>>,
    /// (n_steps, n_vehicle_dofs) vehicle DOF histories, or None when not recorded.
    #[pyo3(get)]
    vehicle_displacement: Option<Py<PyArray2<f64>>>,
    #[pyo3(get)]
    vehicle_velocity: Option<Py<PyArray2<f64>>>,
    #[pyo3(get)]
    vehicle_acceleration: Option<Py<PyArray2<f64>>>,
    /// Seed of a spectral irregularity profile, else None.
    #[pyo3(get)]
    irregularity_seed: Option<u64>,
    /// The wheel–rail contact kinematics of the run (one of CONTACT_KINEMATICS).
    #[pyo3(get)]
    kinematics: &'static str,
}

impl PyVbiOutput {
    pub fn from_response(
        py: Python<'_>,
        r: VbiResponse,
        kinematics: ContactKinematics,
    ) -> PyResult<Self> {
        let (nt, n_ws) = (r.n_steps(), r.n_wheelsets());
        let nb = r.car_body_labels.len();
        let (vd, vv, va) = match r.vehicle {
            Some(v) => {
                let n = v.n_dofs;
                (
                    Some(array2(py, v.displacement, nt, n, "vehicle_displacement")?),
                    Some(array2(py, v.velocity, nt, n, "vehicle_velocity")?),
                    Some(array2(py, v.acceleration, nt, n, "vehicle_acceleration")?),
                )
            }
            None => (None, None, None),
        };
        let n_forces = r.wheel_forces.len();
        let wheel_forces = Array3::from_shape_vec((nt, n_ws, 2), r.wheel_forces)
            .map(|a| a.into_pyarray(py).unbind())
            .map_err(|_| {
                simulation_error(
                    py,
                    format!(
                        "internal error in tbi-py (please report): wheel_forces has {n_forces} \
                         values, not {nt} x {n_ws} x 2"
                    ),
                )
            })?;
        Ok(Self {
            car_body_acceleration: array2(
                py,
                r.car_body_acceleration,
                nt,
                nb,
                "car_body_acceleration",
            )?,
            static_wheel_loads: array2(py, r.static_wheel_loads, n_ws, 2, "static_wheel_loads")?,
            wheel_forces,
            car_body_labels: r.car_body_labels,
            wheelset_labels: r.wheelset_labels,
            vehicle_displacement: vd,
            vehicle_velocity: vv,
            vehicle_acceleration: va,
            irregularity_seed: r.irregularity_seed,
            kinematics: kinematics.name(),
            bridge: Py::new(py, PyPassageOutput::from_response(py, r.bridge)?)?,
        })
    }
}

#[pymethods]
impl PyVbiOutput {
    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        guarded(py, || {
            Ok(format!(
                "VbiOutput({}, {} car bodies, {} wheelsets)",
                self.bridge.get().describe(),
                self.car_body_labels.len(),
                self.wheelset_labels.len()
            ))
        })
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyPassageOutput>()?;
    m.add_class::<PyVbiOutput>()
}
