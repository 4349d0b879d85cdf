//! The vehicle blocks of the coupled Newmark system (seed 002 Eqs. 8–13): everything that
//! depends on the train, the step constants and the vehicle coordinates but not on the
//! bridge — the sparse train blocks, the factor of S_vv, F = L⁻¹ P A and the condensed
//! wheelset matrix E (see [`super::operators`] for the algebra).
//!
//! Building them is the O(n_v³) part of a run (dense products and factorisations of the
//! 87 × 87 HSLM-A10 blocks). A study runs one train many times — every speed, every bridge
//! variant of a diagnosis loop (damping, frequency scale, an extra mode) — so
//! [`VbiTrain::vehicle_operators`] keeps the blocks of the last few step constants and hands
//! them out shared; a run then adds only its bridge's modal terms.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use nalgebra::{Cholesky, DMatrix, Dyn};

use super::hinge_coordinates::HingeCoordinates;
use super::newmark::NewmarkConstants;
use super::sparse::SparseRows;
use super::sparse_cholesky::SparseCholesky;
use super::vbi_train::VbiTrain;
use crate::error::{Error, Result};

/// The vehicle blocks of the coupled system for one train and one set of step constants.
#[derive(Debug)]
pub struct VehicleOperators {
    pub(crate) newmark: NewmarkConstants,
    /// x_v = T q: every vehicle block below acts on the hinge coordinates q, and the
    /// steppers' vehicle states are q (converted at their public accessors).
    pub(crate) coords: HingeCoordinates,
    pub(crate) n_v: usize,
    pub(crate) n_w: usize,
    /// [M_v C_v] (n_v × 2n_v) on [u_v; w_v]: the Newmark history term of R_v.
    pub(crate) history_v: SparseRows,
    /// [`Self::history_v`], P_v, [K_vwᵀ; C_vwᵀ] stacked (2n_w × n_v, rows scattered with
    /// [T η; T η̇] for Eq. 11) and [`Self::vehicle_on_wheelsets`] with the vehicle DOFs (rows and columns) in the
    /// elimination order of [`Self::s_vv`] (`elimination_rank[i]` = the position of DOF i):
    /// the step keeps its vehicle state in that order, so it forms P R_v and
    /// takes P x_v = L⁻ᵀ (…) without a gather or scatter.
    pub(crate) history_v_eliminated: SparseRows,
    pub(crate) gravity_v_eliminated: Vec<f64>,
    pub(crate) wheelsets_on_vehicle_eliminated: SparseRows,
    pub(crate) vehicle_on_wheelsets_eliminated: SparseRows,
    pub(crate) elimination_rank: Vec<u32>,
    /// [K_vwᵀ C_vwᵀ] (n_w × 2n_v) on [x_v; ẋ_v]: the vehicle part of the wheelset forces.
    pub(crate) vehicle_on_wheelsets: SparseRows,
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
    /// [M_w C_w] (n_w × 2n_w) on [φu; φw] scattered over x_w.
    pub(crate) history_w: SparseRows,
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
    /// The x_w DOFs in the order of the wheel-force vector: every wheelset's bounce DOF,
    /// then every roll DOF, then any other (rows of one pattern side by side, so the row
    /// groups of the products below pad fewer slots): `force_rank[d]` is the position of DOF d.
    pub(crate) force_rank: Vec<u32>,
    /// [`Self::vehicle_on_wheelsets_eliminated`], [`Self::wheelset`] and −P_w with their rows
    /// in that order: the wheel forces of every step.
    pub(crate) force_vehicle_rows: SparseRows,
    pub(crate) force_wheelset_rows: SparseRows,
    pub(crate) force_neg_gravity: Vec<f64>,
    /// Cholesky factors of K_v and M_v in the seed's DOFs: the static equilibrium and the
    /// initial accelerations of every run (`VbiStepper::new`).
    pub(crate) stiffness_v_factor: Cholesky<f64, Dyn>,
    pub(crate) mass_v_factor: Cholesky<f64, Dyn>,
    /// E_aa⁻¹ of the sets of contact DOFs met so far (a run meets ~2 per axle, the same
    /// ones for every run over the same span; at most [`Self::E_INVERSE_CACHE`] kept).
    e_inverses: Mutex<HashMap<Vec<usize>, Arc<DMatrix<f64>>>>,
}

impl VehicleOperators {
    /// Builds the vehicle blocks of `train` for the step constants `newmark`, acting on the
    /// coordinates `coords` (identity: the seed's DOFs).
    ///
    /// # Errors
    /// `InvalidParameter` if S_vv, E, K_v or M_v is not positive definite (cannot happen for
    /// a valid [`VbiTrain`]; reported rather than assumed).
    pub(crate) fn new(
        train: &VbiTrain,
        newmark: NewmarkConstants,
        coords: HingeCoordinates,
    ) -> Result<Self> {
        let in_q = coords.vehicle_matrices(train.matrices());
        let m = &in_q;
        let (n_v, n_w) = (train.n_vehicle_dofs(), train.n_wheelset_dofs());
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
        let map = train.dof_map();
        let mut force_order: Vec<u32> = Vec::with_capacity(n_w);
        let mut placed = vec![false; n_w];
        let bounce = map.wheelsets.iter().map(|w| w.bounce_dof);
        let roll = map.wheelsets.iter().map(|w| w.roll_dof);
        for d in bounce.chain(roll).chain(0..n_w) {
            if !std::mem::replace(&mut placed[d], true) {
                force_order.push(d as u32);
            }
        }
        let mut force_rank = vec![0u32; n_w];
        for (k, &d) in force_order.iter().enumerate() {
            force_rank[d as usize] = k as u32;
        }
        let vehicle_on_wheelsets_eliminated = vehicle_on_wheelsets.columns_renamed(&rank_pair);
        let wheelset = SparseRows::from_dense_blocks(&[&m.stiffness_w, &m.damping_w, &m.mass_w]);
        let seed = train.matrices();
        let dense_factor = |m: &DMatrix<f64>, what: &str| {
            m.clone().cholesky().ok_or_else(|| {
                Error::invalid(
                    "train",
                    train.name(),
                    format!("{what} is not positive definite"),
                )
            })
        };
        Ok(VehicleOperators {
            stiffness_v_factor: dense_factor(&seed.stiffness_v, "K_v")?,
            mass_v_factor: dense_factor(&seed.mass_v, "M_v")?,
            newmark,
            coords,
            n_v,
            n_w,
            history_v_eliminated: history_v.rows_in(order).columns_renamed(&rank_pair),
            gravity_v_eliminated: order.iter().map(|&i| m.gravity_v[i as usize]).collect(),
            wheelsets_on_vehicle_eliminated: wheelsets_on_vehicle
                .columns_renamed(&elimination_rank),
            force_vehicle_rows: vehicle_on_wheelsets_eliminated.rows_in(&force_order),
            force_wheelset_rows: wheelset.rows_in(&force_order),
            force_neg_gravity: force_order
                .iter()
                .map(|&d| -m.gravity_w[d as usize])
                .collect(),
            force_rank,
            vehicle_on_wheelsets_eliminated,
            elimination_rank,
            history_v,
            vehicle_on_wheelsets,
            damping_vw_t: SparseRows::from_dense_transposed(&m.damping_vw),
            coupling_t,
            wheelset,
            history_w: SparseRows::from_dense_blocks(&[&m.mass_w, &m.damping_w]),
            wheelset_columns: SparseRows::from_dense_transposed(&DMatrix::from_fn(
                n_w,
                3 * n_w,
                |i, j| [&m.stiffness_w, &m.damping_w, &m.mass_w][j / n_w][(i, j % n_w)],
            )),
            gravity_w: m.gravity_w.iter().copied().collect(),
            s_vv: factor,
            coupling_forward: SparseRows::from_dense(&forward_t),
            e,
            e_inverses: Mutex::new(HashMap::new()),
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

    /// How many E_aa⁻¹ `VehicleOperators::e_inverse_shared` keeps (then it starts over).
    pub const E_INVERSE_CACHE: usize = 1024;

    /// `(E_aa)⁻¹` for the listed x_w DOFs (a principal submatrix of an SPD matrix), computed
    /// once per set of DOFs and shared (by the single-run and the lane steppers).
    ///
    /// # Errors
    /// `InvalidParameter` if round-off made the submatrix indefinite (an ill-posed train).
    pub(crate) fn e_inverse_shared(&self, dofs: &[usize]) -> Result<Arc<DMatrix<f64>>> {
        let mut cache = self.e_inverses.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(e) = cache.get(dofs) {
            return Ok(e.clone());
        }
        let e = Arc::new(self.compute_e_inverse(dofs)?);
        if cache.len() == Self::E_INVERSE_CACHE {
            cache.clear();
        }
        cache.insert(dofs.to_vec(), e.clone());
        Ok(e)
    }

    fn compute_e_inverse(&self, dofs: &[usize]) -> Result<DMatrix<f64>> {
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

#[cfg(test)]
mod tests {
    use super::super::passage::{simulate_vbi, simulate_vbi_in, VbiOptions};
    use super::*;
    use crate::irregularity::IrregularityProfile;
    use crate::modal::{ModalBridge, OutputPoints, RailLine};
    use crate::passage::Track;
    use crate::vehicle::data_file::catalogue_train;

    /// A train keeps its vehicle blocks per step constants: a second request with the same
    /// step shares them, another step builds its own, a clone of the train shares them, and
    /// the oldest go after [`VbiTrain::OPERATOR_CACHE`] other steps. A passage on shared
    /// blocks equals one on blocks built afresh, bit for bit.
    #[test]
    fn a_train_builds_its_blocks_once_per_step() {
        let train = VbiTrain::from_params(&catalogue_train("HSLM-A1").unwrap()).unwrap();
        let step = |h: f64| NewmarkConstants::new(h, 0.5, 0.25).unwrap();
        let first = train.vehicle_operators(step(1e-3)).unwrap();
        assert!(Arc::ptr_eq(
            &first,
            &train.vehicle_operators(step(1e-3)).unwrap()
        ));
        assert!(!Arc::ptr_eq(
            &first,
            &train.vehicle_operators(step(5e-4)).unwrap()
        ));
        let copy = train.clone();
        assert!(Arc::ptr_eq(
            &first,
            &copy.vehicle_operators(step(1e-3)).unwrap()
        ));
        for k in 0..VbiTrain::OPERATOR_CACHE {
            train
                .vehicle_operators(step(2e-4 + 1e-5 * k as f64))
                .unwrap();
        }
        assert!(!Arc::ptr_eq(
            &first,
            &train.vehicle_operators(step(1e-3)).unwrap()
        ));
        // E_aa⁻¹ once per set of contact DOFs, the same numbers as computed afresh.
        let dofs = [0, 1, 4, 5];
        let e = first.e_inverse_shared(&dofs).unwrap();
        assert!(Arc::ptr_eq(&e, &first.e_inverse_shared(&dofs).unwrap()));
        assert_eq!(*e, first.compute_e_inverse(&dofs).unwrap());

        // One mode of a 20 m simply supported beam (unit modal mass).
        let (l, m) = (20.0, 10e3);
        let x: Vec<f64> = (0..=40).map(|i| i as f64 * 0.5).collect();
        let a = 1.0 / (m * l / 2.0_f64).sqrt();
        let psi: Vec<f64> = x
            .iter()
            .map(|x| a * (std::f64::consts::PI * x / l).sin())
            .collect();
        let rail = RailLine::new("rail", x, psi, None, 1).unwrap();
        let bridge = ModalBridge::new(vec![6.0], vec![0.01], vec![rail]).unwrap();
        let outputs = OutputPoints::along_rail(&bridge.rails()[0], &[10.0]).unwrap();
        let (zero, opts) = (IrregularityProfile::zero(), VbiOptions::default());
        let run = || {
            simulate_vbi(
                &bridge,
                &train,
                Track::new(0, 0),
                50.0,
                &outputs,
                &zero,
                &opts,
            )
        };
        let (cached, again) = (run().unwrap(), run().unwrap());
        let coords = HingeCoordinates::new(train.dof_map());
        let fresh = simulate_vbi_in(
            &bridge,
            &train,
            Track::new(0, 0),
            50.0,
            &outputs,
            &zero,
            &opts,
            coords,
        )
        .unwrap();
        for r in [&again, &fresh] {
            assert_eq!(cached.bridge.acceleration, r.bridge.acceleration);
            assert_eq!(cached.wheel_forces, r.wheel_forces);
            assert_eq!(cached.car_body_acceleration, r.car_body_acceleration);
        }
    }
}
