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
//! costs two sparse triangular solves, 2·nnz(L) multiply-adds; L is kept by rows and by
//! columns so that both are gathers (dot products over a row).

use nalgebra::DMatrix;

use super::run_value::RunValue;

/// The strict lower triangle of L (or of Lᵀ read as rows), row by row: row i is
/// `entries[start[i]..start[i + 1]]`, each `(column, value)`. Both triangular solves are then
/// dot products over short rows (no scatter into the solution, so no store-to-load chains).
#[derive(Debug, Clone)]
struct TriangleRows {
    start: Vec<u32>,
    entries: Vec<(u32, f64)>,
}

impl TriangleRows {
    /// Row `i` (`i < n`).
    #[inline(always)]
    fn row(&self, i: usize) -> &[(u32, f64)] {
        // SAFETY: `start` has n + 1 non-decreasing offsets ending at entries.len() (built so
        // in `SparseCholesky::new`), and every caller passes i < n.
        unsafe {
            let (a, b) = (
                *self.start.get_unchecked(i) as usize,
                *self.start.get_unchecked(i + 1) as usize,
            );
            self.entries.get_unchecked(a..b)
        }
    }
}

/// One triangular solve in place, y ← T⁻¹ y (T = L, or Lᵀ read as rows; diagonal 1/T_ii from
/// the factor). A row without off-diagonal entries is solved at once, y_i = y_i / T_ii: in one
/// vectorisable pass over all rows by `scale` (1/T_ii there, 1 where the row has entries);
/// only the rows in `sequential`, in their order of solution, remain for the dependent pass.
/// (HSLM-A10 in hinge coordinates: 50 of the 87 rows of L and 36 of Lᵀ are empty.) Those
/// rows and their entries are stored flat in that order, so the dependent pass reads two
/// streams front to back.
#[derive(Debug, Clone)]
struct Substitution {
    scale: Vec<f64>,
    /// The rows with entries in their order of solution: (row, number of entries, 1/T_ii).
    sequential: Vec<(u32, u32, f64)>,
    /// Their entries (column, value), row after row.
    entries: Vec<(u32, f64)>,
}

impl Substitution {
    /// For `rows` solved first to last (`backward`: last to first).
    fn new(rows: TriangleRows, inv_diag: &[f64], backward: bool) -> Self {
        let n = inv_diag.len();
        let empty = |i: usize| rows.row(i).is_empty();
        let scale = (0..n)
            .map(|i| if empty(i) { inv_diag[i] } else { 1.0 })
            .collect();
        let mut order: Vec<usize> = (0..n).filter(|&i| !empty(i)).collect();
        if backward {
            order.reverse();
        }
        let sequential = order
            .iter()
            .map(|&i| (i as u32, rows.row(i).len() as u32, inv_diag[i]))
            .collect();
        let entries = order
            .iter()
            .flat_map(|&i| rows.row(i).iter().copied())
            .collect();
        Substitution {
            scale,
            sequential,
            entries,
        }
    }

    /// The substitution on `y`.
    // Used by the f64 solves below, which the generic (`RunValue`) solves are tested against.
    #[cfg_attr(not(test), allow(dead_code))]
    #[inline(always)]
    fn apply(&self, y: &mut [f64]) {
        self.apply_with(y, |a, v, b| a - v * b, |a, s| a * s);
    }

    /// The rows with entries, on `y` already scaled by `scale`.
    #[inline(always)]
    fn finish(&self, y: &mut [f64]) {
        self.finish_with(y, |a, v, b| a - v * b, |a, s| a * s);
    }

    /// [`Substitution::apply`] on any [`RunValue`] (per lane the same operations).
    #[inline(always)]
    fn apply_runs<V: RunValue>(&self, y: &mut [V]) {
        self.apply_with(y, |a, v, b| a.sub(b.scale(v)), |a, s| a.scale(s));
    }

    /// The scaling pass, then [`Substitution::finish_with`]; `sub(a, v, b)` = a − v b and
    /// `scale(a, s)` = a s on one value of `y` (an f64, or a vector of lanes).
    #[inline(always)]
    fn apply_with<T: Copy>(
        &self,
        y: &mut [T],
        sub: impl Fn(T, f64, T) -> T,
        scale: impl Fn(T, f64) -> T,
    ) {
        for (yi, &s) in y[..self.scale.len()].iter_mut().zip(&self.scale) {
            *yi = scale(*yi, s);
        }
        self.finish_with(y, sub, scale);
    }

    /// The rows with entries in their order of solution (each reads only rows solved before
    /// it, final by then): y_i = (y_i − Σ T_ij y_j) / T_ii.
    #[inline(always)]
    fn finish_with<T: Copy>(
        &self,
        y: &mut [T],
        sub: impl Fn(T, f64, T) -> T,
        scale: impl Fn(T, f64) -> T,
    ) {
        assert!(
            y.len() >= self.scale.len(),
            "vector shorter than the factor"
        );
        let entries = &self.entries[..];
        let mut k = 0;
        // SAFETY: stored rows and columns are indices < n <= y.len() (asserted above), and
        // the row lengths add up to entries.len() (built so in `new`).
        let at = |y: &[T], j: u32| unsafe { *y.get_unchecked(j as usize) };
        for &(i, len, inv) in &self.sequential {
            let mut acc = at(y, i);
            // Rows of one or two entries (most of them) without a loop; the same subtractions.
            match len {
                1 => {
                    let (j, v) = unsafe { *entries.get_unchecked(k) };
                    acc = sub(acc, v, at(y, j));
                }
                2 => {
                    let [(j0, v0), (j1, v1)] =
                        unsafe { [*entries.get_unchecked(k), *entries.get_unchecked(k + 1)] };
                    acc = sub(sub(acc, v0, at(y, j0)), v1, at(y, j1));
                }
                _ => {
                    for &(j, v) in unsafe { entries.get_unchecked(k..k + len as usize) } {
                        acc = sub(acc, v, at(y, j));
                    }
                }
            }
            k += len as usize;
            unsafe { *y.get_unchecked_mut(i as usize) = scale(acc, inv) };
        }
    }
}

/// `P S Pᵀ = L Lᵀ`: L by rows (for L y = P b) and by columns (the rows of Lᵀ, for
/// Lᵀ (P x) = y), each with its 1/L_ii.
#[derive(Debug, Clone)]
pub struct SparseCholesky {
    n: usize,
    /// `order[k]` = original index of the k-th eliminated DOF.
    order: Vec<u32>,
    lower: Substitution,
    upper: Substitution,
}

impl SparseCholesky {
    /// Factors a symmetric positive definite matrix; `None` if it is not.
    pub fn new(s: &DMatrix<f64>) -> Option<Self> {
        let n = s.nrows();
        let order = minimum_degree_order(s);
        let permuted = DMatrix::from_fn(n, n, |i, j| s[(order[i], order[j])]);
        let l = permuted.cholesky()?.l();
        let rows = |entry: &dyn Fn(usize, usize) -> f64, upper: bool| {
            let mut start = vec![0u32];
            let mut entries = Vec::new();
            for i in 0..n {
                let cols = if upper { i + 1..n } else { 0..i };
                for j in cols {
                    let v = entry(i, j);
                    if v != 0.0 {
                        entries.push((j as u32, v));
                    }
                }
                start.push(entries.len() as u32);
            }
            TriangleRows { start, entries }
        };
        let inv_diag: Vec<f64> = (0..n).map(|i| 1.0 / l[(i, i)]).collect();
        let lower = Substitution::new(rows(&|i, j| l[(i, j)], false), &inv_diag, false);
        let upper = Substitution::new(rows(&|i, j| l[(j, i)], true), &inv_diag, true);
        Some(SparseCholesky {
            n,
            order: order.iter().map(|&k| k as u32).collect(),
            lower,
            upper,
        })
    }

    /// Off-diagonal entries of L.
    pub fn nnz(&self) -> usize {
        self.lower.entries.len()
    }

    /// `x = S⁻¹ b`, using `work` (length n) as scratch.
    ///
    /// # Panics
    /// If `b`, `x` or `work` is shorter than n.
    #[cfg_attr(not(test), allow(dead_code))] // f64 reference of the `_runs` solves
    pub fn solve(&self, b: &[f64], x: &mut [f64], work: &mut [f64]) {
        self.forward(b, work);
        self.backward(work, x);
    }

    /// `order()[k]` = the original index of the k-th eliminated unknown (the rows of P).
    pub fn order(&self) -> &[u32] {
        &self.order
    }

    /// [`SparseCholesky::forward`] of a right-hand side already in elimination order
    /// (`y = P b` on entry, `L⁻¹ P b` on exit).
    ///
    /// # Panics
    /// If `y` is shorter than n.
    #[inline]
    #[cfg_attr(not(test), allow(dead_code))] // f64 reference of the `_runs` solves
    pub fn forward_ordered(&self, y: &mut [f64]) {
        // The scaling of the empty rows (forward's permutation pass, without the gather),
        // then the rows with entries.
        self.lower.apply(&mut y[..self.n]);
    }

    /// [`SparseCholesky::backward`] with the solution left in elimination order
    /// (`P x = L⁻ᵀ y` in place of y).
    ///
    /// # Panics
    /// If `y` is shorter than n.
    #[inline]
    #[cfg_attr(not(test), allow(dead_code))] // f64 reference of the `_runs` solves
    pub fn backward_ordered(&self, y: &mut [f64]) {
        self.upper.apply(&mut y[..self.n]);
    }

    /// The first half of [`SparseCholesky::solve`]: `y = L⁻¹ P b` (y in elimination order).
    ///
    /// # Panics
    /// If `b` or `y` is shorter than n.
    #[inline]
    pub fn forward(&self, b: &[f64], y: &mut [f64]) {
        let n = self.n;
        let (b, y) = (&b[..n], &mut y[..n]);
        // The permutation and the scaling of the empty rows in one pass.
        for ((yi, &k), &s) in y.iter_mut().zip(&self.order[..n]).zip(&self.lower.scale) {
            // SAFETY: order holds a permutation of 0..n.
            *yi = unsafe { *b.get_unchecked(k as usize) } * s;
        }
        self.lower.finish(y);
    }

    /// The second half of [`SparseCholesky::solve`]: `x = Pᵀ L⁻ᵀ y` (y is overwritten).
    ///
    /// # Panics
    /// If `y` or `x` is shorter than n.
    #[inline]
    #[cfg_attr(not(test), allow(dead_code))] // f64 reference of the `_runs` solves
    pub fn backward(&self, y: &mut [f64], x: &mut [f64]) {
        let n = self.n;
        let (y, x) = (&mut y[..n], &mut x[..n]);
        self.upper.apply(y);
        for (&yi, &k) in y.iter().zip(&self.order[..n]) {
            // SAFETY: order holds a permutation of 0..n.
            unsafe { *x.get_unchecked_mut(k as usize) = yi };
        }
    }
}

impl SparseCholesky {
    /// [`SparseCholesky::forward_ordered`] on any [`RunValue`].
    ///
    /// # Panics
    /// If `y` is shorter than n.
    #[inline(always)]
    pub fn forward_ordered_runs<V: RunValue>(&self, y: &mut [V]) {
        self.lower.apply_runs(&mut y[..self.n]);
    }

    /// [`SparseCholesky::backward_ordered`] on any [`RunValue`].
    ///
    /// # Panics
    /// If `y` is shorter than n.
    #[inline(always)]
    pub fn backward_ordered_runs<V: RunValue>(&self, y: &mut [V]) {
        self.upper.apply_runs(&mut y[..self.n]);
    }
}

/// Greedy minimum-degree elimination order of the graph of `s` (ties: lowest index). The
/// graph is kept as bit rows (one bit per DOF), so a degree is a popcount and joining the
/// neighbours of an eliminated DOF is a row OR: O(n³/64) for the n ≈ 100–200 DOFs of a train.
fn minimum_degree_order(s: &DMatrix<f64>) -> Vec<usize> {
    let n = s.nrows();
    let words = n.div_ceil(64);
    let bit = |j: usize| (j / 64, 1u64 << (j % 64));
    let mut adj = vec![0u64; n * words];
    for i in 0..n {
        for j in 0..n {
            if i != j && s[(i, j)] != 0.0 {
                let (w, b) = bit(j);
                adj[i * words + w] |= b;
            }
        }
    }
    let mut alive = vec![0u64; words];
    for j in 0..n {
        let (w, b) = bit(j);
        alive[w] |= b;
    }
    let degree = |adj: &[u64], alive: &[u64], i: usize| -> u32 {
        let row = &adj[i * words..(i + 1) * words];
        row.iter()
            .zip(alive)
            .map(|(a, l)| (a & l).count_ones())
            .sum()
    };
    let mut order = Vec::with_capacity(n);
    for _ in 0..n {
        // Invariant of the loop, not of input: each of the n rounds removes one of n alive nodes.
        #[allow(clippy::expect_used)]
        let pick = (0..n)
            .filter(|&i| alive[i / 64] & (1u64 << (i % 64)) != 0)
            .min_by_key(|&i| degree(&adj, &alive, i))
            .expect("a node is left");
        let (w, b) = bit(pick);
        alive[w] &= !b;
        // The live neighbours of `pick` become a clique.
        let neighbours: Vec<u64> = (0..words)
            .map(|k| adj[pick * words + k] & alive[k])
            .collect();
        for a in 0..n {
            let (wa, ba) = bit(a);
            if neighbours[wa] & ba != 0 {
                for k in 0..words {
                    adj[a * words + k] |= neighbours[k];
                }
                adj[a * words + wa] &= !ba;
            }
        }
        order.push(pick);
    }
    order
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The greedy order by plain boolean rows (the definition).
    fn minimum_degree_plain(s: &DMatrix<f64>) -> Vec<usize> {
        let n = s.nrows();
        let mut adj: Vec<Vec<bool>> = (0..n)
            .map(|i| (0..n).map(|j| i != j && s[(i, j)] != 0.0).collect())
            .collect();
        let mut alive = vec![true; n];
        let mut order = Vec::new();
        for _ in 0..n {
            let pick = (0..n)
                .filter(|&i| alive[i])
                .min_by_key(|&i| (0..n).filter(|&j| alive[j] && adj[i][j]).count())
                .unwrap();
            let nb: Vec<usize> = (0..n).filter(|&j| alive[j] && adj[pick][j]).collect();
            for &a in &nb {
                for &b in &nb {
                    adj[a][b] |= a != b;
                }
            }
            alive[pick] = false;
            order.push(pick);
        }
        order
    }

    #[test]
    fn bit_row_ordering_equals_the_plain_greedy_order() {
        // Random symmetric patterns across one and several 64-bit words.
        for (n, seed) in [(5, 1u64), (63, 2), (64, 3), (65, 4), (150, 5)] {
            let mut state = seed;
            let mut next = || {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (state >> 33) % 100
            };
            let mut s = DMatrix::<f64>::identity(n, n);
            for i in 0..n {
                for j in 0..i {
                    if next() < 6 {
                        s[(i, j)] = 1.0;
                        s[(j, i)] = 1.0;
                    }
                }
            }
            assert_eq!(
                minimum_degree_order(&s),
                minimum_degree_plain(&s),
                "n = {n}"
            );
        }
    }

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
        // The ordered halves on lane vectors give each lane the f64 halves of its own
        // right-hand side, bit for bit.
        let bl: Vec<[f64; 4]> = (0..n)
            .map(|i| [b[i], 2.0 * b[i], -b[i], b[i] + 1.0])
            .collect();
        let mut yl = bl.clone();
        f.forward_ordered_runs(&mut yl);
        f.backward_ordered_runs(&mut yl);
        for l in 0..4 {
            let mut y: Vec<f64> = bl.iter().map(|v| v[l]).collect();
            f.forward_ordered(&mut y);
            f.backward_ordered(&mut y);
            for i in 0..n {
                assert_eq!(yl[i][l].to_bits(), y[i].to_bits());
            }
        }
        let mut bad = s.clone();
        bad[(3, 3)] = -1.0;
        assert!(SparseCholesky::new(&bad).is_none());
    }
}
