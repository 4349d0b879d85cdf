//! Newmark-β constants for a matrix system (Bathe's notation).
//!
//! With the equilibrium written at t_{n+1}, `S y_{n+1} = F_{n+1} + M u + C w`,
//! `S = K + a0 M + a1 C`, `u = a0 y + a2 ẏ + a3 ÿ`, `w = a1 y + a4 ẏ + a5 ÿ` (state at t_n),
//! then `ÿ_{n+1} = a0 (y_{n+1} − y_n) − a2 ẏ_n − a3 ÿ_n`,
//! `ẏ_{n+1} = ẏ_n + h ((1 − γ) ÿ_n + γ ÿ_{n+1})`.

use crate::error::{Error, Result};
use crate::integrate::stability::{check_step, NewmarkStability};

fn check_h(h: f64) -> Result<()> {
    if h.is_finite() && h > 0.0 {
        Ok(())
    } else {
        Err(Error::invalid("dt", h, "must be finite and positive [s]"))
    }
}

/// The constants a0 … a5 of one step size h and one (γ, β).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewmarkConstants {
    pub gamma: f64,
    pub beta: f64,
    /// Time step h \[s\].
    pub h: f64,
    /// 1/(βh²).
    pub a0: f64,
    /// γ/(βh).
    pub a1: f64,
    /// 1/(βh).
    pub a2: f64,
    /// 1/(2β) − 1.
    pub a3: f64,
    /// γ/β − 1.
    pub a4: f64,
    /// h (γ/(2β) − 1).
    pub a5: f64,
}

impl NewmarkConstants {
    /// Constants for step `h` \[s\]; (γ, β) must be unconditionally stable (β = 1/4 …).
    ///
    /// # Errors
    /// `InvalidParameter` unless h > 0 is finite, γ ≥ 1/2 and β ≥ (γ + 1/2)²/4; a
    /// conditionally stable pair needs the frequency bound of [`Self::for_system`].
    pub fn new(h: f64, gamma: f64, beta: f64) -> Result<Self> {
        check_h(h)?;
        if NewmarkStability::of(gamma, beta)? != NewmarkStability::Unconditional {
            return Err(Error::invalid(
                "newmark (gamma, beta)",
                format!("({gamma}, {beta})"),
                "not unconditionally stable (beta < (gamma + 1/2)^2 / 4): this path has no \
                 bound on the system's highest frequency to check the step against",
            ));
        }
        Ok(Self::build(h, gamma, beta))
    }

    /// Constants for step `h` \[s\] of a system whose circular frequencies are at most
    /// `omega_max` [rad/s] (`what` names that bound in the error): any γ ≥ 1/2, β > 0, a
    /// conditionally stable pair (e.g. β = 1/12) only for a step within the stability limit
    /// ([`crate::integrate::stability::check_step`]).
    ///
    /// # Errors
    /// `InvalidParameter` for a bad step or pair, or a step beyond the limit (the message
    /// gives the largest admissible step).
    pub fn for_system(h: f64, gamma: f64, beta: f64, omega_max: f64, what: &str) -> Result<Self> {
        check_h(h)?;
        check_step(gamma, beta, h, omega_max, what)?;
        Ok(Self::build(h, gamma, beta))
    }

    fn build(h: f64, gamma: f64, beta: f64) -> Self {
        NewmarkConstants {
            gamma,
            beta,
            h,
            a0: 1.0 / (beta * h * h),
            a1: gamma / (beta * h),
            a2: 1.0 / (beta * h),
            a3: 0.5 / beta - 1.0,
            a4: gamma / beta - 1.0,
            a5: h * (0.5 * gamma / beta - 1.0),
        }
    }

    /// `(u, w)` of one coordinate with state `(y, ẏ, ÿ)` at t_n.
    #[inline]
    pub fn history(&self, y: f64, v: f64, a: f64) -> (f64, f64) {
        (
            self.a0 * y + self.a2 * v + self.a3 * a,
            self.a1 * y + self.a4 * v + self.a5 * a,
        )
    }

    /// `(ẏ_{n+1}, ÿ_{n+1})` from `y_{n+1}` and the state at t_n.
    #[inline]
    pub fn update(&self, y_new: f64, y: f64, v: f64, a: f64) -> (f64, f64) {
        let a_new = self.a0 * (y_new - y) - self.a2 * v - self.a3 * a;
        let v_new = v + self.h * ((1.0 - self.gamma) * a + self.gamma * a_new);
        (v_new, a_new)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One step of an SDOF system in matrix form equals the scalar Newmark step of
    /// `integrate::newmark::step` (the TLM integrator): the two notations agree.
    #[test]
    fn matrix_form_equals_the_scalar_step() {
        let (m, c, k, h) = (1.0, 0.4, 900.0, 0.003);
        let nk = NewmarkConstants::new(h, 0.5, 0.25).unwrap();
        let (y, v, f0, f1) = (0.01, -0.2, 3.0, 5.0);
        let a = (f0 - c * v - k * y) / m;
        let (u, w) = nk.history(y, v, a);
        let y_new = (f1 + m * u + c * w) / (k + nk.a0 * m + nk.a1 * c);
        let (v_new, _) = nk.update(y_new, y, v, a);
        let (yq, vq) = crate::integrate::newmark::step(y, v, f0, f1, c, k, h, 0.5, 0.25);
        assert!((y_new - yq).abs() < 1e-15 && (v_new - vq).abs() < 1e-13);
    }

    #[test]
    fn unstable_parameters_are_rejected() {
        assert!(NewmarkConstants::new(1e-3, 0.5, 0.1).is_err());
        assert!(NewmarkConstants::new(0.0, 0.5, 0.25).is_err());
        assert!(NewmarkConstants::new(1e-3, 0.6, 0.3025).is_ok());
        // Fox-Goodwin: only with a bound, and only within the limit (0.9 √6 / 1 ms = 2205).
        assert!(NewmarkConstants::new(1e-3, 0.5, 1.0 / 12.0).is_err());
        assert!(NewmarkConstants::for_system(1e-3, 0.5, 1.0 / 12.0, 2200.0, "x").is_ok());
        assert!(NewmarkConstants::for_system(1e-3, 0.5, 1.0 / 12.0, 2210.0, "x").is_err());
    }
}
