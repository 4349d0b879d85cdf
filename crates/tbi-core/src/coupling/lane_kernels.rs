//! The dense inner loops of the coupled step on several runs at once ("lanes").
//!
//! A sweep runs one train at many speeds: the same matrices, different states. Every value of
//! a lane-batched step is a `[f64; LANES]` holding that value for each run, so each multiply
//! or add below serves `LANES` runs in one SIMD instruction, and the loops carry no horizontal
//! reductions. Per lane the arithmetic is plain sequential sums (the same order in every
//! lane), so a lane's numbers do not depend on which other runs share the batch.
//!
//! The functions are `#[inline(always)]`: they are compiled inside the caller's step, which is
//! itself compiled for the baseline target and with AVX2 (see [`super::lanes`]).

/// Runs stepped together. Four f64 fill one AVX2 register.
pub const LANES: usize = 4;

/// One value for each lane.
pub type Lanes = [f64; LANES];

pub const ZERO: Lanes = [0.0; LANES];

/// `v[j..j + LANES]` by value (one bounds check; in registers, not aliasing any output).
#[inline(always)]
pub fn lanes_at(v: &[f64], j: usize) -> Lanes {
    let mut r = ZERO;
    r.copy_from_slice(&v[j..j + LANES]);
    r
}

#[inline(always)]
pub fn splat(v: f64) -> Lanes {
    [v; LANES]
}

/// `acc + a ⊙ b`. By value, so that the compiler sees four independent lanes (one SIMD
/// multiply and add) rather than stores that might alias the operands.
#[inline(always)]
pub fn madd(acc: Lanes, a: Lanes, b: Lanes) -> Lanes {
    let mut r = acc;
    for l in 0..LANES {
        r[l] += a[l] * b[l];
    }
    r
}

/// `acc + s a`.
#[inline(always)]
pub fn sadd(acc: Lanes, s: f64, a: Lanes) -> Lanes {
    let mut r = acc;
    for l in 0..LANES {
        r[l] += s * a[l];
    }
    r
}

/// Four dot products of length n at once, `Σ_j rows[k][j] ⊙ v[j]` (in registers). Even and
/// odd j go to separate partial sums, so eight independent chains hide the add latency.
#[inline(always)]
fn dot4(rows: [&[Lanes]; 4], v: &[Lanes], init: [Lanes; 4]) -> [Lanes; 4] {
    let n = v.len();
    let (r0, r1, r2, r3) = (&rows[0][..n], &rows[1][..n], &rows[2][..n], &rows[3][..n]);
    let [mut a0, mut a1, mut a2, mut a3] = init;
    let [mut b0, mut b1, mut b2, mut b3] = [ZERO; 4];
    let mut j = 0;
    while j + 2 <= n {
        let (x, y) = (v[j], v[j + 1]);
        a0 = madd(a0, r0[j], x);
        a1 = madd(a1, r1[j], x);
        a2 = madd(a2, r2[j], x);
        a3 = madd(a3, r3[j], x);
        b0 = madd(b0, r0[j + 1], y);
        b1 = madd(b1, r1[j + 1], y);
        b2 = madd(b2, r2[j + 1], y);
        b3 = madd(b3, r3[j + 1], y);
        j += 2;
    }
    if j < n {
        let x = v[j];
        a0 = madd(a0, r0[j], x);
        a1 = madd(a1, r1[j], x);
        a2 = madd(a2, r2[j], x);
        a3 = madd(a3, r3[j], x);
    }
    [add(a0, b0), add(a1, b1), add(a2, b2), add(a3, b3)]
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

/// `a + b`.
#[inline(always)]
fn add(a: Lanes, b: Lanes) -> Lanes {
    let mut r = a;
    for l in 0..LANES {
        r[l] += b[l];
    }
    r
}

/// One dot product of length n, `init + Σ_j a[j] ⊙ v[j]`, summed exactly as one row of
/// [`dot4`] (even and odd j apart), so that a row's value does not depend on whether it fell
/// in a block of four (which depends on the batch's row count p).
#[inline(always)]
fn dot1(a: &[Lanes], v: &[Lanes], init: Lanes) -> Lanes {
    let n = v.len();
    let a = &a[..n];
    let (mut acc, mut odd) = (init, ZERO);
    let mut j = 0;
    while j + 2 <= n {
        acc = madd(acc, a[j], v[j]);
        odd = madd(odd, a[j + 1], v[j + 1]);
        j += 2;
    }
    if j < n {
        acc = madd(acc, a[j], v[j]);
    }
    add(acc, odd)
}

/// `out[r] = Σ_j cols[r n + j] ⊙ v[j]` for r < p.
#[inline(always)]
pub fn project(cols: &[Lanes], n: usize, p: usize, v: &[Lanes], out: &mut [Lanes]) {
    let (cols, v, out) = (&cols[..n * p], &v[..n], &mut out[..p]);
    let col = |r: usize| &cols[r * n..(r + 1) * n];
    let mut r = 0;
    while r + 4 <= p {
        let got = dot4([col(r), col(r + 1), col(r + 2), col(r + 3)], v, [ZERO; 4]);
        out[r..r + 4].copy_from_slice(&got);
        r += 4;
    }
    for r in r..p {
        out[r] = dot1(col(r), v, ZERO);
    }
}

/// `out[j] += α Σ_r coef[r] ⊙ cols[r n + j]` for j < n (the terms added in order of r).
#[inline(always)]
pub fn combine(cols: &[Lanes], n: usize, p: usize, alpha: f64, coef: &[Lanes], out: &mut [Lanes]) {
    let (cols, out) = (&cols[..n * p], &mut out[..n]);
    let scaled = |r: usize| {
        let mut c = coef[r];
        for x in c.iter_mut() {
            *x *= alpha;
        }
        c
    };
    let mut r = 0;
    while r + 4 <= p {
        let (c0, c1, c2, c3) = (scaled(r), scaled(r + 1), scaled(r + 2), scaled(r + 3));
        let (x0, x1) = (&cols[r * n..(r + 1) * n], &cols[(r + 1) * n..(r + 2) * n]);
        let (x2, x3) = (
            &cols[(r + 2) * n..(r + 3) * n],
            &cols[(r + 3) * n..(r + 4) * n],
        );
        for j in 0..n {
            let o = madd(
                madd(madd(madd(out[j], c0, x0[j]), c1, x1[j]), c2, x2[j]),
                c3,
                x3[j],
            );
            out[j] = o;
        }
        r += 4;
    }
    for r in r..p {
        let c = scaled(r);
        let x = &cols[r * n..(r + 1) * n];
        for j in 0..n {
            out[j] = madd(out[j], c, x[j]);
        }
    }
}

/// `z[r + p s] = add[r + p s] + Σ_j a[r n + j] w[j] ⊙ a[s n + j]` for s ≤ r, mirrored to
/// s > r (p × p column-major; symmetric when `add` is). `row` (n) is scratch.
#[inline(always)]
pub fn gram(
    a: &[Lanes],
    w: &[f64],
    n: usize,
    p: usize,
    add: &[Lanes],
    z: &mut [Lanes],
    row: &mut [Lanes],
) {
    let (a, w, z, add, row) = (
        &a[..n * p],
        &w[..n],
        &mut z[..p * p],
        &add[..p * p],
        &mut row[..n],
    );
    fn col(m: &[Lanes], n: usize, r: usize) -> &[Lanes] {
        &m[r * n..(r + 1) * n]
    }
    for r in 0..p {
        for ((x, y), wj) in row.iter_mut().zip(col(a, n, r)).zip(w) {
            *x = sadd(ZERO, *wj, *y);
        }
        let ar = &*row;
        let mut s = 0;
        while s + 4 <= r + 1 {
            let init = [
                add[r + p * s],
                add[r + p * (s + 1)],
                add[r + p * (s + 2)],
                add[r + p * (s + 3)],
            ];
            let got = dot4(
                [
                    col(a, n, s),
                    col(a, n, s + 1),
                    col(a, n, s + 2),
                    col(a, n, s + 3),
                ],
                ar,
                init,
            );
            for k in 0..4 {
                z[r + p * (s + k)] = got[k];
                z[(s + k) + p * r] = got[k];
            }
            s += 4;
        }
        for s in s..=r {
            let v = dot1(col(a, n, s), ar, add[r + p * s]);
            z[r + p * s] = v;
            z[s + p * r] = v;
        }
    }
}

/// In-place Cholesky factor of each lane's p × p symmetric positive definite `z`
/// (column-major; the lower triangle becomes L, `inv_diag[k]` = 1/L_kk). Returns a bit mask of
/// the lanes whose matrix is not positive definite (their pivots are replaced by 1 so that the
/// other lanes' arithmetic is untouched and nothing divides by zero). Right-looking: after each
/// pivot the trailing columns take one rank-1 update, independent multiply-adds down contiguous
/// columns, so only the pivots are on the critical path.
#[inline(always)]
pub fn cholesky(z: &mut [Lanes], p: usize, inv_diag: &mut [Lanes]) -> u32 {
    let z = &mut z[..p * p];
    let mut failed = 0u32;
    for k in 0..p {
        let d = z[k + p * k];
        // Branch-free, so that the square roots and divisions of the lanes are one SIMD
        // instruction each (a branch per lane kept them scalar: ~20 cycles apiece).
        let mut root = ZERO;
        for l in 0..LANES {
            let ok = d[l] > 0.0 && d[l] < f64::INFINITY;
            failed |= u32::from(!ok) << l;
            root[l] = if ok { d[l] } else { 1.0 };
        }
        let mut inv = ZERO;
        for l in 0..LANES {
            root[l] = root[l].sqrt();
            inv[l] = 1.0 / root[l];
        }
        z[k + p * k] = root;
        inv_diag[k] = inv;
        let (head, tail) = z.split_at_mut(p * (k + 1));
        let col_k = &mut head[p * k + k + 1..];
        for v in col_k.iter_mut() {
            for l in 0..LANES {
                v[l] *= inv[l];
            }
        }
        // Z_ij −= L_ik L_jk for k < j ≤ i: column j of the trailing block.
        for (jj, col_j) in tail.chunks_exact_mut(p).enumerate() {
            let j = k + 1 + jj;
            let ljk = col_k[jj];
            for (zij, lik) in col_j[j..].iter_mut().zip(&col_k[jj..]) {
                let mut v = *zij;
                for l in 0..LANES {
                    v[l] -= lik[l] * ljk[l];
                }
                *zij = v;
            }
        }
    }
    failed
}

/// `x = (L Lᵀ)⁻¹ x` with the factor of [`cholesky`]. Both passes walk the columns of L
/// (contiguous): the forward one as independent updates of the entries below, the backward
/// one as dot products with two partial sums.
#[inline(always)]
pub fn cholesky_solve(lower: &[Lanes], inv_diag: &[Lanes], p: usize, x: &mut [Lanes]) {
    let x = &mut x[..p];
    for i in 0..p {
        let mut xi = x[i];
        for l in 0..LANES {
            xi[l] *= inv_diag[i][l];
        }
        x[i] = xi;
        let col = &lower[p * i + i + 1..p * (i + 1)];
        for (xm, lmi) in x[i + 1..].iter_mut().zip(col) {
            let mut v = *xm;
            for l in 0..LANES {
                v[l] -= lmi[l] * xi[l];
            }
            *xm = v;
        }
    }
    for i in (0..p).rev() {
        let col = &lower[p * i + i + 1..p * (i + 1)];
        let (mut a, mut b) = (ZERO, ZERO);
        let tail = &x[i + 1..];
        let mut m = 0;
        while m + 2 <= col.len() {
            a = madd(a, col[m], tail[m]);
            b = madd(b, col[m + 1], tail[m + 1]);
            m += 2;
        }
        if m < col.len() {
            a = madd(a, col[m], tail[m]);
        }
        let s = add(a, b);
        let mut v = x[i];
        for l in 0..LANES {
            v[l] = (v[l] - s[l]) * inv_diag[i][l];
        }
        x[i] = v;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each lane of every kernel equals the plain scalar computation of that lane.
    #[test]
    fn every_lane_equals_the_scalar_computation() {
        let (n, p) = (9, 5);
        let val = |i: usize, l: usize| (((i * 7 + 3 * l) % 13) as f64 - 6.0) / 3.0;
        let a: Vec<Lanes> = (0..n * p)
            .map(|i| std::array::from_fn(|l| val(i, l)))
            .collect();
        let v: Vec<Lanes> = (0..n)
            .map(|i| std::array::from_fn(|l| (i as f64 + l as f64).cos()))
            .collect();
        let mut out = vec![ZERO; p];
        project(&a, n, p, &v, &mut out);
        // An SPD matrix per lane: Gram of a plus a diagonal.
        let add: Vec<Lanes> = (0..p * p)
            .map(|k| if k % (p + 1) == 0 { splat(2.0) } else { ZERO })
            .collect();
        let mut z = vec![ZERO; p * p];
        let ones = vec![1.0; n];
        gram(&a, &ones, n, p, &add, &mut z, &mut vec![ZERO; n]);
        let zs = z.clone();
        let mut inv = vec![ZERO; p];
        assert_eq!(cholesky(&mut z, p, &mut inv), 0);
        let mut x = out.clone();
        cholesky_solve(&z, &inv, p, &mut x);
        for l in 0..LANES {
            for r in 0..p {
                let want: f64 = (0..n).map(|j| a[r * n + j][l] * v[j][l]).sum();
                assert!((out[r][l] - want).abs() < 1e-13);
                // (Z x)_r = out_r
                let zx: f64 = (0..p).map(|s| zs[r + p * s][l] * x[s][l]).sum();
                assert!(
                    (zx - out[r][l]).abs() < 1e-10 * (1.0 + want.abs()),
                    "{zx} vs {want}"
                );
            }
        }
        let mut c = v.clone();
        combine(&a, n, p, -2.0, &out, &mut c);
        for l in 0..LANES {
            for j in 0..n {
                let want = v[j][l] - 2.0 * (0..p).map(|r| out[r][l] * a[r * n + j][l]).sum::<f64>();
                assert!((c[j][l] - want).abs() < 1e-12);
            }
        }
        // A row's projection does not depend on the row count (blocks of four or single
        // rows), so a lane's numbers do not depend on the batch it is in.
        let mut padded = a.clone();
        padded.resize(n * (p + 3), ZERO);
        let mut out_padded = vec![ZERO; p + 3];
        project(&padded, n, p + 3, &v, &mut out_padded);
        assert_eq!(&out_padded[..p], &out[..]);
        // A lane with an indefinite matrix is reported; the others are factored.
        let mut bad = zs.clone();
        bad[0][2] = -1.0;
        assert_eq!(cholesky(&mut bad, p, &mut inv), 1 << 2);
        for l in [0, 1, 3] {
            assert_eq!(bad[p * p - 1][l], z[p * p - 1][l]);
        }
    }
}
