//! Compressed sparse rows of the constant train matrices.
//!
//! The blocks of seed 002 Eq. 5 are mostly zero (a DOF couples to its own body, the bodies
//! it is suspended from and, through the hinges, the pitch DOFs of the section), so the step
//! loop multiplies them in compressed form. Built once per run from the dense matrices.

use nalgebra::DMatrix;

use super::row_groups::RowGroups;
use super::run_value::RunValue;

/// A constant sparse matrix in compressed sparse row (CSR) form.
#[derive(Debug, Clone, PartialEq)]
pub struct SparseRows {
    n_rows: usize,
    n_cols: usize,
    /// Row i is `entries[row_start[i]..row_start[i + 1]]` (non-decreasing offsets ending at
    /// entries.len()), each `(column < n_cols, value)`: one stream per row for the gathers.
    row_start: Vec<u32>,
    entries: Vec<(u32, f64)>,
    /// The same entries four rows at a time, for the whole-matrix products of one run
    /// ([`SparseRows::mul_add`], [`SparseRows::mul_offset`]).
    groups: RowGroups,
}

impl SparseRows {
    /// The entries of `m` that are not exactly zero.
    pub fn from_dense(m: &DMatrix<f64>) -> Self {
        let (n_rows, n_cols) = m.shape();
        let mut row_start = Vec::with_capacity(n_rows + 1);
        let mut entries = Vec::new();
        row_start.push(0);
        for i in 0..n_rows {
            for j in 0..n_cols {
                let v = m[(i, j)];
                if v != 0.0 {
                    entries.push((j as u32, v));
                }
            }
            row_start.push(entries.len() as u32);
        }
        let rows = row_start
            .windows(2)
            .map(|w| &entries[w[0] as usize..w[1] as usize]);
        let groups = RowGroups::new(rows, n_cols);
        SparseRows {
            n_rows,
            n_cols,
            row_start,
            entries,
            groups,
        }
    }

    /// `[a b c …]`: the blocks side by side (equal row counts), for one product with the
    /// stacked vector `[x_a; x_b; x_c; …]`.
    pub fn from_dense_blocks(blocks: &[&DMatrix<f64>]) -> Self {
        let rows = blocks[0].nrows();
        let cols: usize = blocks.iter().map(|b| b.ncols()).sum();
        let mut m = DMatrix::zeros(rows, cols);
        let mut c0 = 0;
        for b in blocks {
            assert_eq!(b.nrows(), rows, "blocks side by side need equal row counts");
            m.view_mut((0, c0), b.shape()).copy_from(b);
            c0 += b.ncols();
        }
        Self::from_dense(&m)
    }

    /// The rows of `mᵀ` (i.e. the columns of `m`) in compressed form.
    pub fn from_dense_transposed(m: &DMatrix<f64>) -> Self {
        Self::from_dense(&m.transpose())
    }

    /// Row k of the result is row `order[k]` of self, its entries as stored (each row sums
    /// the same terms in the same order).
    ///
    /// # Panics
    /// If an index in `order` is not a row.
    pub fn rows_in(&self, order: &[u32]) -> Self {
        assert!(
            order.iter().all(|&i| (i as usize) < self.n_rows),
            "row out of range"
        );
        let rows: Vec<&[(u32, f64)]> = order.iter().map(|&i| self.row(i as usize)).collect();
        Self::from_rows(&rows, self.n_cols)
    }

    /// Column j renamed `rename[j]` (a permutation of the columns), the entries kept in their
    /// stored order (each row and each scatter takes the same terms in the same order).
    ///
    /// # Panics
    /// If `rename` is shorter than the number of columns or names a column out of range.
    pub fn columns_renamed(&self, rename: &[u32]) -> Self {
        let renamed: Vec<Vec<(u32, f64)>> = self
            .rows()
            .map(|row| row.iter().map(|&(j, v)| (rename[j as usize], v)).collect())
            .collect();
        assert!(
            renamed
                .iter()
                .flatten()
                .all(|&(j, _)| (j as usize) < self.n_cols),
            "renamed column out of range"
        );
        let rows: Vec<&[(u32, f64)]> = renamed.iter().map(Vec::as_slice).collect();
        Self::from_rows(&rows, self.n_cols)
    }

    fn from_rows(rows: &[&[(u32, f64)]], n_cols: usize) -> Self {
        let mut row_start = vec![0u32];
        let mut entries = Vec::new();
        for row in rows {
            entries.extend_from_slice(row);
            row_start.push(entries.len() as u32);
        }
        SparseRows {
            n_rows: rows.len(),
            n_cols,
            groups: RowGroups::new(rows.iter().copied(), n_cols),
            row_start,
            entries,
        }
    }

    pub fn n_rows(&self) -> usize {
        self.n_rows
    }

    pub fn n_cols(&self) -> usize {
        self.n_cols
    }

    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.entries.len()
    }

    /// The stored entries of row `i`.
    ///
    /// # Panics
    /// If `i >= n_rows`.
    #[inline(always)]
    fn row(&self, i: usize) -> &[(u32, f64)] {
        Self::span(&self.entries, [self.row_start[i], self.row_start[i + 1]])
    }

    /// The entries between two consecutive row offsets.
    #[inline(always)]
    fn span(entries: &[(u32, f64)], [a, b]: [u32; 2]) -> &[(u32, f64)] {
        // SAFETY: the offsets come from row_start, non-decreasing and <= entries.len() (built
        // so in from_dense).
        unsafe { entries.get_unchecked(a as usize..b as usize) }
    }

    /// The rows in order, as spans of stored entries.
    #[inline(always)]
    fn rows(&self) -> impl Iterator<Item = &[(u32, f64)]> {
        self.row_start
            .windows(2)
            .map(|w| Self::span(&self.entries, [w[0], w[1]]))
    }

    /// `Σ_j A[i, j] x[j]`.
    ///
    /// # Panics
    /// If `x` is shorter than the number of columns.
    #[inline(always)]
    pub fn row_dot(&self, i: usize, x: &[f64]) -> f64 {
        assert!(
            x.len() >= self.n_cols,
            "vector shorter than the matrix has columns"
        );
        self.row_dot_unchecked(i, x)
    }

    /// `row_dot` for a caller that has checked `x.len() >= n_cols`.
    #[inline(always)]
    fn row_dot_unchecked(&self, i: usize, x: &[f64]) -> f64 {
        Self::dot(self.row(i), x)
    }

    /// `Σ A[i, j] x[j]` over the stored entries of one row.
    #[inline(always)]
    fn dot(row: &[(u32, f64)], x: &[f64]) -> f64 {
        let mut acc = 0.0;
        for &(j, v) in row {
            // SAFETY: every stored column index is < n_cols (from_dense stores j < ncols)
            // and the callers checked x.len() >= n_cols.
            acc += v * unsafe { *x.get_unchecked(j as usize) };
        }
        acc
    }

    /// The stored `(column, value)` entries of row `i`.
    ///
    /// # Panics
    /// If `i >= n_rows`.
    pub fn row_entries(&self, i: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        assert!(i < self.n_rows, "row {i} out of range");
        self.row(i).iter().map(|&(j, v)| (j as usize, v))
    }

    /// The entry A[i, j] (0 if not stored).
    pub fn entry(&self, i: usize, j: usize) -> f64 {
        self.row(i)
            .iter()
            .find(|&&(c, _)| c as usize == j)
            .map_or(0.0, |&(_, v)| v)
    }

    /// `y[j] += s · A[i, j]` for every stored entry of row `i` (a scaled row scattered into y).
    ///
    /// # Panics
    /// If `y` is shorter than the number of columns.
    #[inline(always)]
    pub fn scatter_row(&self, i: usize, s: f64, y: &mut [f64]) {
        assert!(
            y.len() >= self.n_cols,
            "vector shorter than the matrix has columns"
        );
        for &(j, v) in self.row(i) {
            // SAFETY: j < n_cols <= y.len() (see row_dot).
            unsafe { *y.get_unchecked_mut(j as usize) += s * v };
        }
    }

    /// `y += s · A x` (four rows at a time, [`RowGroups`]).
    ///
    /// # Panics
    /// If `x` is shorter than the number of columns or `y` than the number of rows.
    pub fn mul_add(&self, s: f64, x: &[f64], y: &mut [f64]) {
        self.groups.mul_add(s, x, y);
    }

    /// `y[i] = A[i, :] x + c[i]` for every row i (four rows at a time, [`RowGroups`]).
    ///
    /// # Panics
    /// As for [`SparseRows::mul_add`], or if `c` is shorter than the number of rows.
    pub fn mul_offset(&self, x: &[f64], c: &[f64], y: &mut [f64]) {
        self.groups.mul_offset(x, c, y);
    }

    /// `y += s · Aᵀ x`.
    pub fn mul_add_transposed(&self, s: f64, x: &[f64], y: &mut [f64]) {
        for (i, &xi) in x.iter().enumerate().take(self.n_rows) {
            if xi != 0.0 {
                self.scatter_row(i, s * xi, y);
            }
        }
    }
}

/// The same products on any [`RunValue`] (one run, or a batch of runs in lanes): per lane the
/// operations of the `f64` products above, in the same order (each row summed from 0 in its
/// stored order), so a lane's numbers equal those of its run stepped alone.
impl SparseRows {
    /// `Σ_j A[i, j] x[j]` in lane `l` of `x`, as [`SparseRows::row_dot`] sums it.
    ///
    /// # Panics
    /// If `x` is shorter than the number of columns.
    #[inline(always)]
    pub fn row_dot_lane<V: RunValue>(&self, i: usize, x: &[V], l: usize) -> f64 {
        assert!(
            x.len() >= self.n_cols,
            "vector shorter than the matrix has columns"
        );
        let mut acc = 0.0;
        for &(j, v) in self.row(i) {
            // SAFETY: every stored column index is < n_cols <= x.len() (checked above).
            acc += v * unsafe { x.get_unchecked(j as usize) }.lane(l);
        }
        acc
    }

    /// The sum of row `i` over `x` (`x.len() >= n_cols`, checked by the callers).
    #[inline(always)]
    fn row_sum<V: RunValue>(row: &[(u32, f64)], x: &[V]) -> V {
        let mut acc = V::ZERO;
        for &(j, v) in row {
            // SAFETY: every stored column index is < n_cols <= x.len().
            acc = acc.add(unsafe { *x.get_unchecked(j as usize) }.scale(v));
        }
        acc
    }

    /// [`SparseRows::mul_add`] on any [`RunValue`].
    ///
    /// # Panics
    /// If `x` is shorter than the number of columns or `y` than the number of rows.
    #[inline(always)]
    pub fn mul_add_runs<V: RunValue>(&self, s: f64, x: &[V], y: &mut [V]) {
        assert!(
            x.len() >= self.n_cols,
            "vector shorter than the matrix has columns"
        );
        for (yi, row) in y[..self.n_rows].iter_mut().zip(self.rows()) {
            *yi = yi.add(Self::row_sum(row, x).scale(s));
        }
    }

    /// [`SparseRows::mul_offset`] on any [`RunValue`].
    ///
    /// # Panics
    /// As for [`SparseRows::mul_add_runs`], or if `c` is shorter than the number of rows.
    #[inline(always)]
    pub fn mul_offset_runs<V: RunValue>(&self, x: &[V], c: &[f64], y: &mut [V]) {
        assert!(
            x.len() >= self.n_cols,
            "vector shorter than the matrix has columns"
        );
        for ((yi, &ci), row) in y[..self.n_rows]
            .iter_mut()
            .zip(&c[..self.n_rows])
            .zip(self.rows())
        {
            *yi = Self::row_sum(row, x).add(V::splat(ci));
        }
    }

    /// [`SparseRows::mul_add_transposed`] on any [`RunValue`] (`y[j] += (s x_i) A[i, j]`).
    ///
    /// # Panics
    /// If `y` is shorter than the number of columns.
    #[inline(always)]
    pub fn mul_add_transposed_runs<V: RunValue>(&self, s: f64, x: &[V], y: &mut [V]) {
        assert!(
            y.len() >= self.n_cols,
            "vector shorter than the matrix has columns"
        );
        for (xi, row) in x.iter().zip(self.rows()) {
            let sx = xi.scale(s);
            for &(j, v) in row {
                // SAFETY: j < n_cols <= y.len() (checked above).
                let yj = unsafe { y.get_unchecked_mut(j as usize) };
                *yj = yj.add(sx.scale(v));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn products_match_the_dense_matrix() {
        let m = DMatrix::from_row_slice(
            3,
            4,
            &[1.0, 0.0, 2.0, 0.0, 0.0, 0.0, 0.0, 0.0, -3.0, 4.0, 0.0, 5.0],
        );
        let s = SparseRows::from_dense(&m);
        assert_eq!(s.nnz(), 5);
        let x = [1.0, 2.0, 3.0, 4.0];
        let mut y = vec![1.0; 3];
        s.mul_add(2.0, &x, &mut y);
        let want = &m * nalgebra::DVector::from_column_slice(&x) * 2.0;
        for i in 0..3 {
            assert_eq!(y[i], 1.0 + want[i]);
        }
        let xt = [1.0, -1.0, 0.5];
        let mut yt = vec![0.0; 4];
        s.mul_add_transposed(1.0, &xt, &mut yt);
        let want_t = m.transpose() * nalgebra::DVector::from_column_slice(&xt);
        for j in 0..4 {
            assert_eq!(yt[j], want_t[j]);
        }
        let st = SparseRows::from_dense_transposed(&m);
        assert_eq!((st.n_rows(), st.n_cols()), (4, 3));
        assert_eq!(st.row_dot(2, &xt), m[(0, 2)] * 1.0);
    }

    /// Reordered rows and renamed columns give the same sums, bit for bit, in their new places.
    #[test]
    fn reordered_rows_and_renamed_columns_give_the_same_sums() {
        let (n_rows, n_cols) = (9, 7);
        let m = DMatrix::from_fn(n_rows, n_cols, |i, j| {
            if (3 * i + 5 * j) % 4 == 0 {
                ((i * 7 + j * 3) % 11) as f64 / 3.0 - 1.7
            } else {
                0.0
            }
        });
        let s = SparseRows::from_dense(&m);
        let x: Vec<f64> = (0..n_cols).map(|j| (j as f64 + 0.3).sin()).collect();
        let c: Vec<f64> = (0..n_rows).map(|i| i as f64 * 0.1).collect();
        let order: Vec<u32> = vec![4, 0, 8, 2, 6, 1, 7, 3, 5];
        let mut y = vec![0.0; n_rows];
        s.mul_offset(&x, &c, &mut y);
        let c_in: Vec<f64> = order.iter().map(|&i| c[i as usize]).collect();
        let mut y_in = vec![0.0; n_rows];
        s.rows_in(&order).mul_offset(&x, &c_in, &mut y_in);
        for (k, &i) in order.iter().enumerate() {
            assert_eq!(y_in[k].to_bits(), y[i as usize].to_bits(), "row {i}");
        }
        // Columns renamed by a permutation: the products with the renamed x, and the scatter.
        let rename: Vec<u32> = vec![3, 6, 0, 5, 1, 4, 2];
        let mut x_renamed = vec![0.0; n_cols];
        for (j, &r) in rename.iter().enumerate() {
            x_renamed[r as usize] = x[j];
        }
        let renamed = s.columns_renamed(&rename);
        let mut y_renamed = vec![0.0; n_rows];
        renamed.mul_offset(&x_renamed, &c, &mut y_renamed);
        assert_eq!(y_renamed, y);
        let xt: Vec<f64> = (0..n_rows).map(|i| 1.0 - 0.2 * i as f64).collect();
        let (mut yt, mut yt_renamed) = (vec![0.5; n_cols], vec![0.5; n_cols]);
        s.mul_add_transposed(-1.0, &xt, &mut yt);
        renamed.mul_add_transposed(-1.0, &xt, &mut yt_renamed);
        for (j, &r) in rename.iter().enumerate() {
            assert_eq!(
                yt_renamed[r as usize].to_bits(),
                yt[j].to_bits(),
                "column {j}"
            );
        }
    }

    /// Each lane of the lane products equals the scalar product of that lane.
    /// Each lane of the products on lane vectors equals the f64 product of that lane bit
    /// for bit (the dispatched row groups included).
    #[test]
    fn lane_products_equal_the_scalar_ones() {
        use super::super::run_value::{Lanes, LANES, ZERO};
        let m = DMatrix::from_row_slice(
            5,
            4,
            &[
                1.0, 0.0, 2.0, 0.0, 0.0, 0.0, 0.0, 0.0, -3.0, 4.0, 0.0, 5.0, 0.3, -0.7, 1.1, 0.9,
                0.0, 2.5, 0.0, -1.5,
            ],
        );
        let s = SparseRows::from_dense(&m);
        let x: Vec<Lanes> = (0..4)
            .map(|i| std::array::from_fn(|l| ((i * 3 + l) as f64 - 2.0) / 3.0))
            .collect();
        let xt: Vec<Lanes> = (0..5)
            .map(|i| std::array::from_fn(|l| (i + l) as f64 * 0.7 - 1.0))
            .collect();
        let c = [1.0, 2.0, 3.0, -0.1, 0.2];
        let (mut y, mut yo, mut yt) = (vec![ZERO; 5], vec![ZERO; 5], vec![[0.5; LANES]; 4]);
        s.mul_add_runs(2.0, &x, &mut y);
        s.mul_offset_runs(&x, &c, &mut yo);
        s.mul_add_transposed_runs(-1.0, &xt, &mut yt);
        for l in 0..LANES {
            let xl: Vec<f64> = x.iter().map(|v| v[l]).collect();
            let xtl: Vec<f64> = xt.iter().map(|v| v[l]).collect();
            let (mut ys, mut yos, mut yts) = (vec![0.0; 5], vec![0.0; 5], vec![0.5; 4]);
            s.mul_add(2.0, &xl, &mut ys);
            s.mul_offset(&xl, &c, &mut yos);
            s.mul_add_transposed(-1.0, &xtl, &mut yts);
            for i in 0..5 {
                assert_eq!(y[i][l].to_bits(), ys[i].to_bits());
                assert_eq!(yo[i][l].to_bits(), yos[i].to_bits());
                assert_eq!(s.row_dot_lane(i, &x, l), s.row_dot(i, &xl));
            }
            for j in 0..4 {
                assert_eq!(yt[j][l].to_bits(), yts[j].to_bits());
            }
        }
    }
}
