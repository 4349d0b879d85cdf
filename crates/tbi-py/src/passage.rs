//! Binding of tbi_core::passage: one moving-load passage.

use numpy::PyReadonlyArray1;
use pyo3::prelude::*;
use tbi_core::integrate::Method;
use tbi_core::passage::{simulate_moving_loads, PassageOptions, Track};
use tbi_core::train::AxleTrain;

use crate::errors::{guarded, run_detached, to_py};
use crate::modal::{PyModalBridge, PyOutputPoints};
use crate::output::PyPassageOutput;

/// Simulates one passage of moving axle loads: the bridge response at the output points.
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
) -> PyResult<PyPassageOutput> {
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
        PyPassageOutput::from_response(py, resp)
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(simulate_moving_loads_py, m)?)
}
