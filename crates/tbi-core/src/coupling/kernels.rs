//! The dense inner loops of the coupled step, on blocks of contiguous columns.
//!
//! Φ_a (n_m × p), G_a (n_v × p) are stored column by column, so every product of a step is a
//! set of dot products or scaled column sums of length n_m or n_v. Each kernel is written in
//! plain Rust and compiled twice, for the baseline target and, on x86-64, with AVX2 enabled,
//! chosen at run time (the way `matrixmultiply` dispatches its GEMM kernels); the Gram
//! matrix, the projections and the p × p Cholesky have AVX2 intrinsics versions instead
//! (module `avx2`). The arithmetic is the same on every path (four explicit partial sums, no fused
//! multiply-add, the same order of operations per entry), so results do not depend on the
//! machine; a test compares the paths bit for bit. The portable bodies are generic over the
//! stepper's value ([`RunValue`]): on a batch of runs in lanes they do, per lane, exactly
//! what they do on one run.
//!
//! The blocks are small (p ≈ 10 contact rows, n_m = 25 modes on the benchmark), so loop
//! overhead, not arithmetic, is what costs: the AVX2 products take four columns per pass (one
//! load of the shared vector for four products, four independent sums), the Cholesky runs
//! whole 4-wide chunks over a padded row instead of a remainder loop per row, and the column
//! sums take four columns per pass over the output.

use super::run_value::RunValue;

/// `out[r] = Σ_j cols[r n + j] v[j]` for r < p (p dot products of length n).
#[inline(always)]
pub fn project(cols: &[f64], n: usize, p: usize, v: &[f64], out: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2 (checked just above).
        return unsafe { avx2::project(cols, n, p, v, out) };
    }
    project_generic(cols, n, p, v, out)
}

/// [`project`] of two vectors at once, `u` into `out_u` and `w` into `out_w` (the same sums;
/// each column is read once for both).
#[inline(always)]
pub fn project_pair(
    cols: &[f64],
    n: usize,
    p: usize,
    [u, w]: [&[f64]; 2],
    [out_u, out_w]: [&mut [f64]; 2],
) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2 (checked just above).
        return unsafe { avx2::project_pair(cols, n, p, [u, w], [out_u, out_w]) };
    }
    project_generic(cols, n, p, u, out_u);
    project_generic(cols, n, p, w, out_w);
}

/// `[(a₀·b₀, …, a₀·b₃), (a₁·b₀, …, a₁·b₃)]` over `n` values (eight dot products; each chunk of
/// a `b` read once for both `a`): per product the partial sums c₀…c₃ of the 4-wide chunks,
/// `(c₀ + c₂) + (c₁ + c₃)`, plus the tail summed from 0.
#[inline(always)]
pub fn dot2x4(a: [&[f64]; 2], b: [&[f64]; 4], n: usize) -> [[f64; 4]; 2] {
    let (a, b) = (a.map(|v| &v[..n]), b.map(|v| &v[..n]));
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2 (checked just above); every slice has n values.
        return unsafe { avx2::dot2x4_of(a, b, n) };
    }
    dot2x4_generic(a, b, n)
}

/// [`dot2x4`] for the baseline target.
fn dot2x4_generic(a: [&[f64]; 2], b: [&[f64]; 4], n: usize) -> [[f64; 4]; 2] {
    let mut acc = [[[0.0; 4]; 4]; 2];
    let full = n & !3;
    for j in (0..full).step_by(4) {
        for (i, ai) in a.iter().enumerate() {
            for (m, bm) in b.iter().enumerate() {
                for t in 0..4 {
                    acc[i][m][t] += ai[j + t] * bm[j + t];
                }
            }
        }
    }
    let mut out = [[0.0; 4]; 2];
    for (i, ai) in a.iter().enumerate() {
        for (m, bm) in b.iter().enumerate() {
            let mut tail = 0.0;
            for j in full..n {
                tail += ai[j] * bm[j];
            }
            let c = acc[i][m];
            out[i][m] = ((c[0] + c[2]) + (c[1] + c[3])) + tail;
        }
    }
    out
}

/// `out[j] += α Σ_r coef[r] cols[r n + j]` for j < n.
#[inline(always)]
pub fn combine(cols: &[f64], n: usize, p: usize, alpha: f64, coef: &[f64], out: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2 (checked just above).
        return unsafe { combine_avx2(cols, n, p, alpha, coef, out) };
    }
    combine_generic(cols, n, p, alpha, coef, out)
}

/// The lower triangle `z[r ps + s] = add[r ps + s] + Σ_j a[r n + j] b[s n + j]` for s ≤ r < p,
/// row-major with row stride `ps` ≥ p + 3 ([`padded_stride`]), and zeros in the three
/// entries after the diagonal of each row (the padding [`cholesky`] runs over); the rest of
/// the upper triangle is not written. `add` is laid out as z (p · ps values), its entries up
/// to three past the diagonal finite (they are read, and their sums overwritten by the zeros).
#[inline(always)]
pub fn gram(a: &[f64], b: &[f64], n: usize, p: usize, add: &[f64], z: &mut [f64], ps: usize) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2 (checked just above).
        return unsafe { avx2::gram(a, b, n, p, add, z, ps) };
    }
    gram_generic(a, b, n, p, add, z, ps)
}

/// Row stride of the p × p matrices of [`gram`], [`cholesky`] and [`cholesky_solve`]: p + 3,
/// room for a whole 4-wide chunk starting anywhere up to the diagonal.
pub const fn padded_stride(p: usize) -> usize {
    p + 3
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn combine_avx2(
    cols: &[f64],
    n: usize,
    p: usize,
    alpha: f64,
    coef: &[f64],
    out: &mut [f64],
) {
    combine_generic(cols, n, p, alpha, coef, out)
}

/// [`project`] on any [`RunValue`] (the portable body; the same sums as the AVX2 one).
#[inline(always)]
pub(super) fn project_generic<T: RunValue>(cols: &[T], n: usize, p: usize, v: &[T], out: &mut [T]) {
    let v = &v[..n];
    for (o, col) in out[..p].iter_mut().zip(cols.chunks_exact(n)) {
        *o = dot(col, v);
    }
}

/// [`combine`] on any [`RunValue`].
#[inline(always)]
pub(super) fn combine_generic<T: RunValue>(
    cols: &[T],
    n: usize,
    p: usize,
    alpha: f64,
    coef: &[T],
    out: &mut [T],
) {
    let (out, cols, coef) = (&mut out[..n], &cols[..n * p], &coef[..p]);
    let mut blocks = cols.chunks_exact(4 * n);
    let mut coefs = coef.chunks_exact(4);
    for (block, c) in (&mut blocks).zip(&mut coefs) {
        let c = [c[0], c[1], c[2], c[3]].map(|c| c.scale(alpha));
        let (x0, rest) = block.split_at(n);
        let (x1, rest) = rest.split_at(n);
        let (x2, x3) = rest.split_at(n);
        // Column after column, as four single passes would (the same sums, one pass).
        for ((((o, &a0), &a1), &a2), &a3) in out.iter_mut().zip(x0).zip(x1).zip(x2).zip(x3) {
            *o = o
                .add(c[0].mul(a0))
                .add(c[1].mul(a1))
                .add(c[2].mul(a2))
                .add(c[3].mul(a3));
        }
    }
    for (&c, col) in coefs
        .remainder()
        .iter()
        .zip(blocks.remainder().chunks_exact(n))
    {
        let c = c.scale(alpha);
        for (o, &x) in out.iter_mut().zip(col) {
            *o = o.add(c.mul(x));
        }
    }
}

/// [`gram`] on any [`RunValue`].
#[inline(always)]
pub(super) fn gram_generic<T: RunValue>(
    a: &[T],
    b: &[T],
    n: usize,
    p: usize,
    add: &[T],
    z: &mut [T],
    ps: usize,
) {
    check_gram(a, b, n, p, add, z, ps);
    for r in 0..p {
        let ar = &a[r * n..(r + 1) * n];
        let zr = &mut z[r * ps..r * ps + r + 4];
        for s in 0..=r {
            zr[s] = add[r * ps + s].add(dot(ar, &b[s * n..(s + 1) * n]));
        }
        zr[r + 1..].fill(T::ZERO);
    }
}

/// The sizes [`gram`] relies on.
#[inline(always)]
fn check_gram<T>(a: &[T], b: &[T], n: usize, p: usize, add: &[T], z: &[T], ps: usize) {
    assert!(
        ps >= padded_stride(p)
            && z.len() >= p * ps
            && a.len() >= n * p
            && b.len() >= n * p
            && add.len() >= p * ps,
        "gram: buffers too short"
    );
}

/// In-place Cholesky factor `Z = L Lᵀ` of a small symmetric positive definite p × p matrix
/// given by its lower triangle, row-major with row stride `ps` ≥ [`padded_stride`]`(p)`, the
/// three entries after each diagonal finite (as [`gram`] leaves them): row i of the lower
/// triangle becomes row i of L and `inv_diag[k]` = 1/L_kk; the padding entries are
/// overwritten, the rest of the upper triangle is left as it was. Right-looking: after each
/// pivot the trailing rows take one rank-1 update over whole 4-wide chunks (running up to
/// three entries past the diagonal into the padding), independent multiply-adds, so only
/// the p square roots are on the critical path. `col` (≥ 2 (p + 3) values, finite) is
/// scratch. `false` if Z is not positive definite.
// The step uses `cholesky_with_rhs`; this is the plain factorisation it is tested against.
#[cfg_attr(not(test), allow(dead_code))]
#[inline(always)]
pub fn cholesky(z: &mut [f64], p: usize, ps: usize, inv_diag: &mut [f64], col: &mut [f64]) -> bool {
    factor_rows(z, p, p, ps, inv_diag, col)
}

/// [`cholesky`] of the first p rows, with row p of `z` holding a right-hand side bᵀ (p
/// values, the rest of the row finite): row p takes part in the elimination as one more row
/// below the pivots, so on return it holds y = L⁻¹ b (the forward substitution, its sums
/// in the order of the elimination: y_j = (b_j − y₀ L_j0 − y₁ L_j1 − …) / L_jj); its entries
/// from p on are scratch. `ps` ≥ [`padded_stride`]`(p + 1)`, `z` (p + 1) · ps values, `col`
/// ≥ 2 (p + 4). Then [`cholesky_backward`] gives (L Lᵀ)⁻¹ b.
#[inline(always)]
pub fn cholesky_with_rhs(
    z: &mut [f64],
    p: usize,
    ps: usize,
    inv_diag: &mut [f64],
    col: &mut [f64],
) -> bool {
    factor_rows(z, p, p + 1, ps, inv_diag, col)
}

/// The first `pivots` pivots of the `rows` ≥ pivots rows of z (see [`cholesky_with_rhs`]).
#[inline(always)]
fn factor_rows(
    z: &mut [f64],
    pivots: usize,
    rows: usize,
    ps: usize,
    inv_diag: &mut [f64],
    col: &mut [f64],
) -> bool {
    check_factor(z.len(), pivots, rows, ps, inv_diag.len(), col.len());
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2 (checked just above); sizes checked above.
        return unsafe { avx2::cholesky(z, pivots, rows, ps, inv_diag, col) };
    }
    cholesky_generic(z, pivots, rows, ps, inv_diag, col) == 0
}

/// The sizes the factorisation relies on (`pivots` pivots of `rows` rows, row stride `ps`).
#[inline(always)]
pub(super) fn check_factor(
    z: usize,
    pivots: usize,
    rows: usize,
    ps: usize,
    inv_diag: usize,
    col: usize,
) {
    assert!(
        rows >= pivots
            && ps >= padded_stride(rows)
            && z >= rows * ps
            && col >= 2 * (rows + 3)
            && inv_diag >= pivots,
        "cholesky: buffers too short"
    );
}

/// [`factor_rows`] on any [`RunValue`] (sizes checked by the caller): the mask of the lanes
/// whose matrix is not positive definite. A failed lane's pivot is taken as 1 and the
/// others go on (its numbers are not used); a single run stops at its first bad pivot.
#[inline(always)]
pub(super) fn cholesky_generic<T: RunValue>(
    z: &mut [T],
    p: usize,
    rows: usize,
    ps: usize,
    inv_diag: &mut [T],
    col: &mut [T],
) -> u32 {
    let mut failed = 0;
    for k in 0..p {
        let (d, bad) = z[k * ps + k].positive_or_one();
        failed |= bad;
        if T::WIDTH == 1 && failed != 0 {
            return failed;
        }
        let root = d.sqrt();
        let inv = T::splat(1.0).div(root);
        z[k * ps + k] = root;
        inv_diag[k] = inv;
        for i in k + 1..rows {
            let v = z[i * ps + k].mul(inv);
            z[i * ps + k] = v;
            col[i] = v;
        }
        // Z_ij −= L_ik L_jk for k < j ≤ i (and up to three padding entries after j = i).
        for i in k + 1..rows {
            let lik = col[i];
            let len = (i - k + 3) & !3;
            let row = &mut z[i * ps + k + 1..i * ps + k + 1 + len];
            for (zc, lc) in row
                .chunks_exact_mut(4)
                .zip(col[k + 1..k + 1 + len].chunks_exact(4))
            {
                for t in 0..4 {
                    zc[t] = zc[t].sub(lik.mul(lc[t]));
                }
            }
        }
    }
    failed
}

/// `x = (L Lᵀ)⁻¹ x` with the factor of [`cholesky`] (row stride `ps`).
// The reference solve of the kernel tests.
#[cfg_attr(not(test), allow(dead_code))]
#[inline(always)]
pub fn cholesky_solve(l: &[f64], inv_diag: &[f64], p: usize, ps: usize, x: &mut [f64]) {
    let (x, inv_diag) = (&mut x[..p], &inv_diag[..p]);
    // Row i of L as a slice of length i (the rows cut once, not per use).
    let row = |i: usize| &l[i * ps..i * ps + i];
    for (i, &inv) in inv_diag.iter().enumerate() {
        let (head, rest) = x.split_at_mut(i);
        rest[0] = (rest[0] - dot(row(i), head)) * inv;
    }
    cholesky_backward(l, inv_diag, p, ps, x);
}

/// `x = L⁻ᵀ x` with the factor of [`cholesky`] (the second half of [`cholesky_solve`]).
#[inline(always)]
pub fn cholesky_backward<T: RunValue>(l: &[T], inv_diag: &[T], p: usize, ps: usize, x: &mut [T]) {
    let (x, inv_diag) = (&mut x[..p], &inv_diag[..p]);
    let row = |i: usize| &l[i * ps..i * ps + i];
    // Lᵀ x = y from the last row: once x_i is known, take its column of Lᵀ (row i of L)
    // out of the rows above.
    for i in (0..p).rev() {
        let (head, rest) = x.split_at_mut(i);
        let xi = rest[0].mul(inv_diag[i]);
        rest[0] = xi;
        for (h, &lij) in head.iter_mut().zip(row(i)) {
            *h = h.sub(lij.mul(xi));
        }
    }
}

/// Sum with four independent partial sums (for the finiteness check of a step).
#[inline]
pub fn sum<T: RunValue>(a: &[T]) -> T {
    let mut acc = [T::ZERO; 4];
    let chunks = a.chunks_exact(4);
    let tail = chunks.remainder().iter().fold(T::ZERO, |s, &v| s.add(v));
    for c in chunks {
        for k in 0..4 {
            acc[k] = acc[k].add(c[k]);
        }
    }
    acc[0].add(acc[2]).add(acc[1].add(acc[3])).add(tail)
}

/// Dot product with four independent partial sums (SIMD lanes; hides the add latency).
#[inline(always)]
pub fn dot<T: RunValue>(a: &[T], b: &[T]) -> T {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [T::ZERO; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            acc[k] = acc[k].add(x[k].mul(y[k]));
        }
    }
    let mut tail = T::ZERO;
    for (&x, &y) in ra.iter().zip(rb) {
        tail = tail.add(x.mul(y));
    }
    acc[0].add(acc[2]).add(acc[1].add(acc[3])).add(tail)
}

/// The products that dominate the step, by AVX2 intrinsics: four dot products per pass
/// (one load of the shared vector for four, a register per product; written portably, LLVM
/// vectorises across the products with shuffles instead). Each product is summed exactly
/// as [`dot`] sums it, so the results equal the portable kernels' bit for bit.
#[cfg(target_arch = "x86_64")]
mod avx2 {
    use std::arch::x86_64::{
        __m256d, _mm256_add_pd, _mm256_broadcast_sd, _mm256_hadd_pd, _mm256_loadu_pd,
        _mm256_mul_pd, _mm256_permute2f128_pd, _mm256_permute4x64_pd, _mm256_setr_pd,
        _mm256_setzero_pd, _mm256_storeu_pd,
    };

    use super::{check_gram, dot};
    use std::arch::x86_64::_mm256_sub_pd;

    /// [`super::cholesky`], the same operations in the same order (bit-identical), two pivots
    /// per pass: pivot k, its update of column k + 1, pivot k + 1, then one pass over the
    /// trailing rows that takes both rank-1 updates per chunk (one load and store of Z for
    /// the two, each entry still −= L_ik L_jk, then −= L_i,k+1 L_j,k+1).
    ///
    /// # Safety
    /// AVX2 is available; the sizes were checked by the caller.
    #[target_feature(enable = "avx2")]
    #[inline]
    pub(super) unsafe fn cholesky(
        z: &mut [f64],
        p: usize,
        rows: usize,
        ps: usize,
        inv_diag: &mut [f64],
        col: &mut [f64],
    ) -> bool {
        let (z, inv_diag) = (z.as_mut_ptr(), inv_diag.as_mut_ptr());
        // Columns k and k + 1 of L, each over rows + 3 values (the padding reads stay finite).
        let (col_a, col_b) = (col.as_mut_ptr(), col.as_mut_ptr().add(rows + 3));
        // SAFETY (all accesses): rows i < rows and columns ≤ i + 3 < ps of z (rows · ps
        // values); col_a and col_b up to index rows + 2 (col has ≥ 2 (rows + 3) values).
        let pivot = |k: usize, col: *mut f64| -> bool {
            let d = *z.add(k * ps + k);
            if !(d > 0.0 && d < f64::INFINITY) {
                return false;
            }
            let root = d.sqrt();
            let inv = 1.0 / root;
            *z.add(k * ps + k) = root;
            *inv_diag.add(k) = inv;
            for i in k + 1..rows {
                let v = *z.add(i * ps + k) * inv;
                *z.add(i * ps + k) = v;
                *col.add(i) = v;
            }
            true
        };
        let mut k = 0;
        while k < p {
            if !pivot(k, col_a) {
                return false;
            }
            if k + 1 == p {
                break;
            }
            // Pivot k's update of column k + 1 (the diagonal entry included).
            let l_k1 = *col_a.add(k + 1);
            for i in k + 1..rows {
                let e = z.add(i * ps + k + 1);
                *e -= *col_a.add(i) * l_k1;
            }
            if !pivot(k + 1, col_b) {
                return false;
            }
            // Both updates of columns k + 2 … i of the rows below.
            let (ca, cb) = (col_a.add(k + 2), col_b.add(k + 2));
            for i in k + 2..rows {
                let lia = _mm256_broadcast_sd(&*col_a.add(i));
                let lib = _mm256_broadcast_sd(&*col_b.add(i));
                let row = z.add(i * ps + k + 2);
                let mut j = 0;
                while j < i - k - 1 {
                    let ua = _mm256_mul_pd(lia, _mm256_loadu_pd(ca.add(j)));
                    let ub = _mm256_mul_pd(lib, _mm256_loadu_pd(cb.add(j)));
                    let v = _mm256_sub_pd(_mm256_loadu_pd(row.add(j)), ua);
                    _mm256_storeu_pd(row.add(j), _mm256_sub_pd(v, ub));
                    j += 4;
                }
            }
            k += 2;
        }
        true
    }

    /// `(dot(a, b₀), …, dot(a, b₃))` over `n` values: per product the partial sums c₀…c₃ of
    /// the 4-wide chunks, `(c₀ + c₂) + (c₁ + c₃)`, plus the tail summed from 0.
    ///
    /// # Safety
    /// AVX2 is available; `a` and every `b[m]` point to at least `n` values.
    #[target_feature(enable = "avx2")]
    #[inline]
    unsafe fn dot4(a: *const f64, b: [*const f64; 4], n: usize) -> __m256d {
        let mut acc = [_mm256_setzero_pd(); 4];
        let full = n & !3;
        let mut j = 0;
        while j < full {
            let x = _mm256_loadu_pd(a.add(j));
            for m in 0..4 {
                acc[m] = _mm256_add_pd(acc[m], _mm256_mul_pd(x, _mm256_loadu_pd(b[m].add(j))));
            }
            j += 4;
        }
        let mut tail = _mm256_setzero_pd();
        while j < n {
            let y = _mm256_setr_pd(*b[0].add(j), *b[1].add(j), *b[2].add(j), *b[3].add(j));
            tail = _mm256_add_pd(tail, _mm256_mul_pd(_mm256_broadcast_sd(&*a.add(j)), y));
            j += 1;
        }
        reduce(acc, tail)
    }

    /// [`dot4`] of two vectors `a₀`, `a₁` with the same four `b`: each chunk of a `b` is
    /// loaded once for both (the same sums per product).
    ///
    /// # Safety
    /// AVX2 is available; `a₀`, `a₁` and every `b[m]` point to at least `n` values.
    #[target_feature(enable = "avx2")]
    #[inline]
    unsafe fn dot2x4(a: [*const f64; 2], b: [*const f64; 4], n: usize) -> [__m256d; 2] {
        let mut acc0 = [_mm256_setzero_pd(); 4];
        let mut acc1 = [_mm256_setzero_pd(); 4];
        let full = n & !3;
        let mut j = 0;
        while j < full {
            let x0 = _mm256_loadu_pd(a[0].add(j));
            let x1 = _mm256_loadu_pd(a[1].add(j));
            for m in 0..4 {
                let y = _mm256_loadu_pd(b[m].add(j));
                acc0[m] = _mm256_add_pd(acc0[m], _mm256_mul_pd(x0, y));
                acc1[m] = _mm256_add_pd(acc1[m], _mm256_mul_pd(x1, y));
            }
            j += 4;
        }
        let (mut tail0, mut tail1) = (_mm256_setzero_pd(), _mm256_setzero_pd());
        while j < n {
            let y = _mm256_setr_pd(*b[0].add(j), *b[1].add(j), *b[2].add(j), *b[3].add(j));
            tail0 = _mm256_add_pd(tail0, _mm256_mul_pd(_mm256_broadcast_sd(&*a[0].add(j)), y));
            tail1 = _mm256_add_pd(tail1, _mm256_mul_pd(_mm256_broadcast_sd(&*a[1].add(j)), y));
            j += 1;
        }
        [reduce(acc0, tail0), reduce(acc1, tail1)]
    }

    /// [`super::dot2x4`].
    ///
    /// # Safety
    /// AVX2 is available; every slice has at least `n` values.
    #[target_feature(enable = "avx2")]
    #[inline]
    pub(super) unsafe fn dot2x4_of(a: [&[f64]; 2], b: [&[f64]; 4], n: usize) -> [[f64; 4]; 2] {
        let d = dot2x4(a.map(|v| v.as_ptr()), b.map(|v| v.as_ptr()), n);
        let mut out = [[0.0; 4]; 2];
        _mm256_storeu_pd(out[0].as_mut_ptr(), d[0]);
        _mm256_storeu_pd(out[1].as_mut_ptr(), d[1]);
        out
    }

    /// The four dot products from their chunk sums: `(c₀ + c₂) + (c₁ + c₃)` of each, plus
    /// its tail.
    #[target_feature(enable = "avx2")]
    #[inline]
    unsafe fn reduce(acc: [__m256d; 4], tail: __m256d) -> __m256d {
        let halves = |u: __m256d, v: __m256d| {
            // (u₀ + u₂, u₁ + u₃, v₀ + v₂, v₁ + v₃)
            _mm256_add_pd(
                _mm256_permute2f128_pd::<0x20>(u, v),
                _mm256_permute2f128_pd::<0x31>(u, v),
            )
        };
        // hadd gives (d₀, d₂, d₁, d₃); the permute puts them in order.
        let h = _mm256_hadd_pd(halves(acc[0], acc[1]), halves(acc[2], acc[3]));
        _mm256_add_pd(_mm256_permute4x64_pd::<0b11_01_10_00>(h), tail)
    }

    /// [`super::project`].
    ///
    /// # Safety
    /// AVX2 is available.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn project(cols: &[f64], n: usize, p: usize, v: &[f64], out: &mut [f64]) {
        let (cols, v, out) = (&cols[..n * p], &v[..n], &mut out[..p]);
        let base = cols.as_ptr();
        let blocks = p / 4;
        for k in 0..blocks {
            // SAFETY: columns 4k..4k+3 < p lie within cols (n · p values).
            let c = |m: usize| base.add((4 * k + m) * n);
            let d = dot4(v.as_ptr(), [c(0), c(1), c(2), c(3)], n);
            _mm256_storeu_pd(out.as_mut_ptr().add(4 * k), d);
        }
        for r in 4 * blocks..p {
            out[r] = dot(&cols[r * n..(r + 1) * n], v);
        }
    }

    /// [`super::project_pair`].
    ///
    /// # Safety
    /// AVX2 is available.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn project_pair(
        cols: &[f64],
        n: usize,
        p: usize,
        [u, w]: [&[f64]; 2],
        [out_u, out_w]: [&mut [f64]; 2],
    ) {
        let (cols, u, w) = (&cols[..n * p], &u[..n], &w[..n]);
        let (out_u, out_w) = (&mut out_u[..p], &mut out_w[..p]);
        let base = cols.as_ptr();
        let blocks = p / 4;
        for k in 0..blocks {
            // SAFETY: columns 4k..4k+3 < p lie within cols (n · p values).
            let c = |m: usize| base.add((4 * k + m) * n);
            let [du, dw] = dot2x4([u.as_ptr(), w.as_ptr()], [c(0), c(1), c(2), c(3)], n);
            _mm256_storeu_pd(out_u.as_mut_ptr().add(4 * k), du);
            _mm256_storeu_pd(out_w.as_mut_ptr().add(4 * k), dw);
        }
        for r in 4 * blocks..p {
            let col = &cols[r * n..(r + 1) * n];
            (out_u[r], out_w[r]) = (dot(col, u), dot(col, w));
        }
    }

    /// [`super::gram`].
    ///
    /// # Safety
    /// AVX2 is available.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn gram(
        a: &[f64],
        b: &[f64],
        n: usize,
        p: usize,
        add: &[f64],
        z: &mut [f64],
        ps: usize,
    ) {
        check_gram(a, b, n, p, add, z, ps);
        let (a, b, z) = (a.as_ptr(), b.as_ptr(), z.as_mut_ptr());
        let add = add.as_ptr();
        // Columns s in blocks of four, each stored whole: a block running past the diagonal
        // writes sums into the padding, zeroed below; its columns past p − 1 repeat column
        // p − 1 (computed, not kept).
        // SAFETY (all accesses): rows < p and columns s0 + m or p − 1 < p lie within a and
        // b (n · p values); entries r·ps + s with s ≤ r + 3 < ps lie within z and add
        // (p · ps values).
        let block = |s0: usize| {
            let first = b.add(s0 * n);
            if s0 + 3 < p {
                [first, first.add(n), first.add(2 * n), first.add(3 * n)]
            } else {
                let col = |m: usize| b.add((s0 + m).min(p - 1) * n);
                [col(0), col(1), col(2), col(3)]
            }
        };
        let store = |r: usize, s0: usize, d: __m256d| {
            let (zr, addr) = (z.add(r * ps + s0), add.add(r * ps + s0));
            _mm256_storeu_pd(zr, _mm256_add_pd(_mm256_loadu_pd(addr), d));
        };
        // Rows in pairs (r, r + 1), r even: both have the blocks s0 = 0, 4, … ≤ r, each
        // column chunk loaded once for the two rows.
        let mut r = 0;
        while r + 1 < p {
            let mut s0 = 0;
            while s0 <= r {
                let [d0, d1] = dot2x4([a.add(r * n), a.add((r + 1) * n)], block(s0), n);
                store(r, s0, d0);
                store(r + 1, s0, d1);
                s0 += 4;
            }
            r += 2;
        }
        if r < p {
            let mut s0 = 0;
            while s0 <= r {
                store(r, s0, dot4(a.add(r * n), block(s0), n));
                s0 += 4;
            }
        }
        for r in 0..p {
            for t in 1..4 {
                *z.add(r * ps + r + t) = 0.0;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The dispatched eight dot products equal the portable ones bit for bit, and a plain sum
    /// to round-off, for n around the 4-wide chunks.
    #[test]
    fn dispatched_dot2x4_equals_the_portable_one_bit_for_bit() {
        for n in [1, 3, 4, 5, 8, 13, 25] {
            let v = |k: usize| -> Vec<f64> {
                (0..n).map(|i| ((i * 7 + k) as f64 * 0.37).sin()).collect()
            };
            let (a, b) = ([v(1), v(2)], [v(3), v(4), v(5), v(6)]);
            let a_ref = [&a[0][..], &a[1][..]];
            let b_ref = [&b[0][..], &b[1][..], &b[2][..], &b[3][..]];
            let got = dot2x4(a_ref, b_ref, n);
            let portable = dot2x4_generic(a_ref, b_ref, n);
            for i in 0..2 {
                for m in 0..4 {
                    assert_eq!(got[i][m].to_bits(), portable[i][m].to_bits(), "n {n}");
                    let plain: f64 = a[i].iter().zip(&b[m]).map(|(x, y)| x * y).sum();
                    assert!((got[i][m] - plain).abs() <= 1e-13 * n as f64, "n {n}");
                }
            }
        }
    }

    /// The dispatched kernels (AVX2 where the CPU has it) give the portable kernels' bits for
    /// every block shape: p around the 4-column blocks, n around the 4-wide chunks.
    #[test]
    fn dispatched_kernels_equal_the_portable_ones_bit_for_bit() {
        for n in [1, 3, 4, 5, 8, 25] {
            for p in 1..=13 {
                let a: Vec<f64> = (0..n * p)
                    .map(|i| ((i * 37 % 101) as f64 - 50.0) / 7.0)
                    .collect();
                let b: Vec<f64> = a
                    .iter()
                    .enumerate()
                    .map(|(i, x)| x * (1.0 + (i % n) as f64))
                    .collect();
                let v: Vec<f64> = (0..n).map(|i| (i as f64 + 0.3).sin()).collect();
                let ps = padded_stride(p);
                let add: Vec<f64> = (0..p * ps)
                    .map(|i| ((i % ps) * (i / ps)) as f64 + 2.0)
                    .collect();
                let (mut o1, mut o2) = (vec![0.0; p], vec![0.0; p]);
                project(&a, n, p, &v, &mut o1);
                project_generic(&a, n, p, &v, &mut o2);
                assert_eq!(o1, o2, "project n={n} p={p}");
                let w: Vec<f64> = v.iter().map(|x| 1.0 - 3.0 * x).collect();
                let (mut pu, mut pw) = (vec![0.0; p], vec![0.0; p]);
                project_pair(&a, n, p, [&v, &w], [&mut pu, &mut pw]);
                project_generic(&a, n, p, &w, &mut o2);
                assert_eq!((&pu, &pw), (&o1, &o2), "project_pair n={n} p={p}");
                let (mut z1, mut z2) = (vec![0.5; p * ps], vec![0.5; p * ps]);
                gram(&a, &b, n, p, &add, &mut z1, ps);
                gram_generic(&a, &b, n, p, &add, &mut z2, ps);
                assert_eq!(z1, z2, "gram n={n} p={p}");
                // A positive definite Z: the Gram of a with itself plus a dominant diagonal.
                gram_generic(&a, &a, n, p, &add, &mut z2, ps);
                for r in 0..p {
                    z2[r * ps + r] += 1e3 * (1.0 + r as f64);
                }
                let mut z3 = z2.clone();
                let (mut i1, mut i2) = (vec![0.0; p], vec![0.0; p]);
                let (mut c1, mut c2) = (vec![0.0; 2 * (p + 3)], vec![0.0; 2 * (p + 3)]);
                assert!(cholesky(&mut z2, p, ps, &mut i1, &mut c1), "n={n} p={p}");
                assert_eq!(cholesky_generic(&mut z3, p, p, ps, &mut i2, &mut c2), 0);
                // The factor (the lower triangle) and 1/L_kk; the padding after each diagonal
                // is scratch of either kernel.
                let lower = |z: &[f64]| -> Vec<f64> {
                    (0..p)
                        .flat_map(|r| z[r * ps..=r * ps + r].to_vec())
                        .collect()
                };
                assert_eq!((lower(&z2), i1), (lower(&z3), i2), "cholesky n={n} p={p}");
            }
        }
    }

    /// `cholesky_with_rhs`: the factor is `cholesky`'s, row p holds y = L⁻¹ b summed in the
    /// order of the elimination, and `cholesky_backward` then gives Z⁻¹ b (to 1e-12
    /// relative); the dispatched and portable kernels agree bit for bit.
    #[test]
    fn a_right_hand_side_row_is_forward_solved_with_the_factor() {
        let n = 7;
        for p in 1..=13 {
            let a: Vec<f64> = (0..n * p)
                .map(|i| ((i * 37 % 101) as f64 - 50.0) / 7.0)
                .collect();
            let qs = padded_stride(p + 1);
            // A dominant diagonal (and finite padding) added to a aᵀ.
            let add: Vec<f64> = (0..(p + 1) * qs)
                .map(|i| {
                    if i % qs == i / qs {
                        50.0 * (1.0 + (i / qs) as f64)
                    } else {
                        0.0
                    }
                })
                .collect();
            let mut z = vec![0.0; (p + 1) * qs];
            gram_generic(&a, &a, n, p, &add, &mut z, qs);
            let b: Vec<f64> = (0..p).map(|i| (0.9 * i as f64).cos()).collect();
            z[p * qs..p * qs + p].copy_from_slice(&b);
            let original = z.clone();
            let (mut inv, mut col) = (vec![0.0; p], vec![0.0; 2 * (p + 4)]);
            assert!(cholesky_with_rhs(&mut z, p, qs, &mut inv, &mut col));
            let mut portable = original.clone();
            let (mut inv_p, mut col_p) = (vec![0.0; p], vec![0.0; 2 * (p + 4)]);
            let failed = cholesky_generic(&mut portable, p, p + 1, qs, &mut inv_p, &mut col_p);
            assert_eq!(failed, 0);
            let kept = |z: &[f64]| -> Vec<f64> {
                let factor = (0..p).flat_map(|r| z[r * qs..=r * qs + r].to_vec());
                factor.chain(z[p * qs..p * qs + p].to_vec()).collect()
            };
            assert_eq!((kept(&z), &inv), (kept(&portable), &inv_p), "p={p}");
            let mut alone = original.clone();
            let (mut inv_a, mut col_a) = (vec![0.0; p], vec![0.0; 2 * (p + 3)]);
            assert!(cholesky(&mut alone, p, qs, &mut inv_a, &mut col_a));
            assert_eq!(kept(&z)[..p * (p + 1) / 2], kept(&alone)[..p * (p + 1) / 2]);
            assert_eq!(inv, inv_a);
            let mut y = b.clone();
            for j in 0..p {
                let mut v = y[j];
                for k in 0..j {
                    v -= y[k] * alone[j * qs + k];
                }
                y[j] = v * inv_a[j];
            }
            assert_eq!(&z[p * qs..p * qs + p], &y[..], "p={p}");
            cholesky_backward(&alone, &inv_a, p, qs, &mut y);
            let zfull = |r: usize, s: usize| original[r.max(s) * qs + r.min(s)];
            for (r, &br) in b.iter().enumerate() {
                let zy: f64 = (0..p).map(|s| zfull(r, s) * y[s]).sum();
                assert!(
                    (zy - br).abs() < 1e-12 * (1.0 + br.abs()),
                    "p={p}: {zy} vs {br}"
                );
            }
        }
    }

    #[test]
    fn kernels_agree_with_plain_loops_on_both_paths() {
        let (n, p) = (25, 7);
        let a: Vec<f64> = (0..n * p)
            .map(|i| ((i * 7 % 13) as f64 - 6.0) / 3.0)
            .collect();
        let v: Vec<f64> = (0..n).map(|i| (i as f64).cos()).collect();
        let ps = padded_stride(p);
        let add: Vec<f64> = (0..p * ps)
            .map(|i| ((i % ps) * (i / ps) + 1) as f64)
            .collect();
        let plain_dot = |x: &[f64], y: &[f64]| x.iter().zip(y).map(|(a, b)| a * b).sum::<f64>();
        let (mut o1, mut o2) = (vec![0.0; p], vec![0.0; p]);
        project(&a, n, p, &v, &mut o1);
        project_generic(&a, n, p, &v, &mut o2);
        assert_eq!(o1, o2);
        for r in 0..p {
            assert!((o1[r] - plain_dot(&a[r * n..(r + 1) * n], &v)).abs() < 1e-12);
            assert_eq!(
                o1[r],
                dot(&a[r * n..(r + 1) * n], &v),
                "blocked = one column alone"
            );
        }
        let coef: Vec<f64> = (0..p).map(|r| r as f64 - 2.5).collect();
        let (mut c1, mut c2) = (v.clone(), v.clone());
        combine(&a, n, p, -2.0, &coef, &mut c1);
        combine_generic(&a, n, p, -2.0, &coef, &mut c2);
        assert_eq!(c1, c2);
        for j in 0..n {
            let want = v[j] - 2.0 * (0..p).map(|r| coef[r] * a[r * n + j]).sum::<f64>();
            assert!((c1[j] - want).abs() < 1e-12);
        }
        let mut c3 = v.clone();
        for r in 0..p {
            let c = -2.0 * coef[r];
            for j in 0..n {
                c3[j] += c * a[r * n + j];
            }
        }
        assert_eq!(c1, c3, "blocked = one column after the other");
        let (mut z1, mut z2) = (vec![7.0; p * ps], vec![7.0; p * ps]);
        gram(&a, &a, n, p, &add, &mut z1, ps);
        gram_generic(&a, &a, n, p, &add, &mut z2, ps);
        assert_eq!(z1, z2);
        for r in 0..p {
            for s in 0..=r {
                let want =
                    add[r * ps + s] + plain_dot(&a[r * n..(r + 1) * n], &a[s * n..(s + 1) * n]);
                // Blocked or not, the same sum as one dot product.
                assert_eq!(
                    z1[r * ps + s],
                    add[r * ps + s] + dot(&a[r * n..(r + 1) * n], &a[s * n..(s + 1) * n])
                );
                assert!((z1[r * ps + s] - want).abs() < 1e-12);
            }
            assert_eq!(&z1[r * ps + r + 1..r * ps + r + 4], &[0.0; 3]);
        }
        // Cholesky of Z = a aᵀ + diag + I, then Z x = v, against the full symmetric Z.
        let mut zc = z1.clone();
        for r in 0..p {
            zc[r * ps + r] += 1.0;
        }
        let zfull = |r: usize, s: usize| {
            if s <= r {
                zc[r * ps + s]
            } else {
                zc[s * ps + r]
            }
        };
        let zs: Vec<f64> = (0..p * p).map(|i| zfull(i / p, i % p)).collect();
        let mut inv = vec![0.0; p];
        let mut col = vec![0.0; 2 * (p + 3)];
        assert!(cholesky(&mut zc, p, ps, &mut inv, &mut col));
        let mut x: Vec<f64> = v[..p].to_vec();
        cholesky_solve(&zc, &inv, p, ps, &mut x);
        for r in 0..p {
            let zx: f64 = (0..p).map(|s| zs[r * p + s] * x[s]).sum();
            assert!(
                (zx - v[r]).abs() < 1e-10 * (1.0 + v[r].abs()),
                "{zx} vs {}",
                v[r]
            );
        }
        // The factor equals the unblocked right-looking elimination, entry for entry.
        let mut l = zs.clone();
        for k in 0..p {
            l[k * p + k] = l[k * p + k].sqrt();
            let inv_k = 1.0 / l[k * p + k];
            for i in k + 1..p {
                l[i * p + k] *= inv_k;
            }
            for i in k + 1..p {
                for j in k + 1..=i {
                    l[i * p + j] -= l[i * p + k] * l[j * p + k];
                }
            }
        }
        for i in 0..p {
            for j in 0..=i {
                assert_eq!(zc[i * ps + j], l[i * p + j], "L[{i}][{j}]");
            }
        }
        let mut bad = z1.clone();
        bad[(p - 1) * ps + p - 1] = -1.0;
        assert!(!cholesky(&mut bad, p, ps, &mut inv, &mut col));
    }
}
