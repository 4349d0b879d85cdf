//! The time grid of a passage, the checks of its inputs, and its response from the modal
//! history.

use super::{PassageOptions, Response, Track};
use crate::error::{Error, Result};
use crate::modal::{ModalBridge, OutputPoints};
use crate::record::{Histories, ModalHistory};
use crate::rules::Warning;
use crate::train::AxleTrain;

/// Number of steps for a passage: first axle at `x0` at t = 0 until the last axle passes `x1`,
/// plus the free-vibration tail (t_end = (x1 − x0 + L_train)/v + tail, n = ⌊t_end/dt⌋ + 1).
pub fn passage_steps(
    train: &AxleTrain,
    x0: f64,
    x1: f64,
    speed: f64,
    opts: &PassageOptions,
) -> (usize, f64) {
    let t_exit = (x1 - x0 + train.length()) / speed;
    let n = ((t_exit + opts.tail_s) / opts.dt + 1e-9).floor() as usize + 1;
    (n, t_exit)
}

/// Checks a passage's inputs: the track, the speed (m/s), the options and the outputs.
pub(crate) fn validate(
    bridge: &ModalBridge,
    track: Track,
    speed: f64,
    outputs: &OutputPoints,
    opts: &PassageOptions,
) -> Result<()> {
    track.validate(bridge, "track")?;
    if !(speed.is_finite() && speed > 0.0) {
        return Err(Error::invalid(
            "speed",
            speed,
            "must be finite and positive [m/s]",
        ));
    }
    opts.validate(bridge)?;
    crate::limits::check_run(&crate::limits::RunExtent {
        speed,
        dt: opts.dt,
        tail_s: opts.tail_s,
        loaded_length: track.extent(bridge).1 - track.extent(bridge).0,
        n_modes: bridge.n_modes(),
        stored_per_step: 4 * bridge.n_modes() + 3 * outputs.len(),
    })?;
    check_outputs(bridge, outputs)
}

/// Output shapes must have the bridge's modes.
pub(crate) fn check_outputs(bridge: &ModalBridge, outputs: &OutputPoints) -> Result<()> {
    if outputs.n_modes() != bridge.n_modes() {
        return Err(Error::invalid(
            "outputs",
            outputs.n_modes(),
            format!(
                "output shapes have a different number of modes than the bridge ({})",
                bridge.n_modes()
            ),
        ));
    }
    Ok(())
}

/// Response at the output points from the modal history: Y = Q Ψᵀ for q, q̇, q̈
/// ([`Histories::project`]).
pub(crate) fn recover(
    modal: ModalHistory,
    outputs: &OutputPoints,
    opts: &PassageOptions,
    t_exit: f64,
    warnings: Vec<Warning>,
) -> Response {
    let h = Histories::project(modal, outputs, opts.record_modal);
    Response::from_histories(h, outputs.labels().to_vec(), opts.dt, t_exit, warnings)
}
