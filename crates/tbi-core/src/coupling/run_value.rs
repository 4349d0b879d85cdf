//! The value type of the coupled stepper: one run (`f64`) or a batch of runs side by side
//! ([`Lanes`], one run per SIMD lane).
//!
//! A sweep runs one train at many speeds: the same matrices, different states. The stepper
//! ([`super::stepper::VbiStepper`]) is written once over a [`RunValue`]; with [`Lanes`] every
//! multiply or add of the step serves [`LANES`] runs in one SIMD instruction. Per lane the
//! arithmetic is exactly that of `f64` (the same operations in the same order: the portable
//! kernels of [`super::kernels`] and [`super::sparse`] are generic over the value, and the
//! `f64` overrides below are their dispatched, bit-identical versions), so a run's numbers do
//! not depend on whether it was stepped alone or in a batch, nor on the batch's other runs.

use super::kernels;
use super::newmark::NewmarkConstants;
use super::sparse::SparseRows;

/// Runs stepped together in a batch. Four f64 fill one AVX2 register.
pub const LANES: usize = 4;

/// One value for each run of a batch.
pub type Lanes = [f64; LANES];

pub const ZERO: Lanes = [0.0; LANES];

/// `v[j..j + LANES]` by value (one bounds check; in registers, not aliasing any output).
#[inline(always)]
pub fn lanes_at(v: &[f64], j: usize) -> Lanes {
    let mut r = ZERO;
    r.copy_from_slice(&v[j..j + LANES]);
    r
}

/// `acc + s a`. By value, so that the compiler sees four independent lanes (one SIMD
/// multiply and add) rather than stores that might alias the operands.
#[inline(always)]
pub fn sadd(acc: Lanes, s: f64, a: Lanes) -> Lanes {
    let mut r = acc;
    for l in 0..LANES {
        r[l] += s * a[l];
    }
    r
}

/// `a ⊙ b`.
#[inline(always)]
pub fn mul(a: Lanes, b: Lanes) -> Lanes {
    let mut r = a;
    for l in 0..LANES {
        r[l] *= b[l];
    }
    r
}

/// A value of the coupled step for [`RunValue::WIDTH`] runs at once, with the element-wise
/// arithmetic of one run per lane (no reassociation, no fused multiply-add), and the kernels
/// of the step. The kernels' default bodies are the portable ones; `f64` overrides them with
/// its runtime-dispatched versions (AVX2 across the modes), which give the same bits.
pub trait RunValue: Copy + std::fmt::Debug + Send + Sync + 'static {
    /// Runs carried.
    const WIDTH: usize;
    const ZERO: Self;

    fn splat(v: f64) -> Self;
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self;
    fn lane(self, l: usize) -> f64;
    fn lane_mut(&mut self, l: usize) -> &mut f64;
    fn add(self, o: Self) -> Self;
    fn sub(self, o: Self) -> Self;
    fn mul(self, o: Self) -> Self;
    /// `self · s`.
    fn scale(self, s: f64) -> Self;
    fn div(self, o: Self) -> Self;
    fn sqrt(self) -> Self;
    /// Each lane where 0 < value < ∞, else 1 (so that nothing divides by zero), and the bit
    /// mask of the lanes that were not.
    fn positive_or_one(self) -> (Self, u32);

    /// [`NewmarkConstants::history`] per lane.
    #[inline(always)]
    fn newmark_history(nk: &NewmarkConstants, y: Self, v: Self, a: Self) -> (Self, Self) {
        let (mut u, mut w) = (Self::ZERO, Self::ZERO);
        for l in 0..Self::WIDTH {
            (*u.lane_mut(l), *w.lane_mut(l)) = nk.history(y.lane(l), v.lane(l), a.lane(l));
        }
        (u, w)
    }

    /// [`NewmarkConstants::update`] per lane.
    #[inline(always)]
    fn newmark_update(
        nk: &NewmarkConstants,
        y_new: Self,
        y: Self,
        v: Self,
        a: Self,
    ) -> (Self, Self) {
        let (mut vn, mut an) = (Self::ZERO, Self::ZERO);
        for l in 0..Self::WIDTH {
            (*vn.lane_mut(l), *an.lane_mut(l)) =
                nk.update(y_new.lane(l), y.lane(l), v.lane(l), a.lane(l));
        }
        (vn, an)
    }

    /// [`kernels::project`].
    #[inline(always)]
    fn project(cols: &[Self], n: usize, p: usize, v: &[Self], out: &mut [Self]) {
        kernels::project_generic(cols, n, p, v, out)
    }

    /// [`kernels::project_pair`].
    #[inline(always)]
    fn project_pair(
        cols: &[Self],
        n: usize,
        p: usize,
        [u, w]: [&[Self]; 2],
        [out_u, out_w]: [&mut [Self]; 2],
    ) {
        kernels::project_generic(cols, n, p, u, out_u);
        kernels::project_generic(cols, n, p, w, out_w);
    }

    /// [`kernels::combine`].
    #[inline(always)]
    fn combine(cols: &[Self], n: usize, p: usize, alpha: f64, coef: &[Self], out: &mut [Self]) {
        kernels::combine_generic(cols, n, p, alpha, coef, out)
    }

    /// [`kernels::gram`].
    #[inline(always)]
    fn gram(a: &[Self], b: &[Self], n: usize, p: usize, add: &[Self], z: &mut [Self], ps: usize) {
        kernels::gram_generic(a, b, n, p, add, z, ps)
    }

    /// [`kernels::cholesky_with_rhs`]; the mask of the lanes whose matrix is not positive
    /// definite (0: all factored).
    #[inline(always)]
    fn cholesky_with_rhs(
        z: &mut [Self],
        p: usize,
        ps: usize,
        inv_diag: &mut [Self],
        col: &mut [Self],
    ) -> u32 {
        kernels::check_factor(z.len(), p, p + 1, ps, inv_diag.len(), col.len());
        kernels::cholesky_generic(z, p, p + 1, ps, inv_diag, col)
    }

    /// [`SparseRows::mul_add`].
    #[inline(always)]
    fn sparse_mul_add(m: &SparseRows, s: f64, x: &[Self], y: &mut [Self]) {
        m.mul_add_runs(s, x, y)
    }

    /// [`SparseRows::mul_offset`].
    #[inline(always)]
    fn sparse_mul_offset(m: &SparseRows, x: &[Self], c: &[f64], y: &mut [Self]) {
        m.mul_offset_runs(x, c, y)
    }

    /// [`SparseRows::mul_add_transposed`].
    #[inline(always)]
    fn sparse_mul_add_transposed(m: &SparseRows, s: f64, x: &[Self], y: &mut [Self]) {
        m.mul_add_transposed_runs(s, x, y)
    }

    /// `out` lane l = M_l x lane l for rows below p_l = `size(l)` (M_l the p_l × p_l
    /// column-major matrix `m(l)`), zero from p_l to p; `scratch` ≥ 2 p values.
    fn project_square_each<'m>(
        m: impl Fn(usize) -> (&'m [f64], usize),
        p: usize,
        x: &[Self],
        out: &mut [Self],
        scratch: &mut [f64],
    );

    /// Where run `l` writes its rows of one contact slot, `n` values each of Φ and Φ D_b⁻¹:
    /// one run writes into `rows` and `scaled` themselves, a batch into its share of
    /// `scratch` (≥ 2 WIDTH n values), interleaved by [`RunValue::gather_rows`].
    fn rows_of<'r>(
        rows: &'r mut [Self],
        scaled: &'r mut [Self],
        scratch: &'r mut [f64],
        l: usize,
    ) -> (&'r mut [f64], &'r mut [f64]);

    /// The runs' rows written by [`RunValue::rows_of`] into lane vectors (nothing for one run).
    fn gather_rows(rows: &mut [Self], scaled: &mut [Self], scratch: &[f64]);
}

impl RunValue for f64 {
    const WIDTH: usize = 1;
    const ZERO: Self = 0.0;

    #[inline(always)]
    fn splat(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        f(0)
    }
    #[inline(always)]
    fn lane(self, _: usize) -> f64 {
        self
    }
    #[inline(always)]
    fn lane_mut(&mut self, _: usize) -> &mut f64 {
        self
    }
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        self + o
    }
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        self - o
    }
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        self * o
    }
    #[inline(always)]
    fn scale(self, s: f64) -> Self {
        self * s
    }
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        self / o
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn positive_or_one(self) -> (Self, u32) {
        let ok = self > 0.0 && self < f64::INFINITY;
        (if ok { self } else { 1.0 }, u32::from(!ok))
    }

    #[inline(always)]
    fn newmark_history(nk: &NewmarkConstants, y: f64, v: f64, a: f64) -> (f64, f64) {
        nk.history(y, v, a)
    }
    #[inline(always)]
    fn newmark_update(nk: &NewmarkConstants, y_new: f64, y: f64, v: f64, a: f64) -> (f64, f64) {
        nk.update(y_new, y, v, a)
    }
    #[inline(always)]
    fn project(cols: &[f64], n: usize, p: usize, v: &[f64], out: &mut [f64]) {
        kernels::project(cols, n, p, v, out)
    }
    #[inline(always)]
    fn project_pair(cols: &[f64], n: usize, p: usize, uw: [&[f64]; 2], out: [&mut [f64]; 2]) {
        kernels::project_pair(cols, n, p, uw, out)
    }
    #[inline(always)]
    fn combine(cols: &[f64], n: usize, p: usize, alpha: f64, coef: &[f64], out: &mut [f64]) {
        kernels::combine(cols, n, p, alpha, coef, out)
    }
    #[inline(always)]
    fn gram(a: &[f64], b: &[f64], n: usize, p: usize, add: &[f64], z: &mut [f64], ps: usize) {
        kernels::gram(a, b, n, p, add, z, ps)
    }
    #[inline(always)]
    fn cholesky_with_rhs(
        z: &mut [f64],
        p: usize,
        ps: usize,
        inv_diag: &mut [f64],
        col: &mut [f64],
    ) -> u32 {
        u32::from(!kernels::cholesky_with_rhs(z, p, ps, inv_diag, col))
    }
    #[inline(always)]
    fn sparse_mul_add(m: &SparseRows, s: f64, x: &[f64], y: &mut [f64]) {
        m.mul_add(s, x, y)
    }
    #[inline(always)]
    fn sparse_mul_offset(m: &SparseRows, x: &[f64], c: &[f64], y: &mut [f64]) {
        m.mul_offset(x, c, y)
    }
    #[inline(always)]
    fn sparse_mul_add_transposed(m: &SparseRows, s: f64, x: &[f64], y: &mut [f64]) {
        m.mul_add_transposed(s, x, y)
    }
    #[inline(always)]
    fn project_square_each<'m>(
        m: impl Fn(usize) -> (&'m [f64], usize),
        _p: usize,
        x: &[f64],
        out: &mut [f64],
        _scratch: &mut [f64],
    ) {
        let (m, p) = m(0);
        kernels::project(m, p, p, x, out)
    }
    #[inline(always)]
    fn rows_of<'r>(
        rows: &'r mut [f64],
        scaled: &'r mut [f64],
        _scratch: &'r mut [f64],
        _l: usize,
    ) -> (&'r mut [f64], &'r mut [f64]) {
        (rows, scaled)
    }
    #[inline(always)]
    fn gather_rows(_rows: &mut [f64], _scaled: &mut [f64], _scratch: &[f64]) {}
}

impl RunValue for Lanes {
    const WIDTH: usize = LANES;
    const ZERO: Self = ZERO;

    #[inline(always)]
    fn splat(v: f64) -> Self {
        [v; LANES]
    }
    #[inline(always)]
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self {
        std::array::from_fn(f)
    }
    #[inline(always)]
    fn lane(self, l: usize) -> f64 {
        self[l]
    }
    #[inline(always)]
    fn lane_mut(&mut self, l: usize) -> &mut f64 {
        &mut self[l]
    }
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        let mut r = self;
        for l in 0..LANES {
            r[l] += o[l];
        }
        r
    }
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        let mut r = self;
        for l in 0..LANES {
            r[l] -= o[l];
        }
        r
    }
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        mul(self, o)
    }
    #[inline(always)]
    fn scale(self, s: f64) -> Self {
        let mut r = self;
        for v in r.iter_mut() {
            *v *= s;
        }
        r
    }
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        let mut r = self;
        for l in 0..LANES {
            r[l] /= o[l];
        }
        r
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        let mut r = self;
        for v in r.iter_mut() {
            *v = v.sqrt();
        }
        r
    }
    #[inline(always)]
    fn positive_or_one(self) -> (Self, u32) {
        // Branch-free, so that the square roots and divisions after it stay one SIMD
        // instruction each.
        let (mut r, mut failed) = (self, 0);
        for l in 0..LANES {
            let ok = self[l] > 0.0 && self[l] < f64::INFINITY;
            failed |= u32::from(!ok) << l;
            r[l] = if ok { self[l] } else { 1.0 };
        }
        (r, failed)
    }

    #[inline(always)]
    fn project_square_each<'m>(
        m: impl Fn(usize) -> (&'m [f64], usize),
        p: usize,
        x: &[Lanes],
        out: &mut [Lanes],
        scratch: &mut [f64],
    ) {
        let (xs, ys) = scratch[..2 * p].split_at_mut(p);
        out[..p].fill(ZERO);
        for l in 0..LANES {
            let (m, pl) = m(l);
            for (s, v) in xs.iter_mut().zip(&x[..pl]) {
                *s = v[l];
            }
            kernels::project(m, pl, pl, &xs[..pl], &mut ys[..pl]);
            for (o, &y) in out.iter_mut().zip(&ys[..pl]) {
                o[l] = y;
            }
        }
    }

    #[inline(always)]
    fn rows_of<'r>(
        rows: &'r mut [Lanes],
        _scaled: &'r mut [Lanes],
        scratch: &'r mut [f64],
        l: usize,
    ) -> (&'r mut [f64], &'r mut [f64]) {
        let n = rows.len();
        scratch[2 * n * l..2 * n * (l + 1)].split_at_mut(n)
    }

    #[inline(always)]
    fn gather_rows(rows: &mut [Lanes], scaled: &mut [Lanes], scratch: &[f64]) {
        let n = rows.len();
        let run = |l: usize| &scratch[2 * n * l..2 * n * (l + 1)];
        let (r0, r1, r2, r3) = (run(0), run(1), run(2), run(3));
        // Whole-vector stores.
        for (j, (o, os)) in rows.iter_mut().zip(scaled[..n].iter_mut()).enumerate() {
            *o = [r0[j], r1[j], r2[j], r3[j]];
            *os = [r0[n + j], r1[n + j], r2[n + j], r3[n + j]];
        }
    }
}
