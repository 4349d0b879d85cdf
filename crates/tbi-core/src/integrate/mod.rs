//! Time integration of uncoupled modal equations q̈ + 2ζω q̇ + ω² q = f(t) (unit modal mass).
//!
//! Both methods here are linear one-step maps of the state (q, q̇) and the load samples
//! (f_n, f_{n+1}); each reduces to a per-mode [`StepCoefficients`] set, so the inner loop is
//! the same six multiply-adds per mode and step whichever method is chosen.
//! [`ModalStepper`] steps all modes of a bridge block by block (the one integrator of the
//! moving-load engine, [`crate::tlm`]).

pub mod exact;
pub mod modal_stepper;
pub mod newmark;
pub mod stability;

pub use crate::record::ModalHistory;
pub use modal_stepper::{ModalStepCoefficients, ModalStepper};

/// How to integrate the modal equations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Newmark-β with parameters γ and β; (1/2, 1/4) is the average-acceleration rule,
    /// unconditionally stable and second-order accurate.
    Newmark { gamma: f64, beta: f64 },
    /// Exact solution for a load varying linearly between samples (Nigam–Jennings type).
    /// Exact at the sample times for piecewise-linear loads; for moving loads the only error
    /// is the linearisation of the modal force between steps.
    PiecewiseLinearExact,
}

/// The names [`Method::from_name`] accepts: `"newmark"` and `"exact"`.
pub const METHOD_NAMES: [&str; 2] = ["newmark", "exact"];

impl Method {
    /// Newmark average acceleration (γ = 1/2, β = 1/4).
    pub const AVERAGE_ACCELERATION: Method = Method::Newmark {
        gamma: 0.5,
        beta: 0.25,
    };

    /// The method called `name` (one of [`METHOD_NAMES`]); `gamma` and `beta` are the
    /// Newmark parameters, unused by `"exact"`. Their range is checked where the method is
    /// used, against the step and the frequencies.
    ///
    /// # Errors
    /// `InvalidParameter` (name `method`) for any other name.
    pub fn from_name(name: &str, gamma: f64, beta: f64) -> crate::Result<Method> {
        match name {
            "newmark" => Ok(Method::Newmark { gamma, beta }),
            "exact" => Ok(Method::PiecewiseLinearExact),
            other => Err(crate::Error::invalid(
                "method",
                format!("'{other}'"),
                format!("expected one of {}", METHOD_NAMES.join(", ")),
            )),
        }
    }
}

impl Default for Method {
    fn default() -> Self {
        Self::AVERAGE_ACCELERATION
    }
}

/// One step of a linear single-degree-of-freedom recurrence:
/// q' = a\[0\]\[0\] q + a\[0\]\[1\] v + b\[0\]\[0\] f_n + b\[0\]\[1\] f_{n+1}, same for v' with row 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepCoefficients {
    pub a: [[f64; 2]; 2],
    pub b: [[f64; 2]; 2],
}

impl StepCoefficients {
    /// Coefficients of any linear step map, read off by stepping unit inputs.
    pub fn from_linear_step(step: impl Fn(f64, f64, f64, f64) -> (f64, f64)) -> Self {
        let (q1, v1) = step(1.0, 0.0, 0.0, 0.0);
        let (q2, v2) = step(0.0, 1.0, 0.0, 0.0);
        let (q3, v3) = step(0.0, 0.0, 1.0, 0.0);
        let (q4, v4) = step(0.0, 0.0, 0.0, 1.0);
        StepCoefficients {
            a: [[q1, q2], [v1, v2]],
            b: [[q3, q4], [v3, v4]],
        }
    }

    /// Coefficients of `method` for a mode with circular frequency `omega` [rad/s],
    /// damping ratio `zeta` and step `dt` \[s\].
    pub fn for_mode(method: Method, omega: f64, zeta: f64, dt: f64) -> Self {
        match method {
            Method::Newmark { gamma, beta } => newmark::coefficients(omega, zeta, dt, gamma, beta),
            Method::PiecewiseLinearExact => exact::coefficients(omega, zeta, dt),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_listed_name_parses_and_others_are_refused() {
        assert_eq!(
            Method::from_name("newmark", 0.5, 1.0 / 6.0).unwrap(),
            Method::Newmark {
                gamma: 0.5,
                beta: 1.0 / 6.0
            }
        );
        assert_eq!(
            Method::from_name("exact", f64::NAN, f64::NAN).unwrap(),
            Method::PiecewiseLinearExact
        );
        for name in METHOD_NAMES {
            assert!(Method::from_name(name, 0.5, 0.25).is_ok(), "{name}");
        }
        let err = Method::from_name("Newmark", 0.5, 0.25).unwrap_err();
        assert!(
            err.to_string().contains("expected one of newmark, exact"),
            "{err}"
        );
    }
}
