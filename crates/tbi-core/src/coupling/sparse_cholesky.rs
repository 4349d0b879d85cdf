//! Sparse Cholesky factor of the constant vehicle matrix S_vv, for the per-step solve.
//!
//! In the seed's DOFs S_vv = K_v + a0 M_v + a1 C_v is sparse but not banded: the hinge
//! elimination of seed 002 Eq. 14 couples z and θy of car A₁ and θy of every car with the
//! pitch DOFs and bogie bounces of all the cars behind it. The steppers factor it in hinge
//! coordinates ([`super::hinge_coordinates`]), where it is banded along a section; the
//! ordering below serves both. A greedy minimum-degree ordering (eliminate the DOF with the fewest remaining neighbours,
//! then join its neighbours) pushes those DOFs to the end and keeps the factor small
//! (HSLM-A10: 87 DOFs, nnz(L) in docs/vbi-coupling.md). The numbers are nalgebra's dense
//! Cholesky of the permuted matrix; entries outside the elimination pattern are exactly zero
//! there (they are sums of products with structural zeros) and are dropped. The step then
//! costs two sparse triangular solves, 2·nnz(L) multiply-adds.

use nalgebra::DMatrix;

use super::lane_kernels::{sadd, Lanes};

/// `P S Pᵀ = L Lᵀ` with L stored by rows (strictly lower part) and its diagonal.
#[derive(Debug, Clone)]
pub struct SparseCholesky {
    n: usize,
    /// `order[k]` = original index of the k-th eliminated DOF.
    order: Vec<usize>,
    row_start: Vec<usize>,
    cols: Vec<usize>,
    values: Vec<f64>,
    inv_diag: Vec<f64>,
}

impl SparseCholesky {
    /// Factors a symmetric positive definite matrix; `None` if it is not.
    pub fn new(s: &DMatrix<f64>) -> Option<Self> {
        let n = s.nrows();
        let order = minimum_degree_order(s);
        let permuted = DMatrix::from_fn(n, n, |i, j| s[(order[i], order[j])]);
        let l = permuted.cholesky()?.l();
        let mut row_start = Vec::with_capacity(n + 1);
        let (mut cols, mut values) = (Vec::new(), Vec::new());
        let mut inv_diag = Vec::with_capacity(n);
        row_start.push(0);
        for i in 0..n {
            for j in 0..i {
                let v = l[(i, j)];
                if v != 0.0 {
                    cols.push(j);
                    values.push(v);
                }
            }
            row_start.push(cols.len());
            inv_diag.push(1.0 / l[(i, i)]);
        }
        Some(SparseCholesky {
            n,
            order,
            row_start,
            cols,
            values,
            inv_diag,
        })
    }

    /// Off-diagonal entries of L.
    pub fn nnz(&self) -> usize {
        self.values.len()
    }

    /// `x = S⁻¹ b`, using `work` (length n) as scratch.
    ///
    /// # Panics
    /// If `b`, `x` or `work` is shorter than n.
    pub fn solve(&self, b: &[f64], x: &mut [f64], work: &mut [f64]) {
        let n = self.n;
        let (b, x, y) = (&b[..n], &mut x[..n], &mut work[..n]);
        // L y = P b
        for i in 0..n {
            let (a, e) = (self.row_start[i], self.row_start[i + 1]);
            let mut acc = b[self.order[i]];
            for (&j, &v) in self.cols[a..e].iter().zip(&self.values[a..e]) {
                // SAFETY: stored columns of row i are j < i < n = y.len().
                acc -= v * unsafe { *y.get_unchecked(j) };
            }
            y[i] = acc * self.inv_diag[i];
        }
        // Lᵀ (P x) = y, by rows of L from the last: column-oriented update of y.
        for i in (0..n).rev() {
            let xi = y[i] * self.inv_diag[i];
            y[i] = xi;
            let (a, e) = (self.row_start[i], self.row_start[i + 1]);
            for (&j, &v) in self.cols[a..e].iter().zip(&self.values[a..e]) {
                // SAFETY: as above, j < i < n.
                unsafe { *y.get_unchecked_mut(j) -= v * xi };
            }
        }
        for i in 0..n {
            x[self.order[i]] = y[i];
        }
    }
}

impl SparseCholesky {
    /// [`SparseCholesky::solve`] on lane vectors (each lane its own right-hand side).
    ///
    /// # Panics
    /// If `b`, `x` or `work` is shorter than n.
    #[inline(always)]
    pub fn solve_lanes(&self, b: &[Lanes], x: &mut [Lanes], work: &mut [Lanes]) {
        let n = self.n;
        let (b, x, y) = (&b[..n], &mut x[..n], &mut work[..n]);
        for i in 0..n {
            let (a, e) = (self.row_start[i], self.row_start[i + 1]);
            let mut acc = b[self.order[i]];
            for (&j, &v) in self.cols[a..e].iter().zip(&self.values[a..e]) {
                // SAFETY: stored columns of row i are j < i < n = y.len().
                acc = sadd(acc, -v, unsafe { *y.get_unchecked(j) });
            }
            let d = self.inv_diag[i];
            for l in acc.iter_mut() {
                *l *= d;
            }
            y[i] = acc;
        }
        for i in (0..n).rev() {
            let d = self.inv_diag[i];
            let mut xi = y[i];
            for l in xi.iter_mut() {
                *l *= d;
            }
            y[i] = xi;
            let (a, e) = (self.row_start[i], self.row_start[i + 1]);
            for (&j, &v) in self.cols[a..e].iter().zip(&self.values[a..e]) {
                // SAFETY: as above, j < i < n.
                let yj = unsafe { y.get_unchecked_mut(j) };
                *yj = sadd(*yj, -v, xi);
            }
        }
        for i in 0..n {
            x[self.order[i]] = y[i];
        }
    }
}

/// Greedy minimum-degree elimination order of the graph of `s` (ties: lowest index).
fn minimum_degree_order(s: &DMatrix<f64>) -> Vec<usize> {
    let n = s.nrows();
    let mut adj: Vec<Vec<bool>> = (0..n)
        .map(|i| (0..n).map(|j| i != j && s[(i, j)] != 0.0).collect())
        .collect();
    let mut alive = vec![true; n];
    let mut order = Vec::with_capacity(n);
    for _ in 0..n {
        let pick = (0..n)
            .filter(|&i| alive[i])
            .min_by_key(|&i| (0..n).filter(|&j| alive[j] && adj[i][j]).count())
            .expect("a node is left");
        let neighbours: Vec<usize> = (0..n).filter(|&j| alive[j] && adj[pick][j]).collect();
        for &a in &neighbours {
            for &b in &neighbours {
                if a != b {
                    adj[a][b] = true;
                }
            }
        }
        alive[pick] = false;
        order.push(pick);
    }
    order
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_an_arrow_matrix_and_keeps_it_sparse() {
        // Arrow: diagonal plus a dense first row/column; minimum degree eliminates the
        // leaves first, so L has only the arrow (n − 1 entries), no fill.
        let n = 30;
        let mut s = DMatrix::identity(n, n) * 4.0;
        for i in 1..n {
            s[(0, i)] = 0.1;
            s[(i, 0)] = 0.1;
            s[(0, 0)] += 0.1;
        }
        let f = SparseCholesky::new(&s).unwrap();
        assert_eq!(f.nnz(), n - 1);
        let b: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
        let (mut x, mut w) = (vec![0.0; n], vec![0.0; n]);
        f.solve(&b, &mut x, &mut w);
        let r = &s * nalgebra::DVector::from_column_slice(&x);
        for i in 0..n {
            assert!((r[i] - b[i]).abs() < 1e-13, "{i}: {} vs {}", r[i], b[i]);
        }
        // The lane solve gives each lane the scalar solution of its own right-hand side.
        let bl: Vec<super::super::lane_kernels::Lanes> =
            b.iter().map(|&v| [v, 2.0 * v, -v, v + 1.0]).collect();
        let (mut xl, mut wl) = (bl.clone(), bl.clone());
        f.solve_lanes(&bl, &mut xl, &mut wl);
        for (l, scale) in [(0, 1.0), (1, 2.0), (2, -1.0)] {
            for i in 0..n {
                assert!((xl[i][l] - scale * x[i]).abs() < 1e-14);
            }
        }
        let mut bad = s.clone();
        bad[(3, 3)] = -1.0;
        assert!(SparseCholesky::new(&bad).is_none());
    }
}
