//! The dense inner loops of the coupled step, on blocks of contiguous columns.
//!
//! Φ_a (n_m × p), G_a (n_v × p) are stored column by column, so every product of a step is a
//! set of dot products or scaled column sums of length n_m or n_v. Each kernel is written
//! once in plain Rust and compiled twice: for the baseline target and, on x86-64, with AVX2
//! enabled, chosen at run time (the way `matrixmultiply` dispatches its GEMM kernels). The
//! arithmetic is the same in both (four explicit partial sums, no fused multiply-add), so
//! results do not depend on the machine.

/// `out[r] = Σ_j cols[r n + j] v[j]` for r < p (p dot products of length n).
pub fn project(cols: &[f64], n: usize, p: usize, v: &[f64], out: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2 (checked just above).
        return unsafe { project_avx2(cols, n, p, v, out) };
    }
    project_generic(cols, n, p, v, out)
}

/// `out[j] += α Σ_r coef[r] cols[r n + j]` for j < n.
pub fn combine(cols: &[f64], n: usize, p: usize, alpha: f64, coef: &[f64], out: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2 (checked just above).
        return unsafe { combine_avx2(cols, n, p, alpha, coef, out) };
    }
    combine_generic(cols, n, p, alpha, coef, out)
}

/// `z[r + p s] = add[r + p s] + Σ_j a[r n + j] b[s n + j]` for r, s < p, written for s ≤ r
/// and mirrored (z symmetric when `add` is and b = a·diag); column-major p × p slices.
pub fn gram(a: &[f64], b: &[f64], n: usize, p: usize, add: &[f64], z: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2 (checked just above).
        return unsafe { gram_avx2(a, b, n, p, add, z) };
    }
    gram_generic(a, b, n, p, add, z)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn project_avx2(cols: &[f64], n: usize, p: usize, v: &[f64], out: &mut [f64]) {
    project_generic(cols, n, p, v, out)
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

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn gram_avx2(a: &[f64], b: &[f64], n: usize, p: usize, add: &[f64], z: &mut [f64]) {
    gram_generic(a, b, n, p, add, z)
}

#[inline(always)]
fn project_generic(cols: &[f64], n: usize, p: usize, v: &[f64], out: &mut [f64]) {
    let v = &v[..n];
    for (o, col) in out[..p].iter_mut().zip(cols.chunks_exact(n)) {
        *o = dot(col, v);
    }
}

#[inline(always)]
fn combine_generic(cols: &[f64], n: usize, p: usize, alpha: f64, coef: &[f64], out: &mut [f64]) {
    let out = &mut out[..n];
    for (&c, col) in coef[..p].iter().zip(cols.chunks_exact(n)) {
        let c = alpha * c;
        for (o, x) in out.iter_mut().zip(col) {
            *o += c * x;
        }
    }
}

#[inline(always)]
fn gram_generic(a: &[f64], b: &[f64], n: usize, p: usize, add: &[f64], z: &mut [f64]) {
    for r in 0..p {
        let ar = &a[r * n..(r + 1) * n];
        for s in 0..=r {
            let v = add[r + p * s] + dot(ar, &b[s * n..(s + 1) * n]);
            z[r + p * s] = v;
            z[s + p * r] = v;
        }
    }
}

/// In-place Cholesky factor `Z = L Lᵀ` of a small symmetric positive definite p × p matrix
/// (column-major = row-major by symmetry; row i of the lower triangle becomes row i of L and
/// `inv_diag[k]` = 1/L_kk; the strict upper triangle is left as it was). Right-looking:
/// after each pivot the trailing rows take one rank-1 update, independent multiply-adds over
/// contiguous memory, so only the p square roots are on the critical path (a row-by-row form
/// chains every entry to the one before it). `col` (p) is scratch. `false` if Z is not
/// positive definite.
#[inline(always)]
pub fn cholesky(z: &mut [f64], p: usize, inv_diag: &mut [f64], col: &mut [f64]) -> bool {
    let (z, col) = (&mut z[..p * p], &mut col[..p]);
    for k in 0..p {
        let d = z[k * p + k];
        if !(d > 0.0 && d < f64::INFINITY) {
            return false;
        }
        let root = d.sqrt();
        let inv = 1.0 / root;
        z[k * p + k] = root;
        inv_diag[k] = inv;
        for i in k + 1..p {
            let v = z[i * p + k] * inv;
            z[i * p + k] = v;
            col[i] = v;
        }
        // Z_ij −= L_ik L_jk for k < j ≤ i.
        for i in k + 1..p {
            let lik = col[i];
            for (zij, &ljk) in z[i * p + k + 1..=i * p + i].iter_mut().zip(&col[k + 1..=i]) {
                *zij -= lik * ljk;
            }
        }
    }
    true
}

/// `x = (L Lᵀ)⁻¹ x` with the factor of [`cholesky`].
#[inline(always)]
pub fn cholesky_solve(l: &[f64], inv_diag: &[f64], p: usize, x: &mut [f64]) {
    let (l, x) = (&l[..p * p], &mut x[..p]);
    for i in 0..p {
        x[i] = (x[i] - dot(&l[i * p..i * p + i], &x[..i])) * inv_diag[i];
    }
    // Lᵀ x = y from the last row: once x_i is known, take its column of Lᵀ (row i of L)
    // out of the rows above.
    for i in (0..p).rev() {
        let xi = x[i] * inv_diag[i];
        x[i] = xi;
        let (head, _) = x.split_at_mut(i);
        for (h, &lij) in head.iter_mut().zip(&l[i * p..i * p + i]) {
            *h -= lij * xi;
        }
    }
}

/// Sum with four independent partial sums (for the finiteness check of a step).
#[inline]
pub fn sum(a: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let chunks = a.chunks_exact(4);
    let tail: f64 = chunks.remainder().iter().sum();
    for c in chunks {
        for k in 0..4 {
            acc[k] += c[k];
        }
    }
    (acc[0] + acc[2]) + (acc[1] + acc[3]) + tail
}

/// Dot product with four independent partial sums (SIMD lanes; hides the add latency).
#[inline(always)]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    let mut tail = 0.0;
    for (x, y) in ra.iter().zip(rb) {
        tail += x * y;
    }
    (acc[0] + acc[2]) + (acc[1] + acc[3]) + tail
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kernels_agree_with_plain_loops_on_both_paths() {
        let (n, p) = (25, 7);
        let a: Vec<f64> = (0..n * p)
            .map(|i| ((i * 7 % 13) as f64 - 6.0) / 3.0)
            .collect();
        let v: Vec<f64> = (0..n).map(|i| (i as f64).cos()).collect();
        let add: Vec<f64> = (0..p * p).map(|i| ((i % p) * (i / p) + 1) as f64).collect();
        let plain_dot = |x: &[f64], y: &[f64]| x.iter().zip(y).map(|(a, b)| a * b).sum::<f64>();
        let (mut o1, mut o2) = (vec![0.0; p], vec![0.0; p]);
        project(&a, n, p, &v, &mut o1);
        project_generic(&a, n, p, &v, &mut o2);
        assert_eq!(o1, o2);
        for r in 0..p {
            assert!((o1[r] - plain_dot(&a[r * n..(r + 1) * n], &v)).abs() < 1e-12);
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
        let (mut z1, mut z2) = (vec![0.0; p * p], vec![0.0; p * p]);
        gram(&a, &a, n, p, &add, &mut z1);
        gram_generic(&a, &a, n, p, &add, &mut z2);
        assert_eq!(z1, z2);
        for r in 0..p {
            for s in 0..=r {
                let want =
                    add[r + p * s] + plain_dot(&a[r * n..(r + 1) * n], &a[s * n..(s + 1) * n]);
                assert!((z1[r + p * s] - want).abs() < 1e-12 && z1[s + p * r] == z1[r + p * s]);
            }
        }
        // Cholesky of Z = a aᵀ + diag, then Z x = v.
        let mut zc = z1.clone();
        for r in 0..p {
            zc[r + p * r] += 1.0;
        }
        let zs = zc.clone();
        let mut inv = vec![0.0; p];
        let mut col = vec![0.0; p];
        assert!(cholesky(&mut zc, p, &mut inv, &mut col));
        let mut x: Vec<f64> = v[..p].to_vec();
        cholesky_solve(&zc, &inv, p, &mut x);
        for r in 0..p {
            let zx: f64 = (0..p).map(|s| zs[r + p * s] * x[s]).sum();
            assert!(
                (zx - v[r]).abs() < 1e-10 * (1.0 + v[r].abs()),
                "{zx} vs {}",
                v[r]
            );
        }
        let mut bad = zs.clone();
        bad[p * p - 1] = -1.0;
        assert!(!cholesky(&mut bad, p, &mut inv, &mut col));
    }
}
