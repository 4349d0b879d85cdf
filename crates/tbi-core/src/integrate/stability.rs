//! Stability limit of Newmark-β and the step check for conditionally stable (γ, β).
//!
//! Undamped, the amplification matrix of Newmark-β for a mode of circular frequency ω has
//! spectral radius ≤ 1 (distinct eigenvalues on the unit circle) iff γ ≥ 1/2 and either
//! 2β ≥ γ or Ω = ω h < Ω_crit = 1/√(γ/2 − β). Modal damping ζ ≥ 0 raises the limit for
//! γ > 1/2 (Ω_crit(ζ) = [ζ(γ − ½) + √(γ/2 − β + ζ²(γ − ½)²)]/(γ/2 − β)) and leaves it
//! unchanged for γ = 1/2, so the undamped value is used for every γ: it is the conservative
//! one. For a matrix system the condition applies to its highest circular frequency Ω_max
//! (frozen in time for the coupled VBI system), for which callers pass a rigorous upper bound.

use crate::error::{Error, Result};

/// Required fraction of the critical step: Ω_max h ≤ MARGIN · Ω_crit. The 10 % covers the
/// round-off of the frequency bound and keeps the spectral radius away from the bifurcation
/// at Ω_crit, where the two eigenvalues meet at −1.
pub const STABILITY_MARGIN: f64 = 0.9;

/// The tolerance of the unconditional-stability test, as before (β = 1/4 written 0.25).
const TOL: f64 = 1e-12;

/// What a (γ, β) pair needs of the step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NewmarkStability {
    /// γ ≥ 1/2, β ≥ (γ + 1/2)²/4: stable for every step, with maximal high-frequency
    /// dissipation for γ > 1/2 (the pairs tbi always accepted).
    Unconditional,
    /// γ ≥ 1/2, 0 < β < (γ + 1/2)²/4: stable for ω h < `omega_h_crit` (∞ when 2β ≥ γ).
    Conditional { omega_h_crit: f64 },
}

impl NewmarkStability {
    /// Classifies (γ, β).
    ///
    /// # Errors
    /// `InvalidParameter` for non-finite values, γ < 1/2 (unstable for every step) or β ≤ 0
    /// (explicit: not supported).
    pub fn of(gamma: f64, beta: f64) -> Result<Self> {
        if !(gamma.is_finite() && beta.is_finite() && gamma >= 0.5 - TOL && beta > 0.0) {
            return Err(Error::invalid(
                "newmark (gamma, beta)",
                format!("({gamma}, {beta})"),
                "need gamma >= 1/2 and beta > 0: beta >= (gamma + 1/2)^2 / 4 is \
                 unconditionally stable, a smaller beta (e.g. 1/12, Fox-Goodwin) only for a \
                 step below the stability limit",
            ));
        }
        if beta >= 0.25 * (0.5 + gamma).powi(2) - TOL {
            return Ok(NewmarkStability::Unconditional);
        }
        let d = 0.5 * gamma - beta;
        let omega_h_crit = if d > 0.0 {
            1.0 / d.sqrt()
        } else {
            f64::INFINITY
        };
        Ok(NewmarkStability::Conditional { omega_h_crit })
    }

    /// The largest admissible step for a system whose circular frequencies are at most
    /// `omega_max` [rad/s], with the margin: `MARGIN · Ω_crit / omega_max` (∞ if none).
    pub fn max_step(&self, omega_max: f64) -> f64 {
        match *self {
            NewmarkStability::Unconditional => f64::INFINITY,
            NewmarkStability::Conditional { omega_h_crit } => {
                STABILITY_MARGIN * omega_h_crit / omega_max
            }
        }
    }
}

/// Refuses a step `h` \[s\] that (γ, β) cannot integrate stably for a system whose circular
/// frequencies are bounded by `omega_max` [rad/s]; `what` says where the bound comes from
/// (it is quoted in the error, e.g. "the highest bridge mode (52.6 Hz)").
///
/// # Errors
/// Those of [`NewmarkStability::of`], and `InvalidParameter` naming the bound, the step and
/// the largest admissible step when Ω_max h > MARGIN · Ω_crit.
pub fn check_step(gamma: f64, beta: f64, h: f64, omega_max: f64, what: &str) -> Result<()> {
    let stability = NewmarkStability::of(gamma, beta)?;
    let NewmarkStability::Conditional { omega_h_crit } = stability else {
        return Ok(());
    };
    if omega_max * h <= STABILITY_MARGIN * omega_h_crit {
        return Ok(());
    }
    let h_max = stability.max_step(omega_max);
    Err(Error::invalid(
        "dt",
        format!("{:.4} ms", h * 1e3),
        format!(
            "Newmark (gamma, beta) = ({gamma}, {beta}) is only conditionally stable: \
             Omega_max dt must be <= {STABILITY_MARGIN} x {omega_h_crit:.4} (the critical \
             1/sqrt(gamma/2 - beta) with a 10 % margin), but {what} gives Omega_max = \
             {omega_max:.1} rad/s ({:.2} Hz), Omega_max dt = {:.4}; use dt <= {:.4} ms or \
             beta = 1/4",
            omega_max / (2.0 * std::f64::consts::PI),
            omega_max * h,
            h_max * 1e3
        ),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::newmark::step;

    /// Spectral radius of the undamped Newmark map (q, v) → (q', v') of a unit-mass SDOF
    /// with ω h = `omega_h` (h = 1), from its 2 × 2 matrix (an independent computation of
    /// the limit the module states).
    fn spectral_radius(omega_h: f64, gamma: f64, beta: f64) -> f64 {
        let k = omega_h * omega_h;
        let col0 = step(1.0, 0.0, 0.0, 0.0, 0.0, k, 1.0, gamma, beta);
        let col1 = step(0.0, 1.0, 0.0, 0.0, 0.0, k, 1.0, gamma, beta);
        let (tr, det) = (col0.0 + col1.1, col0.0 * col1.1 - col1.0 * col0.1);
        let disc = tr * tr / 4.0 - det;
        if disc >= 0.0 {
            (tr / 2.0).abs() + disc.sqrt()
        } else {
            det.sqrt()
        }
    }

    #[test]
    fn the_stated_limit_is_where_the_spectral_radius_leaves_one() {
        for (gamma, beta) in [(0.5, 1.0 / 12.0), (0.5, 1.0 / 6.0), (0.6, 0.2), (0.7, 0.1)] {
            let NewmarkStability::Conditional { omega_h_crit } =
                NewmarkStability::of(gamma, beta).unwrap()
            else {
                panic!("({gamma}, {beta}) should be conditional");
            };
            for f in [0.1, 0.5, 0.9, 0.99] {
                let r = spectral_radius(f * omega_h_crit, gamma, beta);
                assert!(r <= 1.0 + 1e-12, "({gamma}, {beta}) at {f} Ω_crit: ρ = {r}");
            }
            let r = spectral_radius(1.01 * omega_h_crit, gamma, beta);
            assert!(r > 1.0 + 1e-3, "({gamma}, {beta}) at 1.01 Ω_crit: ρ = {r}");
        }
        // 2β ≥ γ: no limit.
        assert_eq!(
            NewmarkStability::of(0.6, 0.3).unwrap(),
            NewmarkStability::Conditional {
                omega_h_crit: f64::INFINITY
            }
        );
        for omega_h in [1.0, 10.0, 1e3] {
            assert!(spectral_radius(omega_h, 0.6, 0.3) <= 1.0 + 1e-12);
        }
        // Fox-Goodwin: Ω_crit = √6.
        let NewmarkStability::Conditional { omega_h_crit } =
            NewmarkStability::of(0.5, 1.0 / 12.0).unwrap()
        else {
            unreachable!()
        };
        assert!((omega_h_crit - 6.0_f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn check_step_names_the_bound_and_the_admissible_step() {
        let omega = 2.0 * std::f64::consts::PI * 400.0;
        assert!(check_step(0.5, 0.25, 1.0, omega, "x").is_ok());
        assert!(check_step(0.5, 1.0 / 12.0, 0.5e-3, omega, "x").is_ok());
        let e = check_step(0.5, 1.0 / 12.0, 1e-3, omega, "the highest bridge mode")
            .unwrap_err()
            .to_string();
        // 0.9 √6 / (2π 400) = 0.87716 ms.
        assert!(
            e.contains("the highest bridge mode") && e.contains("400.00 Hz"),
            "{e}"
        );
        assert!(e.contains("use dt <= 0.8772 ms or beta = 1/4"), "{e}");
        assert!(NewmarkStability::of(0.4, 0.3).is_err());
        assert!(NewmarkStability::of(0.5, 0.0).is_err());
    }
}
