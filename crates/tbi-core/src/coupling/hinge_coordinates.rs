//! Hinge coordinates: the vehicle DOFs the coupled step integrates in, `x_v = T q`.
//!
//! The seed's independent DOFs of a hinged section (seed 002 Eq. 14,
//! [`DofMap::bounce_expression`]) give car body A_k the height
//! `z_k = z_1 + Σ_{j<k} [(d_{h,j} − d_j) θ_j + (d_{j+1} − d_{h,j}) θ_{j+1}]`, so M_v, C_v, K_v
//! are dense over (z_1, θ_1 … θ_n) and so are the factor of S_vv and the history products.
//! Here the pitch θ_F of the front body of every hinge k is replaced by the hinge height
//! `h_k = z_F + (d_{h,k} − d_F) θ_F` (same lever convention, distances rearwards); the other
//! DOFs are kept. Then every body depends on at most two coordinates:
//!
//! ```text
//! first body:   z_1 = z_1,                θ_1 = (h_1 − z_1) / (d_{h,1} − d_1)
//! middle body:  θ_k = (h_k − h_{k−1}) / (d_{h,k} − d_{h,k−1}),   z_k = h_{k−1} + (d_k − d_{h,k−1}) θ_k
//! last body:    θ_n = θ_n,                z_n = h_{n−1} + (d_n − d_{h,n−1}) θ_n
//! ```
//!
//! and M, C, K in q (`Tᵀ A T`) are banded along the section. T is constant, so Newmark in q
//! gives the same x_v = T q to round-off. Trains without hinges, and any hinge layout other
//! than chains of bodies with pitch DOFs (first body with its own z), keep T = I and skip the
//! transform.
//!
//! **Exact zeros.** Tᵀ A T is formed in floating point from the dense seed blocks, so entries
//! that vanish in exact arithmetic (e.g. h_1 with h_5) come out as cancellation residue
//! (~1e-16 of the diagonal). Entries with `|a_ij| ≤ DROP · sqrt(|a_ii a_jj|)` (diagonal of the
//! full train matrix in q, wheelsets included) are set to zero; the test checks that the
//! dropped entries are residue (outside the pattern the bodies' kinematics allow, and
//! ‖Tᵀ A T − A_q‖ ≤ 1e-13 ‖A‖).

use nalgebra::DMatrix;

use super::run_value::{sadd, Lanes, ZERO};
use crate::vehicle::{DofMap, VehicleMatrices};

/// Relative size below which an entry of a transformed block is cancellation residue.
pub const DROP: f64 = 1e-12;

/// `x_v = T q` and its inverse, each row a short linear combination.
#[derive(Debug, Clone)]
pub struct HingeCoordinates {
    n: usize,
    /// Row i of T: `x_v[i] = Σ c · q[j]` over `(j, c)` (≤ 2 entries); empty when T = I.
    t_rows: Vec<Vec<(usize, f64)>>,
    /// Row j of T⁻¹: `q[j] = Σ c · x_v[i]`; empty when T = I.
    inv_rows: Vec<Vec<(usize, f64)>>,
    /// Per hinge, the q index of its height h_k (the index of the front body's pitch).
    heights: Vec<usize>,
}

impl HingeCoordinates {
    /// T for the vehicle DOFs of `map` (identity when it has no hinges or another layout).
    pub fn new(map: &DofMap) -> Self {
        Self::hinged(map).unwrap_or_else(|| Self::identity(map.n_vehicle_dofs))
    }

    /// T = I on `n` DOFs (the seed coordinates; also the reference of the tests).
    pub fn identity(n: usize) -> Self {
        HingeCoordinates {
            n,
            t_rows: Vec::new(),
            inv_rows: Vec::new(),
            heights: Vec::new(),
        }
    }

    fn hinged(map: &DofMap) -> Option<Self> {
        let n = map.n_vehicle_dofs;
        if map.hinges.is_empty() {
            return None;
        }
        let mut t_rows: Vec<Vec<(usize, f64)>> = (0..n).map(|i| vec![(i, 1.0)]).collect();
        let mut inv_rows = t_rows.clone();
        let mut heights = Vec::with_capacity(map.hinges.len());
        for (k, hinge) in map.hinges.iter().enumerate() {
            let front = map.bodies.get(hinge.front_body)?;
            let rear = map.bodies.get(hinge.rear_body)?;
            let pitch = front.pitch.filter(|&p| p < n)?;
            // The rear body must hang on this hinge alone (z from the expression) and pitch.
            if rear.bounce.is_some() || rear.pitch.is_none_or(|p| p >= n) {
                return None;
            }
            // What the front body's pitch is measured from: its own z or the hinge ahead.
            let ahead = map.hinges[..k]
                .iter()
                .position(|h| h.rear_body == hinge.front_body);
            let (base, d_base) = match (front.bounce, ahead) {
                (Some(z), None) if z < n => (z, front.distance_from_front),
                (None, Some(j)) => (heights[j], map.hinges[j].distance_from_front),
                _ => return None,
            };
            let lever = hinge.distance_from_front - d_base;
            if !(lever.is_finite() && lever.abs() > 0.0) {
                return None;
            }
            t_rows[pitch] = vec![(pitch, 1.0 / lever), (base, -1.0 / lever)];
            // h_k = (height of the front body's reference point) + lever arm · θ_F.
            let mut h = map.bounce_expression(hinge.front_body);
            h.push((pitch, hinge.distance_from_front - front.distance_from_front));
            inv_rows[pitch] = merge(h);
            heights.push(pitch);
        }
        Some(HingeCoordinates {
            n,
            t_rows,
            inv_rows,
            heights,
        })
    }

    /// T = I: the seed coordinates themselves.
    pub fn is_identity(&self) -> bool {
        self.t_rows.is_empty()
    }

    /// Per hinge, the index in q of its height.
    pub fn heights(&self) -> &[usize] {
        &self.heights
    }

    /// T as a dense matrix (n_v × n_v).
    pub fn matrix(&self) -> DMatrix<f64> {
        if self.is_identity() {
            return DMatrix::identity(self.n, self.n);
        }
        let mut t = DMatrix::zeros(self.n, self.n);
        for (i, row) in self.t_rows.iter().enumerate() {
            for &(j, c) in row {
                t[(i, j)] += c;
            }
        }
        t
    }

    /// T⁻¹ as a dense matrix, from the closed-form rows (not by inversion).
    pub fn inverse_matrix(&self) -> DMatrix<f64> {
        if self.is_identity() {
            return DMatrix::identity(self.n, self.n);
        }
        let mut t = DMatrix::zeros(self.n, self.n);
        for (j, row) in self.inv_rows.iter().enumerate() {
            for &(i, c) in row {
                t[(j, i)] += c;
            }
        }
        t
    }

    /// `x = T q` (seed coordinates from hinge coordinates).
    pub fn to_seed(&self, q: &[f64], x: &mut [f64]) {
        apply(&self.t_rows, q, x);
    }

    /// `x = T q` of every SIMD lane.
    pub fn to_seed_lanes(&self, q: &[Lanes], x: &mut [Lanes]) {
        if self.is_identity() {
            x.copy_from_slice(q);
            return;
        }
        for (o, row) in x.iter_mut().zip(&self.t_rows) {
            *o = ZERO;
            for &(j, c) in row {
                *o = sadd(*o, c, q[j]);
            }
        }
    }

    /// `q = T⁻¹ x`.
    pub fn to_hinge(&self, x: &[f64], q: &mut [f64]) {
        apply(&self.inv_rows, x, q);
    }

    /// The vertical displacement of body `body`'s reference point as `Σ c · q[j]`: the
    /// closed form of `bounce_expression(body) · T` (≤ 2 terms in a hinged section).
    pub fn bounce_expression(&self, map: &DofMap, body: usize) -> Vec<(usize, f64)> {
        if self.is_identity() {
            return map.bounce_expression(body);
        }
        let Some(info) = map.bodies.get(body) else {
            return Vec::new();
        };
        if self.heights.is_empty() {
            // Any other T (tests): the seed expression times T.
            let e = map.bounce_expression(body);
            return merge(
                e.iter()
                    .flat_map(|&(i, c)| self.t_rows[i].iter().map(move |&(j, t)| (j, c * t)))
                    .collect(),
            );
        }
        if let Some(z) = info.bounce {
            return vec![(z, 1.0)];
        }
        let Some(k) = map.hinges.iter().position(|h| h.rear_body == body) else {
            return Vec::new();
        };
        let Some(pitch) = info.pitch else {
            return Vec::new();
        };
        // z = h_k + (d − d_h) θ, θ by its row of T.
        let lever = info.distance_from_front - map.hinges[k].distance_from_front;
        let mut e = vec![(self.heights[k], 1.0)];
        e.extend(self.t_rows[pitch].iter().map(|&(j, c)| (j, lever * c)));
        merge(e)
    }

    /// The train's vehicle blocks in q: `Tᵀ M_v T`, `Tᵀ C_v T`, `Tᵀ K_v T`, `Tᵀ C_vw`,
    /// `Tᵀ K_vw`, `Tᵀ P_v`, residue dropped (see the module docs); wheelset blocks unchanged.
    pub fn vehicle_matrices(&self, m: &VehicleMatrices) -> VehicleMatrices {
        if self.is_identity() {
            return m.clone();
        }
        let mut q = m.clone();
        for (v, vw, w) in [
            (&mut q.mass_v, None, &m.mass_w),
            (&mut q.damping_v, Some(&mut q.damping_vw), &m.damping_w),
            (
                &mut q.stiffness_v,
                Some(&mut q.stiffness_vw),
                &m.stiffness_w,
            ),
        ] {
            *v = self.transpose_times(&self.times(v));
            let d_v: Vec<f64> = v.diagonal().iter().copied().collect();
            let d_w: Vec<f64> = w.diagonal().iter().copied().collect();
            drop_residue(v, &d_v, &d_v);
            if let Some(vw) = vw {
                *vw = self.transpose_times(vw);
                drop_residue(vw, &d_v, &d_w);
            }
        }
        q.gravity_v = self
            .transpose_times(&DMatrix::from_column_slice(
                self.n,
                1,
                m.gravity_v.as_slice(),
            ))
            .column(0)
            .into_owned();
        q
    }

    /// `A T` over the stored entries of T (≤ 2 a row): column j of the product is
    /// Σ_i T_ij · column i of A.
    fn times(&self, a: &DMatrix<f64>) -> DMatrix<f64> {
        let mut out = DMatrix::zeros(a.nrows(), self.n);
        for (i, row) in self.t_rows.iter().enumerate() {
            for &(j, c) in row {
                out.column_mut(j).axpy(c, &a.column(i), 1.0);
            }
        }
        out
    }

    /// `Tᵀ A` over the stored entries of T: row j of the product is Σ_i T_ij · row i of A.
    fn transpose_times(&self, a: &DMatrix<f64>) -> DMatrix<f64> {
        let mut out = DMatrix::zeros(self.n, a.ncols());
        for col in 0..a.ncols() {
            for (i, row) in self.t_rows.iter().enumerate() {
                for &(j, c) in row {
                    out[(j, col)] += c * a[(i, col)];
                }
            }
        }
        out
    }
}

/// Sets `a_ij` to zero where `|a_ij| ≤ DROP · sqrt(|d_i e_j|)`.
fn drop_residue(a: &mut DMatrix<f64>, d: &[f64], e: &[f64]) {
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            if a[(i, j)].abs() <= DROP * (d[i] * e[j]).abs().sqrt() {
                a[(i, j)] = 0.0;
            }
        }
    }
}

/// `out[i] = Σ c · x[j]` over row i; a copy when `rows` is empty (T = I).
#[inline]
fn apply(rows: &[Vec<(usize, f64)>], x: &[f64], out: &mut [f64]) {
    if rows.is_empty() {
        out.copy_from_slice(x);
        return;
    }
    for (o, row) in out.iter_mut().zip(rows) {
        *o = row.iter().map(|&(j, c)| c * x[j]).sum();
    }
}

/// Sums the coefficients of repeated indices, in order of first appearance.
fn merge(terms: Vec<(usize, f64)>) -> Vec<(usize, f64)> {
    let mut out: Vec<(usize, f64)> = Vec::with_capacity(terms.len());
    for (i, c) in terms {
        match out.iter_mut().find(|(j, _)| *j == i) {
            Some((_, s)) => *s += c,
            None => out.push((i, c)),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::coupling::passage::simulate_vbi_in;
    use crate::coupling::{simulate_vbi, VbiOptions, VbiResponse, VbiTrain};
    use crate::irregularity::TrackSpectra;
    use crate::irregularity::{spectral_profile, IrregularityProfile, SpectralProfileOptions};
    use crate::modal::{ModalBridge, OutputPoints, RailLine};
    use crate::passage::{Response, Track};
    use crate::vehicle::data_file::catalogue_train;
    use crate::vehicle::BodyKind;

    const HINGED: [&str; 4] = ["HSLM-A1", "HSLM-A10", "RENFE-S100", "RENFE-S102"];
    const CONVENTIONAL: &str = "Metro-Type-A-8";

    fn train(name: &str) -> VbiTrain {
        VbiTrain::from_params(&catalogue_train(name).unwrap()).unwrap()
    }

    fn fro(a: &DMatrix<f64>) -> f64 {
        a.norm()
    }

    /// The q indices each vehicle body's pose depends on (z, θx, θy), and, per body, the
    /// bodies it can be tied to by a suspension: itself, its parent and children, the other
    /// body of its hinge and the children of the front body sitting at the hinge (Jacobs
    /// bogies). Entries of a matrix in q outside these pairs vanish in exact arithmetic.
    fn predicted_pattern(map: &DofMap, c: &HingeCoordinates) -> DMatrix<bool> {
        let (n_v, n) = (map.n_vehicle_dofs, map.n_dofs());
        let q_of = |b: usize| -> Vec<usize> {
            let info = &map.bodies[b];
            if info.kind == BodyKind::Wheelset {
                return vec![info.bounce.unwrap(), info.roll.unwrap()];
            }
            let mut q: Vec<usize> = c.bounce_expression(map, b).iter().map(|t| t.0).collect();
            q.extend(info.roll);
            if let Some(p) = info.pitch {
                q.extend(c.t_rows[p].iter().map(|t| t.0));
            }
            q
        };
        let nb = map.bodies.len();
        let mut tied = DMatrix::from_fn(nb, nb, |a, b| {
            a == b || map.bodies[a].parent == Some(b) || map.bodies[b].parent == Some(a)
        });
        for h in &map.hinges {
            let (f, r) = (h.front_body, h.rear_body);
            tied[(f, r)] = true;
            tied[(r, f)] = true;
            for (k, body) in map.bodies.iter().enumerate() {
                if body.parent == Some(f) {
                    tied[(k, r)] = true;
                    tied[(r, k)] = true;
                }
            }
        }
        let mut pattern = DMatrix::from_element(n, n, false);
        for a in 0..nb {
            for b in 0..nb {
                if tied[(a, b)] {
                    for &i in &q_of(a) {
                        for &j in &q_of(b) {
                            pattern[(i, j)] = true;
                        }
                    }
                }
            }
        }
        assert_eq!(pattern.nrows(), n_v + map.n_wheelset_dofs);
        pattern
    }

    /// Largest |a_ij| / sqrt(|d_i e_j|) over the entries outside `pattern` (offset rows and
    /// columns into it), and whether every non-zero of `kept` lies inside.
    fn outside(
        exact: &DMatrix<f64>,
        kept: &DMatrix<f64>,
        d: &[f64],
        e: &[f64],
        pattern: &DMatrix<bool>,
        col_offset: usize,
    ) -> (f64, bool) {
        let mut worst = 0.0_f64;
        let mut inside = true;
        for j in 0..exact.ncols() {
            for i in 0..exact.nrows() {
                let scale = (d[i] * e[j]).abs().sqrt();
                if pattern[(i, j + col_offset)] {
                    continue;
                }
                worst = worst.max(exact[(i, j)].abs() / scale);
                inside &= kept[(i, j)] == 0.0;
            }
        }
        (worst, inside)
    }

    /// T from the DofMap has ≤ 2 entries a row and the closed-form T⁻¹ (‖T⁻¹T − I‖ ≤ 1e-13);
    /// the car-body heights in q are `bounce_expression · T` (1e-13 of the largest
    /// coefficient) with ≤ 2 terms; the blocks in q equal Tᵀ(·)T, Tᵀ(·) to 1e-13 of the seed
    /// block's norm, and what was dropped lies outside the pattern the body kinematics allow
    /// and is round-off (≤ 1e-14 of sqrt(|a_ii a_jj|), against DROP = 1e-12), while the kept
    /// entries lie inside it. Trains without hinges keep T = I.
    #[test]
    fn hinge_coordinates_band_the_vehicle_matrices_exactly() {
        assert!(HingeCoordinates::new(train(CONVENTIONAL).dof_map()).is_identity());
        for name in HINGED {
            let tr = train(name);
            let map = tr.dof_map();
            let c = HingeCoordinates::new(map);
            assert!(!c.is_identity(), "{name}");
            assert_eq!(c.heights().len(), map.hinges.len());
            assert!(c.t_rows.iter().all(|r| r.len() <= 2));
            let (t, ti) = (c.matrix(), c.inverse_matrix());
            let n_v = map.n_vehicle_dofs;
            let err = (&ti * &t - DMatrix::identity(n_v, n_v)).amax();
            assert!(err < 1e-13, "{name}: T⁻¹T − I = {err:.1e}");
            for &b in &tr.car_bodies() {
                let seed = map.bounce_expression(b);
                let mut row = DMatrix::zeros(1, n_v);
                for &(i, v) in &seed {
                    row[(0, i)] += v;
                }
                let via_t = &row * &t;
                let q = c.bounce_expression(map, b);
                assert!(q.len() <= 2, "{name}: body {b}: {q:?}");
                let mut closed = DMatrix::zeros(1, n_v);
                for &(i, v) in &q {
                    closed[(0, i)] += v;
                }
                let scale = seed.iter().map(|t| t.1.abs()).fold(1.0, f64::max);
                assert!(
                    (&via_t - &closed).amax() < 1e-13 * scale,
                    "{name}: body {b}"
                );
            }

            let m = tr.matrices();
            let mq = c.vehicle_matrices(m);
            let pattern = predicted_pattern(map, &c);
            let tt = t.transpose();
            let (mut worst, mut seed_nnz, mut q_nnz) = (0.0_f64, 0, 0);
            for (v, vq, vw, vwq, w) in [
                (&m.mass_v, &mq.mass_v, None, None, &m.mass_w),
                (
                    &m.damping_v,
                    &mq.damping_v,
                    Some(&m.damping_vw),
                    Some(&mq.damping_vw),
                    &m.damping_w,
                ),
                (
                    &m.stiffness_v,
                    &mq.stiffness_v,
                    Some(&m.stiffness_vw),
                    Some(&mq.stiffness_vw),
                    &m.stiffness_w,
                ),
            ] {
                let exact = &tt * v * &t;
                let gap = fro(&(&exact - vq));
                assert!(gap <= 1e-13 * fro(v), "{name}: ‖TᵀAT − A_q‖ = {gap:.2e}");
                let d: Vec<f64> = exact.diagonal().iter().copied().collect();
                let (r, inside) = outside(&exact, vq, &d, &d, &pattern, 0);
                assert!(inside && r <= 1e-14, "{name}: outside the band {r:.2e}");
                worst = worst.max(r);
                seed_nnz += v.iter().filter(|x| **x != 0.0).count();
                q_nnz += vq.iter().filter(|x| **x != 0.0).count();
                if let (Some(vw), Some(vwq)) = (vw, vwq) {
                    let exact = &tt * vw;
                    let gap = fro(&(&exact - vwq));
                    assert!(
                        gap <= 1e-13 * fro(vw),
                        "{name}: ‖TᵀA_vw − A_vw,q‖ = {gap:.2e}"
                    );
                    let e: Vec<f64> = w.diagonal().iter().copied().collect();
                    let (r, inside) = outside(&exact, vwq, &d, &e, &pattern, n_v);
                    assert!(inside && r <= 1e-14, "{name}: vw outside the band {r:.2e}");
                    worst = worst.max(r);
                }
            }
            let p = &tt * &m.gravity_v;
            assert!((&p - &mq.gravity_v).amax() <= 1e-13 * m.gravity_v.amax());
            eprintln!(
                "{name}: M, C, K stored entries {seed_nnz} (seed) → {q_nnz} (q); \
                 largest dropped residue {worst:.1e} of sqrt(|a_ii a_jj|)"
            );
        }
    }

    /// A 25 m span with three exact modes on two rail lines with the same shapes.
    fn span() -> (ModalBridge, OutputPoints) {
        let (x, values, slopes) = crate::test_support::ss_span_shapes(25.0, 1.5e4, 3, 51);
        let nm = 3;
        let rail = |name: &str| {
            RailLine::new(name, x.clone(), values.clone(), Some(slopes.clone()), nm).unwrap()
        };
        let (right, left) = (rail("right"), rail("left"));
        let outputs = OutputPoints::along_rail(&right, &[6.25, 12.5]).unwrap();
        let bridge = ModalBridge::new(vec![5.0, 20.0, 45.0], vec![0.01; 3], vec![right, left]);
        (bridge.unwrap(), outputs)
    }

    fn rel_diff(a: &[f64], b: &[f64]) -> f64 {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs() / y.abs().max(1e-300))
            .fold(0.0, f64::max)
    }

    /// `x_v = T D q'` with a diagonal D that is not a power of two: the same coordinates
    /// with other round-off.
    fn rescaled(c: &HingeCoordinates) -> HingeCoordinates {
        let d: Vec<f64> = (0..c.n)
            .map(|i| 1.0 + 0.37 * (1.7 * i as f64).sin())
            .collect();
        let t = c.matrix();
        let ti = c.inverse_matrix();
        let rows =
            |m: &DMatrix<f64>, scale: &dyn Fn(usize, usize) -> f64| -> Vec<Vec<(usize, f64)>> {
                (0..c.n)
                    .map(|i| {
                        (0..c.n)
                            .filter(|&j| m[(i, j)] != 0.0)
                            .map(|j| (j, m[(i, j)] * scale(i, j)))
                            .collect()
                    })
                    .collect()
            };
        HingeCoordinates {
            n: c.n,
            t_rows: rows(&t, &|_, j| d[j]),
            inv_rows: rows(&ti, &|i, _| 1.0 / d[i]),
            heights: Vec::new(),
        }
    }

    /// Newmark is invariant under the constant change of coordinates x_v = T q: a passage
    /// stepped in q equals the one stepped in the seed's DOFs (operators built with T = I,
    /// the old path) to round-off, on smooth and irregular rails (left and right rails differ,
    /// so roll is excited). Car-body acceleration peaks and the recorded x_v agree to 1e-6
    /// (of the peak). Deck acceleration peaks: to 1e-9, or to twice the seed path's own
    /// round-off spread when that is larger. The seed DOFs are ill-conditioned (S_vv scaled
    /// to unit diagonal: condition ~1e3 against ~8 in q), so the old path disagrees with
    /// itself under an equivalent rescaling of its DOFs by up to 4e-9 on these peaks (HSLM-A1,
    /// measured), more than it disagrees with the run in q; the run in q rescaled the same way
    /// moves 4–8× less (HSLM-A1, A10; asserted: at most half, where the seed path's spread is
    /// above 1e-9). Trains without hinges take the identical path (T = I, no transform).
    #[test]
    fn a_passage_in_hinge_coordinates_equals_the_seed_coordinate_passage() {
        let (bridge, outputs) = span();
        let rough = spectral_profile(
            &TrackSpectra::german_low(),
            &SpectralProfileOptions::new(-500.0, 600.0, 7),
        )
        .unwrap();
        let track = Track::new(0, 1);
        let opts = VbiOptions {
            record_vehicle: true,
            ..VbiOptions::default()
        };
        let (np, speed) = (outputs.len(), 290.0 / 3.6);
        let deck = |a: &VbiResponse, b: &VbiResponse| {
            rel_diff(
                &Response::max_abs(&a.bridge.acceleration, np),
                &Response::max_abs(&b.bridge.acceleration, np),
            )
        };
        let body = |a: &VbiResponse, b: &VbiResponse| {
            let nb = a.car_body_labels.len();
            rel_diff(
                &Response::max_abs(&a.car_body_acceleration, nb),
                &Response::max_abs(&b.car_body_acceleration, nb),
            )
        };
        let x_v = |a: &VbiResponse, b: &VbiResponse| {
            let (x, y) = (
                &a.vehicle.as_ref().unwrap().displacement,
                &b.vehicle.as_ref().unwrap().displacement,
            );
            let peak = y.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
            x.iter()
                .zip(y)
                .map(|(u, v)| (u - v).abs())
                .fold(0.0, f64::max)
                / peak
        };
        for profile in [&IrregularityProfile::zero(), &rough] {
            let tr = train(CONVENTIONAL);
            let run = |c| simulate_vbi_in(&bridge, &tr, track, speed, &outputs, profile, &opts, c);
            let q = simulate_vbi(&bridge, &tr, track, speed, &outputs, profile, &opts).unwrap();
            let seed = run(HingeCoordinates::identity(tr.n_vehicle_dofs())).unwrap();
            assert_eq!(q.bridge.acceleration, seed.bridge.acceleration);
            assert_eq!(q.car_body_acceleration, seed.car_body_acceleration);
            for name in HINGED {
                let tr = train(name);
                let run = |c| {
                    simulate_vbi_in(&bridge, &tr, track, speed, &outputs, profile, &opts, c)
                        .unwrap()
                };
                let c = HingeCoordinates::new(tr.dof_map());
                let identity = HingeCoordinates::identity(tr.n_vehicle_dofs());
                let q = simulate_vbi(&bridge, &tr, track, speed, &outputs, profile, &opts).unwrap();
                let (q_d, seed, seed_d) = (
                    run(rescaled(&c)),
                    run(identity.clone()),
                    run(rescaled(&identity)),
                );
                let (d_q, d_seed, d_diff) = (deck(&q_d, &q), deck(&seed_d, &seed), deck(&q, &seed));
                let (b, x) = (body(&q, &seed), x_v(&q, &seed));
                eprintln!(
                    "{name}: q vs seed: deck {d_diff:.1e}, car body {b:.1e}, x_v {x:.1e}; \
                     own spread: seed {d_seed:.1e}, q {d_q:.1e}"
                );
                assert!(
                    d_diff <= 1e-9_f64.max(2.0 * d_seed),
                    "{name}: deck peaks {d_diff:.2e}"
                );
                // Where the seed path's own spread is above the round-off level of these peaks
                // (1e-9, as above), the run in q must spread at most half as much; elsewhere
                // both are round-off (RENFE-S100: 2–3e-10 in either coordinates, and which of
                // the two is larger changes with the last bits of the step).
                let bound = if d_seed > 1e-9 { 0.5 * d_seed } else { 1e-9 };
                assert!(
                    d_q <= bound,
                    "{name}: q spread {d_q:.1e} > {bound:.1e} (seed {d_seed:.1e})"
                );
                assert!(
                    b < 1e-6 && x < 1e-6,
                    "{name}: car body {b:.2e}, x_v {x:.2e}"
                );
            }
        }
    }

    /// The public accessors return the seed's x_v: `VbiStepper::vehicle_state` of a run in
    /// q against the same run in the seed's DOFs, after 1500 steps (HSLM-A10 on the bridge),
    /// to 1e-6 of the largest value (the round-off spread of ẍ_v, see above); and
    /// `LaneStepper::vehicle_acceleration` of a one-run batch equal to the single run's.
    #[test]
    fn the_steppers_report_the_seed_vehicle_dofs() {
        use crate::coupling::passage::plan_run;
        use crate::coupling::{CoupledOperators, VbiStepper};
        use crate::coupling::{LaneRun, LaneStepper};
        let (bridge, outputs) = span();
        let tr = train("HSLM-A10");
        let profile = IrregularityProfile::zero();
        let opts = VbiOptions::default();
        let plan = plan_run(
            &bridge,
            &tr,
            Track::new(0, 1),
            80.0,
            &outputs,
            &profile,
            &opts,
        )
        .unwrap();
        let ops = CoupledOperators::new(&tr, &bridge, plan.newmark).unwrap();
        assert!(!ops.coordinates().is_identity());
        let identity = HingeCoordinates::identity(tr.n_vehicle_dofs());
        let seed_ops =
            CoupledOperators::in_coordinates(&tr, &bridge, plan.newmark, identity).unwrap();
        let mut q = VbiStepper::new(&ops, &tr, plan.geo, &profile).unwrap();
        let mut x = VbiStepper::new(&seed_ops, &tr, plan.geo, &profile).unwrap();
        let runs = [LaneRun {
            geo: plan.geo,
            profile: &profile,
        }];
        let mut lanes = LaneStepper::batch(&ops, &tr, &runs).unwrap();
        for _ in 0..1500 {
            q.advance().unwrap();
            x.advance().unwrap();
            lanes.advance().unwrap();
        }
        let gap = |a: &[f64], b: &[f64]| {
            let peak = b.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
            a.iter()
                .zip(b)
                .map(|(u, v)| (u - v).abs())
                .fold(0.0, f64::max)
                / peak
        };
        let (xq, vq, aq) = q.vehicle_state();
        let (xq, vq, aq) = (xq.to_vec(), vq.to_vec(), aq.to_vec());
        let (xx, vx, ax) = x.vehicle_state();
        let lane: Vec<f64> = lanes.vehicle_acceleration().iter().map(|v| v[0]).collect();
        let gaps = [gap(&xq, xx), gap(&vq, vx), gap(&aq, ax), gap(&lane, &aq)];
        eprintln!("x_v, ẋ_v, ẍ_v in q vs seed, lanes vs single: {gaps:?}");
        assert!(gaps.iter().all(|g| *g < 1e-6), "{gaps:?}");
        // A lane does the single run's operations: the same bits.
        assert_eq!(gaps[3], 0.0);
    }
}
