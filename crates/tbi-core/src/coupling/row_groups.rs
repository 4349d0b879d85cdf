//! The rows of a constant sparse matrix in groups of four, stored slot by slot (the sliced
//! ELLPACK layout), for the whole-matrix products of a single run.
//!
//! The train matrices have two to six entries a row, so a product row by row is mostly loop
//! overhead and one dependent add chain per row. Here slot k of a group holds the k-th entry
//! of each of its four rows: one multiply-add on four rows at once, with the four x values
//! gathered. A row shorter than the longest of its group is padded with zero entries (column
//! 0). Each row is still summed from 0 in its stored order, as [`super::sparse::SparseRows`]
//! sums it; a padding slot adds a zero product, which can change only the sign of a sum that
//! is exactly zero.

/// A sparse matrix as groups of four rows, slot by slot.
#[derive(Debug, Clone, PartialEq)]
pub struct RowGroups {
    n_rows: usize,
    n_cols: usize,
    /// The slots of group g (rows 4g..4g + 4) are `group_start[g]..group_start[g + 1]`.
    group_start: Vec<u32>,
    values: Vec<[f64; 4]>,
    /// Column of each value (< n_cols; 0 for padding).
    cols: Vec<[i32; 4]>,
}

impl RowGroups {
    /// From the stored entries of each row, `(column < n_cols, value)` in order.
    ///
    /// # Panics
    /// If a column is not below `n_cols`, or `n_cols` does not fit an `i32`.
    pub fn new<'a>(rows: impl Iterator<Item = &'a [(u32, f64)]>, n_cols: usize) -> Self {
        assert!(i32::try_from(n_cols).is_ok(), "too many columns");
        let rows: Vec<&[(u32, f64)]> = rows.collect();
        let mut group = RowGroups {
            n_rows: rows.len(),
            n_cols,
            group_start: vec![0],
            values: Vec::new(),
            cols: Vec::new(),
        };
        for chunk in rows.chunks(4) {
            let width = chunk.iter().map(|r| r.len()).max().unwrap_or(0);
            for k in 0..width {
                let (mut v, mut c) = ([0.0; 4], [0; 4]);
                for (m, row) in chunk.iter().enumerate() {
                    if let Some(&(j, x)) = row.get(k) {
                        assert!((j as usize) < n_cols, "column {j} out of range");
                        (v[m], c[m]) = (x, j as i32);
                    }
                }
                group.values.push(v);
                group.cols.push(c);
            }
            group.group_start.push(group.values.len() as u32);
        }
        group
    }

    /// `y += s · A x`.
    ///
    /// # Panics
    /// If `x` is shorter than the number of columns or `y` than the number of rows.
    #[inline(always)]
    pub fn mul_add(&self, s: f64, x: &[f64], y: &mut [f64]) {
        self.check(x, y);
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above); sizes checked above.
            return unsafe { self.mul_add_avx2(s, x, y) };
        }
        self.mul_add_with(s, y, |g| self.group_sums(x, g));
    }

    /// `y[i] = A[i, :] x + c[i]` for every row i.
    ///
    /// # Panics
    /// As for [`RowGroups::mul_add`], or if `c` is shorter than the number of rows.
    #[inline(always)]
    pub fn mul_offset(&self, x: &[f64], c: &[f64], y: &mut [f64]) {
        self.check(x, y);
        assert!(
            c.len() >= self.n_rows,
            "offset shorter than the matrix has rows"
        );
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above); sizes checked above.
            return unsafe { self.mul_offset_avx2(x, c, y) };
        }
        self.mul_offset_with(c, y, |g| self.group_sums(x, g));
    }

    fn check(&self, x: &[f64], y: &[f64]) {
        assert!(
            x.len() >= self.n_cols && y.len() >= self.n_rows,
            "vector shorter than the matrix has columns or rows"
        );
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn mul_add_avx2(&self, s: f64, x: &[f64], y: &mut [f64]) {
        use std::arch::x86_64::{
            _mm256_add_pd, _mm256_loadu_pd, _mm256_mul_pd, _mm256_set1_pd, _mm256_storeu_pd,
        };
        let (scale, out) = (_mm256_set1_pd(s), y.as_mut_ptr());
        // SAFETY: x.len() >= n_cols and y.len() >= n_rows (checked by the caller); group g
        // writes rows 4g..4g + 4 <= n_rows.
        self.whole_groups_avx2(x, |g, acc| {
            let rows = out.add(4 * g);
            let sum = _mm256_add_pd(_mm256_loadu_pd(rows), _mm256_mul_pd(scale, acc));
            _mm256_storeu_pd(rows, sum);
        });
        let whole = self.n_rows / 4;
        if self.n_rows % 4 != 0 {
            let v = self.group_sums_avx2(x, whole);
            for (yi, v) in y[4 * whole..self.n_rows].iter_mut().zip(v) {
                *yi += s * v;
            }
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn mul_offset_avx2(&self, x: &[f64], c: &[f64], y: &mut [f64]) {
        use std::arch::x86_64::{_mm256_add_pd, _mm256_loadu_pd, _mm256_storeu_pd};
        let (offsets, out) = (c.as_ptr(), y.as_mut_ptr());
        // SAFETY: x.len() >= n_cols, c.len() and y.len() >= n_rows (checked by the caller);
        // group g reads and writes rows 4g..4g + 4 <= n_rows.
        self.whole_groups_avx2(x, |g, acc| {
            let sum = _mm256_add_pd(acc, _mm256_loadu_pd(offsets.add(4 * g)));
            _mm256_storeu_pd(out.add(4 * g), sum);
        });
        let whole = self.n_rows / 4;
        if self.n_rows % 4 != 0 {
            let v = self.group_sums_avx2(x, whole);
            let rest = y[4 * whole..self.n_rows].iter_mut().zip(&c[4 * whole..]);
            for ((yi, &ci), v) in rest.zip(v) {
                *yi = v + ci;
            }
        }
    }

    /// The four row sums of each whole group g (rows 4g..4g + 4 ≤ n_rows), as
    /// [`RowGroups::group_sums`] forms them, passed to `store(g, sums)`: one pass over the
    /// slots of all groups, without the bounds checks and per-group calls of group_sums.
    ///
    /// # Safety
    /// AVX2 is available and `x.len() >= n_cols`.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[inline]
    unsafe fn whole_groups_avx2(
        &self,
        x: &[f64],
        mut store: impl FnMut(usize, std::arch::x86_64::__m256d),
    ) {
        let mut start = 0;
        for (g, &end) in self.group_start[1..=self.n_rows / 4].iter().enumerate() {
            let acc = self.slot_sums_avx2(x, start..end as usize);
            start = end as usize;
            store(g, acc);
        }
    }

    // Whole groups take four rows per pass (one vector add and store); only the last group
    // of a row count that is not a multiple of four goes row by row. The same sums either way.
    #[inline(always)]
    fn mul_add_with(&self, s: f64, y: &mut [f64], sums: impl Fn(usize) -> [f64; 4]) {
        let mut groups = y[..self.n_rows].chunks_exact_mut(4);
        let whole = groups.len();
        for (g, y_rows) in (&mut groups).enumerate() {
            let v = sums(g);
            for m in 0..4 {
                y_rows[m] += s * v[m];
            }
        }
        let rest = groups.into_remainder();
        if !rest.is_empty() {
            for (yi, v) in rest.iter_mut().zip(sums(whole)) {
                *yi += s * v;
            }
        }
    }

    #[inline(always)]
    fn mul_offset_with(&self, c: &[f64], y: &mut [f64], sums: impl Fn(usize) -> [f64; 4]) {
        let mut groups = y[..self.n_rows].chunks_exact_mut(4);
        let mut offsets = c[..self.n_rows].chunks_exact(4);
        let whole = groups.len();
        for (g, (y_rows, c_rows)) in (&mut groups).zip(&mut offsets).enumerate() {
            let v = sums(g);
            for m in 0..4 {
                y_rows[m] = v[m] + c_rows[m];
            }
        }
        let rest = groups.into_remainder();
        if !rest.is_empty() {
            for ((yi, &ci), v) in rest.iter_mut().zip(offsets.remainder()).zip(sums(whole)) {
                *yi = v + ci;
            }
        }
    }

    /// The slots of group `g`.
    #[inline(always)]
    fn slots(&self, g: usize) -> std::ops::Range<usize> {
        self.group_start[g] as usize..self.group_start[g + 1] as usize
    }

    /// The four row sums of group `g` (x.len() >= n_cols).
    #[inline(always)]
    fn group_sums(&self, x: &[f64], g: usize) -> [f64; 4] {
        let mut acc = [0.0; 4];
        for k in self.slots(g) {
            let (v, c) = (&self.values[k], &self.cols[k]);
            for m in 0..4 {
                acc[m] += v[m] * x[c[m] as usize];
            }
        }
        acc
    }

    /// The four sums of the slots `slots` (one group's), by AVX2 gathers: from 0, one
    /// multiply-add per slot, as [`RowGroups::group_sums`] forms them.
    ///
    /// # Safety
    /// AVX2 is available, `x.len() >= n_cols` and `slots` lies within the stored slots.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[inline]
    unsafe fn slot_sums_avx2(
        &self,
        x: &[f64],
        slots: std::ops::Range<usize>,
    ) -> std::arch::x86_64::__m256d {
        use std::arch::x86_64::{
            __m128i, _mm256_add_pd, _mm256_i32gather_pd, _mm256_loadu_pd, _mm256_mul_pd,
            _mm256_setzero_pd, _mm_loadu_si128,
        };
        let (values, cols, x) = (self.values.as_ptr(), self.cols.as_ptr(), x.as_ptr());
        let mut acc = _mm256_setzero_pd();
        // SAFETY: the slots lie within values and cols (the caller's contract); every stored
        // column is below n_cols ≤ x.len().
        for k in slots {
            let v = _mm256_loadu_pd((*values.add(k)).as_ptr());
            let idx = _mm_loadu_si128(cols.add(k) as *const __m128i);
            acc = _mm256_add_pd(acc, _mm256_mul_pd(v, _mm256_i32gather_pd::<8>(x, idx)));
        }
        acc
    }

    /// [`RowGroups::group_sums`] by AVX2 gathers (the same operations per row).
    ///
    /// # Safety
    /// AVX2 is available and `x.len() >= n_cols` (every stored column is below n_cols).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[inline]
    unsafe fn group_sums_avx2(&self, x: &[f64], g: usize) -> [f64; 4] {
        use std::arch::x86_64::_mm256_storeu_pd;
        let acc = self.slot_sums_avx2(x, self.slots(g));
        let mut out = [0.0; 4];
        _mm256_storeu_pd(out.as_mut_ptr(), acc);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn products_equal_the_row_by_row_sums() {
        // 7 rows of 0 to 4 entries (a short last group, an empty row).
        let rows: Vec<Vec<(u32, f64)>> = (0..7)
            .map(|i| {
                (0..i % 5)
                    .map(|k| (((3 * i + 2 * k) % 9) as u32, (i * 5 + k) as f64 - 11.5))
                    .collect()
            })
            .collect();
        let g = RowGroups::new(rows.iter().map(|r| r.as_slice()), 9);
        let x: Vec<f64> = (0..9).map(|j| (j as f64 * 0.7).cos()).collect();
        let c: Vec<f64> = (0..7).map(|i| i as f64).collect();
        let dot = |r: &[(u32, f64)]| r.iter().fold(0.0, |acc, &(j, v)| acc + v * x[j as usize]);
        let mut y: Vec<f64> = vec![1.0; 8];
        g.mul_add(-2.0, &x, &mut y);
        let mut z = vec![0.0; 7];
        g.mul_offset(&x, &c, &mut z);
        let mut portable = vec![0.0; 7];
        for (i, r) in rows.iter().enumerate() {
            assert_eq!(y[i], 1.0 + -2.0 * dot(r), "row {i}");
            assert_eq!(z[i], dot(r) + c[i], "row {i}");
            portable[i] = g.group_sums(&x, i / 4)[i % 4];
        }
        assert_eq!(y[7], 1.0, "rows past the matrix untouched");
        let direct: Vec<f64> = rows.iter().map(|r| dot(r)).collect();
        assert_eq!(portable, direct, "portable sums");
    }
}
