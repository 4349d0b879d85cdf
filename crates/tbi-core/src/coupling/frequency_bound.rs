//! A rigorous upper bound on the highest circular frequency of the coupled VBI system, for
//! the stability check of conditionally stable Newmark (β < 1/4, e.g. Fox–Goodwin β = 1/12).
//!
//! Frozen at one train position, the undamped coupled system on y = [x_v; ξ] (wheelsets
//! condensed, x_w = Φ ξ) has
//!
//! ```text
//! M = blockdiag(M_v, I + Φᵀ M_w Φ) ≥ blockdiag(M_v, I)      (the train has no M_vw block)
//! K = Jᵀ K_full J + blockdiag(0, Ω²),  J = blockdiag(I, Φ),  K_full = [[K_v, K_vw], [K_vwᵀ, K_w]]
//! ```
//!
//! K_full ≥ 0 gives 2 aᵀ K_vw b ≤ aᵀ K_v a + bᵀ K_w b (evaluate it at [a; −b]), so
//! yᵀ K y ≤ 2 x_vᵀ K_v x_v + ξᵀ (Ω² + 2 Φᵀ K_w Φ) ξ and, by the Rayleigh quotient,
//!
//! ```text
//! Ω_max² ≤ max(2 λ_max(K_v, M_v), ω_max² + 2 λ_max(Φᵀ K_w Φ)).
//! ```
//!
//! With Φ_k = T Ψ_k (Ψ_k: the 2 × n_m shapes of the right and left rail at wheelset k, T of
//! seed 002 Eq. 6) and K_w block-diagonal per wheelset (checked; otherwise its largest
//! eigenvalue replaces every block's), `Φᵀ K_w Φ = Σ_k Ψ_kᵀ (Tᵀ K_k T) Ψ_k`, hence
//! `λ_max(Φᵀ K_w Φ) ≤ Σ_{k on the bridge} λ_max(Tᵀ K_k T) · ‖Ψ_k‖_F²` with
//! `‖Ψ_k‖_F² ≤ S = max_x Σ_j ψ_j,right(x)² + max_x Σ_j ψ_j,left(x)²`. S is bounded from the
//! Hermite data of each rail segment (values v, slopes m, length h): the cubic Hermite
//! interpolant satisfies |ψ(x)| ≤ max(|v_i|, |v_{i+1}|) + (4/27) h (|m_i| + |m_{i+1}|)
//! (the value weights are in [0, 1] and sum to 1, the slope weights are at most 4h/27 in
//! magnitude). The sum over k takes the worst set of wheelsets that fit on the loaded length
//! at once. Everything is computed once per run and only for a conditionally stable β.

use nalgebra::{DMatrix, Matrix2};

use super::vbi_train::VbiTrain;
use crate::error::{Error, Result};
use crate::modal::{ModalBridge, RailLine};
use crate::passage::Track;

/// Relative tolerance on a negative eigenvalue of K_full (round-off of a PSD matrix).
const PSD_TOL: f64 = 1e-9;

/// The two parts of the bound, [rad/s]; `omega_max` = the larger.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoupledFrequencyBound {
    /// √(2 λ_max(K_v, M_v)): the vehicle on rigid track, doubled in λ.
    pub vehicle: f64,
    /// √(ω_max² + 2 λ_max(Φᵀ K_w Φ)) bounded as above: the bridge modes stiffened by the
    /// primary suspensions of the wheelsets on the bridge.
    pub bridge: f64,
    pub omega_max: f64,
}

impl CoupledFrequencyBound {
    /// The bound for `train` on the rails of `track` of `bridge`, contact points
    /// ±`half_gauge` \[m\] apart from the track centre.
    ///
    /// # Errors
    /// `InvalidParameter` if the train's full stiffness matrix is not positive
    /// semidefinite (the bound, and the physics, need it).
    pub fn new(
        train: &VbiTrain,
        bridge: &ModalBridge,
        track: Track,
        half_gauge: f64,
    ) -> Result<Self> {
        let m = train.matrices();
        let k_full = m.full_stiffness();
        let eig = ((&k_full + k_full.transpose()) * 0.5).symmetric_eigenvalues();
        let (lo, hi) = (eig.min(), eig.max());
        if lo < -PSD_TOL * hi.abs().max(f64::MIN_POSITIVE) {
            return Err(Error::invalid(
                format!("train {}", train.name()),
                format!("min eigenvalue {lo:.3e}"),
                "the stiffness matrix [[K_v, K_vw], [K_vwᵀ, K_w]] is not positive semidefinite",
            ));
        }
        let lambda_v = (2.0 * std::f64::consts::PI * train.max_frequency_hz()).powi(2);
        let lambdas = wheelset_stiffness_in_rail_coordinates(train, half_gauge);
        let rails = bridge.rails();
        let s =
            hermite_square_bound(&rails[track.right]) + hermite_square_bound(&rails[track.left]);
        let (xa, xb) = track.extent(bridge);
        let distances: Vec<f64> = train
            .dof_map()
            .wheelsets
            .iter()
            .map(|w| w.distance_from_front)
            .collect();
        let on_bridge = worst_window_sum(&distances, &lambdas, xb - xa);
        let w_max = bridge.omegas().iter().fold(0.0_f64, |a, &w| a.max(w));
        let vehicle = (2.0 * lambda_v).sqrt();
        let bridge_part = (w_max * w_max + 2.0 * on_bridge * s).sqrt();
        Ok(CoupledFrequencyBound {
            vehicle,
            bridge: bridge_part,
            omega_max: vehicle.max(bridge_part),
        })
    }

    /// For the stability error: which part bounds Ω_max and by how much.
    pub fn describe(&self) -> String {
        let hz = |w: f64| w / (2.0 * std::f64::consts::PI);
        format!(
            "the coupled train-bridge frequency bound (vehicle on rigid track x sqrt 2: {:.1} Hz; \
             bridge modes stiffened by the wheelsets on the bridge: {:.1} Hz)",
            hz(self.vehicle),
            hz(self.bridge)
        )
    }
}

/// λ_max(Tᵀ K_k T) per wheelset (front to rear), T = [[1/2, 1/2], [−1/l_v, 1/l_v]] on
/// (right, left); K_w's largest eigenvalue in rail coordinates for every wheelset if K_w
/// couples two wheelsets.
fn wheelset_stiffness_in_rail_coordinates(train: &VbiTrain, half_gauge: f64) -> Vec<f64> {
    let k_w = &train.matrices().stiffness_w;
    let wheelsets = &train.dof_map().wheelsets;
    let inv_lv = 0.5 / half_gauge;
    let t = Matrix2::new(0.5, 0.5, -inv_lv, inv_lv);
    let mut owner = vec![0usize; k_w.nrows()];
    for (k, w) in wheelsets.iter().enumerate() {
        owner[w.bounce_dof] = k;
        owner[w.roll_dof] = k;
    }
    let coupled = (0..k_w.nrows())
        .any(|i| (0..k_w.ncols()).any(|j| owner[i] != owner[j] && k_w[(i, j)] != 0.0));
    if coupled {
        let n = k_w.nrows();
        let mut t_all = DMatrix::zeros(n, n);
        for w in wheelsets {
            let (z, r) = (w.bounce_dof, w.roll_dof);
            // Columns: (right, left) rail of this wheelset, stored in the (z, r) slots.
            for (c, col) in [(z, 0), (r, 1)] {
                t_all[(z, c)] = t[(0, col)];
                t_all[(r, c)] = t[(1, col)];
            }
        }
        let q = t_all.transpose() * k_w * &t_all;
        let top = ((&q + q.transpose()) * 0.5)
            .symmetric_eigenvalues()
            .max()
            .max(0.0);
        return vec![top; wheelsets.len()];
    }
    wheelsets
        .iter()
        .map(|w| {
            let (z, r) = (w.bounce_dof, w.roll_dof);
            let k = Matrix2::new(k_w[(z, z)], k_w[(z, r)], k_w[(r, z)], k_w[(r, r)]);
            let q = t.transpose() * k * t;
            let (mean, diff) = (0.5 * (q[(0, 0)] + q[(1, 1)]), 0.5 * (q[(0, 0)] - q[(1, 1)]));
            let off = 0.5 * (q[(0, 1)] + q[(1, 0)]);
            (mean + diff.hypot(off)).max(0.0)
        })
        .collect()
}

/// An upper bound on max_x Σ_j ψ_j(x)² over the rail line, for its Hermite interpolation.
pub(crate) fn hermite_square_bound(rail: &RailLine) -> f64 {
    let x = rail.positions();
    let nodes: Vec<(Vec<f64>, Vec<f64>)> = x
        .iter()
        .map(|&xi| (rail.shape_at(xi), rail.slope_at(xi)))
        .collect();
    let mut worst = 0.0_f64;
    for i in 0..x.len().saturating_sub(1) {
        let h = x[i + 1] - x[i];
        let ((v0, m0), (v1, m1)) = (&nodes[i], &nodes[i + 1]);
        let s: f64 = (0..rail.n_modes())
            .map(|j| {
                let b = v0[j].abs().max(v1[j].abs()) + 4.0 / 27.0 * h * (m0[j].abs() + m1[j].abs());
                b * b
            })
            .sum();
        worst = worst.max(s);
    }
    worst
}

/// max over the sets of wheelsets whose distances fit in a closed window of `length` of the
/// sum of their `weights` (the wheelsets on the bridge at once are such a set).
fn worst_window_sum(distances: &[f64], weights: &[f64], length: f64) -> f64 {
    (0..distances.len())
        .map(|i| {
            (i..distances.len())
                .take_while(|&k| distances[k] - distances[i] <= length)
                .map(|k| weights[k])
                .sum::<f64>()
        })
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn window_sum_takes_the_worst_set_that_fits() {
        let d = [0.0, 2.5, 17.5, 20.0, 26.0];
        let w = [1.0, 1.0, 1.0, 1.0, 5.0];
        assert_eq!(worst_window_sum(&d, &w, 20.0), 7.0);
        assert_eq!(worst_window_sum(&d, &w, 6.0), 6.0);
        assert_eq!(worst_window_sum(&d, &w, 1.0), 5.0);
    }

    /// The Hermite bound is ≥ the sampled maximum of Σ ψ² (and close to it for a fine mesh).
    #[test]
    fn hermite_bound_covers_the_interpolant() {
        let (l, nm, nn) = (25.0_f64, 4usize, 41usize);
        let x: Vec<f64> = (0..nn).map(|i| l * i as f64 / (nn - 1) as f64).collect();
        let values: Vec<f64> = x
            .iter()
            .flat_map(|&xi| (1..=nm).map(move |n| (n as f64 * std::f64::consts::PI * xi / l).sin()))
            .collect();
        let rail = RailLine::new("r", x, values, None, nm).unwrap();
        let bound = hermite_square_bound(&rail);
        let sampled = (0..=10_000)
            .map(|i| {
                let s = rail.shape_at(l * i as f64 / 10_000.0);
                s.iter().map(|v| v * v).sum::<f64>()
            })
            .fold(0.0, f64::max);
        assert!(
            bound >= sampled && bound < 1.3 * sampled,
            "{bound} vs {sampled}"
        );
    }
}
