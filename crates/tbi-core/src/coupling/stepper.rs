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
//!
//! The stepper is written once over its value type (`RunValue`): `f64` for one run, or
//! `Lanes` for a batch of runs of one train side by side ([`LaneStepper`], a sweep), where
//! every pass over a sparse train matrix, the S_vv factor or a dense block of the Woodbury
//! solve serves all the runs in one SIMD instruction. Only positions differ between the runs
//! of a batch, and so Φ and the set of wheelsets on the bridge: each run keeps its own set,
//! contact terms and E_aa⁻¹, and the contact rows of a batch are padded to its largest count
//! p with zero rows of Φ and an identity block of E_aa⁻¹. Per lane every operation is that of
//! the run stepped alone, in the same order, and a padded row adds only exact zeros (its λ
//! is zero), so a lane's numbers equal its single run's bit for bit.
//!
//! A lane whose run has ended stops moving ([`LaneStepper::freeze`]: its Φ, irregularity and
//! set of wheelsets stay as they were) and its results are no longer read; a lane whose run
//! failed (non-finite state, a matrix that is not positive definite, an irregularity profile
//! too short) is frozen the same way and keeps its error ([`LaneStepper::lane_error`]). A
//! single run returns the error from [`VbiStepper::advance`] instead.

use std::sync::Arc;

use nalgebra::{DMatrix, DVector};

use super::kernels;
use super::newmark::NewmarkConstants;
use super::operators::CoupledOperators;
use super::passage::ContactKinematics;
use super::rail_table::{bounce_row, wheelset_rows, RailPairTable, RailTable};
use super::run_value::{Lanes, RunValue, LANES};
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
    /// Start and end of the bridge rails \[m\] (union of both lines).
    pub extent: (f64, f64),
    /// Position of the train's front reference point at t = 0 \[m\].
    pub front_at_start: f64,
    /// Speed [m/s].
    pub speed: f64,
    /// Half the distance between the wheel–rail contact points, l_v/2 \[m\].
    pub half_gauge: f64,
    /// How the wheels follow the deflected rail.
    pub kinematics: ContactKinematics,
}

/// Wheelsets `first..last` are on the bridge: xa <= front − d_k <= xb (distances ascending).
#[cfg(test)]
fn wheelsets_on(distances: &[f64], front: f64, (xa, xb): (f64, f64)) -> (usize, usize) {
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

/// [`NewmarkConstants::history`] of one value (per lane).
#[inline(always)]
fn history_of<V: RunValue>(nk: NewmarkConstants, y: V, v: V, a: V) -> (V, V) {
    V::newmark_history(&nk, y, v, a)
}

/// `(u, w)` of every coordinate ([`NewmarkConstants::history`]), as one loop over zipped
/// slices (no bounds checks: the loop vectorises).
#[inline(always)]
fn history<V: RunValue>(nk: NewmarkConstants, x: &[V], v: &[V], a: &[V], u: &mut [V], w: &mut [V]) {
    let state = x.iter().zip(v).zip(a);
    for ((ui, wi), ((&y, &yd), &ydd)) in u.iter_mut().zip(w.iter_mut()).zip(state) {
        (*ui, *wi) = history_of(nk, y, yd, ydd);
    }
}

/// The state at t_{n+1} from `y_new` and the state at t_n ([`NewmarkConstants::update`]),
/// then the `(u, w)` of the new state for the next step ([`history`]): one pass.
#[inline(always)]
fn update_with_history<V: RunValue>(
    nk: NewmarkConstants,
    y_new: &[V],
    [y, v, a]: [&mut [V]; 3],
    [u, w]: [&mut [V]; 2],
) {
    let state = y.iter_mut().zip(v.iter_mut()).zip(a.iter_mut());
    let terms = u.iter_mut().zip(w.iter_mut());
    for ((&yn, ((yi, vi), ai)), (ui, wi)) in y_new.iter().zip(state).zip(terms) {
        let (vn, an) = V::newmark_update(&nk, yn, *yi, *vi, *ai);
        (*yi, *vi, *ai) = (yn, vn, an);
        (*ui, *wi) = history_of(nk, yn, vn, an);
    }
}

/// P_b of Eq. 12 for x_w DOF `d` of lane `l`: its gravity load, less the irregularity terms
/// [K_w C_w M_w] [T η; T η̇; T η̈] on irregular track (`eta`).
#[inline(always)]
fn gravity_load<V: RunValue>(ops: &CoupledOperators, eta: Option<&[V]>, d: usize, l: usize) -> f64 {
    let pb = ops.vehicle.gravity_w[d];
    match eta {
        Some(eta) => pb - ops.vehicle.wheelset.row_dot_lane(d, eta, l),
        None => pb,
    }
}

/// One run of a lane batch: where the train is and what it runs on.
#[derive(Debug, Clone, Copy)]
pub struct LaneRun<'a> {
    pub geo: RunGeometry<'a>,
    pub profile: &'a IrregularityProfile,
}

/// Up to `LANES` coupled runs of one train stepped together, one per SIMD lane.
pub type LaneStepper<'a> = VbiStepper<'a, Lanes>;

/// What is a run's own in a batch: its position, its wheelsets on the bridge and the contact
/// terms listed for them.
struct Run<'a> {
    geo: RunGeometry<'a>,
    profile: &'a IrregularityProfile,
    irregular: bool,
    /// Exact contact kinematics: the convective bridge terms enter the contact rows.
    convective: bool,
    /// Position of the front at the current step [m].
    front: f64,
    /// The segment of each wheelset on the right and left rail tables.
    cursors: Vec<[usize; 2]>,
    /// Wheelsets `active.0..active.1` are on the bridge; their contact x_w DOFs and E_aa⁻¹.
    active: (usize, usize),
    dofs: Vec<usize>,
    e_inv: Arc<DMatrix<f64>>,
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
    /// The wheel-force terms, (force row, index in phi_state, entry of [K_w C_w M_w]): the
    /// columns of the contact DOFs listed once per set.
    force_terms: Vec<(u32, u32, f64)>,
    /// Not moving any more (ended or failed).
    frozen: bool,
    error: Option<Error>,
}

impl<'a> Run<'a> {
    fn new(geo: RunGeometry<'a>, profile: &'a IrregularityProfile, n_ws: usize) -> Self {
        let irregular = !matches!(profile.metadata(), ProfileMetadata::Zero);
        let convective = geo.kinematics == ContactKinematics::Exact;
        Run {
            geo,
            profile,
            irregular,
            convective,
            front: geo.front_at_start,
            cursors: vec![[0, 0]; n_ws],
            active: (0, 0),
            dofs: Vec::with_capacity(2 * n_ws),
            e_inv: Arc::new(DMatrix::zeros(0, 0)),
            history_terms: Vec::new(),
            history_span: vec![0],
            dot_terms: Vec::new(),
            dot_span: Vec::new(),
            damping_terms: Vec::new(),
            forward_terms: Vec::new(),
            force_terms: Vec::new(),
            frozen: false,
            error: None,
        }
    }
}

/// The state of `RunValue::WIDTH` coupled runs of one train and the work buffers of their
/// step: `VbiStepper<f64>` is one run, [`LaneStepper`] a batch.
pub struct VbiStepper<'a, V: RunValue = f64> {
    ops: &'a CoupledOperators,
    /// Both rails are one rail line: the θx rows of Φ vanish (Eq. 6 with z_r1 = z_r2), so
    /// only the z DOFs of the wheelsets couple to the bridge.
    single_rail: bool,
    /// Axle distances behind the front, and the x_w DOFs (z, θx) of each wheelset.
    distances: Vec<f64>,
    wheelset_dofs: Vec<[usize; 2]>,
    /// Wheelset k's forces are at k (bounce) and n_ws + k (roll) of the force vector (whose
    /// order is the operators' `force_rank`).
    paired_dofs: bool,
    /// Nodal shapes of the right and left rail lines.
    right: RailTable,
    left: RailTable,
    /// The half-sum and difference of the two rails when they share their nodes.
    pair: Option<RailPairTable>,
    runs: Vec<Run<'a>>,
    /// Some run is on an irregular track.
    irregular: bool,
    /// Some run has the exact contact kinematics.
    convective: bool,
    step: usize,
    /// Contact rows of the batch (the largest count over the runs), and whether a set of
    /// wheelsets has changed since the padded E_aa⁻¹ was written.
    p: usize,
    pad_stale: bool,
    /// Vehicle state [q; q̇; q̈] (3 n_v) at the current step, in the operators' coordinates
    /// (x_v = T q) and each third in the elimination order of S_vv: `veh[rank[i]]` = q_i
    /// ([`CoupledOperators::elimination_rank`]), so the vehicle solve needs no permutation.
    veh: Vec<V>,
    /// [q; q̇; q̈] in DOF order, and [x_v; ẋ_v; ẍ_v], converted for the accessors.
    hinge: Vec<V>,
    seed: Vec<V>,
    /// Modal state ξ, ξ̇, ξ̈ at the current step.
    xi: Vec<V>,
    vi: Vec<V>,
    ai: Vec<V>,
    /// [T η; T η̇; T η̈] over x_w (3 n_w) at the current step.
    eta: Vec<V>,
    /// The lower triangle of E_aa⁻¹ laid out as Z (row stride `kernels::padded_stride(p + 1)`,
    /// zeros after the diagonal; a lane's rows past its own count an identity block), the
    /// addend of the Gram kernel.
    e_inv_rows: Vec<V>,
    /// The Woodbury matrix Z (lower triangle, row stride `kernels::padded_stride(p + 1)`) and
    /// Φ_a g as row p, then its Cholesky factor and L⁻¹ Φ_a g; and 1/L_kk.
    z_buf: Vec<V>,
    inv_diag: Vec<V>,
    /// [Φ_a ξ; Φ_a ξ̇; Φ_a ξ̈] at the current step (contact row r of each at r, n_w + r,
    /// 2 n_w + r), for the wheel forces.
    phi_state: Vec<V>,
    /// Φ_a rows as columns (n_m × p, column-major; zero rows past a lane's own count), and the
    /// same scaled by D_b⁻¹.
    phi: Vec<V>,
    phi_scaled: Vec<V>,
    /// One contact slot's rows of every lane, before they are interleaved (batches only).
    row_scratch: Vec<f64>,
    /// One lane's λ and Φ_a ξ (batches only).
    lane_scratch: Vec<f64>,
    /// Each lane's Newmark predictor of ξ and ξ̇ at t_{n+1} (`[lane][ξ* | ξ̇*][mode]`).
    predictor: Vec<f64>,
    /// The convective terms of the contact rows at t_{n+1} (exact kinematics; zeros
    /// otherwise): 2 v Φ′ ξ* + v² Φ″ ξ* at r, v Φ′ ξ* at n_w + r (the layout of `phi_uw`).
    conv: Vec<V>,
    // work vectors
    /// [u_v; w_v] (2 n_v).
    uw_v: Vec<V>,
    u_b: Vec<V>,
    w_b: Vec<V>,
    /// [φu; φw] = Φ_a [u_b, w_b] (φu from 0, φw from n_w).
    phi_uw: Vec<V>,
    /// L⁻¹ P R_v, then L⁻¹ P (R_v − A_a Φ_a ξ) (the vehicle solve's two halves).
    y_v: Vec<V>,
    b: Vec<V>,
    r_b: Vec<V>,
    lambda: Vec<V>,
    s: Vec<V>,
    xi_new: Vec<V>,
    force: Vec<V>,
}

impl<'a> VbiStepper<'a, f64> {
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
        let mut st = Self::with_runs(ops, train, geo, vec![(geo, profile)]);
        st.locate(0, 0)?;
        st.pad_rows();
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
        let dofs = &self.runs[0].dofs;
        let p = dofs.len();
        if p > 0 {
            let mut rhs_b = DVector::zeros(n_m);
            let mut mass = DMatrix::identity(n_m, n_m);
            let irregular = self.runs[0].irregular.then_some(&self.eta[..]);
            for r in 0..p {
                let d = dofs[r];
                let pb = gravity_load(ops, irregular, d, 0)
                    - ops
                        .vehicle
                        .vehicle_on_wheelsets_eliminated
                        .row_dot(d, &self.veh[..2 * n_v]);
                let col_r = &self.phi[r * n_m..(r + 1) * n_m];
                for j in 0..n_m {
                    rhs_b[j] += pb * col_r[j];
                }
                for (s, &dof_s) in dofs[..p].iter().enumerate() {
                    let mw = ops.vehicle.wheelset.entry(d, 2 * n_w + dof_s);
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
        self.project_modal_state();
        self.check_finite()?;
        self.fill_history();
        Ok(self)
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

    /// Range of wheelset indices on the bridge at the current step.
    pub fn wheelsets_on_bridge(&self) -> std::ops::Range<usize> {
        let (first, last) = self.runs[0].active;
        first..last
    }

    /// Position of the train's front at step `n` \[m\].
    #[inline]
    pub fn front_position(&self, n: usize) -> f64 {
        self.runs[0].geo.front_at_start + self.runs[0].geo.speed * (n as f64 * self.ops.newmark.h)
    }
}

impl<'a> VbiStepper<'a, Lanes> {
    /// The runs at t = 0, each in the state [`VbiStepper::new`] gives it. `runs` has 1 to
    /// `LANES` entries on the same rails; missing lanes repeat the last run (their results
    /// are not meaningful). A run that cannot start is kept as a failed lane
    /// ([`LaneStepper::lane_error`]).
    ///
    /// # Errors
    /// `InvalidParameter` if `runs` is empty, too long or not on one pair of rails.
    pub fn batch(
        ops: &'a CoupledOperators,
        train: &VbiTrain,
        runs: &[LaneRun<'a>],
    ) -> Result<Self> {
        if runs.is_empty() || runs.len() > LANES {
            return Err(Error::invalid(
                "lane runs",
                runs.len(),
                format!("a lane batch holds 1 to {LANES} runs"),
            ));
        }
        let geo0 = runs[0].geo;
        if runs
            .iter()
            .any(|r| !std::ptr::eq(r.geo.right, geo0.right) || !std::ptr::eq(r.geo.left, geo0.left))
        {
            return Err(Error::invalid(
                "lane runs",
                runs.len(),
                "the runs of a lane batch must be on the same rails",
            ));
        }
        let lane_runs = (0..LANES)
            .map(|l| {
                let r = runs[l.min(runs.len() - 1)];
                (r.geo, r.profile)
            })
            .collect();
        let mut st = Self::with_runs(ops, train, geo0, lane_runs);
        for l in 0..LANES {
            let (geo, profile) = (st.runs[l].geo, st.runs[l].profile);
            match VbiStepper::<f64>::new(ops, train, geo, profile) {
                Ok(one) => {
                    for (mine, theirs) in [
                        (&mut st.veh, &one.veh),
                        (&mut st.xi, &one.xi),
                        (&mut st.vi, &one.vi),
                        (&mut st.ai, &one.ai),
                        (&mut st.eta, &one.eta),
                    ] {
                        for (d, v) in mine.iter_mut().zip(theirs) {
                            d[l] = *v;
                        }
                    }
                    if let Err(e) = st.locate(l, 0) {
                        st.fail(l, e)?;
                    }
                }
                Err(e) => st.fail(l, e)?,
            }
        }
        st.pad_rows();
        st.project_modal_state();
        st.fill_history();
        Ok(st)
    }

    /// The error that stopped lane `l`, if any.
    pub fn lane_error(&self, l: usize) -> Option<&Error> {
        self.runs[l].error.as_ref()
    }

    /// Stops moving lane `l` (its run has ended): from the next step on its state is not
    /// meaningful.
    pub fn freeze(&mut self, l: usize) {
        self.runs[l].frozen = true;
    }

    /// ẍ_v (the seed's DOFs) of every lane at the current step.
    pub fn vehicle_acceleration(&mut self) -> &[Lanes] {
        let n = self.ops.n_v;
        self.fill_hinge();
        self.ops
            .vehicle
            .coords
            .to_seed_lanes(&self.hinge[2 * n..], &mut self.seed[..n]);
        &self.seed[..n]
    }
}

impl<'a, V: RunValue> VbiStepper<'a, V> {
    /// The buffers of a stepper over `runs` (WIDTH of them, on the rails of `geo`), at rest.
    fn with_runs(
        ops: &'a CoupledOperators,
        train: &VbiTrain,
        geo: RunGeometry<'a>,
        runs: Vec<(RunGeometry<'a>, &'a IrregularityProfile)>,
    ) -> Self {
        assert_eq!(runs.len(), V::WIDTH, "one run per lane");
        let (n_v, n_w, n_m) = (ops.n_v, ops.n_w, ops.n_m);
        let map = train.dof_map();
        let n_ws = map.wheelsets.len();
        let zeros = |n: usize| vec![V::ZERO; n];
        let batch = |n: usize| if V::WIDTH > 1 { n } else { 0 };
        let runs: Vec<Run<'a>> = runs
            .into_iter()
            .map(|(geo, profile)| Run::new(geo, profile, n_ws))
            .collect();
        VbiStepper {
            ops,
            single_rail: std::ptr::eq(geo.right, geo.left),
            distances: train.axle_distances_from_front(),
            wheelset_dofs: map
                .wheelsets
                .iter()
                .map(|w| [w.bounce_dof, w.roll_dof])
                .collect(),
            paired_dofs: {
                let rank = &ops.vehicle.force_rank;
                map.wheelsets.iter().enumerate().all(|(k, w)| {
                    [rank[w.bounce_dof], rank[w.roll_dof]] == [k as u32, (n_ws + k) as u32]
                })
            },
            right: RailTable::new(geo.right),
            left: RailTable::new(geo.left),
            pair: RailPairTable::new(&RailTable::new(geo.right), &RailTable::new(geo.left)),
            irregular: runs.iter().any(|r| r.irregular),
            convective: runs.iter().any(|r| r.convective),
            runs,
            step: 0,
            p: 0,
            pad_stale: true,
            veh: zeros(3 * n_v),
            hinge: zeros(3 * n_v),
            seed: zeros(3 * n_v),
            xi: zeros(n_m),
            vi: zeros(n_m),
            ai: zeros(n_m),
            eta: zeros(3 * n_w),
            e_inv_rows: zeros(n_w * kernels::padded_stride(n_w + 1)),
            z_buf: zeros((n_w + 1) * kernels::padded_stride(n_w + 1)),
            inv_diag: zeros(n_w),
            phi_state: zeros(3 * n_w),
            phi: zeros(n_m * n_w),
            phi_scaled: zeros(n_m * n_w),
            row_scratch: vec![0.0; batch(4 * V::WIDTH * n_m)],
            lane_scratch: vec![0.0; batch(2 * n_w)],
            predictor: vec![0.0; 2 * n_m * V::WIDTH],
            conv: zeros(2 * n_w),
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
            xi_new: zeros(n_m),
            force: zeros(n_w),
        }
    }

    /// Run `l` failed with `e`: a single run returns it, a batch keeps it and freezes the lane.
    #[inline(always)]
    fn fail(&mut self, l: usize, e: Error) -> Result<()> {
        if V::WIDTH == 1 {
            return Err(e);
        }
        let run = &mut self.runs[l];
        if run.error.is_none() {
            run.error = Some(e);
        }
        run.frozen = true;
        Ok(())
    }

    /// [Φ_a ξ; Φ_a ξ̇; Φ_a ξ̈] of the current state.
    fn project_modal_state(&mut self) {
        let (n_m, n_w, p) = (self.ops.n_m, self.ops.n_w, self.p);
        for (k, q) in [&self.xi, &self.vi, &self.ai].into_iter().enumerate() {
            V::project(
                &self.phi,
                n_m,
                p,
                q,
                &mut self.phi_state[k * n_w..k * n_w + p],
            );
        }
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

    /// Run `l` at step `n` (unless it is frozen): its front, its set of wheelsets on the
    /// bridge and its T η, T η̇, T η̈.
    #[inline(always)]
    fn locate(&mut self, l: usize, n: usize) -> Result<()> {
        let run = &mut self.runs[l];
        if run.frozen {
            return Ok(());
        }
        let front = run.geo.front_at_start + run.geo.speed * (n as f64 * self.ops.newmark.h);
        run.front = front;
        let (first, last) = wheelsets_on_from(&self.distances, front, run.geo.extent, run.active);
        if (first, last) != run.active {
            self.set_active(l, first, last)?;
        }
        let run = &self.runs[l];
        if run.irregular {
            let (n_w, inv_lv) = (self.ops.n_w, 0.5 / run.geo.half_gauge);
            for (k, &[dz, dr]) in self.wheelset_dofs.iter().enumerate() {
                let x = front - self.distances[k];
                let t_eta = wheelset_irregularity(run.profile, x, run.geo.speed, inv_lv, k, n)?;
                for (order, [ez, er]) in t_eta.into_iter().enumerate() {
                    *self.eta[order * n_w + dz].lane_mut(l) = ez;
                    *self.eta[order * n_w + dr].lane_mut(l) = er;
                }
            }
        }
        Ok(())
    }

    /// New set of wheelsets on the bridge for run `l`: its x_w DOFs, the cached E_aa⁻¹ and
    /// the contact terms.
    fn set_active(&mut self, l: usize, first: usize, last: usize) -> Result<()> {
        let ops = self.ops;
        let n_w = ops.n_w;
        let run = &mut self.runs[l];
        run.active = (first, last);
        contact_dofs(
            &self.wheelset_dofs,
            first,
            last,
            self.single_rail,
            &mut run.dofs,
        );
        run.e_inv = ops.vehicle.e_inverse_shared(&run.dofs)?;
        self.pad_stale = true;
        let contact_row = |dofs: &[usize], dof: usize| dofs.iter().position(|&d| d == dof);
        run.history_terms.clear();
        run.history_span.clear();
        run.history_span.push(0);
        for &d in &run.dofs {
            // Columns of [M_w C_w]: DOF c of the φu block, or DOF c − n_w of the φw block.
            for (c, v) in ops.vehicle.history_w.row_entries(d) {
                let (dof, base) = if c < n_w { (c, 0) } else { (c - n_w, n_w) };
                if let Some(r) = contact_row(&run.dofs, dof) {
                    run.history_terms.push(((base + r) as u32, v));
                }
            }
            run.history_span.push(run.history_terms.len() as u32);
        }
        // C_vw and F of the contact rows, once for the dot products of b (row r's damping
        // entries then its F entries, split at dot_span[r]) and once as the scatters into
        // P R_v (targets in elimination order) and into L⁻¹ P R_v.
        run.dot_terms.clear();
        run.dot_span.clear();
        run.damping_terms.clear();
        run.forward_terms.clear();
        let rank = &ops.vehicle.elimination_rank;
        for (r, &d) in run.dofs.iter().enumerate() {
            for (j, v) in ops.vehicle.damping_vw_t.row_entries(d) {
                run.dot_terms.push((rank[j], v));
                run.damping_terms.push((rank[j], r as u32, v));
            }
            let damping_end = run.dot_terms.len() as u32;
            for (j, v) in ops.vehicle.coupling_forward.row_entries(d) {
                run.dot_terms.push((j as u32, v));
                run.forward_terms.push((j as u32, r as u32, v));
            }
            run.dot_span.push([damping_end, run.dot_terms.len() as u32]);
        }
        run.force_terms.clear();
        let rank = &ops.vehicle.force_rank;
        for order in 0..3 {
            for (r, &d) in run.dofs.iter().enumerate() {
                let column = ops.vehicle.wheelset_columns.row_entries(order * n_w + d);
                let src = (order * n_w + r) as u32;
                run.force_terms
                    .extend(column.map(|(j, v)| (rank[j], src, v)));
            }
        }
        Ok(())
    }

    /// Writes Φ_a of every run (zero rows past a run's own count) and, when a set of
    /// wheelsets has changed, the batch's contact-row count p and the padded E_aa⁻¹.
    #[inline(always)]
    fn pad_rows(&mut self) {
        self.fill_phi();
        if !self.pad_stale {
            return;
        }
        self.pad_stale = false;
        let p = self.runs.iter().map(|r| r.dofs.len()).max().unwrap_or(0);
        self.p = p;
        let ps = kernels::padded_stride(p + 1);
        for (l, run) in self.runs.iter().enumerate() {
            let (pl, e) = (run.dofs.len(), &run.e_inv);
            for (r, row) in self.e_inv_rows[..p * ps].chunks_exact_mut(ps).enumerate() {
                for (s, v) in row.iter_mut().enumerate() {
                    *v.lane_mut(l) = if s > r {
                        0.0
                    } else if r < pl {
                        e[(r, s)]
                    } else if r == s {
                        1.0
                    } else {
                        0.0
                    };
                }
            }
        }
    }

    /// Φ_a and Φ_a D_b⁻¹ of every run at its front, one contact slot (a wheelset's z and θx
    /// rows, or its z row on one rail line) of all runs at a time; a run with fewer wheelsets
    /// on the bridge gets zero rows up to the batch's count.
    #[inline(always)]
    fn fill_phi(&mut self) {
        let n_m = self.ops.n_m;
        let slots = self
            .runs
            .iter()
            .map(|r| r.active.1 - r.active.0)
            .max()
            .unwrap_or(0);
        let per_slot = if self.single_rail { 1 } else { 2 };
        let d_inv = &self.ops.d_b_inv;
        if self.convective {
            self.fill_predictor();
        }
        let n_w = self.ops.n_w;
        for i in 0..slots {
            let span = per_slot * i * n_m..per_slot * (i + 1) * n_m;
            let (rows, scaled) = (&mut self.phi[span.clone()], &mut self.phi_scaled[span]);
            for (l, run) in self.runs.iter_mut().enumerate() {
                let (rows, scaled) = V::rows_of(rows, scaled, &mut self.row_scratch, l);
                let k = run.active.0 + i;
                if k >= run.active.1 {
                    rows.fill(0.0);
                    scaled.fill(0.0);
                    if run.convective {
                        for c in 0..per_slot {
                            *self.conv[per_slot * i + c].lane_mut(l) = 0.0;
                            *self.conv[n_w + per_slot * i + c].lane_mut(l) = 0.0;
                        }
                    }
                    continue;
                }
                let x = run.front - self.distances[k];
                let inv_lv = 0.5 / run.geo.half_gauge;
                let [cr, cl] = &mut run.cursors[k];
                let right = &self.right;
                let two_tables = !self.single_rail && self.pair.is_none();
                let at_right = right.locate(x, cr);
                let at_left = if two_tables {
                    self.left.locate(x, cl)
                } else {
                    None
                };
                if self.single_rail {
                    bounce_row(right, at_right, d_inv, rows, scaled);
                } else if let Some(pair) = &self.pair {
                    pair.rows(at_right, inv_lv, d_inv, rows, scaled);
                } else {
                    let left = &self.left;
                    wheelset_rows(right, at_right, left, at_left, inv_lv, d_inv, rows, scaled);
                }
                if run.convective {
                    // [ψ′·ξ*, ψ′·ξ̇*, ψ″·ξ*] of the z row and of the θx row.
                    let n_m2 = 2 * n_m;
                    let (pred, rate) = self.predictor[l * n_m2..(l + 1) * n_m2].split_at(n_m);
                    let dots = if self.single_rail {
                        [right.derivative_dots(at_right, pred, rate), [0.0; 3]]
                    } else if let Some(pair) = &self.pair {
                        let (half_sum, diff) = pair.tables();
                        [
                            half_sum.derivative_dots(at_right, pred, rate),
                            diff.derivative_dots(at_right, pred, rate)
                                .map(|d| d * inv_lv),
                        ]
                    } else {
                        let r = right.derivative_dots(at_right, pred, rate);
                        let lf = self.left.derivative_dots(at_left, pred, rate);
                        [
                            [0, 1, 2].map(|i| 0.5 * (r[i] + lf[i])),
                            [0, 1, 2].map(|i| (lf[i] - r[i]) * inv_lv),
                        ]
                    };
                    let v = run.geo.speed;
                    for (c, [slope, slope_rate, curvature]) in dots[..per_slot].iter().enumerate() {
                        let row = per_slot * i + c;
                        *self.conv[row].lane_mut(l) = 2.0 * v * slope_rate + v * v * curvature;
                        *self.conv[n_w + row].lane_mut(l) = v * slope;
                    }
                }
            }
            V::gather_rows(rows, scaled, &self.row_scratch);
        }
    }

    /// The Newmark predictor of every convective lane from the state at t_n:
    /// ξ* = ξ + h ξ̇ + h²/2 ξ̈, ξ̇* = ξ̇ + h ξ̈ (errors O(h³), O(h²) against t_{n+1}).
    #[inline(always)]
    fn fill_predictor(&mut self) {
        let (n_m, h) = (self.ops.n_m, self.ops.newmark.h);
        for (l, run) in self.runs.iter().enumerate() {
            if !run.convective {
                continue;
            }
            let block = &mut self.predictor[2 * n_m * l..2 * n_m * (l + 1)];
            let (pred, rate) = block.split_at_mut(n_m);
            for j in 0..n_m {
                let (x, v, a) = (self.xi[j].lane(l), self.vi[j].lane(l), self.ai[j].lane(l));
                pred[j] = x + h * v + 0.5 * h * h * a;
                rate[j] = v + h * a;
            }
        }
    }

    /// Advances the state from step n to n + 1 (a batch: every lane still moving; the others
    /// are integrated at their frozen positions and their results are not read).
    ///
    /// # Errors
    /// One run: `NonFinite` if the response stops being finite; `InvalidParameter` as for
    /// [`VbiStepper::new`]. A batch keeps these per lane ([`LaneStepper::lane_error`]) and
    /// returns `Ok`.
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

    /// [`VbiStepper::advance`] compiled for the baseline target only (for the test that the
    /// dispatched path gives the same bits).
    #[cfg(test)]
    pub(crate) fn advance_portable(&mut self) -> Result<()> {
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
        for l in 0..V::WIDTH {
            if let Err(e) = self.locate(l, n1) {
                self.fail(l, e)?;
            }
        }
        self.pad_rows();
        let ops = self.ops;
        let nk = ops.newmark;
        let (n_v, n_w, n_m, p) = (ops.n_v, ops.n_w, ops.n_m, self.p);

        // (uw_v, u_b, w_b hold the Newmark history terms of the current state: see
        // `fill_history` and the end of this step.)
        {
            let (phi_u, phi_w) = self.phi_uw.split_at_mut(n_w);
            V::project_pair(
                &self.phi,
                n_m,
                p,
                [&self.u_b, &self.w_b],
                [&mut phi_u[..p], &mut phi_w[..p]],
            );
            if self.convective {
                // Exact kinematics: ẍ_w = Φ ξ̈ + c̈ and ẋ_w = Φ ξ̇ + ċ with the convective terms
                // c̈ = 2 v Φ′ ξ̇ + v² Φ″ ξ, ċ = v Φ′ ξ (at the predictor). With the Newmark
                // relations, Φ ξ̈ = a0 Φ ξ − φu and Φ ξ̇ = a1 Φ ξ − φw, so they enter every use
                // of φu, φw (the loads of the contact rows, C_vw φw, the wheel forces) as
                // φu − c̈, φw − ċ.
                let (conv_a, conv_v) = self.conv.split_at(n_w);
                for (u, &c) in phi_u[..p].iter_mut().zip(&conv_a[..p]) {
                    *u = u.sub(c);
                }
                for (w, &c) in phi_w[..p].iter_mut().zip(&conv_v[..p]) {
                    *w = w.sub(c);
                }
            }
        }

        // P R_v (Eq. 11 plus the Newmark history terms, rows in elimination order) and
        // y = L⁻¹ P R_v.
        if self.irregular {
            for (y, &g) in self.y_v.iter_mut().zip(&ops.vehicle.gravity_v_eliminated) {
                *y = V::splat(g);
            }
            V::sparse_mul_add_transposed(
                &ops.vehicle.wheelsets_on_vehicle_eliminated,
                -1.0,
                &self.eta[..2 * n_w],
                &mut self.y_v,
            );
            V::sparse_mul_add(
                &ops.vehicle.history_v_eliminated,
                1.0,
                &self.uw_v,
                &mut self.y_v,
            );
        } else {
            // P_v + [M_v C_v][u_v; w_v] in one pass (the same sums as the copy and add).
            V::sparse_mul_offset(
                &ops.vehicle.history_v_eliminated,
                &self.uw_v,
                &ops.vehicle.gravity_v_eliminated,
                &mut self.y_v,
            );
        }
        let phi_w = &self.phi_uw[n_w..n_w + p];
        let y_v = &mut self.y_v[..n_v];
        for (l, run) in self.runs.iter().enumerate() {
            for &(j, r, v) in &run.damping_terms {
                // SAFETY: set_active lists targets < n_v (ranks of vehicle DOFs) and contact
                // rows r < p (phi_w has p values).
                unsafe {
                    let y = y_v.get_unchecked_mut(j as usize).lane_mut(l);
                    *y += phi_w.get_unchecked(r as usize).lane(l) * v;
                }
            }
        }
        ops.vehicle.s_vv.forward_ordered_runs(&mut self.y_v);

        // Contact-row loads b = [P_b + M_w φu + C_w φw + C_vwᵀ w_v − Aᵀ S_vv⁻¹ R_v]_a.
        // (Each sum as SparseRows::row_dot takes it: from 0, the stored entries in order.)
        let (w_v, y_v) = (&self.uw_v[n_v..2 * n_v], &self.y_v[..n_v]);
        let b = &mut self.b[..p];
        if V::WIDTH > 1 {
            // The padded rows of a lane (its b multiplies zero rows of Φ).
            b.fill(V::ZERO);
        }
        for (l, run) in self.runs.iter().enumerate() {
            // (Sliced to the run's rows up front: one bounds check per slice, none per row.)
            let pl = run.dofs.len();
            let dofs = &run.dofs[..pl];
            let (history_span, dot_span) = (&run.history_span[..pl + 1], &run.dot_span[..pl]);
            let eta = run.irregular.then_some(&self.eta[..]);
            let mut row_start = 0;
            for r in 0..pl {
                let d = dofs[r];
                let span = history_span[r] as usize..history_span[r + 1] as usize;
                let mut history = 0.0;
                for &(src, v) in &run.history_terms[span] {
                    // SAFETY: set_active lists sources < n_w + p (phi_uw has 2 n_w values).
                    history += v * unsafe { self.phi_uw.get_unchecked(src as usize) }.lane(l);
                }
                let [damping_end, row_end] = dot_span[r].map(|e| e as usize);
                let (mut damping, mut forward) = (0.0, 0.0);
                // SAFETY: the indices are columns of damping_vw_t (n_v) and coupling_forward
                // (n_v).
                for &(j, v) in &run.dot_terms[row_start..damping_end] {
                    damping += v * unsafe { w_v.get_unchecked(j as usize) }.lane(l);
                }
                for &(j, v) in &run.dot_terms[damping_end..row_end] {
                    forward += v * unsafe { y_v.get_unchecked(j as usize) }.lane(l);
                }
                row_start = row_end;
                let gravity = gravity_load(ops, eta, d, l);
                *b[r].lane_mut(l) = gravity + history + damping - forward;
            }
        }

        // r = u_b + C_b w_b + Φ_aᵀ b; g = D_b⁻¹ r, kept in xi_new (ξ = g − D_b⁻¹ Φ_aᵀ λ below,
        // after λ = Z⁻¹ Φ_a g has read it).
        let bridge_history = self.u_b.iter().zip(&ops.c_b).zip(&self.w_b);
        for (r, ((&u, &c), &w)) in self.r_b.iter_mut().zip(bridge_history) {
            *r = u.add(w.scale(c));
        }
        V::combine(&self.phi, n_m, p, 1.0, &self.b, &mut self.r_b);
        for ((x, &r), &d) in self.xi_new.iter_mut().zip(&self.r_b).zip(&ops.d_b_inv) {
            *x = r.scale(d);
        }

        if p > 0 {
            // Z = E_aa⁻¹ + Φ_a D_b⁻¹ Φ_aᵀ, λ = Z⁻¹ Φ_a g (Φ_a g as row p of Z, forward-solved
            // by the factorisation).
            let ps = kernels::padded_stride(p + 1);
            V::gram(
                &self.phi,
                &self.phi_scaled,
                n_m,
                p,
                &self.e_inv_rows,
                &mut self.z_buf,
                ps,
            );
            let rhs = &mut self.z_buf[p * ps..(p + 1) * ps];
            V::project(&self.phi, n_m, p, &self.xi_new, rhs);
            rhs[p..].fill(V::ZERO);
            let failed =
                V::cholesky_with_rhs(&mut self.z_buf, p, ps, &mut self.inv_diag, &mut self.s);
            if failed != 0 {
                for l in 0..V::WIDTH {
                    if failed & (1 << l) != 0 && !self.runs[l].frozen {
                        self.fail(
                            l,
                            Error::invalid(
                                format!("coupled system at step {n1}"),
                                "E_aa⁻¹ + Φ D_b⁻¹ Φᵀ",
                                "not positive definite",
                            ),
                        )?;
                    }
                }
            }
            self.lambda[..p].copy_from_slice(&self.z_buf[p * ps..p * ps + p]);
            kernels::cholesky_backward(&self.z_buf, &self.inv_diag, p, ps, &mut self.lambda);
            V::combine(
                &self.phi_scaled,
                n_m,
                p,
                -1.0,
                &self.lambda,
                &mut self.xi_new,
            );
            // Φ_a ξ = E_aa⁻¹ λ (E_aa⁻¹ symmetric: its columns are its rows), each run with its
            // own E_aa⁻¹.
            let runs = &self.runs;
            V::project_square_each(
                |l| (runs[l].e_inv.as_slice(), runs[l].dofs.len()),
                p,
                &self.lambda,
                &mut self.s,
                &mut self.lane_scratch,
            );
            // Φ_a ξ̈ = a0 Φ_a ξ − φu and Φ_a ξ̇ = a1 Φ_a ξ − φw (the Newmark relations with Φ at
            // t_{n+1}), for the wheel forces without projecting ξ̇, ξ̈ again.
            let (x, rest) = self.phi_state.split_at_mut(n_w);
            let (v, a) = rest.split_at_mut(n_w);
            let (phi_u, phi_w) = (&self.phi_uw[..p], &self.phi_uw[n_w..n_w + p]);
            let phi_xi = &self.s[..p];
            for r in 0..p {
                let s = phi_xi[r];
                x[r] = s;
                v[r] = s.scale(nk.a1).sub(phi_w[r]);
                a[r] = s.scale(nk.a0).sub(phi_u[r]);
            }
        }

        // P x_v = L⁻ᵀ (y − F_a Φ_a ξ) (the state is kept in elimination order).
        let (y_v, s) = (&mut self.y_v[..n_v], &self.s[..p]);
        for (l, run) in self.runs.iter().enumerate() {
            for &(j, r, v) in &run.forward_terms {
                // SAFETY: set_active lists F's columns j < n_v and contact rows r < p.
                unsafe {
                    let y = y_v.get_unchecked_mut(j as usize).lane_mut(l);
                    *y += -s.get_unchecked(r as usize).lane(l) * v;
                }
            }
        }
        ops.vehicle.s_vv.backward_ordered_runs(&mut self.y_v);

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
    fn check_finite(&mut self) -> Result<()> {
        // A NaN or ∞ anywhere reaches ξ̈ and ẍ_v within the step; their sums show it.
        let n_v = self.ops.n_v;
        let sum = kernels::sum(&self.ai).add(kernels::sum(&self.veh[2 * n_v..]));
        for l in 0..V::WIDTH {
            if sum.lane(l).is_finite() || self.runs[l].frozen {
                continue;
            }
            let mode = self
                .xi
                .iter()
                .chain(&self.ai)
                .position(|v| !v.lane(l).is_finite())
                .map_or(0, |i| i % self.ops.n_m);
            let e = Error::NonFinite {
                step: self.step,
                time: self.step as f64 * self.ops.newmark.h,
                mode,
            };
            self.fail(l, e)?;
        }
        Ok(())
    }

    /// Current step index n (t = n·dt).
    pub fn step_index(&self) -> usize {
        self.step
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
    pub fn hinge_acceleration(&self) -> &[V] {
        &self.veh[2 * self.ops.n_v..]
    }

    /// Modal coordinates ξ, ξ̇, ξ̈ at the current step.
    pub fn modal_state(&self) -> (&[V], &[V], &[V]) {
        (&self.xi, &self.vi, &self.ai)
    }

    /// Wheel–rail contact forces at the current step, from the wheelset equations (second row
    /// of seed 002 Eq. 5): F = M_w ẍ_w + C_w ẋ_w + K_w x_w + C_vwᵀ ẋ_v + K_vwᵀ x_v − P_w.
    /// Writes `(right, left)` wheel forces \[N\] (positive = the rail pushes the wheel up) per
    /// wheelset into `out[2k]`, `out[2k + 1]`.
    pub fn wheel_forces(&mut self, out: &mut [V]) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above).
            return unsafe { self.wheel_forces_avx2(out) };
        }
        self.wheel_forces_impl(out)
    }

    /// [`VbiStepper::wheel_forces`] compiled for the baseline target only.
    #[cfg(test)]
    pub(crate) fn wheel_forces_portable(&mut self, out: &mut [V]) {
        self.wheel_forces_impl(out)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn wheel_forces_avx2(&mut self, out: &mut [V]) {
        self.wheel_forces_impl(out)
    }

    #[inline(always)]
    fn wheel_forces_impl(&mut self, out: &mut [V]) {
        let ops = self.ops;
        let (n_v, n_w) = (ops.n_v, ops.n_w);
        // x_w = Φ_a ξ + T η: the vehicle and T η parts over every wheelset, then the Φ_a parts
        // column by column of the contact rows.
        // (The force vector in the order of the operators' `force_rank`.)
        V::sparse_mul_offset(
            &ops.vehicle.force_vehicle_rows,
            &self.veh[..2 * n_v],
            &ops.vehicle.force_neg_gravity,
            &mut self.force,
        );
        if self.irregular {
            V::sparse_mul_add(
                &ops.vehicle.force_wheelset_rows,
                1.0,
                &self.eta,
                &mut self.force,
            );
        }
        let (force, phi_state) = (&mut self.force[..n_w], &self.phi_state[..3 * n_w]);
        // The Φ_a parts, column by column of the contact rows (as listed by set_active).
        for (l, run) in self.runs.iter().enumerate() {
            for &(j, src, v) in &run.force_terms {
                // SAFETY: set_active lists force rows j < n_w and sources < 3 n_w.
                unsafe {
                    let f = force.get_unchecked_mut(j as usize).lane_mut(l);
                    *f += phi_state.get_unchecked(src as usize).lane(l) * v;
                }
            }
        }
        let lever = V::from_fn(|l| 0.5 / self.runs[l].geo.half_gauge);
        let split = |fz: V, mx: V| {
            let (half, moment) = (fz.scale(0.5), mx.mul(lever));
            (half.sub(moment), half.add(moment))
        };
        let out = &mut out[..2 * self.wheelset_dofs.len()];
        if self.paired_dofs {
            // Bounce of wheelset k at k, its roll at n_ws + k.
            let (bounce, roll) = force.split_at(out.len() / 2);
            for (o, (&fz, &mx)) in out.chunks_exact_mut(2).zip(bounce.iter().zip(roll)) {
                (o[0], o[1]) = split(fz, mx);
            }
            return;
        }
        let rank = &ops.vehicle.force_rank;
        for (o, &[dz, dr]) in out.chunks_exact_mut(2).zip(&self.wheelset_dofs) {
            (o[0], o[1]) = split(force[rank[dz] as usize], force[rank[dr] as usize]);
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

    /// The dispatched step (AVX2 where the CPU has it) equals the portable one bit for bit,
    /// for one run and for a batch; and each lane of a batch (different speeds and lengths on
    /// the bridge, smooth and irregular rails, one lane repeated) equals its run stepped
    /// alone bit for bit: modal state, vehicle state and wheel forces, every step.
    #[test]
    fn dispatched_and_batched_steps_equal_the_portable_single_runs_bit_for_bit() {
        use crate::coupling::passage::plan_run;
        use crate::coupling::{CoupledOperators, VbiOptions};
        use crate::modal::{ModalBridge, OutputPoints};
        use crate::passage::Track;
        use crate::vehicle::data_file::catalogue_train;
        let (l, nm, nn) = (30.0_f64, 6usize, 61usize);
        let x: Vec<f64> = (0..nn).map(|i| l * i as f64 / (nn - 1) as f64).collect();
        let scale = (2.0 / (1.2e4 * l)).sqrt();
        let shapes = |skew: f64| -> (Vec<f64>, Vec<f64>) {
            let (mut values, mut slopes) = (Vec::new(), Vec::new());
            for &xi in &x {
                for n in 1..=nm {
                    let k = n as f64 * std::f64::consts::PI / l;
                    let a = scale * (1.0 + skew * n as f64);
                    values.push(a * (k * xi).sin());
                    slopes.push(a * k * (k * xi).cos());
                }
            }
            (values, slopes)
        };
        let rail = |name: &str, skew: f64| {
            let (v, s) = shapes(skew);
            RailLine::new(name, x.clone(), v, Some(s), nm).unwrap()
        };
        let freqs: Vec<f64> = (1..=nm).map(|n| 4.0 * (n * n) as f64).collect();
        let bridge = ModalBridge::new(
            freqs,
            vec![0.01; nm],
            vec![rail("right", 0.0), rail("left", 0.05)],
        )
        .unwrap();
        let outputs = OutputPoints::along_rail(&bridge.rails()[0], &[7.5, 15.0]).unwrap();
        let tr = VbiTrain::from_params(&catalogue_train("HSLM-A3").unwrap()).unwrap();
        let rough = crate::irregularity::spectral_profile(
            &crate::irregularity::TrackSpectra::german_low(),
            &crate::irregularity::SpectralProfileOptions::new(-500.0, 600.0, 3),
        )
        .unwrap();
        let smooth = IrregularityProfile::zero();
        let opts = VbiOptions::default();
        // Both rails one line (one contact row per wheelset), and two rail lines.
        for track in [Track::new(0, 0), Track::new(0, 1)] {
            let cases = [(250.0, &smooth), (320.0, &rough), (180.0, &smooth)];
            let plans: Vec<_> = cases
                .iter()
                .map(|&(v, pr)| {
                    plan_run(&bridge, &tr, track, v / 3.6, &outputs, pr, &opts).unwrap()
                })
                .collect();
            let ops = CoupledOperators::new(&tr, &bridge, plans[0].newmark).unwrap();
            let runs: Vec<LaneRun> = plans
                .iter()
                .zip(&cases)
                .map(|(p, c)| LaneRun {
                    geo: p.geo,
                    profile: c.1,
                })
                .collect();
            let mut singles: Vec<VbiStepper> = runs
                .iter()
                .map(|r| VbiStepper::new(&ops, &tr, r.geo, r.profile).unwrap())
                .collect();
            let mut portable = VbiStepper::new(&ops, &tr, runs[1].geo, runs[1].profile).unwrap();
            let mut batch = LaneStepper::batch(&ops, &tr, &runs).unwrap();
            let mut batch_portable = LaneStepper::batch(&ops, &tr, &runs).unwrap();
            let n_wheels = 2 * tr.n_wheelsets();
            let (mut f, mut fp) = (vec![0.0; n_wheels], vec![0.0; n_wheels]);
            let (mut fl, mut flp) = (vec![[0.0; LANES]; n_wheels], vec![[0.0; LANES]; n_wheels]);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            let lane = |v: &[Lanes], l: usize| v.iter().map(|x| x[l].to_bits()).collect::<Vec<_>>();
            let n_steps = plans.iter().map(|p| p.n_steps).min().unwrap();
            let mut on_bridge = 0;
            for n in 0..n_steps {
                if n > 0 {
                    for s in &mut singles {
                        s.advance().unwrap();
                    }
                    portable.advance_portable().unwrap();
                    batch.advance().unwrap();
                    batch_portable.advance_portable().unwrap();
                }
                on_bridge = on_bridge.max(singles[1].wheelsets_on_bridge().len());
                singles[1].wheel_forces(&mut f);
                portable.wheel_forces_portable(&mut fp);
                assert_eq!(bits(&f), bits(&fp), "wheel forces, step {n}");
                let (a, b) = (singles[1].modal_state(), portable.modal_state());
                assert_eq!(bits(a.2), bits(b.2), "ξ̈, step {n}");
                assert_eq!(bits(a.0), bits(b.0), "ξ, step {n}");
                batch.wheel_forces(&mut fl);
                batch_portable.wheel_forces_portable(&mut flp);
                assert_eq!(fl, flp, "batch wheel forces, step {n}");
                assert_eq!(batch.modal_state().2, batch_portable.modal_state().2);
                for (l, s) in singles.iter_mut().enumerate() {
                    s.wheel_forces(&mut f);
                    assert_eq!(lane(&fl, l), bits(&f), "lane {l} wheel forces, step {n}");
                    let (xi, vi, ai) = batch.modal_state();
                    let (sx, sv, sa) = s.modal_state();
                    assert_eq!(lane(xi, l), bits(sx), "lane {l} ξ, step {n}");
                    assert_eq!(lane(vi, l), bits(sv), "lane {l} ξ̇, step {n}");
                    assert_eq!(lane(ai, l), bits(sa), "lane {l} ξ̈, step {n}");
                    let qdd = s.hinge_acceleration().to_vec();
                    assert_eq!(
                        lane(batch.hinge_acceleration(), l),
                        bits(&qdd),
                        "lane {l} q̈"
                    );
                }
                // The repeated fourth lane is the third run.
                assert_eq!(lane(&fl, 3), lane(&fl, 2));
            }
            assert!(on_bridge > 2, "the train reaches the bridge ({on_bridge})");
            assert!(batch.lane_error(0).is_none() && batch.lane_error(1).is_none());
        }
    }
}
