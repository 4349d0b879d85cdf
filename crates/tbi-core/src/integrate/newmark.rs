//! Newmark-β for one mode with unit modal mass.

use super::StepCoefficients;

/// One Newmark step of q̈ + c q̇ + k q = f from (q, v) with loads f_n, f_{n+1}.
///
/// The acceleration at step n is taken from equilibrium, a_n = f_n − c v − k q, which is what
/// Newmark maintains at every step when started from equilibrium.
// The reference formula in scalars: the state, the two loads, the mode and the method constants.
#[allow(clippy::too_many_arguments)]
pub fn step(
    q: f64,
    v: f64,
    f0: f64,
    f1: f64,
    c: f64,
    k: f64,
    dt: f64,
    gamma: f64,
    beta: f64,
) -> (f64, f64) {
    let a0 = f0 - c * v - k * q;
    let q_pred = q + dt * v + dt * dt * (0.5 - beta) * a0;
    let v_pred = v + dt * (1.0 - gamma) * a0;
    let a1 = (f1 - c * v_pred - k * q_pred) / (1.0 + gamma * dt * c + beta * dt * dt * k);
    (q_pred + beta * dt * dt * a1, v_pred + gamma * dt * a1)
}

/// Step coefficients of Newmark-β for a mode (ω \[rad/s\], ζ, dt \[s\]).
pub fn coefficients(omega: f64, zeta: f64, dt: f64, gamma: f64, beta: f64) -> StepCoefficients {
    let (c, k) = (2.0 * zeta * omega, omega * omega);
    StepCoefficients::from_linear_step(|q, v, f0, f1| step(q, v, f0, f1, c, k, dt, gamma, beta))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Average acceleration: the free-vibration period elongation is (ωh)²/12 to leading
    /// order and the amplitude is conserved (no numerical damping).
    #[test]
    fn average_acceleration_conserves_energy_and_elongates_period() {
        let (omega, dt) = (2.0 * std::f64::consts::PI * 10.0, 0.005);
        let co = coefficients(omega, 0.0, dt, 0.5, 0.25);
        // The step matrix has eigenvalues on the unit circle: det = 1.
        let det = co.a[0][0] * co.a[1][1] - co.a[0][1] * co.a[1][0];
        assert!((det - 1.0).abs() < 1e-12, "det {det}");
        // Phase advance per step: cos(ω̄h) = trace/2.
        let omega_bar = ((co.a[0][0] + co.a[1][1]) / 2.0).acos() / dt;
        let elongation = omega / omega_bar - 1.0;
        let expected = (omega * dt).powi(2) / 12.0;
        assert!(
            (elongation - expected).abs() < 0.05 * expected,
            "{elongation} vs {expected}"
        );
    }
}
