//! The stepping loop of a moving-load passage, generic over the force law and the recorder.

use std::sync::atomic::{AtomicBool, Ordering};

use super::forces::{ForceLaw, StepForces};
use crate::error::Result;
use crate::integrate::{ModalStepCoefficients, ModalStepper};
use crate::modal::{ModalBridge, OutputPoints};
use crate::record::{HistoryRecorder, ModalBlock, Recorder, BLOCK_STEPS};
use crate::rules::check_run;
use crate::run::{passage_steps, validate, PassageOptions, Response, Track};
use crate::train::AxleTrain;

/// Steps the modal equations of one passage of `n_steps` steps from rest, with the loads of
/// `forces`, and feeds the modal state to `recorder` in blocks of [`BLOCK_STEPS`] steps.
/// Returns `None` when `cancel` was raised (checked once a block).
///
/// # Errors
/// `NonFinite` when the integration diverges, and the errors of the recorder.
pub fn step_passage<F: ForceLaw, R: Recorder>(
    steps: &ModalStepCoefficients,
    forces: &mut F,
    n_steps: usize,
    mut recorder: R,
    cancel: Option<&AtomicBool>,
) -> Result<Option<R::Output>> {
    let nm = steps.n_modes();
    let mut stepper = ModalStepper::new(steps);
    let block = BLOCK_STEPS.min(n_steps);
    let mut qb = vec![0.0; block * nm];
    let (mut vb, mut ab) = (qb.clone(), qb.clone());
    // Forces of a block: the step before it (row 0, kept in `last`), then its own steps.
    let mut fb = vec![0.0; (block + 1) * nm];
    let mut last = vec![0.0; nm];
    let mut start = 0;
    while start < n_steps {
        if cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
            return Ok(None);
        }
        let nb = block.min(n_steps - start);
        let (first, rows) = if start == 0 {
            (0, 0..nb)
        } else {
            fb[..nm].copy_from_slice(&last);
            (start - 1, 1..nb + 1)
        };
        forces.fill(start, &mut fb[rows.start * nm..rows.end * nm]);
        last.copy_from_slice(&fb[(rows.end - 1) * nm..rows.end * nm]);
        let (q, v, a) = (&mut qb[..nb * nm], &mut vb[..nb * nm], &mut ab[..nb * nm]);
        stepper.advance(&fb[..rows.end * nm], first, q, v, a)?;
        recorder.record(&ModalBlock {
            first: start,
            n_modes: nm,
            q,
            qd: v,
            qdd: a,
        })?;
        start += nb;
    }
    recorder.finish().map(Some)
}

/// Simulates one passage of `train` at `speed` (m/s) with moving axle loads: the loads of
/// [`StepForces`], the response at `outputs` recorded in full ([`HistoryRecorder`]).
pub fn simulate_moving_loads(
    bridge: &ModalBridge,
    train: &AxleTrain,
    track: Track,
    speed: f64,
    outputs: &OutputPoints,
    opts: &PassageOptions,
) -> Result<Response> {
    validate(bridge, track, speed, outputs, opts)?;
    let (xa, xb) = track.extent(bridge);
    let x0 = opts.x_start.unwrap_or(xa);
    let (n_steps, t_exit) = passage_steps(train, x0, xb, speed, opts);
    let steps = ModalStepCoefficients::new(bridge, opts.method, opts.dt);
    let mut forces = StepForces::new(bridge, train, track, speed, x0, opts.dt);
    let recorder = HistoryRecorder::new(outputs, opts.record_modal, n_steps);
    // Invariant of the call, not of input: without a cancel flag the stepper never stops early.
    #[allow(clippy::expect_used)]
    let histories = step_passage(&steps, &mut forces, n_steps, recorder, None)?
        .expect("a passage without a cancel flag runs to the end");
    Ok(Response::from_histories(
        histories,
        outputs.labels().to_vec(),
        opts.dt,
        t_exit,
        check_run(bridge.frequencies_hz(), opts.dt),
    ))
}
