//! The options of one passage.

use crate::error::{Error, Result};
use crate::integrate::stability::check_step;
use crate::integrate::Method;
use crate::modal::ModalBridge;

/// Options of one passage. `Default` gives dt = 1 ms, average-acceleration Newmark, 1 s of
/// free vibration after the last axle leaves, the first axle at the start of the rails at t = 0.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct PassageOptions {
    /// Time step (s).
    pub dt: f64,
    pub method: Method,
    /// Free vibration after the last axle has left the bridge (s).
    pub tail_s: f64,
    /// Keep the modal coordinates in the response.
    pub record_modal: bool,
    /// Position of the first axle at t = 0 (m); `None` = the start of the track.
    pub x_start: Option<f64>,
}

impl Default for PassageOptions {
    fn default() -> Self {
        PassageOptions {
            dt: 1e-3,
            method: Method::default(),
            tail_s: 1.0,
            record_modal: false,
            x_start: None,
        }
    }
}

// Builders: `PassageOptions::default().with_dt(5e-4)…`.
with_setters!(PassageOptions {
    /// Sets `dt` (time step in s).
    with_dt => dt: f64,
    /// Sets `method` (the integrator).
    with_method => method: Method,
    /// Sets `tail_s` (free vibration after the train in s).
    with_tail_s => tail_s: f64,
    /// Sets `record_modal` (keep the modal coordinates).
    with_record_modal => record_modal: bool,
    /// Sets `x_start` (first axle at t = 0, in m).
    with_x_start => x_start: Option<f64>,
});

impl PassageOptions {
    /// Checks the step, the tail, the start and, for a conditionally stable Newmark pair, the
    /// step against the highest mode of `bridge`.
    pub(crate) fn validate(&self, bridge: &ModalBridge) -> Result<()> {
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(Error::invalid(
                "dt",
                self.dt,
                "must be finite and positive [s]",
            ));
        }
        if !(self.tail_s.is_finite() && self.tail_s >= 0.0) {
            return Err(Error::invalid(
                "tail_s",
                self.tail_s,
                "must be finite and >= 0 [s]",
            ));
        }
        if let Some(x) = self.x_start {
            if !x.is_finite() {
                return Err(Error::invalid("x_start", x, "must be finite [m]"));
            }
        }
        if let Method::Newmark { gamma, beta } = self.method {
            check_newmark_step(bridge, gamma, beta, self.dt)?;
        }
        Ok(())
    }
}

/// The moving-load modal equations are uncoupled: Newmark with (γ, β) is stable when the
/// highest bridge mode is, so a conditionally stable pair (β = 1/12 …) is checked against
/// ω_max (crate::integrate::stability).
pub(crate) fn check_newmark_step(
    bridge: &ModalBridge,
    gamma: f64,
    beta: f64,
    dt: f64,
) -> Result<()> {
    let f_max = bridge
        .frequencies_hz()
        .iter()
        .fold(0.0_f64, |a, &f| a.max(f));
    check_step(
        gamma,
        beta,
        dt,
        2.0 * std::f64::consts::PI * f_max,
        &format!("the highest bridge mode ({f_max:.2} Hz)"),
    )
}
