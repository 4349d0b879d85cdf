//! Integration of all modes of a bridge under sampled modal loads.

use super::{Method, StepCoefficients};
use crate::error::{Error, Result};
use crate::record::ModalHistory;

/// Integrates q̈ + 2ζω q̇ + ω² q = f from rest, with `forces` sampled `[step][mode]` at t_n = n·dt.
pub fn integrate_modal(
    forces: &[f64],
    n_modes: usize,
    omega: &[f64],
    zeta: &[f64],
    dt: f64,
    method: Method,
) -> Result<ModalHistory> {
    let n_steps = forces.len() / n_modes.max(1);
    if n_modes == 0 || forces.len() != n_steps * n_modes || n_steps == 0 {
        return Err(Error::invalid(
            "modal forces",
            forces.len(),
            format!("not a whole number of steps × {n_modes} modes"),
        ));
    }
    let coeffs: Vec<StepCoefficients> = (0..n_modes)
        .map(|j| StepCoefficients::for_mode(method, omega[j], zeta[j], dt))
        .collect();
    let c: Vec<f64> = (0..n_modes).map(|j| 2.0 * zeta[j] * omega[j]).collect();
    let k: Vec<f64> = omega.iter().map(|w| w * w).collect();

    let mut q = vec![0.0; forces.len()];
    let mut qd = vec![0.0; forces.len()];
    let mut qdd = vec![0.0; forces.len()];
    qdd[..n_modes].copy_from_slice(&forces[..n_modes]);
    for n in 1..n_steps {
        let (prev, cur) = ((n - 1) * n_modes, n * n_modes);
        for j in 0..n_modes {
            let co = &coeffs[j];
            let (q0, v0) = (q[prev + j], qd[prev + j]);
            let (f0, f1) = (forces[prev + j], forces[cur + j]);
            let q1 = co.a[0][0] * q0 + co.a[0][1] * v0 + co.b[0][0] * f0 + co.b[0][1] * f1;
            let v1 = co.a[1][0] * q0 + co.a[1][1] * v0 + co.b[1][0] * f0 + co.b[1][1] * f1;
            q[cur + j] = q1;
            qd[cur + j] = v1;
            qdd[cur + j] = f1 - c[j] * v1 - k[j] * q1;
        }
    }
    if let Some(bad) = q.iter().position(|x| !x.is_finite()) {
        return Err(Error::NonFinite {
            step: bad / n_modes,
            time: (bad / n_modes) as f64 * dt,
            mode: bad % n_modes,
        });
    }
    Ok(ModalHistory {
        n_steps,
        n_modes,
        q,
        qd,
        qdd,
    })
}
