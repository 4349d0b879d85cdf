//! Several coupled runs of one train stepped together, one run per SIMD lane.
//!
//! A sweep runs each train at many speeds. The runs share every constant matrix
//! ([`CoupledOperators`]); only the positions, and so Φ and the set of wheelsets on the bridge,
//! differ. [`LaneStepper`] keeps the states of [`LANES`] such runs side by side
//! (`[f64; LANES]` per value, [`super::lane_kernels`]) and advances them with the equations of
//! [`super::stepper`], so each pass over a sparse matrix or a dense block serves all of them.
//! To keep the lanes uniform the step is arranged slightly differently from the single-run
//! stepper (same equations, other order of the same sums):
//!
//! - the contact loads b are formed for every wheelset DOF and then picked per lane, and the
//!   contact terms C_vw φw and A Φ_a ξ enter R_v as products with vectors over all wheelset
//!   DOFs that are zero off the lane's contact rows;
//! - x_v = S_vv⁻¹ (R_v − A Φ_a ξ) by a second sparse solve, instead of z − G_a Φ_a ξ with the
//!   lane's own columns of G;
//! - each lane's contact rows are padded to the largest count p of the batch with zero rows of
//!   Φ and an identity block in E_aa⁻¹, which leaves its λ, ξ and x_v unchanged (the padded
//!   λ are zero).
//!
//! A lane whose run has ended stops moving (its Φ, irregularity and set of wheelsets stay as
//! they were) and its results are no longer read; a lane whose run failed (non-finite state,
//! a matrix that is not positive definite, an irregularity profile too short) is frozen the same
//! way and keeps its error. Lanes never mix: a lane's numbers are those of its run alone.

use std::sync::Arc;

use nalgebra::DMatrix;

use super::lane_kernels::{self as lk, Lanes, LANES, ZERO};
use super::newmark::NewmarkConstants;
use super::operators::CoupledOperators;
use super::rail_table::{wheelset_rows_lanes, RailPairTable, RailPoint, RailTable};
use super::stepper::{contact_dofs, wheelset_irregularity, wheelsets_on, RunGeometry, VbiStepper};
use super::vbi_train::VbiTrain;
use crate::error::{Error, Result};
use crate::irregularity::{IrregularityProfile, ProfileMetadata};

/// One run of a lane batch: where the train is and what it runs on.
#[derive(Debug, Clone, Copy)]
pub struct LaneRun<'a> {
    pub geo: RunGeometry<'a>,
    pub profile: &'a IrregularityProfile,
}

struct Lane<'a> {
    geo: RunGeometry<'a>,
    profile: &'a IrregularityProfile,
    irregular: bool,
    cursors: Vec<[usize; 2]>,
    /// Where each wheelset on the bridge is on the right and left rail (contact order).
    points: Vec<[Option<RailPoint>; 2]>,
    active: (usize, usize),
    dofs: Vec<usize>,
    /// E_aa⁻¹ of its contact DOFs (shared with the vehicle blocks, column-major).
    e_inv: Arc<DMatrix<f64>>,
    frozen: bool,
    error: Option<Error>,
}

/// The states of up to [`LANES`] coupled runs of one train and the work buffers of their step.
pub struct LaneStepper<'a> {
    ops: &'a CoupledOperators,
    single_rail: bool,
    distances: Vec<f64>,
    wheelset_dofs: Vec<[usize; 2]>,
    right: RailTable,
    left: RailTable,
    /// The half-sum and difference of the two rails when they share their nodes.
    pair: Option<RailPairTable>,
    lanes: Vec<Lane<'a>>,
    step: usize,
    /// [q; q̇; q̈] (3 n_v, x_v = T q as in [`VbiStepper`]), ξ, ξ̇, ξ̈ (n_m),
    /// [T η; T η̇; T η̈] (3 n_w).
    veh: Vec<Lanes>,
    /// ẍ_v converted for [`LaneStepper::vehicle_acceleration`].
    seed_acceleration: Vec<Lanes>,
    xi: Vec<Lanes>,
    vi: Vec<Lanes>,
    ai: Vec<Lanes>,
    eta: Vec<Lanes>,
    /// Contact rows of the batch (the largest count over the lanes).
    p: usize,
    /// Φ_a rows as columns (n_m × p per lane, zero rows past the lane's own count).
    phi: Vec<Lanes>,
    /// One row per lane (4 n_m), for forming Φ rows.
    row_scratch: Vec<f64>,
    /// The x_w DOFs that are contact rows of any lane (the rows the contact loads need).
    union_dofs: Vec<usize>,
    /// E_aa⁻¹ of each lane padded with an identity block to p × p; the Woodbury matrix and
    /// its factor.
    e_pad: Vec<Lanes>,
    pad_stale: bool,
    zm: Vec<Lanes>,
    inv_diag: Vec<Lanes>,
    /// [Φ_a ξ; Φ_a ξ̇; Φ_a ξ̈] (3 p), for the wheel forces.
    phi_state: Vec<Lanes>,
    uw_v: Vec<Lanes>,
    u_b: Vec<Lanes>,
    w_b: Vec<Lanes>,
    phi_u: Vec<Lanes>,
    phi_w: Vec<Lanes>,
    r_v: Vec<Lanes>,
    z: Vec<Lanes>,
    work: Vec<Lanes>,
    xv_new: Vec<Lanes>,
    /// [φu; φw] over x_w (2 n_w), then Φ_a ξ over x_w (first n_w); zero off the contact rows.
    scatter: Vec<Lanes>,
    b_full: Vec<Lanes>,
    b: Vec<Lanes>,
    r_b: Vec<Lanes>,
    xi_new: Vec<Lanes>,
    lambda: Vec<Lanes>,
    s: Vec<Lanes>,
    /// Φ_a ξ, Φ_a ξ̇, Φ_a ξ̈ of each lane over x_w (3 n_w), zero off its contact rows.
    xw: Vec<Lanes>,
    force: Vec<Lanes>,
}

impl<'a> LaneStepper<'a> {
    /// The runs at t = 0, each in the state [`VbiStepper::new`] gives it. `runs` has 1 to
    /// [`LANES`] entries on the same rails; missing lanes repeat the last run (their results
    /// are not meaningful). A run that cannot start is kept as a failed lane
    /// ([`LaneStepper::lane_error`]).
    ///
    /// # Errors
    /// `InvalidParameter` if `runs` is empty, too long or not on one pair of rails.
    pub fn new(ops: &'a CoupledOperators, train: &VbiTrain, runs: &[LaneRun<'a>]) -> Result<Self> {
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
        let (n_v, n_w, n_m) = (ops.n_v, ops.n_w, ops.n_m);
        let map = train.dof_map();
        let wheelset_dofs: Vec<[usize; 2]> = map
            .wheelsets
            .iter()
            .map(|w| [w.bounce_dof, w.roll_dof])
            .collect();
        let n_ws = wheelset_dofs.len();
        let single_rail = std::ptr::eq(geo0.right, geo0.left);
        let p_cap = if single_rail { n_ws } else { 2 * n_ws };
        let zeros = |n: usize| vec![ZERO; n];
        let lanes: Vec<Lane<'a>> = (0..LANES)
            .map(|l| {
                let r = runs[l.min(runs.len() - 1)];
                Lane {
                    geo: r.geo,
                    profile: r.profile,
                    irregular: !matches!(r.profile.metadata(), ProfileMetadata::Zero),
                    cursors: vec![[0, 0]; n_ws],
                    points: Vec::with_capacity(n_ws),
                    active: (0, 0),
                    dofs: Vec::with_capacity(p_cap),
                    e_inv: Arc::new(DMatrix::zeros(0, 0)),
                    frozen: false,
                    error: None,
                }
            })
            .collect();
        let mut st = LaneStepper {
            ops,
            single_rail,
            distances: train.axle_distances_from_front(),
            wheelset_dofs,
            right: RailTable::new(geo0.right),
            left: RailTable::new(geo0.left),
            pair: RailPairTable::new(&RailTable::new(geo0.right), &RailTable::new(geo0.left)),
            lanes,
            step: 0,
            veh: zeros(3 * n_v),
            seed_acceleration: zeros(n_v),
            xi: zeros(n_m),
            vi: zeros(n_m),
            ai: zeros(n_m),
            eta: zeros(3 * n_w),
            p: 0,
            phi: zeros(p_cap * n_m),
            row_scratch: vec![0.0; LANES * n_m],
            union_dofs: Vec::with_capacity(LANES * p_cap),
            e_pad: Vec::new(),
            pad_stale: true,
            zm: Vec::new(),
            inv_diag: zeros(p_cap),
            phi_state: zeros(3 * p_cap),
            uw_v: zeros(2 * n_v),
            u_b: zeros(n_m),
            w_b: zeros(n_m),
            phi_u: zeros(p_cap),
            phi_w: zeros(p_cap),
            r_v: zeros(n_v),
            z: zeros(n_v),
            work: zeros(n_v),
            xv_new: zeros(n_v),
            scatter: zeros(2 * n_w),
            b_full: zeros(n_w),
            b: zeros(p_cap),
            r_b: zeros(n_m),
            xi_new: zeros(n_m),
            lambda: zeros(p_cap),
            s: zeros(p_cap),
            xw: zeros(3 * n_w),
            force: zeros(n_w),
        };
        for l in 0..LANES {
            let (geo, profile) = (st.lanes[l].geo, st.lanes[l].profile);
            match VbiStepper::new(ops, train, geo, profile) {
                Ok(mut one) => {
                    put(&mut st.veh, l, one.hinge_state());
                    put(&mut st.xi, l, &one.xi);
                    put(&mut st.vi, l, &one.vi);
                    put(&mut st.ai, l, &one.ai);
                    put(&mut st.eta, l, &one.eta);
                    if let Err(e) = st.locate(l, 0) {
                        st.fail(l, e);
                    }
                }
                Err(e) => st.fail(l, e),
            }
        }
        st.pad_rows();
        let p = st.p;
        for (k, q) in [&st.xi, &st.vi, &st.ai].into_iter().enumerate() {
            lk::project(&st.phi, n_m, p, q, &mut st.phi_state[k * p..(k + 1) * p]);
        }
        Ok(st)
    }

    fn fail(&mut self, l: usize, e: Error) {
        let lane = &mut self.lanes[l];
        if lane.error.is_none() {
            lane.error = Some(e);
        }
        lane.frozen = true;
    }

    /// The error that stopped lane `l`, if any.
    pub fn lane_error(&self, l: usize) -> Option<&Error> {
        self.lanes[l].error.as_ref()
    }

    /// Stops moving lane `l` (its run has ended): from the next step on its state is not
    /// meaningful.
    pub fn freeze(&mut self, l: usize) {
        self.lanes[l].frozen = true;
    }

    /// Current step index n (t = n·dt).
    pub fn step_index(&self) -> usize {
        self.step
    }

    /// ξ, ξ̈ of every lane at the current step.
    pub fn modal_state(&self) -> (&[Lanes], &[Lanes]) {
        (&self.xi, &self.ai)
    }

    /// ẍ_v (the seed's DOFs) of every lane at the current step.
    pub fn vehicle_acceleration(&mut self) -> &[Lanes] {
        let n_v = self.ops.n_v;
        self.ops
            .vehicle
            .coords
            .to_seed_lanes(&self.veh[2 * n_v..], &mut self.seed_acceleration);
        &self.seed_acceleration
    }

    /// q̈ of every lane (x_v = T q, [`CoupledOperators::coordinates`]) at the current step.
    pub fn hinge_acceleration(&self) -> &[Lanes] {
        &self.veh[2 * self.ops.n_v..]
    }

    /// The lane's wheelsets on the bridge, where they are on the rails (for Φ_a) and its
    /// T η, T η̇, T η̈ at step `n`.
    #[inline(always)]
    fn locate(&mut self, l: usize, n: usize) -> Result<()> {
        let n_w = self.ops.n_w;
        let lane = &mut self.lanes[l];
        let front = lane.geo.front_at_start + lane.geo.speed * (n as f64 * self.ops.newmark.h);
        let (first, last) = wheelsets_on(&self.distances, front, lane.geo.extent);
        if (first, last) != lane.active {
            lane.active = (first, last);
            contact_dofs(
                &self.wheelset_dofs,
                first,
                last,
                self.single_rail,
                &mut lane.dofs,
            );
            lane.e_inv = self.ops.vehicle.e_inverse_shared(&lane.dofs)?;
            self.pad_stale = true;
        }
        let inv_lv = 0.5 / lane.geo.half_gauge;
        lane.points.clear();
        for k in first..last {
            let x = front - self.distances[k];
            let [cr, cl] = &mut lane.cursors[k];
            let at_r = self.right.locate(x, cr);
            let at_l = if self.single_rail || self.pair.is_some() {
                None
            } else {
                self.left.locate(x, cl)
            };
            lane.points.push([at_r, at_l]);
        }
        if lane.irregular {
            for (k, &[dz, dr]) in self.wheelset_dofs.iter().enumerate() {
                let x = front - self.distances[k];
                let t_eta = wheelset_irregularity(lane.profile, x, lane.geo.speed, inv_lv, k, n)?;
                for (order, [ez, er]) in t_eta.into_iter().enumerate() {
                    self.eta[order * n_w + dz][l] = ez;
                    self.eta[order * n_w + dr][l] = er;
                }
            }
        }
        Ok(())
    }

    /// Writes Φ_a of every lane (zero rows past a lane's own count) and, when a set of
    /// wheelsets has changed, the batch's contact-row count p, the union of the lanes'
    /// contact rows and the padded E_aa⁻¹.
    #[inline(always)]
    fn pad_rows(&mut self) {
        self.fill_phi();
        if !self.pad_stale {
            return;
        }
        let p = self.lanes.iter().map(|l| l.dofs.len()).max().unwrap_or(0);
        self.p = p;
        self.union_dofs.clear();
        for lane in &self.lanes {
            self.union_dofs.extend_from_slice(&lane.dofs);
        }
        self.union_dofs.sort_unstable();
        self.union_dofs.dedup();
        self.pad_stale = false;
        self.e_pad.clear();
        self.e_pad.resize(p * p, ZERO);
        self.zm.resize(p * p, ZERO);
        for (l, lane) in self.lanes.iter().enumerate() {
            let pl = lane.dofs.len();
            for s in 0..p {
                for r in 0..p {
                    self.e_pad[r + p * s][l] = if r < pl && s < pl {
                        lane.e_inv[r + pl * s]
                    } else if r == s {
                        1.0
                    } else {
                        0.0
                    };
                }
            }
        }
    }

    /// Φ_a of every lane from the points of its wheelsets, one contact slot (a wheelset's z and
    /// θx rows, or its z row on one rail line) of all lanes at a time; a lane with fewer
    /// wheelsets on the bridge gets zero rows up to the batch's p.
    #[inline(always)]
    fn fill_phi(&mut self) {
        let n_m = self.ops.n_m;
        let slots = self.lanes.iter().map(|l| l.points.len()).max().unwrap_or(0);
        let inv_lv: Lanes = std::array::from_fn(|l| 0.5 / self.lanes[l].geo.half_gauge);
        for i in 0..slots {
            let at = |side: usize| -> [Option<RailPoint>; LANES] {
                std::array::from_fn(|l| self.lanes[l].points.get(i).and_then(|p| p[side]))
            };
            let at_r = at(0);
            if self.single_rail {
                self.right.shape_lanes(
                    &at_r,
                    &mut self.row_scratch,
                    &mut self.phi[i * n_m..(i + 1) * n_m],
                );
            } else if let Some(pair) = &self.pair {
                pair.rows_lanes(
                    &at_r,
                    inv_lv,
                    &mut self.row_scratch,
                    &mut self.phi[2 * i * n_m..(2 * i + 2) * n_m],
                );
            } else {
                wheelset_rows_lanes(
                    &self.right,
                    &at_r,
                    &self.left,
                    &at(1),
                    inv_lv,
                    &mut self.row_scratch,
                    &mut self.phi[2 * i * n_m..(2 * i + 2) * n_m],
                );
            }
        }
    }

    /// Advances every lane that is still moving from step n to n + 1 (the others are
    /// integrated at their frozen positions; their results are not read).
    pub fn advance(&mut self) {
        // The step compiled with AVX2 where the CPU has it (the lane loops run four wide; no
        // reassociation or FMA, so the numbers are the same either way).
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above).
            return unsafe { self.advance_avx2() };
        }
        self.advance_impl()
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn advance_avx2(&mut self) {
        self.advance_impl()
    }

    #[inline(always)]
    fn advance_impl(&mut self) {
        let n1 = self.step + 1;
        for l in 0..LANES {
            if !self.lanes[l].frozen {
                if let Err(e) = self.locate(l, n1) {
                    self.fail(l, e);
                }
            }
        }
        self.pad_rows();
        let ops = self.ops;
        let nk = ops.newmark;
        let (n_v, n_w, n_m, p) = (ops.n_v, ops.n_w, ops.n_m, self.p);

        {
            let (x, rest) = self.veh.split_at(n_v);
            let (v, a) = rest.split_at(n_v);
            let (u, w) = self.uw_v.split_at_mut(n_v);
            for i in 0..n_v {
                (u[i], w[i]) = history(&nk, x[i], v[i], a[i]);
            }
        }
        for j in 0..n_m {
            (self.u_b[j], self.w_b[j]) = history(&nk, self.xi[j], self.vi[j], self.ai[j]);
        }
        lk::project(&self.phi, n_m, p, &self.u_b, &mut self.phi_u);
        lk::project(&self.phi, n_m, p, &self.w_b, &mut self.phi_w);
        for (l, lane) in self.lanes.iter().enumerate() {
            for (r, &d) in lane.dofs.iter().enumerate() {
                self.scatter[d][l] = self.phi_u[r][l];
                self.scatter[n_w + d][l] = self.phi_w[r][l];
            }
        }

        // R_v (Eq. 11 plus the history terms, C_vw φw over all x_w) and z = S_vv⁻¹ R_v.
        for (r, g) in self.r_v.iter_mut().zip(&ops.vehicle.gravity_v) {
            *r = lk::splat(*g);
        }
        let irregular = self.lanes.iter().any(|l| l.irregular);
        if irregular {
            ops.vehicle.wheelsets_on_vehicle.mul_add_transposed_lanes(
                -1.0,
                &self.eta[..2 * n_w],
                &mut self.r_v,
            );
        }
        ops.vehicle
            .history_v
            .mul_add_lanes(1.0, &self.uw_v, &mut self.r_v);
        for &d in &self.union_dofs {
            ops.vehicle.damping_vw_t.scatter_row_lanes(
                d,
                1.0,
                self.scatter[n_w + d],
                &mut self.r_v,
            );
        }
        ops.vehicle
            .s_vv
            .solve_lanes(&self.r_v, &mut self.z, &mut self.work);

        // b = P_b + M_w φu + C_w φw + C_vwᵀ w_v − Aᵀ z on the rows of any lane, then each
        // lane's own rows.
        let w_v = &self.uw_v[n_v..];
        for &d in &self.union_dofs {
            let mut b = lk::splat(ops.vehicle.gravity_w[d]);
            if irregular {
                b = lk::sadd(b, -1.0, ops.vehicle.wheelset.row_dot_lanes(d, &self.eta));
            }
            b = lk::sadd(
                b,
                1.0,
                ops.vehicle.history_w.row_dot_lanes(d, &self.scatter),
            );
            b = lk::sadd(b, 1.0, ops.vehicle.damping_vw_t.row_dot_lanes(d, w_v));
            b = lk::sadd(b, -1.0, ops.vehicle.coupling_t.row_dot_lanes(d, &self.z));
            self.b_full[d] = b;
        }
        self.b[..p].fill(ZERO);
        for (l, lane) in self.lanes.iter().enumerate() {
            for (r, &d) in lane.dofs.iter().enumerate() {
                self.b[r][l] = self.b_full[d][l];
                self.scatter[d][l] = 0.0;
                self.scatter[n_w + d][l] = 0.0;
            }
        }

        // r = u_b + C_b w_b + Φ_aᵀ b; g = D_b⁻¹ r (kept in xi_new).
        for j in 0..n_m {
            let mut r = self.u_b[j];
            r = lk::sadd(r, ops.c_b[j], self.w_b[j]);
            self.r_b[j] = r;
        }
        lk::combine(&self.phi, n_m, p, 1.0, &self.b, &mut self.r_b);
        for j in 0..n_m {
            self.xi_new[j] = lk::sadd(ZERO, ops.d_b_inv[j], self.r_b[j]);
        }
        if p > 0 {
            // Z = E_aa⁻¹ + Φ_a D_b⁻¹ Φ_aᵀ, λ = Z⁻¹ Φ_a g, ξ = g − D_b⁻¹ Φ_aᵀ λ, Φ_a ξ = E_aa⁻¹ λ.
            lk::gram(
                &self.phi,
                &ops.d_b_inv,
                n_m,
                p,
                &self.e_pad,
                &mut self.zm,
                &mut self.r_b,
            );
            lk::project(&self.phi, n_m, p, &self.xi_new, &mut self.lambda);
            let failed = lk::cholesky(&mut self.zm, p, &mut self.inv_diag);
            if failed != 0 {
                for l in 0..LANES {
                    if failed & (1 << l) != 0 && !self.lanes[l].frozen {
                        self.fail(
                            l,
                            Error::invalid(
                                format!("coupled system at step {n1}"),
                                "E_aa⁻¹ + Φ D_b⁻¹ Φᵀ",
                                "not positive definite",
                            ),
                        );
                    }
                }
            }
            lk::cholesky_solve(&self.zm, &self.inv_diag, p, &mut self.lambda);
            // ξ = g − D_b⁻¹ (Φ_aᵀ λ), Φ_aᵀ λ formed in r_b (free after g).
            self.r_b.fill(ZERO);
            lk::combine(&self.phi, n_m, p, 1.0, &self.lambda, &mut self.r_b);
            for j in 0..n_m {
                self.xi_new[j] = lk::sadd(self.xi_new[j], -ops.d_b_inv[j], self.r_b[j]);
            }
            lk::project(&self.e_pad, p, p, &self.lambda, &mut self.s);
            let (x, rest) = self.phi_state[..3 * p].split_at_mut(p);
            let (v, a) = rest.split_at_mut(p);
            for r in 0..p {
                let (s, pw, pu) = (self.s[r], self.phi_w[r], self.phi_u[r]);
                x[r] = s;
                v[r] = lk::sadd(lk::sadd(ZERO, -1.0, pw), nk.a1, s);
                a[r] = lk::sadd(lk::sadd(ZERO, -1.0, pu), nk.a0, s);
            }
        }

        // x_v = S_vv⁻¹ (R_v − A Φ_a ξ), with Φ_a ξ scattered over x_w.
        for (l, lane) in self.lanes.iter().enumerate() {
            for (r, &d) in lane.dofs.iter().enumerate() {
                self.scatter[d][l] = self.s[r][l];
            }
        }
        // r_v still holds R_v (the first solve only read it).
        for &d in &self.union_dofs {
            ops.vehicle
                .coupling_t
                .scatter_row_lanes(d, -1.0, self.scatter[d], &mut self.r_v);
        }
        ops.vehicle
            .s_vv
            .solve_lanes(&self.r_v, &mut self.xv_new, &mut self.work);
        for (l, lane) in self.lanes.iter().enumerate() {
            for &d in &lane.dofs {
                self.scatter[d][l] = 0.0;
            }
        }

        {
            let (x, rest) = self.veh.split_at_mut(n_v);
            let (v, a) = rest.split_at_mut(n_v);
            for i in 0..n_v {
                let (vn, an) = update(&nk, self.xv_new[i], x[i], v[i], a[i]);
                (x[i], v[i], a[i]) = (self.xv_new[i], vn, an);
            }
        }
        for j in 0..n_m {
            let (v, a) = update(&nk, self.xi_new[j], self.xi[j], self.vi[j], self.ai[j]);
            (self.xi[j], self.vi[j], self.ai[j]) = (self.xi_new[j], v, a);
        }
        self.step = n1;
        self.check_finite();
    }

    /// A lane whose ξ̈ or ẍ_v stopped being finite fails with `NonFinite`.
    fn check_finite(&mut self) {
        let n_v = self.ops.n_v;
        let mut sum = ZERO;
        for v in self.ai.iter().chain(&self.veh[2 * n_v..]) {
            for l in 0..LANES {
                sum[l] += v[l];
            }
        }
        for l in 0..LANES {
            if !sum[l].is_finite() && !self.lanes[l].frozen {
                let mode = self
                    .xi
                    .iter()
                    .chain(&self.ai)
                    .position(|v| !v[l].is_finite())
                    .map_or(0, |i| i % self.ops.n_m);
                self.fail(
                    l,
                    Error::NonFinite {
                        step: self.step,
                        time: self.step as f64 * self.ops.newmark.h,
                        mode,
                    },
                );
            }
        }
    }

    /// Wheel–rail contact forces of every lane at the current step (as
    /// [`VbiStepper::wheel_forces`]): `out[2k]`, `out[2k + 1]` = (right, left) of wheelset k [N].
    pub fn wheel_forces(&mut self, out: &mut [Lanes]) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above).
            return unsafe { self.wheel_forces_avx2(out) };
        }
        self.wheel_forces_impl(out)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn wheel_forces_avx2(&mut self, out: &mut [Lanes]) {
        self.wheel_forces_impl(out)
    }

    #[inline(always)]
    fn wheel_forces_impl(&mut self, out: &mut [Lanes]) {
        let ops = self.ops;
        let (n_v, n_w, p) = (ops.n_v, ops.n_w, self.p);
        // As VbiStepper::wheel_forces: the vehicle and T η parts over every wheelset, then the
        // Φ_a parts column by column of the rows that are contact rows of some lane (each
        // lane's values scattered over x_w, zero where the row is not its own).
        ops.vehicle.vehicle_on_wheelsets.mul_offset_lanes(
            &self.veh[..2 * n_v],
            &ops.vehicle.neg_gravity_w,
            &mut self.force,
        );
        if self.lanes.iter().any(|l| l.irregular) {
            ops.vehicle
                .wheelset
                .mul_add_lanes(1.0, &self.eta, &mut self.force);
        }
        for (l, lane) in self.lanes.iter().enumerate() {
            for order in 0..3 {
                for (r, &d) in lane.dofs.iter().enumerate() {
                    self.xw[order * n_w + d][l] = self.phi_state[order * p + r][l];
                }
            }
        }
        for order in 0..3 {
            for &d in &self.union_dofs {
                let c = order * n_w + d;
                ops.vehicle
                    .wheelset_columns
                    .scatter_row_lanes(c, 1.0, self.xw[c], &mut self.force);
                self.xw[c] = ZERO;
            }
        }
        let lever: Lanes = std::array::from_fn(|l| 0.5 / self.lanes[l].geo.half_gauge);
        for (k, &[dz, dr]) in self.wheelset_dofs.iter().enumerate() {
            let (fz, mx) = (self.force[dz], self.force[dr]);
            let (mut right, mut left) = (ZERO, ZERO);
            for l in 0..LANES {
                right[l] = 0.5 * fz[l] - mx[l] * lever[l];
                left[l] = 0.5 * fz[l] + mx[l] * lever[l];
            }
            (out[2 * k], out[2 * k + 1]) = (right, left);
        }
    }
}

/// [`NewmarkConstants::history`] per lane.
#[inline(always)]
fn history(nk: &NewmarkConstants, y: Lanes, v: Lanes, a: Lanes) -> (Lanes, Lanes) {
    let (mut u, mut w) = (ZERO, ZERO);
    for l in 0..LANES {
        (u[l], w[l]) = nk.history(y[l], v[l], a[l]);
    }
    (u, w)
}

/// [`NewmarkConstants::update`] per lane.
#[inline(always)]
fn update(nk: &NewmarkConstants, y_new: Lanes, y: Lanes, v: Lanes, a: Lanes) -> (Lanes, Lanes) {
    let (mut vn, mut an) = (ZERO, ZERO);
    for l in 0..LANES {
        (vn[l], an[l]) = nk.update(y_new[l], y[l], v[l], a[l]);
    }
    (vn, an)
}

/// Writes `values` into lane `l` of `lanes`.
fn put(lanes: &mut [Lanes], l: usize, values: &[f64]) {
    for (d, v) in lanes.iter_mut().zip(values) {
        d[l] = *v;
    }
}
