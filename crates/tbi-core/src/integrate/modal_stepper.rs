//! Block-by-block integration of the uncoupled modal equations q̈ + c q̇ + k q = f
//! (c = 2ζω (1/s), k = ω² (1/s²), unit modal mass), from rest:
//! q₀ = q̇₀ = 0, q̈₀ = f₀; (q, q̇)ₙ₊₁ = A (q, q̇)ₙ + B (fₙ, fₙ₊₁) with the per-mode
//! [`StepCoefficients`] of the method; q̈ₙ₊₁ = fₙ₊₁ − c q̇ₙ₊₁ − k qₙ₊₁ (equilibrium).
//! The state lives between blocks, so a run never needs its whole force history at once.

use super::{Method, StepCoefficients};
use crate::error::{Error, Result};
use crate::modal::ModalBridge;

/// One mode's step: the [`StepCoefficients`] with c = 2ζω and k = ω².
#[derive(Debug, Clone, Copy)]
struct ModeStep {
    a: [[f64; 2]; 2],
    b: [[f64; 2]; 2],
    c: f64,
    k: f64,
}

/// Per-mode step coefficients of a bridge for one method and time step (shared by all runs).
#[derive(Debug, Clone)]
pub struct ModalStepCoefficients {
    modes: Vec<ModeStep>,
    dt: f64,
}

impl ModalStepCoefficients {
    pub fn new(bridge: &ModalBridge, method: Method, dt: f64) -> Self {
        let omega = bridge.omegas();
        let zeta = bridge.damping();
        let modes = (0..omega.len())
            .map(|j| {
                let co = StepCoefficients::for_mode(method, omega[j], zeta[j], dt);
                ModeStep {
                    a: co.a,
                    b: co.b,
                    c: 2.0 * zeta[j] * omega[j],
                    k: omega[j] * omega[j],
                }
            })
            .collect();
        ModalStepCoefficients { modes, dt }
    }

    pub fn n_modes(&self) -> usize {
        self.modes.len()
    }
}

/// The state (q, q̇) of all modes between blocks.
pub struct ModalStepper<'a> {
    co: &'a ModalStepCoefficients,
    q: Vec<f64>,
    v: Vec<f64>,
    /// Next step to compute.
    next: usize,
}

impl<'a> ModalStepper<'a> {
    /// At rest before step 0.
    pub fn new(co: &'a ModalStepCoefficients) -> Self {
        let nm = co.n_modes();
        ModalStepper {
            co,
            q: vec![0.0; nm],
            v: vec![0.0; nm],
            next: 0,
        }
    }

    /// Computes the next `q_out.len() / n_modes` steps. `forces` holds the `[step][mode]`
    /// loads from step `first` on, which must include the step before the block (if any)
    /// and every step of it; `q_out`, `qd_out` and `qdd_out` receive `[step][mode]` blocks.
    pub fn advance(
        &mut self,
        forces: &[f64],
        first: usize,
        q_out: &mut [f64],
        qd_out: &mut [f64],
        qdd_out: &mut [f64],
    ) -> Result<()> {
        let nm = self.co.n_modes();
        let nb = q_out.len() / nm;
        debug_assert!(first <= self.next.saturating_sub(1));
        let (modes, qs, vs) = (&self.co.modes[..], &mut self.q[..], &mut self.v[..]);
        let rows = q_out
            .chunks_exact_mut(nm)
            .zip(qd_out.chunks_exact_mut(nm))
            .zip(qdd_out.chunks_exact_mut(nm))
            .take(nb);
        for (b, ((qr, vr), ar)) in rows.enumerate() {
            let n = self.next + b;
            let row = (n - first) * nm;
            if n == 0 {
                qr.fill(0.0);
                vr.fill(0.0);
                ar.copy_from_slice(&forces[row..row + nm]);
                continue;
            }
            let (f0s, f1s) = (&forces[row - nm..row], &forces[row..row + nm]);
            // Zipped iterators: no bounds checks in the loop over the modes.
            let state = modes.iter().zip(qs.iter_mut()).zip(vs.iter_mut());
            let loads = f0s.iter().zip(f1s);
            let out = qr.iter_mut().zip(vr.iter_mut()).zip(ar.iter_mut());
            for (((m, q), v), ((f0, f1), ((qo, vo), ao))) in state.zip(loads.zip(out)) {
                let (q0, v0, f0, f1) = (*q, *v, *f0, *f1);
                let q1 = m.a[0][0] * q0 + m.a[0][1] * v0 + m.b[0][0] * f0 + m.b[0][1] * f1;
                let v1 = m.a[1][0] * q0 + m.a[1][1] * v0 + m.b[1][0] * f0 + m.b[1][1] * f1;
                *q = q1;
                *v = v1;
                *qo = q1;
                *vo = v1;
                *ao = f1 - m.c * v1 - m.k * q1;
            }
        }
        // Checked once a block, reporting the first non-finite displacement.
        if let Some(bad) = q_out[..nb * nm].iter().position(|x| !x.is_finite()) {
            let n = self.next + bad / nm;
            return Err(Error::NonFinite {
                step: n,
                time: n as f64 * self.co.dt,
                mode: bad % nm,
            });
        }
        self.next += nb;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::modal::RailLine;

    /// The recurrence written out step by step, mode by mode.
    fn scalar(co: &[StepCoefficients], c: &[f64], k: &[f64], f: &[f64]) -> [Vec<f64>; 3] {
        let nm = co.len();
        let nt = f.len() / nm;
        let (mut q, mut v, mut a) = (vec![0.0; nt * nm], vec![0.0; nt * nm], f.to_vec());
        for n in 1..nt {
            for j in 0..nm {
                let (p, i, s) = ((n - 1) * nm + j, n * nm + j, &co[j]);
                q[i] = s.a[0][0] * q[p] + s.a[0][1] * v[p] + s.b[0][0] * f[p] + s.b[0][1] * f[i];
                v[i] = s.a[1][0] * q[p] + s.a[1][1] * v[p] + s.b[1][0] * f[p] + s.b[1][1] * f[i];
                a[i] = f[i] - c[j] * v[i] - k[j] * q[i];
            }
        }
        [q, v, a]
    }

    /// Blocks of any size reproduce the recurrence stepped in one go, bit for bit.
    #[test]
    fn blocks_equal_the_recurrence() {
        let x = vec![0.0, 10.0, 20.0];
        let rail = RailLine::new("r", x, vec![0.0, 0.0, 1.0, 0.5, 0.0, 0.0], None, 2).unwrap();
        let bridge = ModalBridge::new(vec![3.0, 11.0], vec![0.02, 0.01], vec![rail]).unwrap();
        let nt = 517;
        let forces: Vec<f64> = (0..nt * 2)
            .map(|i| ((i as f64) * 0.37).sin() * 1e3)
            .collect();
        let dt = 2e-3;
        let (w, z) = (bridge.omegas(), bridge.damping().to_vec());
        for method in [Method::AVERAGE_ACCELERATION, Method::PiecewiseLinearExact] {
            let co: Vec<StepCoefficients> = (0..2)
                .map(|j| StepCoefficients::for_mode(method, w[j], z[j], dt))
                .collect();
            let c: Vec<f64> = (0..2).map(|j| 2.0 * z[j] * w[j]).collect();
            let k: Vec<f64> = w.iter().map(|w| w * w).collect();
            let [q_want, v_want, a_want] = scalar(&co, &c, &k, &forces);
            let steps = ModalStepCoefficients::new(&bridge, method, dt);
            let mut st = ModalStepper::new(&steps);
            let (mut q, mut v, mut a) = (Vec::new(), Vec::new(), Vec::new());
            let mut done = 0;
            for nb in [1usize, 7, 100, 409] {
                let mut qb = vec![0.0; nb * 2];
                let (mut vb, mut ab) = (qb.clone(), qb.clone());
                st.advance(&forces, 0, &mut qb, &mut vb, &mut ab).unwrap();
                q.extend(qb);
                v.extend(vb);
                a.extend(ab);
                done += nb;
            }
            assert_eq!(done, nt);
            assert_eq!(q, q_want);
            assert_eq!(v, v_want);
            assert_eq!(a, a_want);
        }
    }

    /// A diverging integration names the first non-finite step and mode.
    #[test]
    fn divergence_is_reported() {
        let rail = RailLine::new("r", vec![0.0, 1.0], vec![0.0, 1.0], None, 1).unwrap();
        let bridge = ModalBridge::new(vec![3.0], vec![0.0], vec![rail]).unwrap();
        let steps = ModalStepCoefficients::new(&bridge, Method::AVERAGE_ACCELERATION, 1e-3);
        let mut forces = vec![1.0; 10];
        forces[6] = f64::INFINITY;
        let mut st = ModalStepper::new(&steps);
        let mut b = vec![0.0; 10];
        let (mut v, mut a) = (b.clone(), b.clone());
        match st.advance(&forces, 0, &mut b, &mut v, &mut a) {
            Err(crate::Error::NonFinite { step, mode, .. }) => assert_eq!((step, mode), (6, 0)),
            other => panic!("{other:?}"),
        }
    }
}
