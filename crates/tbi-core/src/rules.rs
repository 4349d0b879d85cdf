//! Code rules for the mode cut-off and the time step, and the warnings they raise.

/// Highest frequency to consider in the deck-acceleration check (Hz):
/// max(30 Hz, 1.5 f₁, f₃), EN 1990 Annex A2 (A2.4.4.2.1) and EN 1991-2 6.4.6.
/// `f3` is `None` when the bridge has fewer than three modes.
pub fn en1990_cutoff_hz(f1: f64, f3: Option<f64>) -> f64 {
    30.0_f64.max(1.5 * f1).max(f3.unwrap_or(0.0))
}

/// Steps per period of the highest relevant mode below which tbi warns.
///
/// With the average-acceleration rule the period error is (ωΔt)²/12: 20 steps per period
/// keep it under 0.9 %, which keeps resonance peaks of the sweep in place.
pub const MIN_STEPS_PER_PERIOD: f64 = 20.0;

/// Largest recommended time step (s) for modes up to `f_max_hz`.
pub fn recommended_dt(f_max_hz: f64) -> f64 {
    1.0 / (MIN_STEPS_PER_PERIOD * f_max_hz)
}

/// Something the user should know about a run; not an error.
#[derive(Debug, Clone, PartialEq)]
pub struct Warning {
    /// Short stable identifier, e.g. `"dt-too-large"`.
    pub code: &'static str,
    pub message: String,
}

/// Checks the modes and step of a run against the code rules.
///
/// `frequencies_hz` are the retained modes. Warns when the retained modes stop below the
/// EN 1990 cut-off (relevant modes may be missing) and when `dt` resolves the highest relevant
/// mode with fewer than [`MIN_STEPS_PER_PERIOD`] steps.
pub fn check_run(frequencies_hz: &[f64], dt: f64) -> Vec<Warning> {
    let mut warnings = Vec::new();
    if frequencies_hz.is_empty() {
        return warnings;
    }
    let mut sorted = frequencies_hz.to_vec();
    sorted.sort_by(f64::total_cmp);
    let cutoff = en1990_cutoff_hz(sorted[0], sorted.get(2).copied());
    let f_top = sorted[sorted.len() - 1];
    if f_top < cutoff {
        warnings.push(Warning {
            code: "modes-below-cutoff",
            message: format!(
                "the highest retained mode is {f_top:.2} Hz, below the EN 1990 A2 cut-off max(30 Hz, 1.5 f1, f3) = {cutoff:.2} Hz: modes that matter for deck acceleration may be missing"
            ),
        });
    }
    let f_relevant = sorted
        .iter()
        .copied()
        .filter(|&f| f <= cutoff)
        .fold(sorted[0], f64::max);
    let dt_max = recommended_dt(f_relevant);
    if dt > dt_max * (1.0 + 1e-9) {
        warnings.push(Warning {
            code: "dt-too-large",
            message: format!(
                "dt = {:.3} ms resolves the {f_relevant:.2} Hz mode with {:.1} steps per period; use dt <= {:.3} ms ({MIN_STEPS_PER_PERIOD} steps)",
                dt * 1e3,
                1.0 / (dt * f_relevant),
                dt_max * 1e3
            ),
        });
    }
    warnings
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cutoff_and_dt_rules() {
        assert_eq!(en1990_cutoff_hz(5.0, Some(45.0)), 45.0);
        assert_eq!(en1990_cutoff_hz(25.0, Some(28.0)), 37.5);
        assert!(check_run(&[5.0, 20.0, 45.0], 0.001).is_empty());
        let w = check_run(&[5.0, 20.0, 45.0], 0.002);
        assert_eq!(w.len(), 1);
        assert_eq!(w[0].code, "dt-too-large");
        let w = check_run(&[3.0, 12.0], 0.001);
        assert_eq!(w[0].code, "modes-below-cutoff");
    }
}
