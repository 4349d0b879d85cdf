//! Binding of tbi_core::sweep: a parallel batch of moving-load runs, each record handed to a
//! Python callback as soon as it is finished.
//!
//! The runs execute on a rayon pool in a scoped thread without the GIL. The calling thread
//! waits on a channel with the GIL released, re-acquires it for each record to call
//! `on_record`, and checks for signals between records: Ctrl-C (or an exception raised by the
//! callback, or a failed run) raises the cancel flag, the workers stop at their next block of
//! time steps, the records finished meanwhile are still delivered, and the exception is raised
//! once every worker has stopped. A panic in the core becomes `tbi.errors.SimulationError`.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::Duration;

use numpy::ndarray::Array1;
use numpy::{IntoPyArray, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::{PyKeyboardInterrupt, PyValueError};
use pyo3::prelude::*;
use tbi_core::integrate::Method;
use tbi_core::passage::{PassageOptions, Track};
use tbi_core::sweep::{
    quasi_static_peaks, run_batch, MovingLoadSweep, RunFailure, RunKernel, RunOutcome, RunSpec,
    SosFilter, TrainOnTrack, VbiSweep,
};
use tbi_core::train::AxleTrain;

use crate::errors::{guarded, run_detached, simulation_error, to_py};
use crate::irregularity::PyIrregularityProfile;
use crate::modal::{PyModalBridge, PyOutputPoints};
use crate::options::vbi_options;
use crate::record::{PyBatchSummary, PyRunRecord};
use crate::vbi::PyVbiTrain;

/// How often the waiting thread wakes up to check for Ctrl-C.
const POLL: Duration = Duration::from_millis(50);

type TrainArgs<'py> = (
    String,
    PyReadonlyArray1<'py, f64>,
    PyReadonlyArray1<'py, f64>,
    String,
    String,
    f64,
);

fn train_on_track(
    py: Python<'_>,
    bridge: &PyModalBridge,
    t: TrainArgs<'_>,
) -> PyResult<TrainOnTrack> {
    let (name, positions, loads, left, right, share) = t;
    let b = &bridge.inner;
    let track = Track {
        left: b.rail_index(&left).map_err(|e| to_py(py, e))?,
        right: b.rail_index(&right).map_err(|e| to_py(py, e))?,
        left_share: share,
    };
    let train = AxleTrain::new(
        name,
        positions.as_array().to_vec(),
        loads.as_array().to_vec(),
    )
    .map_err(|e| to_py(py, e))?;
    Ok(TrainOnTrack { train, track })
}

fn lowpass_from(py: Python<'_>, sos: Option<PyReadonlyArray2<f64>>) -> PyResult<Option<SosFilter>> {
    let Some(sos) = sos else { return Ok(None) };
    let a = sos.as_array();
    if a.ncols() != 6 {
        return Err(PyValueError::new_err(format!(
            "lowpass_sos: expected (n_sections, 6) coefficients, got {:?}",
            a.shape()
        )));
    }
    let sections = a
        .rows()
        .into_iter()
        .map(|r| [r[0], r[1], r[2], r[3], r[4], r[5]])
        .collect();
    SosFilter::new(sections).map(Some).map_err(|e| to_py(py, e))
}

/// Runs `specs` on `kernel` and hands each record to `on_record` in the calling thread, with
/// the GIL released while waiting; Ctrl-C, a callback error or a failed run cancel the batch
/// (see the module docs). Returns the number of records delivered.
fn drive<K: RunKernel>(
    py: Python<'_>,
    kernel: &K,
    specs: &[RunSpec],
    n_threads: Option<usize>,
    on_record: &Bound<'_, PyAny>,
) -> PyResult<usize> {
    let cancel = AtomicBool::new(false);
    let (tx, rx) = mpsc::channel::<(usize, RunOutcome)>();
    let mut completed = 0usize;
    let mut failure: Option<PyErr> = None;
    let mut deliver = true;
    let worker_result = std::thread::scope(|scope| {
        let cancel = &cancel;
        let worker = scope.spawn(move || {
            let sink = move |i: usize, outcome: RunOutcome| {
                // The receiver lives until every worker has stopped; a failed send is impossible.
                let _ = tx.send((i, outcome));
            };
            run_batch(kernel, specs, n_threads, cancel, &sink)
        });
        let mut rx = rx;
        loop {
            let (back, msg) = py.detach(move || {
                let m = rx.recv_timeout(POLL);
                (rx, m)
            });
            rx = back;
            match msg {
                Ok((i, Ok(rec))) => {
                    if deliver {
                        let call =
                            PyRunRecord::from_record(py, rec).and_then(|r| on_record.call1((i, r)));
                        match call {
                            Ok(_) => completed += 1,
                            Err(e) => {
                                cancel.store(true, Ordering::Relaxed);
                                // Ctrl-C landing inside the callback still keeps the runs that
                                // finish meanwhile; any other error stops the deliveries.
                                if !e.is_instance_of::<PyKeyboardInterrupt>(py) {
                                    deliver = false;
                                }
                                failure.get_or_insert(e);
                            }
                        }
                    }
                }
                Ok((i, Err(f))) => {
                    cancel.store(true, Ordering::Relaxed);
                    let (speed, train) = (specs[i].speed, specs[i].train);
                    let context = format!("run {i} (train #{train}, {:.3} km/h)", speed * 3.6);
                    let err = match f {
                        RunFailure::Error(e) => {
                            let base = to_py(py, e);
                            let msg = format!("{context}: {}", base.value(py));
                            PyErr::from_type(base.get_type(py), msg)
                        }
                        RunFailure::Panic(_) => simulation_error(py, format!("{context}: {f}")),
                    };
                    failure.get_or_insert(err);
                }
                Err(mpsc::RecvTimeoutError::Timeout) => {}
                Err(mpsc::RecvTimeoutError::Disconnected) => break,
            }
            if let Err(e) = py.check_signals() {
                cancel.store(true, Ordering::Relaxed);
                failure.get_or_insert(e);
            }
        }
        worker.join()
    });
    match worker_result {
        Ok(Ok(())) => {}
        Ok(Err(e)) => {
            failure.get_or_insert(to_py(py, e));
        }
        Err(_) => {
            failure.get_or_insert(simulation_error(
                py,
                "internal error in tbi-core (please report): the sweep thread panicked".into(),
            ));
        }
    }
    match failure {
        Some(e) => Err(e),
        None => Ok(completed),
    }
}

/// Runs a batch of moving-load passages; calls `on_record(index, record)` with a `RunRecord`
/// for each finished run.
///
/// `trains`: list of (name, axle positions [m], axle loads [N], left rail, right rail,
/// left share); `runs`: list of (train index, speed [m/s]). Returns a `BatchSummary` (the
/// number of runs completed and the code-rule warnings).
#[pyfunction]
#[pyo3(signature = (bridge, outputs, *, trains, runs, dt, method, gamma, beta, tail_s, x_start,
                    lowpass_sos, n_threads, on_record))]
#[allow(clippy::too_many_arguments)]
fn sweep_moving_loads<'py>(
    py: Python<'py>,
    bridge: &PyModalBridge,
    outputs: &PyOutputPoints,
    trains: Vec<TrainArgs<'py>>,
    runs: Vec<(usize, f64)>,
    dt: f64,
    method: &str,
    gamma: f64,
    beta: f64,
    tail_s: f64,
    x_start: Option<f64>,
    lowpass_sos: Option<PyReadonlyArray2<'py, f64>>,
    n_threads: Option<usize>,
    on_record: Bound<'py, PyAny>,
) -> PyResult<PyBatchSummary> {
    guarded(py, || {
        let fleet = trains
            .into_iter()
            .map(|t| train_on_track(py, bridge, t))
            .collect::<PyResult<Vec<_>>>()?;
        let opts = PassageOptions::default()
            .with_dt(dt)
            .with_method(Method::from_name(method, gamma, beta).map_err(|e| to_py(py, e))?)
            .with_tail_s(tail_s)
            .with_record_modal(false)
            .with_x_start(x_start);
        let filter = lowpass_from(py, lowpass_sos)?;
        let specs: Vec<RunSpec> = runs
            .iter()
            .map(|&(train, speed)| RunSpec {
                train,
                speed,
                realisation: 0,
            })
            .collect();
        let b = &bridge.inner;
        let out = &outputs.inner;
        let kernel = MovingLoadSweep::new(b, out, &fleet, &opts, filter.as_ref())
            .map_err(|e| to_py(py, e))?;

        let completed = drive(py, &kernel, &specs, n_threads, &on_record)?;
        let warnings = kernel
            .warnings()
            .iter()
            .map(|w| (w.code.to_string(), w.message.clone()))
            .collect();
        Ok(PyBatchSummary::new(completed, warnings))
    })
}

/// Runs a batch of VBI passages (multibody trains, one irregularity profile per realisation);
/// calls `on_record(index, record)` with a `RunRecord` (with its vehicle peaks; the car-body
/// series only with `car_body_series`) for each finished run. `runs`: list of (train index,
/// speed [m/s], realisation index). Returns a `BatchSummary`.
#[pyfunction]
#[pyo3(signature = (bridge, outputs, *, trains, profiles, left_rail, right_rail, runs, dt, gamma, beta,
                    tail_s, x_start, half_gauge, lowpass_sos, n_threads, on_record,
                    car_body_series=false, kinematics="exact"))]
#[allow(clippy::too_many_arguments)]
fn sweep_vbi<'py>(
    py: Python<'py>,
    bridge: &PyModalBridge,
    outputs: &PyOutputPoints,
    trains: Vec<PyRef<'py, PyVbiTrain>>,
    profiles: Vec<PyRef<'py, PyIrregularityProfile>>,
    left_rail: &str,
    right_rail: &str,
    runs: Vec<(usize, f64, usize)>,
    dt: f64,
    gamma: f64,
    beta: f64,
    tail_s: f64,
    x_start: Option<f64>,
    half_gauge: f64,
    lowpass_sos: Option<PyReadonlyArray2<'py, f64>>,
    n_threads: Option<usize>,
    on_record: Bound<'py, PyAny>,
    car_body_series: bool,
    kinematics: &str,
) -> PyResult<PyBatchSummary> {
    guarded(py, || {
        let b = &bridge.inner;
        let track = Track::new(
            b.rail_index(left_rail).map_err(|e| to_py(py, e))?,
            b.rail_index(right_rail).map_err(|e| to_py(py, e))?,
        );
        let fleet: Vec<_> = trains.iter().map(|t| t.inner.clone()).collect();
        let profiles: Vec<_> = profiles.iter().map(|p| p.inner.clone()).collect();
        let opts = vbi_options(py, dt, gamma, beta, tail_s, x_start, half_gauge, kinematics)?;
        let filter = lowpass_from(py, lowpass_sos)?;
        let specs: Vec<RunSpec> = runs
            .iter()
            .map(|&(train, speed, realisation)| RunSpec {
                train,
                speed,
                realisation,
            })
            .collect();
        let kernel = VbiSweep::new(
            b,
            &outputs.inner,
            &fleet,
            &profiles,
            track,
            &opts,
            filter.as_ref(),
        )
        .map_err(|e| to_py(py, e))?
        .with_car_body_series(car_body_series);
        let completed = drive(py, &kernel, &specs, n_threads, &on_record)?;
        Ok(PyBatchSummary::new(completed, Vec::new()))
    })
}

/// Peak quasi-static deflection per output point of one train stepped by `dx` [m] (for the
/// dynamic amplification factor): (np,) array [m].
#[pyfunction(name = "quasi_static_peaks")]
#[pyo3(signature = (bridge, outputs, *, train, dx, x_start))]
fn quasi_static_peaks_py<'py>(
    py: Python<'py>,
    bridge: &PyModalBridge,
    outputs: &PyOutputPoints,
    train: TrainArgs<'py>,
    dx: f64,
    x_start: Option<f64>,
) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
    guarded(py, || {
        let t = train_on_track(py, bridge, train)?;
        let (b, out) = (&bridge.inner, &outputs.inner);
        let peaks = run_detached(py, || quasi_static_peaks(b, out, &t, dx, x_start))?;
        Ok(Array1::from(peaks).into_pyarray(py))
    })
}

/// Zero-phase filtering of the columns of `x` (n_samples, n_channels) by second-order sections
/// `sos` (n_sections, 6): the core's equivalent of `scipy.signal.sosfiltfilt(sos, x, axis=0)`.
#[pyfunction]
fn sos_filtfilt<'py>(
    py: Python<'py>,
    sos: PyReadonlyArray2<'py, f64>,
    x: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
    guarded(py, || {
        let filter = lowpass_from(py, Some(sos))?.expect("sections given");
        let a = x.as_array();
        let (n, nc) = (a.nrows(), a.ncols());
        let mut data: Vec<f64> = a.iter().copied().collect();
        filter
            .filtfilt_rows(&mut data, nc)
            .map_err(|e| to_py(py, e))?;
        Ok(numpy::ndarray::Array2::from_shape_vec((n, nc), data)
            .expect("shape")
            .into_pyarray(py))
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(sos_filtfilt, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_moving_loads, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_vbi, m)?)?;
    m.add_function(wrap_pyfunction!(quasi_static_peaks_py, m)?)
}
