//! Binding of tbi_core::passage: one moving-load passage.

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use tbi_core::integrate::Method;
use tbi_core::passage::{simulate_moving_loads, PassageOptions, Track};
use tbi_core::train::AxleTrain;

use crate::errors::{guarded, run_detached, to_py};
use crate::modal::{PyModalBridge, PyOutputPoints};

/// Simulates one passage of moving axle loads; returns a dict of arrays and metadata.
#[pyfunction(name = "simulate_moving_loads")]
#[pyo3(signature = (bridge, outputs, *, axle_positions, axle_loads, train_name, left_rail, right_rail,
                    left_share, speed, dt, method, gamma, beta, tail_s, record_modal, x_start))]
#[allow(clippy::too_many_arguments)]
fn simulate_moving_loads_py<'py>(
    py: Python<'py>,
    bridge: &PyModalBridge,
    outputs: &PyOutputPoints,
    axle_positions: PyReadonlyArray1<f64>,
    axle_loads: PyReadonlyArray1<f64>,
    train_name: String,
    left_rail: &str,
    right_rail: &str,
    left_share: f64,
    speed: f64,
    dt: f64,
    method: &str,
    gamma: f64,
    beta: f64,
    tail_s: f64,
    record_modal: bool,
    x_start: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    guarded(py, || {
        let b = &bridge.inner;
        let left = b.rail_index(left_rail).map_err(|e| to_py(py, e))?;
        let right = b.rail_index(right_rail).map_err(|e| to_py(py, e))?;
        let train = AxleTrain::new(
            train_name,
            axle_positions.as_array().to_vec(),
            axle_loads.as_array().to_vec(),
        )
        .map_err(|e| to_py(py, e))?;
        let opts = PassageOptions::default()
            .with_dt(dt)
            .with_method(Method::from_name(method, gamma, beta).map_err(|e| to_py(py, e))?)
            .with_tail_s(tail_s)
            .with_record_modal(record_modal)
            .with_x_start(x_start);
        let track = Track {
            left,
            right,
            left_share,
        };
        let out = &outputs.inner;
        let resp = run_detached(py, || {
            simulate_moving_loads(b, &train, track, speed, out, &opts)
        })?;

        let (nt, np) = (resp.n_steps, resp.n_points());
        let d = PyDict::new(py);
        let to2 = |v: Vec<f64>, cols: usize| Array2::from_shape_vec((nt, cols), v).expect("shape");
        d.set_item("dt", resp.dt)?;
        d.set_item("n_steps", nt)?;
        d.set_item("t_exit", resp.t_exit)?;
        d.set_item("labels", resp.labels.clone())?;
        d.set_item("displacement", to2(resp.displacement, np).into_pyarray(py))?;
        d.set_item("velocity", to2(resp.velocity, np).into_pyarray(py))?;
        d.set_item("acceleration", to2(resp.acceleration, np).into_pyarray(py))?;
        if let Some(m) = resp.modal {
            let nm = m.n_modes;
            d.set_item("q", to2(m.q, nm).into_pyarray(py))?;
            d.set_item("qd", to2(m.qd, nm).into_pyarray(py))?;
            d.set_item("qdd", to2(m.qdd, nm).into_pyarray(py))?;
        }
        let warnings: Vec<(&str, String)> = resp
            .warnings
            .iter()
            .map(|w| (w.code, w.message.clone()))
            .collect();
        d.set_item("warnings", warnings)?;
        Ok(d)
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(simulate_moving_loads_py, m)?)
}
