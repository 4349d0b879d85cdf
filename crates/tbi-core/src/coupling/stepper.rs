//! One coupled vehicle–bridge run, advanced step by step (seed 002 Eqs. 6–13, Newmark).
//!
//! Unknowns y = [x_v; ξ]; the wheelsets are condensed by wheel–rail compatibility (Eq. 6):
//! `x_w = Φ ξ + T η`, `ẋ_w = Φ ξ̇ + T η̇`, `ẍ_w = Φ ξ̈ + T η̈` with η̇ = v η′, η̈ = v² η″
//! (only the convective irregularity terms, Φ̇ neglected, as seed 002). Rows of Φ = T Ψ_r
//! are non-zero only for wheelsets on the bridge; the others run on rigid track (x_w = T η).
//!
//! Each step solves the Newmark equilibrium at t_{n+1} (matrices at t_{n+1}) in structured
//! form, without forming Eq. 8 (see [`super::operators`]):
//!
//! ```text
//! u = a0 y + a2 ẏ + a3 ÿ,  w = a1 y + a4 ẏ + a5 ÿ,  φu = Φ_a u_b,  φw = Φ_a w_b
//! R_v = P_t + M_v u_v + C_v w_v + C_vw φw,        P_t = P_v − C_vw T η̇ − K_vw T η   (Eq. 11)
//! R_b = u_b + C_b w_b + Φ_aᵀ [P_b + M_w φu + C_w φw + C_vwᵀ w_v]_a,
//!                                  P_b = P_w − M_w T η̈ − C_w T η̇ − K_w T η         (Eq. 12)
//! y = L⁻¹ P R_v,   r = R_b − Φ_aᵀ (Fᵀ y)_a,   (D_b + Φ_aᵀ E_aa Φ_a) ξ = r,
//! x_v = Pᵀ L⁻ᵀ (y − F_a Φ_a ξ)        (P S_vv Pᵀ = L Lᵀ, F = L⁻¹ P A: x_v = S_vv⁻¹ (R_v − A_a Φ_a ξ))
//! ```
//!
//! The modal system is solved by the Woodbury identity on the p = 2·(wheelsets on the bridge)
//! contact rows (p = 1· for a track on one rail line, whose θx rows vanish), with `E_aa⁻¹`
//! cached while the set of wheelsets on the bridge is unchanged:
//! `g = D_b⁻¹ r`, `Z = E_aa⁻¹ + Φ_a D_b⁻¹ Φ_aᵀ`, `λ = Z⁻¹ Φ_a g`, `ξ = g − D_b⁻¹ Φ_aᵀ λ`,
//! `Φ_a ξ = E_aa⁻¹ λ`. Cost per step O(p² n_m + p³) plus the sparse vehicle products, the
//! vehicle solve and F's entries in the contact rows; nothing is allocated except when the set
//! of wheelsets on the bridge changes.
//!
//! The vehicle state is kept in the operators' hinge coordinates q (x_v = T q, see
//! [`super::hinge_coordinates`]); [`VbiStepper::vehicle_state`] returns x_v.

use std::sync::Arc;

use nalgebra::{DMatrix, DVector};

use super::kernels;
use super::newmark::NewmarkConstants;
use super::operators::CoupledOperators;
use super::rail_table::{bounce_row, wheelset_rows, RailPairTable, RailTable};
use super::vbi_train::VbiTrain;
use crate::error::{Error, Result};
use crate::irregularity::{IrregularityProfile, ProfileMetadata};
use crate::modal::RailLine;

/// Where the train is and how it runs: the inputs of a stepper besides the operators.
#[derive(Debug, Clone, Copy)]
pub struct RunGeometry<'a> {
    /// Rail line of the right rail (r₁, y = −b₁) and of the left rail (r₂, y = +b₁).
    pub right: &'a RailLine,
    pub left: &'a RailLine,
    /// Start and end of the bridge rails [m] (union of both lines).
    pub extent: (f64, f64),
    /// Position of the train's front reference point at t = 0 [m].
    pub front_at_start: f64,
    /// Speed [m/s].
    pub speed: f64,
    /// Half the distance between the wheel–rail contact points, l_v/2 [m].
    pub half_gauge: f64,
}

/// Wheelsets `first..last` are on the bridge: xa <= front − d_k <= xb (distances ascending).
#[inline]
pub(super) fn wheelsets_on(distances: &[f64], front: f64, (xa, xb): (f64, f64)) -> (usize, usize) {
    let first = distances.partition_point(|&d| d < front - xb);
    let last = distances.partition_point(|&d| d <= front - xa);
    (first, last)
}

/// [`wheelsets_on`] found by moving the bounds of the previous step's `(first, last)`: the
/// same result (the distances ascend), in a few comparisons when the train has moved a
/// fraction of an axle spacing.
#[inline]
pub(super) fn wheelsets_on_from(
    distances: &[f64],
    front: f64,
    (xa, xb): (f64, f64),
    (first, last): (usize, usize),
) -> (usize, usize) {
    // first = #{d < front − xb}, last = #{d ≤ front − xa}.
    let count = |mut k: usize, below: &dyn Fn(f64) -> bool| {
        while k < distances.len() && below(distances[k]) {
            k += 1;
        }
        while k > 0 && !below(distances[k - 1]) {
            k -= 1;
        }
        k
    };
    let (lo, hi) = (front - xb, front - xa);
    (count(first, &|d| d < lo), count(last, &|d| d <= hi))
}

/// The x_w DOFs of the contact rows of wheelsets `first..last`, in contact order: z and θx of
/// each, or z only on a track whose two rails are one rail line.
pub(super) fn contact_dofs(
    wheelset_dofs: &[[usize; 2]],
    first: usize,
    last: usize,
    single_rail: bool,
    out: &mut Vec<usize>,
) {
    out.clear();
    for dofs in &wheelset_dofs[first..last] {
        if single_rail {
            out.push(dofs[0]);
        } else {
            out.extend_from_slice(dofs);
        }
    }
}

/// T η, T η̇, T η̈ of wheelset `k` at x (step `n`, for the error): `[z, θx]` of each, with
/// η̇ = v η′, η̈ = v² η″ (seed 002 Eq. 6, the convective terms only).
#[inline]
pub(super) fn wheelset_irregularity(
    profile: &IrregularityProfile,
    x: f64,
    speed: f64,
    inv_lv: f64,
    k: usize,
    n: usize,
) -> Result<[[f64; 2]; 3]> {
    let s = profile.wheelset(x).map_err(|e| {
        Error::invalid(
            format!("irregularity at wheelset {k} (step {n})"),
            x,
            e.to_string(),
        )
    })?;
    let (r, l, v) = (s.right, s.left, speed);
    let pairs = [
        (r.value, l.value),
        (v * r.slope, v * l.slope),
        (v * v * r.curvature, v * v * l.curvature),
    ];
    Ok(pairs.map(|(er, el)| [0.5 * (er + el), (el - er) * inv_lv]))
}

/// `(u, w)` of every coordinate ([`NewmarkConstants::history`]), as one loop over zipped
/// slices (no bounds checks: the loop vectorises).
#[inline(always)]
fn history(nk: NewmarkConstants, x: &[f64], v: &[f64], a: &[f64], u: &mut [f64], w: &mut [f64]) {
    let state = x.iter().zip(v).zip(a);
    for ((ui, wi), ((&y, &yd), &ydd)) in u.iter_mut().zip(w.iter_mut()).zip(state) {
        (*ui, *wi) = nk.history(y, yd, ydd);
    }
}

/// The state at t_{n+1} from `y_new` and the state at t_n ([`NewmarkConstants::update`]),
/// then the `(u, w)` of the new state for the next step ([`history`]): one pass.
#[inline(always)]
fn update_with_history(
    nk: NewmarkConstants,
    y_new: &[f64],
    [y, v, a]: [&mut [f64]; 3],
    [u, w]: [&mut [f64]; 2],
) {
    let state = y.iter_mut().zip(v.iter_mut()).zip(a.iter_mut());
    let terms = u.iter_mut().zip(w.iter_mut());
    for ((&yn, ((yi, vi), ai)), (ui, wi)) in y_new.iter().zip(state).zip(terms) {
        let (vn, an) = nk.update(yn, *yi, *vi, *ai);
        (*yi, *vi, *ai) = (yn, vn, an);
        (*ui, *wi) = nk.history(yn, vn, an);
    }
}

/// P_b of Eq. 12 for x_w DOF `d`: its gravity load, less the irregularity terms
/// [K_w C_w M_w] [T η; T η̇; T η̈] on irregular track (`eta`).
#[inline(always)]
fn gravity_load(ops: &CoupledOperators, eta: Option<&[f64]>, d: usize) -> f64 {
    let pb = ops.vehicle.gravity_w[d];
    match eta {
        Some(eta) => pb - ops.vehicle.wheelset.row_dot(d, eta),
        None => pb,
    }
}

/// The state of a coupled run and the work buffers of its step.
pub struct VbiStepper<'a> {
    ops: &'a CoupledOperators,
    geo: RunGeometry<'a>,
    profile: &'a IrregularityProfile,
    irregular: bool,
    /// Both rails are one rail line: the θx rows of Φ vanish (Eq. 6 with z_r1 = z_r2), so
    /// only the z DOFs of the wheelsets couple to the bridge.
    single_rail: bool,
    /// Axle distances behind the front, and the x_w DOFs (z, θx) of each wheelset.
    distances: Vec<f64>,
    wheelset_dofs: Vec<[usize; 2]>,
    step: usize,
    /// Vehicle state [q; q̇; q̈] (3 n_v) at the current step, in the operators' coordinates
    /// (x_v = T q) and each third in the elimination order of S_vv: `veh[rank[i]]` = q_i
    /// ([`CoupledOperators::elimination_rank`]), so the vehicle solve needs no permutation.
    veh: Vec<f64>,
    /// [q; q̇; q̈] in DOF order, and [x_v; ẋ_v; ẍ_v] (hinged trains only), converted for
    /// [`VbiStepper::vehicle_state`].
    hinge: Vec<f64>,
    seed: Vec<f64>,
    /// Modal state ξ, ξ̇, ξ̈ at the current step.
    pub(super) xi: Vec<f64>,
    pub(super) vi: Vec<f64>,
    pub(super) ai: Vec<f64>,
    /// [T η; T η̇; T η̈] over x_w (3 n_w) at the current step.
    pub(super) eta: Vec<f64>,
    // wheelsets on the bridge
    active: (usize, usize),
    dofs: Vec<usize>,
    e_inv: Arc<DMatrix<f64>>,
    /// The lower triangle of E_aa⁻¹ laid out as Z (row stride `kernels::padded_stride(p + 1)`,
    /// zeros after the diagonal), the addend of the Gram kernel.
    e_inv_rows: Vec<f64>,
    /// The Woodbury matrix Z (lower triangle, row stride `kernels::padded_stride(p + 1)`) and
    /// Φ_a g as row p, then its Cholesky factor and L⁻¹ Φ_a g; and 1/L_kk.
    z_buf: Vec<f64>,
    inv_diag: Vec<f64>,
    /// [Φ_a ξ; Φ_a ξ̇; Φ_a ξ̈] (3 p) at the current step, for the wheel forces.
    phi_state: Vec<f64>,
    /// The wheel-force terms of the wheelsets on the bridge, (x_w DOF, index in phi_state,
    /// entry of [K_w C_w M_w]): the columns of the contact DOFs listed once per set.
    force_terms: Vec<(u32, u32, f64)>,
    /// Wheelset k's forces are at k (bounce) and n_ws + k (roll) of the force vector (whose
    /// order is the operators' `force_rank`).
    paired_dofs: bool,
    /// Φ_a rows as columns (n_m × p, column-major), and the same scaled by D_b⁻¹.
    phi: Vec<f64>,
    phi_scaled: Vec<f64>,
    /// Nodal shapes of the right and left rail lines, and the segment of each wheelset on them.
    right: RailTable,
    left: RailTable,
    /// The half-sum and difference of the two rails when they share their nodes.
    pair: Option<RailPairTable>,
    cursors: Vec<[usize; 2]>,
    // work vectors
    /// [u_v; w_v] (2 n_v).
    uw_v: Vec<f64>,
    u_b: Vec<f64>,
    w_b: Vec<f64>,
    /// [φu; φw] = Φ_a [u_b, w_b] (p each, φw from index p).
    phi_uw: Vec<f64>,
    /// L⁻¹ P R_v, then L⁻¹ P (R_v − A_a Φ_a ξ) (the vehicle solve's two halves).
    y_v: Vec<f64>,
    b: Vec<f64>,
    r_b: Vec<f64>,
    lambda: Vec<f64>,
    s: Vec<f64>,
    /// The sparse blocks the contact rows take, restricted to the wheelsets on the bridge and
    /// listed by `set_active` in the order of their stored entries (the sums and scatters
    /// are those of the full rows less products with zero):
    /// [M_w C_w] of contact row r as `(index in phi_uw, entry)`, rows split at `history_span`;
    history_terms: Vec<(u32, f64)>,
    history_span: Vec<u32>,
    /// C_vwᵀ w_v and Fᵀ y of contact row r as `(index in w_v or y, entry)`, the rows of
    /// `damping_vw_t` and `coupling_forward` split at `dot_span[r]` = [damping, forward].
    dot_terms: Vec<(u32, f64)>,
    dot_span: Vec<[u32; 2]>,
    /// C_vw φw into P R_v and −A Φ_a ξ into L⁻¹ P R_v (F's rows) as `(target, contact row,
    /// entry)`, targets in elimination order.
    damping_terms: Vec<(u32, u32, f64)>,
    forward_terms: Vec<(u32, u32, f64)>,
    xi_new: Vec<f64>,
    force: Vec<f64>,
}

impl<'a> VbiStepper<'a> {
    /// The state at t = 0: the vehicle in static equilibrium on rigid track including the
    /// irregularity at its initial position (K_v x_v = P_v − K_vw T η), at rest; the bridge
    /// at rest and undeformed; accelerations from the equations of motion at t = 0.
    ///
    /// # Errors
    /// `InvalidParameter` if the irregularity profile does not cover a wheelset position, or
    /// a matrix that must be positive definite is not.
    pub fn new(
        ops: &'a CoupledOperators,
        train: &VbiTrain,
        geo: RunGeometry<'a>,
        profile: &'a IrregularityProfile,
    ) -> Result<Self> {
        let (n_v, n_w, n_m) = (ops.n_v, ops.n_w, ops.n_m);
        let map = train.dof_map();
        let zeros = |n: usize| vec![0.0; n];
        let mut st = VbiStepper {
            ops,
            geo,
            profile,
            irregular: !matches!(profile.metadata(), ProfileMetadata::Zero),
            single_rail: std::ptr::eq(geo.right, geo.left),
            distances: train.axle_distances_from_front(),
            wheelset_dofs: map
                .wheelsets
                .iter()
                .map(|w| [w.bounce_dof, w.roll_dof])
                .collect(),
            step: 0,
            veh: zeros(3 * n_v),
            hinge: zeros(3 * n_v),
            seed: zeros(if ops.vehicle.coords.is_identity() {
                0
            } else {
                3 * n_v
            }),
            xi: zeros(n_m),
            vi: zeros(n_m),
            ai: zeros(n_m),
            eta: zeros(3 * n_w),
            active: (0, 0),
            dofs: Vec::with_capacity(n_w),
            e_inv: Arc::new(DMatrix::zeros(0, 0)),
            e_inv_rows: zeros(n_w * kernels::padded_stride(n_w + 1)),
            z_buf: zeros((n_w + 1) * kernels::padded_stride(n_w + 1)),
            inv_diag: zeros(n_w),
            phi_state: zeros(6 * n_w),
            force_terms: Vec::new(),
            paired_dofs: {
                let (rank, n_ws) = (&ops.vehicle.force_rank, map.wheelsets.len());
                map.wheelsets.iter().enumerate().all(|(k, w)| {
                    [rank[w.bounce_dof], rank[w.roll_dof]] == [k as u32, (n_ws + k) as u32]
                })
            },
            phi: zeros(n_m * n_w),
            phi_scaled: zeros(n_m * n_w),
            right: RailTable::new(geo.right),
            left: RailTable::new(geo.left),
            pair: RailPairTable::new(&RailTable::new(geo.right), &RailTable::new(geo.left)),
            cursors: vec![[0, 0]; map.wheelsets.len()],
            uw_v: zeros(2 * n_v),
            u_b: zeros(n_m),
            w_b: zeros(n_m),
            phi_uw: zeros(2 * n_w),
            y_v: zeros(n_v),
            b: zeros(n_w),
            r_b: zeros(n_m),
            lambda: zeros(n_w),
            // p entries, then scratch of the Cholesky kernel (2 (p + 4) values, kept finite).
            s: zeros(2 * (n_w + 4)),
            history_terms: Vec::new(),
            history_span: vec![0],
            dot_terms: Vec::new(),
            dot_span: Vec::new(),
            damping_terms: Vec::new(),
            forward_terms: Vec::new(),
            xi_new: zeros(n_m),
            force: zeros(n_w),
        };
        st.locate(0)?;
        st.initial_state(train)
    }

    fn initial_state(mut self, train: &VbiTrain) -> Result<Self> {
        let ops = self.ops;
        let (n_v, n_w, n_m) = (ops.n_v, ops.n_w, ops.n_m);
        // Static equilibrium on rigid track with the irregularity, in the seed's DOFs:
        // K_v x_v = P_v − K_vw T η; then M_v ẍ_v = P_t − K_v x_v (ẋ_v = 0, ξ = ξ̇ = 0), where
        // the −C_vw T η̇ term of Eq. 11 remains. The state is kept in q = T⁻¹ x_v.
        let m = train.matrices();
        let eta = DVector::from_column_slice(&self.eta[..n_w]);
        let eta_dot = DVector::from_column_slice(&self.eta[n_w..2 * n_w]);
        let rhs = &m.gravity_v - &m.stiffness_vw * &eta;
        // (K_v and M_v factored once per train and step, with the vehicle blocks.)
        let x0 = ops.vehicle.stiffness_v_factor.solve(&rhs);
        let f = rhs - &m.damping_vw * &eta_dot - &m.stiffness_v * &x0;
        let a0 = ops.vehicle.mass_v_factor.solve(&f);
        let rank = &ops.vehicle.elimination_rank;
        for (k, x) in [(0, &x0), (2, &a0)] {
            let q = &mut self.hinge[k * n_v..(k + 1) * n_v];
            ops.vehicle.coords.to_hinge(x.as_slice(), q);
            for (i, &qi) in q.iter().enumerate() {
                self.veh[k * n_v + rank[i] as usize] = qi;
            }
        }
        // (I + Φ_aᵀ M_w Φ_a) ξ̈ = Φ_aᵀ [P_b − K_vwᵀ x_v]_a (ξ = ξ̇ = 0, ẋ_v = 0).
        let p = self.dofs.len();
        if p > 0 {
            let mut rhs_b = DVector::zeros(n_m);
            let mut mass = DMatrix::identity(n_m, n_m);
            for r in 0..p {
                let d = self.dofs[r];
                let pb = self.wheelset_gravity_load(d)
                    - ops
                        .vehicle
                        .vehicle_on_wheelsets_eliminated
                        .row_dot(d, &self.veh[..2 * n_v]);
                let col_r = &self.phi[r * n_m..(r + 1) * n_m];
                for j in 0..n_m {
                    rhs_b[j] += pb * col_r[j];
                }
                for s in 0..p {
                    let mw = ops.vehicle.wheelset.entry(d, 2 * n_w + self.dofs[s]);
                    if mw != 0.0 {
                        let col_s = &self.phi[s * n_m..(s + 1) * n_m];
                        for i in 0..n_m {
                            for j in 0..n_m {
                                mass[(i, j)] += col_r[i] * mw * col_s[j];
                            }
                        }
                    }
                }
            }
            let ai = mass
                .cholesky()
                .ok_or_else(|| Error::invalid("bridge", "I + Φᵀ M_w Φ", "not positive definite"))?
                .solve(&rhs_b);
            self.ai.copy_from_slice(ai.as_slice());
        }
        let (state, p) = (&mut self.phi_state, self.dofs.len());
        for (k, q) in [&self.xi, &self.vi, &self.ai].into_iter().enumerate() {
            kernels::project(&self.phi, n_m, p, q, &mut state[k * p..(k + 1) * p]);
        }
        self.check_finite()?;
        self.fill_history();
        Ok(self)
    }

    /// The Newmark history terms of the current state: [u_v; w_v] and u_b, w_b.
    fn fill_history(&mut self) {
        let (nk, n_v) = (self.ops.newmark, self.ops.n_v);
        let (x, rest) = self.veh.split_at(n_v);
        let (v, a) = rest.split_at(n_v);
        let (u, w) = self.uw_v.split_at_mut(n_v);
        history(nk, x, v, a, u, w);
        history(
            nk,
            &self.xi,
            &self.vi,
            &self.ai,
            &mut self.u_b,
            &mut self.w_b,
        );
    }

    /// P_b of Eq. 12 for x_w DOF `d` at the current step.
    #[inline]
    fn wheelset_gravity_load(&self, d: usize) -> f64 {
        gravity_load(self.ops, self.irregular.then_some(&self.eta[..]), d)
    }

    /// Position of the train's front at step `n` [m].
    #[inline]
    pub fn front_position(&self, n: usize) -> f64 {
        self.geo.front_at_start + self.geo.speed * (n as f64 * self.ops.newmark.h)
    }

    /// Sets Φ_a, the active set and T η, T η̇, T η̈ for step `n`.
    #[inline(always)]
    fn locate(&mut self, n: usize) -> Result<()> {
        let front = self.front_position(n);
        let (first, last) = wheelsets_on_from(&self.distances, front, self.geo.extent, self.active);
        if (first, last) != self.active {
            self.set_active(first, last)?;
        }
        let n_m = self.ops.n_m;
        let inv_lv = 0.5 / self.geo.half_gauge;
        for (i, k) in (first..last).enumerate() {
            let x = front - self.distances[k];
            let [cr, cl] = &mut self.cursors[k];
            if self.single_rail {
                let at = self.right.locate(x, cr);
                let span = i * n_m..(i + 1) * n_m;
                bounce_row(
                    &self.right,
                    at,
                    &self.ops.d_b_inv,
                    &mut self.phi[span.clone()],
                    &mut self.phi_scaled[span],
                );
                continue;
            }
            let span = 2 * i * n_m..2 * (i + 1) * n_m;
            if let Some(pair) = &self.pair {
                let at = self.right.locate(x, cr);
                pair.rows(
                    at,
                    inv_lv,
                    &self.ops.d_b_inv,
                    &mut self.phi[span.clone()],
                    &mut self.phi_scaled[span],
                );
                continue;
            }
            let (at_right, at_left) = (self.right.locate(x, cr), self.left.locate(x, cl));
            wheelset_rows(
                &self.right,
                at_right,
                &self.left,
                at_left,
                inv_lv,
                &self.ops.d_b_inv,
                &mut self.phi[span.clone()],
                &mut self.phi_scaled[span],
            );
        }
        if self.irregular {
            let n_w = self.ops.n_w;
            for (k, &[dz, dr]) in self.wheelset_dofs.iter().enumerate() {
                let x = front - self.distances[k];
                let t_eta = wheelset_irregularity(self.profile, x, self.geo.speed, inv_lv, k, n)?;
                for (order, [ez, er]) in t_eta.into_iter().enumerate() {
                    self.eta[order * n_w + dz] = ez;
                    self.eta[order * n_w + dr] = er;
                }
            }
        }
        Ok(())
    }

    /// New set of wheelsets on the bridge: their x_w DOFs and the cached E_aa⁻¹.
    fn set_active(&mut self, first: usize, last: usize) -> Result<()> {
        self.active = (first, last);
        contact_dofs(
            &self.wheelset_dofs,
            first,
            last,
            self.single_rail,
            &mut self.dofs,
        );
        self.e_inv = self.ops.vehicle.e_inverse_shared(&self.dofs)?;
        let (n_w, p) = (self.ops.n_w, self.dofs.len());
        let ps = kernels::padded_stride(p + 1);
        for (r, row) in self.e_inv_rows[..p * ps].chunks_exact_mut(ps).enumerate() {
            for (s, e) in row.iter_mut().enumerate() {
                *e = if s <= r { self.e_inv[(r, s)] } else { 0.0 };
            }
        }
        let contact_row = |dofs: &[usize], dof: usize| dofs.iter().position(|&d| d == dof);
        self.history_terms.clear();
        self.history_span.clear();
        self.history_span.push(0);
        for &d in &self.dofs {
            // Columns of [M_w C_w]: DOF c of the φu block, or DOF c − n_w of the φw block.
            for (c, v) in self.ops.vehicle.history_w.row_entries(d) {
                let (dof, base) = if c < n_w { (c, 0) } else { (c - n_w, p) };
                if let Some(r) = contact_row(&self.dofs, dof) {
                    self.history_terms.push(((base + r) as u32, v));
                }
            }
            self.history_span.push(self.history_terms.len() as u32);
        }
        // C_vw and F of the contact rows, once for the dot products of b (row r's damping
        // entries then its F entries, split at dot_span[r]) and once as the scatters into
        // P R_v (targets in elimination order) and into L⁻¹ P R_v.
        self.dot_terms.clear();
        self.dot_span.clear();
        self.damping_terms.clear();
        self.forward_terms.clear();
        let rank = &self.ops.vehicle.elimination_rank;
        for (r, &d) in self.dofs.iter().enumerate() {
            for (j, v) in self.ops.vehicle.damping_vw_t.row_entries(d) {
                self.dot_terms.push((rank[j], v));
                self.damping_terms.push((rank[j], r as u32, v));
            }
            let damping_end = self.dot_terms.len() as u32;
            for (j, v) in self.ops.vehicle.coupling_forward.row_entries(d) {
                self.dot_terms.push((j as u32, v));
                self.forward_terms.push((j as u32, r as u32, v));
            }
            self.dot_span
                .push([damping_end, self.dot_terms.len() as u32]);
        }
        self.force_terms.clear();
        let rank = &self.ops.vehicle.force_rank;
        for order in 0..3 {
            for (r, &d) in self.dofs.iter().enumerate() {
                let column = self
                    .ops
                    .vehicle
                    .wheelset_columns
                    .row_entries(order * n_w + d);
                let src = (order * p + r) as u32;
                self.force_terms
                    .extend(column.map(|(j, v)| (rank[j], src, v)));
            }
        }
        Ok(())
    }

    /// Advances the state from step n to n + 1.
    ///
    /// # Errors
    /// `NonFinite` if the response stops being finite; `InvalidParameter` as for
    /// [`VbiStepper::new`].
    pub fn advance(&mut self) -> Result<()> {
        // The step compiled with AVX2 where the CPU has it (element-wise loops run four lanes
        // wide; no reassociation or FMA, so the numbers are the same either way).
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above).
            return unsafe { self.advance_avx2() };
        }
        self.advance_impl()
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn advance_avx2(&mut self) -> Result<()> {
        self.advance_impl()
    }

    #[inline(always)]
    fn advance_impl(&mut self) -> Result<()> {
        let n1 = self.step + 1;
        self.locate(n1)?;
        let ops = self.ops;
        let nk = ops.newmark;
        let (n_v, n_w, n_m) = (ops.n_v, ops.n_w, ops.n_m);
        let p = self.dofs.len();

        // (uw_v, u_b, w_b hold the Newmark history terms of the current state: see
        // `fill_history` and the end of this step.)
        let (phi_u, phi_w) = self.phi_uw[..2 * p].split_at_mut(p);
        kernels::project_pair(&self.phi, n_m, p, [&self.u_b, &self.w_b], [phi_u, phi_w]);

        // P R_v (Eq. 11 plus the Newmark history terms, rows in elimination order) and
        // y = L⁻¹ P R_v.
        if self.irregular {
            self.y_v.copy_from_slice(&ops.vehicle.gravity_v_eliminated);
            ops.vehicle
                .wheelsets_on_vehicle_eliminated
                .mul_add_transposed(-1.0, &self.eta[..2 * n_w], &mut self.y_v);
            ops.vehicle
                .history_v_eliminated
                .mul_add(1.0, &self.uw_v, &mut self.y_v);
        } else {
            // P_v + [M_v C_v][u_v; w_v] in one pass (the same sums as the copy and add).
            ops.vehicle.history_v_eliminated.mul_offset(
                &self.uw_v,
                &ops.vehicle.gravity_v_eliminated,
                &mut self.y_v,
            );
        }
        let phi_w = &self.phi_uw[p..2 * p];
        let y_v = &mut self.y_v[..n_v];
        for &(j, r, v) in &self.damping_terms {
            // SAFETY: set_active lists targets < n_v (ranks of vehicle DOFs) and contact
            // rows r < p (phi_w has p values).
            unsafe { *y_v.get_unchecked_mut(j as usize) += *phi_w.get_unchecked(r as usize) * v };
        }
        ops.vehicle.s_vv.forward_ordered(&mut self.y_v);

        // Contact-row loads b = [P_b + M_w φu + C_w φw + C_vwᵀ w_v − Aᵀ S_vv⁻¹ R_v]_a.
        // (Each sum as SparseRows::row_dot takes it: from 0, the stored entries in order.)
        let (w_v, y_v) = (&self.uw_v[n_v..2 * n_v], &self.y_v[..n_v]);
        // (Sliced to p rows up front: one bounds check per slice, none per row.)
        let (dofs, b) = (&self.dofs[..p], &mut self.b[..p]);
        let (history_span, dot_span) = (&self.history_span[..p + 1], &self.dot_span[..p]);
        let mut row_start = 0;
        for r in 0..p {
            let d = dofs[r];
            let span = history_span[r] as usize..history_span[r + 1] as usize;
            let mut history = 0.0;
            for &(src, v) in &self.history_terms[span] {
                // SAFETY: set_active lists sources < 2p (phi_uw has 2 n_w ≥ 2p values).
                history += v * unsafe { *self.phi_uw.get_unchecked(src as usize) };
            }
            let [damping_end, row_end] = dot_span[r].map(|e| e as usize);
            let (mut damping, mut forward) = (0.0, 0.0);
            // SAFETY: the indices are columns of damping_vw_t (n_v) and coupling_forward (n_v).
            for &(j, v) in &self.dot_terms[row_start..damping_end] {
                damping += v * unsafe { *w_v.get_unchecked(j as usize) };
            }
            for &(j, v) in &self.dot_terms[damping_end..row_end] {
                forward += v * unsafe { *y_v.get_unchecked(j as usize) };
            }
            row_start = row_end;
            let gravity = gravity_load(ops, self.irregular.then_some(&self.eta[..]), d);
            b[r] = gravity + history + damping - forward;
        }

        // r = u_b + C_b w_b + Φ_aᵀ b; g = D_b⁻¹ r, kept in xi_new (ξ = g − D_b⁻¹ Φ_aᵀ λ below,
        // after λ = Z⁻¹ Φ_a g has read it).
        let bridge_history = self.u_b.iter().zip(&ops.c_b).zip(&self.w_b);
        for (r, ((&u, &c), &w)) in self.r_b.iter_mut().zip(bridge_history) {
            *r = u + c * w;
        }
        kernels::combine(&self.phi, n_m, p, 1.0, &self.b, &mut self.r_b);
        for ((x, &r), &d) in self.xi_new.iter_mut().zip(&self.r_b).zip(&ops.d_b_inv) {
            *x = r * d;
        }

        if p > 0 {
            // Z = E_aa⁻¹ + Φ_a D_b⁻¹ Φ_aᵀ, λ = Z⁻¹ Φ_a g (Φ_a g as row p of Z, forward-solved
            // by the factorisation).
            let ps = kernels::padded_stride(p + 1);
            kernels::gram(
                &self.phi,
                &self.phi_scaled,
                n_m,
                p,
                &self.e_inv_rows,
                &mut self.z_buf,
                ps,
            );
            let rhs = &mut self.z_buf[p * ps..(p + 1) * ps];
            kernels::project(&self.phi, n_m, p, &self.xi_new, rhs);
            rhs[p..].fill(0.0);
            if !kernels::cholesky_with_rhs(&mut self.z_buf, p, ps, &mut self.inv_diag, &mut self.s)
            {
                return Err(Error::invalid(
                    format!("coupled system at step {n1}"),
                    "E_aa⁻¹ + Φ D_b⁻¹ Φᵀ",
                    "not positive definite",
                ));
            }
            self.lambda[..p].copy_from_slice(&self.z_buf[p * ps..p * ps + p]);
            kernels::cholesky_backward(&self.z_buf, &self.inv_diag, p, ps, &mut self.lambda);
            kernels::combine(
                &self.phi_scaled,
                n_m,
                p,
                -1.0,
                &self.lambda,
                &mut self.xi_new,
            );
            // Φ_a ξ = E_aa⁻¹ λ (E_aa⁻¹ symmetric: its columns are its rows).
            kernels::project(self.e_inv.as_slice(), p, p, &self.lambda, &mut self.s);
            // Φ_a ξ̈ = a0 Φ_a ξ − φu and Φ_a ξ̇ = a1 Φ_a ξ − φw (the Newmark relations with Φ at
            // t_{n+1}), for the wheel forces without projecting ξ̇, ξ̈ again.
            let (x, rest) = self.phi_state[..3 * p].split_at_mut(p);
            let (v, a) = rest.split_at_mut(p);
            let (phi_u, phi_w) = self.phi_uw[..2 * p].split_at(p);
            let phi_xi = &self.s[..p];
            for r in 0..p {
                let s = phi_xi[r];
                x[r] = s;
                v[r] = nk.a1 * s - phi_w[r];
                a[r] = nk.a0 * s - phi_u[r];
            }
        }

        // P x_v = L⁻ᵀ (y − F_a Φ_a ξ) (the state is kept in elimination order).
        let (y_v, s) = (&mut self.y_v[..n_v], &self.s[..p]);
        for &(j, r, v) in &self.forward_terms {
            // SAFETY: set_active lists F's columns j < n_v and contact rows r < p.
            unsafe { *y_v.get_unchecked_mut(j as usize) += -*s.get_unchecked(r as usize) * v };
        }
        ops.vehicle.s_vv.backward_ordered(&mut self.y_v);

        // The state at t_{n+1}, and its history terms for the next step.
        {
            let (x, rest) = self.veh.split_at_mut(n_v);
            let (v, a) = rest.split_at_mut(n_v);
            let (u, w) = self.uw_v.split_at_mut(n_v);
            update_with_history(nk, &self.y_v, [x, v, a], [u, w]);
        }
        let modal = [&mut self.xi[..], &mut self.vi[..], &mut self.ai[..]];
        update_with_history(nk, &self.xi_new, modal, [&mut self.u_b, &mut self.w_b]);
        self.step = n1;
        self.check_finite()
    }

    #[inline(always)]
    fn check_finite(&self) -> Result<()> {
        // A NaN or ∞ anywhere reaches ξ̈ and ẍ_v within the step; their sums show it.
        let n_v = self.ops.n_v;
        let sum = kernels::sum(&self.ai) + kernels::sum(&self.veh[2 * n_v..]);
        if sum.is_finite() {
            return Ok(());
        }
        let mode = self
            .xi
            .iter()
            .chain(&self.ai)
            .position(|v| !v.is_finite())
            .map_or(0, |i| i % self.ops.n_m);
        Err(Error::NonFinite {
            step: self.step,
            time: self.step as f64 * self.ops.newmark.h,
            mode,
        })
    }

    /// Current step index n (t = n·dt).
    pub fn step_index(&self) -> usize {
        self.step
    }

    /// Vehicle DOFs x_v, ẋ_v, ẍ_v (the seed's, [`VbiTrain::dof_map`]) at the current step.
    pub fn vehicle_state(&mut self) -> (&[f64], &[f64], &[f64]) {
        let n = self.ops.n_v;
        self.fill_hinge();
        let coords = &self.ops.vehicle.coords;
        let state = if coords.is_identity() {
            &self.hinge
        } else {
            for k in 0..3 {
                let span = k * n..(k + 1) * n;
                coords.to_seed(&self.hinge[span.clone()], &mut self.seed[span]);
            }
            &self.seed
        };
        (&state[..n], &state[n..2 * n], &state[2 * n..])
    }

    /// [q; q̇; q̈] in DOF order (3 n_v) at the current step.
    pub(super) fn hinge_state(&mut self) -> &[f64] {
        self.fill_hinge();
        &self.hinge
    }

    fn fill_hinge(&mut self) {
        let n = self.ops.n_v;
        for (q, state) in self.hinge.chunks_exact_mut(n).zip(self.veh.chunks_exact(n)) {
            for (qi, &k) in q.iter_mut().zip(&self.ops.vehicle.elimination_rank) {
                *qi = state[k as usize];
            }
        }
    }

    /// q̈ (x_v = T q, [`CoupledOperators::coordinates`]) at the current step, in the
    /// elimination order (q̈_i at `elimination_rank[i]`): for quantities that are expressions
    /// in the vehicle DOFs, mapped once instead of converted every step.
    pub fn hinge_acceleration(&self) -> &[f64] {
        &self.veh[2 * self.ops.n_v..]
    }

    /// Modal coordinates ξ, ξ̇, ξ̈ at the current step.
    pub fn modal_state(&self) -> (&[f64], &[f64], &[f64]) {
        (&self.xi, &self.vi, &self.ai)
    }

    /// Range of wheelset indices on the bridge at the current step.
    pub fn wheelsets_on_bridge(&self) -> std::ops::Range<usize> {
        self.active.0..self.active.1
    }

    /// Wheel–rail contact forces at the current step, from the wheelset equations (second row
    /// of seed 002 Eq. 5): F = M_w ẍ_w + C_w ẋ_w + K_w x_w + C_vwᵀ ẋ_v + K_vwᵀ x_v − P_w.
    /// Writes `(right, left)` wheel forces [N] (positive = the rail pushes the wheel up) per
    /// wheelset into `out[2k]`, `out[2k + 1]`.
    pub fn wheel_forces(&mut self, out: &mut [f64]) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above).
            return unsafe { self.wheel_forces_avx2(out) };
        }
        self.wheel_forces_impl(out)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn wheel_forces_avx2(&mut self, out: &mut [f64]) {
        self.wheel_forces_impl(out)
    }

    #[inline(always)]
    fn wheel_forces_impl(&mut self, out: &mut [f64]) {
        let ops = self.ops;
        let (n_v, n_w) = (ops.n_v, ops.n_w);
        // x_w = Φ_a ξ + T η: the vehicle and T η parts over every wheelset, then the Φ_a parts
        // column by column of the contact rows.
        // (The force vector in the order of the operators' `force_rank`.)
        ops.vehicle.force_vehicle_rows.mul_offset(
            &self.veh[..2 * n_v],
            &ops.vehicle.force_neg_gravity,
            &mut self.force,
        );
        if self.irregular {
            ops.vehicle
                .force_wheelset_rows
                .mul_add(1.0, &self.eta, &mut self.force);
        }
        let (force, phi_state) = (
            &mut self.force[..n_w],
            &self.phi_state[..3 * self.dofs.len()],
        );
        // The Φ_a parts, column by column of the contact rows (as listed by set_active).
        for &(j, src, v) in &self.force_terms {
            // SAFETY: set_active lists x_w DOFs j < n_w and sources < 3p.
            unsafe {
                *force.get_unchecked_mut(j as usize) += *phi_state.get_unchecked(src as usize) * v
            };
        }
        let lever = 0.5 / self.geo.half_gauge;
        let out = &mut out[..2 * self.wheelset_dofs.len()];
        if self.paired_dofs {
            // Bounce of wheelset k at k, its roll at n_ws + k.
            let (bounce, roll) = force.split_at(out.len() / 2);
            for (o, (&fz, &mx)) in out.chunks_exact_mut(2).zip(bounce.iter().zip(roll)) {
                (o[0], o[1]) = (0.5 * fz - mx * lever, 0.5 * fz + mx * lever);
            }
            return;
        }
        let rank = &ops.vehicle.force_rank;
        for (o, &[dz, dr]) in out.chunks_exact_mut(2).zip(&self.wheelset_dofs) {
            let (fz, mx) = (force[rank[dz] as usize], force[rank[dr] as usize]);
            (o[0], o[1]) = (0.5 * fz - mx * lever, 0.5 * fz + mx * lever);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Moving the previous bounds gives the binary search's set for fronts going forward,
    /// backward and jumping, on the node of a distance and with repeated distances.
    #[test]
    fn the_moved_bounds_equal_the_searched_set() {
        let distances = [0.0, 2.5, 2.5, 17.0, 19.5, 30.0, 30.0];
        let extent = (-1.0, 20.0);
        let mut fronts: Vec<f64> = (0..400).map(|i| -5.0 + 0.17 * i as f64).collect();
        fronts.extend([19.5, 21.0, 40.0, -3.0, 50.0, 12.0, 12.0, f64::NAN, 8.0]);
        fronts.extend((0..100).map(|i| 60.0 - 0.61 * i as f64));
        let mut set = (0, 0);
        for front in fronts {
            set = wheelsets_on_from(&distances, front, extent, set);
            assert_eq!(
                set,
                wheelsets_on(&distances, front, extent),
                "front {front}"
            );
        }
    }
}
