//! Mode shapes at the wheels, evaluated the way the rail lines interpolate them, but laid
//! out for the step: nodal values and slopes of all modes side by side, and a cursor per
//! wheel that remembers its segment.
//!
//! [`RailLine::weights`] finds the segment of x by binary search. A wheel advances by v·dt
//! per step (8 cm at 300 km/h and 1 ms, less than a node spacing), so the segment of the
//! previous step, moved a node at a time, is the segment of this step. The weights are the
//! same cubic Hermite basis with the same segment rule (x_i ≤ x < x_{i+1}, the last segment
//! at the last node), and the nodal data are read from the rail line itself
//! ([`RailLine::shape_at`], [`RailLine::slope_at`] at the nodes return them exactly), so the
//! shapes equal `RailLine::shape_at` (tested).

use super::kernels;
use super::run_value::{lanes_at, mul, Lanes, LANES};
use crate::modal::RailLine;

/// Nodal values and slopes of one rail line, `[node][value | slope][mode]`.
#[derive(Debug, Clone)]
pub struct RailTable {
    x: Vec<f64>,
    data: Vec<f64>,
    n_modes: usize,
}

/// Segment and Hermite weights of a wheel on one rail (`None` off the rail).
#[derive(Debug, Clone, Copy)]
pub struct RailPoint {
    segment: usize,
    w: [f64; 4],
    /// Local coordinate (x − x_i)/h in the segment and its length h (for the derivatives).
    s: f64,
    h: f64,
}

impl RailPoint {
    /// The weights of dψ/dx and d²ψ/dx² of the same cubic Hermite basis: ψ′ is continuous
    /// (quadratic per segment), ψ″ linear per segment and in general discontinuous at the
    /// nodes.
    #[inline]
    fn derivative_weights(&self) -> ([f64; 4], [f64; 4]) {
        let (s, h) = (self.s, self.h);
        let s2 = s * s;
        let slope = [
            (6.0 * s2 - 6.0 * s) / h,
            3.0 * s2 - 4.0 * s + 1.0,
            (6.0 * s - 6.0 * s2) / h,
            3.0 * s2 - 2.0 * s,
        ];
        let curvature = [
            (12.0 * s - 6.0) / (h * h),
            (6.0 * s - 4.0) / h,
            (6.0 - 12.0 * s) / (h * h),
            (6.0 * s - 2.0) / h,
        ];
        (slope, curvature)
    }
}

impl RailTable {
    pub fn new(rail: &RailLine) -> Self {
        let x = rail.positions().to_vec();
        let mut data = Vec::with_capacity(2 * x.len() * rail.n_modes());
        for &xi in &x {
            data.extend(rail.shape_at(xi));
            data.extend(rail.slope_at(xi));
        }
        RailTable {
            x,
            data,
            n_modes: rail.n_modes(),
        }
    }

    /// Where `x` is, starting the search from `cursor` (updated); `None` off the line.
    pub fn locate(&self, x: f64, cursor: &mut usize) -> Option<RailPoint> {
        let nodes = &self.x;
        let n = nodes.len();
        if !(x >= nodes[0] && x <= nodes[n - 1]) {
            return None;
        }
        let mut i = (*cursor).min(n - 2);
        while i + 1 < n - 1 && nodes[i + 1] <= x {
            i += 1;
        }
        while i > 0 && nodes[i] > x {
            i -= 1;
        }
        *cursor = i;
        let h = nodes[i + 1] - nodes[i];
        let s = (x - nodes[i]) / h;
        let (s2, s3) = (s * s, s * s * s);
        Some(RailPoint {
            segment: i,
            w: [
                2.0 * s3 - 3.0 * s2 + 1.0,
                h * (s3 - 2.0 * s2 + s),
                -2.0 * s3 + 3.0 * s2,
                h * (s3 - s2),
            ],
            s,
            h,
        })
    }

    /// `[ψ′·a, ψ′·b, ψ″·a]` at `point` (Σ over the modes of the derivatives of the Hermite
    /// interpolant weighted by `a` or `b`; zeros off the line): the four nodal vectors of the
    /// segment are dotted with `a` and `b` once (`kernels::dot2x4`), then weighted.
    #[inline(always)]
    pub fn derivative_dots(&self, point: Option<RailPoint>, a: &[f64], b: &[f64]) -> [f64; 3] {
        let Some(p) = point else {
            return [0.0; 3];
        };
        let n = self.n_modes;
        let (a, b) = (&a[..n], &b[..n]);
        let [v0, d0, v1, d1] = self.basis(p.segment);
        let basis = [&v0[..n], &d0[..n], &v1[..n], &d1[..n]];
        let [da, db] = kernels::dot2x4([a, b], basis, n);
        let (slope, curvature) = p.derivative_weights();
        let weigh =
            |w: [f64; 4], d: [f64; 4]| w[0] * d[0] + w[1] * d[1] + w[2] * d[2] + w[3] * d[3];
        [weigh(slope, da), weigh(slope, db), weigh(curvature, da)]
    }

    /// The four nodal vectors (value_i, slope_i, value_{i+1}, slope_{i+1}) of a segment.
    #[inline]
    fn basis(&self, segment: usize) -> [&[f64]; 4] {
        let nm = self.n_modes;
        let at = |k: usize| &self.data[k * nm..(k + 1) * nm];
        let b = 2 * segment;
        [at(b), at(b + 1), at(b + 2), at(b + 3)]
    }

    /// ψ_j at `point` of every mode (zeros for `None`).
    #[inline(always)]
    pub fn shape(&self, point: Option<RailPoint>, out: &mut [f64]) {
        let out = &mut out[..self.n_modes];
        match point {
            None => out.fill(0.0),
            Some(p) => {
                // Four modes at a time in registers, then the rest (see RailPairTable::rows).
                let n = out.len();
                let [v0, d0, v1, d1] = self.basis(p.segment);
                let b = [&v0[..n], &d0[..n], &v1[..n], &d1[..n]];
                let whole = n & !3;
                for j in (0..whole).step_by(LANES) {
                    out[j..j + LANES].copy_from_slice(&hermite(p.w, b, j));
                }
                for j in whole..n {
                    out[j] =
                        p.w[0] * b[0][j] + p.w[1] * b[1][j] + p.w[2] * b[2][j] + p.w[3] * b[3][j];
                }
            }
        }
    }
}

/// The two Φ rows of a wheelset and the same scaled by `d_inv`:
/// z-row ½(ψ_r + ψ_l), θx-row (ψ_l − ψ_r)/l_v (seed 002 Eq. 6 applied to Eq. 7).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn wheelset_rows(
    right: &RailTable,
    right_at: Option<RailPoint>,
    left: &RailTable,
    left_at: Option<RailPoint>,
    inv_lv: f64,
    d_inv: &[f64],
    rows: &mut [f64],
    scaled: &mut [f64],
) {
    let nm = right.n_modes;
    let zero = [0.0; 4];
    let (wr, sr) = right_at.map_or((zero, 0), |p| (p.w, p.segment));
    let (wl, sl) = left_at.map_or((zero, 0), |p| (p.w, p.segment));
    let [r0, r1, r2, r3] = right.basis(sr);
    let [l0, l1, l2, l3] = left.basis(sl);
    let (z, t) = rows[..2 * nm].split_at_mut(nm);
    let (zs, ts) = scaled[..2 * nm].split_at_mut(nm);
    let d_inv = &d_inv[..nm];
    for j in 0..nm {
        let r = wr[0] * r0[j] + wr[1] * r1[j] + wr[2] * r2[j] + wr[3] * r3[j];
        let l = wl[0] * l0[j] + wl[1] * l1[j] + wl[2] * l2[j] + wl[3] * l3[j];
        z[j] = 0.5 * (r + l);
        t[j] = (l - r) * inv_lv;
        zs[j] = z[j] * d_inv[j];
        ts[j] = t[j] * d_inv[j];
    }
}

/// The z row of Φ of a wheelset on a track whose two rails are one rail line (ψ_r = ψ_l = ψ,
/// the θx row is zero), and the same scaled by `d_inv`.
#[inline(always)]
pub fn bounce_row(
    rail: &RailTable,
    at: Option<RailPoint>,
    d_inv: &[f64],
    row: &mut [f64],
    scaled: &mut [f64],
) {
    rail.shape(at, row);
    let nm = rail.n_modes;
    for j in 0..nm {
        scaled[j] = row[j] * d_inv[j];
    }
}

/// The two rails of a track whose rail lines have the same nodes (rails output at the same
/// stations, the usual case): the half-sum ½(ψ_r + ψ_l) and the difference ψ_l − ψ_r of their
/// nodal values and slopes. A wheelset's z and θx rows (seed 002 Eq. 6 on Eq. 7) are then one
/// Hermite combination each at the common weights, instead of one per rail and two sums.
#[derive(Debug, Clone)]
pub struct RailPairTable {
    half_sum: RailTable,
    diff: RailTable,
}

impl RailPairTable {
    /// The half-sum and difference tables.
    pub fn tables(&self) -> (&RailTable, &RailTable) {
        (&self.half_sum, &self.diff)
    }

    /// `None` unless both tables have exactly the same nodes.
    pub fn new(right: &RailTable, left: &RailTable) -> Option<Self> {
        if right.x != left.x || right.n_modes != left.n_modes {
            return None;
        }
        let combine = |f: fn(f64, f64) -> f64| RailTable {
            x: right.x.clone(),
            data: right
                .data
                .iter()
                .zip(&left.data)
                .map(|(&r, &l)| f(r, l))
                .collect(),
            n_modes: right.n_modes,
        };
        Some(RailPairTable {
            half_sum: combine(|r, l| 0.5 * (r + l)),
            diff: combine(|r, l| l - r),
        })
    }

    /// The z row Σ w ½(ψ_r + ψ_l) and θx row (Σ w (ψ_l − ψ_r)) / l_v at `at` (a point located on
    /// either rail: the nodes are the same), and both scaled by `d_inv`.
    #[inline(always)]
    pub fn rows(
        &self,
        at: Option<RailPoint>,
        inv_lv: f64,
        d_inv: &[f64],
        rows: &mut [f64],
        scaled: &mut [f64],
    ) {
        let nm = self.half_sum.n_modes;
        let (z, t) = rows[..2 * nm].split_at_mut(nm);
        let (zs, ts) = scaled[..2 * nm].split_at_mut(nm);
        let Some(p) = at else {
            for out in [z, t, zs, ts] {
                out.fill(0.0);
            }
            return;
        };
        // One pass, four modes at a time in registers (the loads of a chunk come before its
        // stores, so nothing has to be ruled out to vectorise it); per mode the operations of
        // `RailTable::shape` and then the scalings, in that order.
        let w = p.w;
        let [s0, s1, s2, s3] = self.half_sum.basis(p.segment);
        let [d0, d1, d2, d3] = self.diff.basis(p.segment);
        let s = [&s0[..nm], &s1[..nm], &s2[..nm], &s3[..nm]];
        let d = [&d0[..nm], &d1[..nm], &d2[..nm], &d3[..nm]];
        let d_inv = &d_inv[..nm];
        let whole = nm & !3;
        for j in (0..whole).step_by(LANES) {
            let zj = hermite(w, s, j);
            let tj = mul(hermite(w, d, j), [inv_lv; LANES]);
            let di = lanes_at(d_inv, j);
            z[j..j + LANES].copy_from_slice(&zj);
            t[j..j + LANES].copy_from_slice(&tj);
            zs[j..j + LANES].copy_from_slice(&mul(zj, di));
            ts[j..j + LANES].copy_from_slice(&mul(tj, di));
        }
        for j in whole..nm {
            let zj = w[0] * s[0][j] + w[1] * s[1][j] + w[2] * s[2][j] + w[3] * s[3][j];
            let tj = (w[0] * d[0][j] + w[1] * d[1][j] + w[2] * d[2][j] + w[3] * d[3][j]) * inv_lv;
            (z[j], t[j], zs[j], ts[j]) = (zj, tj, zj * d_inv[j], tj * d_inv[j]);
        }
    }
}

/// `w₀ b₀ + w₁ b₁ + w₂ b₂ + w₃ b₃` over `b_k[j..j + 4]`, lane by lane, summed left to right
/// as `RailTable::shape` sums it.
#[inline(always)]
fn hermite(w: [f64; 4], b: [&[f64]; 4], j: usize) -> Lanes {
    let (b0, b1, b2, b3) = (
        lanes_at(b[0], j),
        lanes_at(b[1], j),
        lanes_at(b[2], j),
        lanes_at(b[3], j),
    );
    let mut r = [0.0; LANES];
    for l in 0..LANES {
        r[l] = w[0] * b0[l] + w[1] * b1[l] + w[2] * b2[l] + w[3] * b3[l];
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The half-sum and difference tables give the rows of the two rails (rounding apart),
    /// and every row writer gives zero rows where a wheelset is off the rails.
    #[test]
    fn pair_rows_equal_the_two_rail_rows() {
        let x = vec![0.0, 0.4, 1.1, 1.5, 2.5, 3.0];
        let nm = 6;
        let shape = |x: f64, j: usize| ((j + 1) as f64 * x).sin() + 0.1 * j as f64;
        let values: Vec<f64> = x
            .iter()
            .flat_map(|&x| (0..nm).map(move |j| shape(x, j)))
            .collect();
        let right = RailLine::new("r", x.clone(), values.clone(), None, nm).unwrap();
        let left_values: Vec<f64> = values.iter().map(|v| 0.7 * v - 0.05).collect();
        let left = RailLine::new("l", x, left_values, None, nm).unwrap();
        let (tr, tl) = (RailTable::new(&right), RailTable::new(&left));
        let pair = RailPairTable::new(&tr, &tl).expect("same nodes");
        let d_inv: Vec<f64> = (0..nm).map(|j| 1.0 / (1.0 + j as f64)).collect();
        for pos in [0.2, 2.9, 1.3, 5.4] {
            let (at_r, at_l) = (tr.locate(pos, &mut 0), tl.locate(pos, &mut 0));
            let (mut rows, mut scaled) = (vec![0.0; 2 * nm], vec![0.0; 2 * nm]);
            wheelset_rows(&tr, at_r, &tl, at_l, 0.7, &d_inv, &mut rows, &mut scaled);
            let (mut prow, mut pscaled) = (vec![0.0; 2 * nm], vec![0.0; 2 * nm]);
            pair.rows(at_r, 0.7, &d_inv, &mut prow, &mut pscaled);
            let (mut bounce, mut bscaled) = (vec![1.0; nm], vec![1.0; nm]);
            bounce_row(&tr, at_r, &d_inv, &mut bounce, &mut bscaled);
            for j in 0..2 * nm {
                assert!((prow[j] - rows[j]).abs() <= 1e-15, "x {pos}, entry {j}");
                assert_eq!(pscaled[j], prow[j] * d_inv[j % nm]);
            }
            if at_r.is_none() {
                assert!(rows.iter().chain(&prow).chain(&bounce).all(|&v| v == 0.0));
            }
        }
    }

    #[test]
    fn equals_the_rail_line_interpolation_forwards_backwards_and_at_nodes() {
        let x = vec![0.0, 0.4, 1.1, 1.5, 2.5, 3.0];
        let nm = 2;
        let values: Vec<f64> = x
            .iter()
            .flat_map(|&x: &f64| [x.sin(), (2.0 * x).cos()])
            .collect();
        let rail = RailLine::new("r", x.clone(), values, None, nm).unwrap();
        let table = RailTable::new(&rail);
        let mut cursor = 0;
        let mut got = vec![0.0; nm];
        let mut probes: Vec<f64> = (-5..=35).map(|i| i as f64 * 0.1).collect();
        probes.extend(x.iter().copied());
        probes.extend((-5..=35).rev().map(|i| i as f64 * 0.1 + 0.013));
        for &p in &probes {
            table.shape(table.locate(p, &mut cursor), &mut got);
            let want = rail.shape_at(p);
            for j in 0..nm {
                assert!(
                    (got[j] - want[j]).abs() <= 1e-15,
                    "x = {p}: {got:?} vs {want:?}"
                );
            }
        }
    }
}
