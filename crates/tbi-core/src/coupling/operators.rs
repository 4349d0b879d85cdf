//! The constant parts of the coupled Newmark system, built once per (train, bridge, step).
//!
//! With y = [x_v; ξ] and x_w = Φ ξ + T η (seed 002 Eqs. 6–8), the Newmark matrix
//! S = K + a0 M + a1 C of Eq. 8 has the blocks
//!
//! ```text
//! S_vv = K_v + a0 M_v + a1 C_v                     (constant)
//! S_vb = A Φ,           A = K_vw + a1 C_vw         (A constant)
//! S_bb = D_b + Φᵀ W Φ,  W = K_w + a0 M_w + a1 C_w, D_b = diag(ω² + a0 + a1 2ζω)
//! ```
//!
//! Eliminating x_v (Schur complement onto the modes) leaves
//! `(D_b + Φᵀ E Φ) ξ = R_b − Φᵀ Aᵀ S_vv⁻¹ R_v` with the constant `E = W − Aᵀ S_vv⁻¹ A`
//! (n_w × n_w) and `x_v = S_vv⁻¹ (R_v − A Φ ξ)`. Only the rows of Φ of the wheelsets on the
//! bridge are non-zero, so per step only those enter. With the sparse factor
//! P S_vv Pᵀ = L Lᵀ and F = L⁻¹ P A (a few entries per column): y = L⁻¹ P R_v,
//! Aᵀ S_vv⁻¹ R_v = Fᵀ y, x_v = Pᵀ L⁻ᵀ (y − F Φ ξ) and E = W − Fᵀ F, one solve per step.
//!
//! Every vehicle block acts on the hinge coordinates q, x_v = T q
//! ([`super::hinge_coordinates`]; T = I for trains without hinges): M_v, C_v, K_v stand for
//! Tᵀ(·)T, K_vw, C_vw for Tᵀ(·), P_v for Tᵀ P_v.

use nalgebra::DMatrix;

use super::hinge_coordinates::HingeCoordinates;
use super::newmark::NewmarkConstants;
use super::sparse::SparseRows;
use super::sparse_cholesky::SparseCholesky;
use super::vbi_train::VbiTrain;
use crate::error::{Error, Result};
use crate::modal::ModalBridge;

/// Constant matrices of one coupled run (everything that does not depend on the position).
#[derive(Debug, Clone)]
pub struct CoupledOperators {
    pub(crate) newmark: NewmarkConstants,
    /// x_v = T q: every vehicle block below acts on the hinge coordinates q, and the
    /// steppers' vehicle states are q (converted at their public accessors).
    pub(crate) coords: HingeCoordinates,
    pub(crate) n_v: usize,
    pub(crate) n_w: usize,
    pub(crate) n_m: usize,
    /// [M_v C_v] (n_v × 2n_v) on [u_v; w_v]: the Newmark history term of R_v.
    pub(crate) history_v: SparseRows,
    /// [`Self::history_v`], [`Self::gravity_v`], [`Self::wheelsets_on_vehicle`] and
    /// [`Self::vehicle_on_wheelsets`] with the vehicle DOFs (rows and columns) in the
    /// elimination order of [`Self::s_vv`] (`elimination_rank[i]` = the position of DOF i):
    /// the single-run step keeps its vehicle state in that order, so it forms P R_v and
    /// takes P x_v = L⁻ᵀ (…) without a gather or scatter.
    pub(crate) history_v_eliminated: SparseRows,
    pub(crate) gravity_v_eliminated: Vec<f64>,
    pub(crate) wheelsets_on_vehicle_eliminated: SparseRows,
    pub(crate) vehicle_on_wheelsets_eliminated: SparseRows,
    pub(crate) elimination_rank: Vec<u32>,
    /// [K_vwᵀ C_vwᵀ] (n_w × 2n_v) on [x_v; ẋ_v]: the vehicle part of the wheelset forces.
    pub(crate) vehicle_on_wheelsets: SparseRows,
    /// [K_vwᵀ; C_vwᵀ] stacked (2n_w × n_v): rows scattered with [T η; T η̇] for Eq. 11.
    pub(crate) wheelsets_on_vehicle: SparseRows,
    /// Rows of C_vwᵀ (one per x_w DOF).
    pub(crate) damping_vw_t: SparseRows,
    /// Rows of Aᵀ = (K_vw + a1 C_vw)ᵀ.
    pub(crate) coupling_t: SparseRows,
    /// [K_w C_w M_w] (n_w × 3n_w) on [x_w; ẋ_w; ẍ_w] (and on [T η; T η̇; T η̈], Eq. 12).
    pub(crate) wheelset: SparseRows,
    /// The columns of [K_w C_w M_w] (one row per column o·n_w + d): the wheelset equations
    /// (second row of seed 002 Eq. 5) take Φ_a ξ, Φ_a ξ̇, Φ_a ξ̈ column by column of the
    /// contact rows, so the wheel forces touch only the wheelsets on the bridge.
    pub(crate) wheelset_columns: SparseRows,
    /// −P_w.
    pub(crate) neg_gravity_w: Vec<f64>,
    /// [M_w C_w] (n_w × 2n_w) on [φu; φw] scattered over x_w.
    pub(crate) history_w: SparseRows,
    pub(crate) gravity_v: Vec<f64>,
    pub(crate) gravity_w: Vec<f64>,
    /// Sparse Cholesky factor of S_vv.
    pub(crate) s_vv: SparseCholesky,
    /// Rows of Fᵀ, F = L⁻¹ P A (n_v × n_w, rows in the factor's elimination order; P S_vv Pᵀ
    /// = L Lᵀ): with y = L⁻¹ P R_v, (Aᵀ S_vv⁻¹ R_v)_d = f_d · y and S_vv⁻¹ A c = Pᵀ L⁻ᵀ (F c),
    /// so the step needs only the few entries of the contact DOFs' rows (not the dense
    /// S_vv⁻¹ A, which does not stay in cache with the rest of the step).
    pub(crate) coupling_forward: SparseRows,
    /// E = W − Aᵀ S_vv⁻¹ A = W − Fᵀ F (n_w × n_w, symmetric positive definite).
    pub(crate) e: DMatrix<f64>,
    /// Modal damping 2ζω (unit modal mass).
    pub(crate) c_b: Vec<f64>,
    /// 1 / (ω² + a0 + a1 2ζω).
    pub(crate) d_b_inv: Vec<f64>,
}

impl CoupledOperators {
    /// Builds the constant blocks for `train` on `bridge` with the step constants `newmark`.
    ///
    /// # Errors
    /// `InvalidParameter` if S_vv or E is not positive definite (cannot happen for a valid
    /// [`VbiTrain`]; reported rather than assumed).
    pub fn new(train: &VbiTrain, bridge: &ModalBridge, newmark: NewmarkConstants) -> Result<Self> {
        Self::in_coordinates(
            train,
            bridge,
            newmark,
            HingeCoordinates::new(train.dof_map()),
        )
    }

    /// As [`CoupledOperators::new`] with the vehicle blocks in the coordinates `coords`
    /// (identity: the seed's DOFs, the reference of the tests).
    pub(crate) fn in_coordinates(
        train: &VbiTrain,
        bridge: &ModalBridge,
        newmark: NewmarkConstants,
        coords: HingeCoordinates,
    ) -> Result<Self> {
        let in_q = coords.vehicle_matrices(train.matrices());
        let m = &in_q;
        let (n_v, n_w, n_m) = (
            train.n_vehicle_dofs(),
            train.n_wheelset_dofs(),
            bridge.n_modes(),
        );
        let (a0, a1) = (newmark.a0, newmark.a1);
        let s_vv = &m.stiffness_v + &m.mass_v * a0 + &m.damping_v * a1;
        let a = &m.stiffness_vw + &m.damping_vw * a1;
        let w = &m.stiffness_w + &m.mass_w * a0 + &m.damping_w * a1;
        let not_spd = || {
            Error::invalid(
                format!("train {}", train.name()),
                "S_vv = K_v + a0 M_v + a1 C_v",
                "is not positive definite",
            )
        };
        let factor = SparseCholesky::new(&s_vv).ok_or_else(not_spd)?;
        // F = L⁻¹ P A (P S_vv Pᵀ = L Lᵀ) column by column with the sparse factor; then
        // Aᵀ S_vv⁻¹ A = Fᵀ F, so E = W − Fᵀ F.
        let mut forward_t = DMatrix::zeros(n_w, n_v);
        let mut column = vec![0.0; n_v];
        for c in 0..n_w {
            factor.forward(a.column(c).as_slice(), &mut column);
            for (k, &v) in column.iter().enumerate() {
                forward_t[(c, k)] = v;
            }
        }
        let coupling_t = SparseRows::from_dense_transposed(&a);
        let e = w - &forward_t * forward_t.transpose();
        if e.clone().cholesky().is_none() {
            return Err(Error::invalid(
                format!("train {}", train.name()),
                "E = W − Aᵀ S_vv⁻¹ A",
                "the condensed wheelset matrix is not positive definite",
            ));
        }
        let omega = bridge.omegas();
        let c_b: Vec<f64> = omega
            .iter()
            .zip(bridge.damping())
            .map(|(w, z)| 2.0 * z * w)
            .collect();
        let d_b_inv = (0..n_m)
            .map(|j| 1.0 / (omega[j] * omega[j] + a0 + a1 * c_b[j]))
            .collect();
        let history_v = SparseRows::from_dense_blocks(&[&m.mass_v, &m.damping_v]);
        let wheelsets_on_vehicle =
            SparseRows::from_dense_transposed(&DMatrix::from_fn(n_v, 2 * n_w, |i, j| {
                if j < n_w {
                    m.stiffness_vw[(i, j)]
                } else {
                    m.damping_vw[(i, j - n_w)]
                }
            }));
        let order = factor.order();
        let mut elimination_rank = vec![0u32; n_v];
        for (k, &i) in order.iter().enumerate() {
            elimination_rank[i as usize] = k as u32;
        }
        // The ranks of [x; ẋ] (or [u; w]) over 2 n_v columns.
        let rank_pair: Vec<u32> = (0..2 * n_v)
            .map(|c| elimination_rank[c % n_v] + if c < n_v { 0 } else { n_v as u32 })
            .collect();
        let vehicle_on_wheelsets = SparseRows::from_dense_blocks(&[
            &m.stiffness_vw.transpose(),
            &m.damping_vw.transpose(),
        ]);
        Ok(CoupledOperators {
            newmark,
            coords,
            n_v,
            n_w,
            n_m,
            history_v_eliminated: history_v.rows_in(order).columns_renamed(&rank_pair),
            gravity_v_eliminated: order.iter().map(|&i| m.gravity_v[i as usize]).collect(),
            wheelsets_on_vehicle_eliminated: wheelsets_on_vehicle
                .columns_renamed(&elimination_rank),
            vehicle_on_wheelsets_eliminated: vehicle_on_wheelsets.columns_renamed(&rank_pair),
            elimination_rank,
            history_v,
            vehicle_on_wheelsets,
            wheelsets_on_vehicle,
            damping_vw_t: SparseRows::from_dense_transposed(&m.damping_vw),
            coupling_t,
            wheelset: SparseRows::from_dense_blocks(&[&m.stiffness_w, &m.damping_w, &m.mass_w]),
            history_w: SparseRows::from_dense_blocks(&[&m.mass_w, &m.damping_w]),
            wheelset_columns: SparseRows::from_dense_transposed(&DMatrix::from_fn(
                n_w,
                3 * n_w,
                |i, j| [&m.stiffness_w, &m.damping_w, &m.mass_w][j / n_w][(i, j % n_w)],
            )),
            neg_gravity_w: m.gravity_w.iter().map(|g| -g).collect(),
            gravity_v: m.gravity_v.iter().copied().collect(),
            gravity_w: m.gravity_w.iter().copied().collect(),
            s_vv: factor,
            coupling_forward: SparseRows::from_dense(&forward_t),
            e,
            c_b,
            d_b_inv,
        })
    }

    /// Stored entries of [M_v C_v], [K_vwᵀ C_vwᵀ], Aᵀ, [K_w C_w M_w] and of the factor L of
    /// S_vv (off-diagonal): the per-step work of the vehicle part.
    pub fn nnz_summary(&self) -> [usize; 5] {
        [
            self.history_v.nnz(),
            self.vehicle_on_wheelsets.nnz(),
            self.coupling_t.nnz(),
            self.wheelset.nnz(),
            self.s_vv.nnz(),
        ]
    }

    /// The vehicle coordinates the blocks act on, x_v = T q.
    pub fn coordinates(&self) -> &HingeCoordinates {
        &self.coords
    }

    /// `(E_aa)⁻¹` for the listed x_w DOFs (a principal submatrix of an SPD matrix).
    ///
    /// # Errors
    /// `InvalidParameter` if round-off made the submatrix indefinite (an ill-posed train).
    pub(crate) fn e_inverse(&self, dofs: &[usize]) -> Result<DMatrix<f64>> {
        let p = dofs.len();
        let sub = DMatrix::from_fn(p, p, |r, s| self.e[(dofs[r], dofs[s])]);
        sub.cholesky().map(|c| c.inverse()).ok_or_else(|| {
            Error::invalid(
                "wheelsets on the bridge",
                format!("{dofs:?}"),
                "their condensed matrix E_aa is not positive definite",
            )
        })
    }
}
