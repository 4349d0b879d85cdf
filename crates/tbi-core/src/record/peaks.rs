//! Running maxima of |Ψ ξ(t)| at the output points, without storing the point histories.
//!
//! The modal history is projected onto the output points one block of time steps at a time
//! (Y = Ψ Q_block through nalgebra's GEMM) and reduced to the maximum magnitude per point, so
//! a run costs O(block × points) memory instead of O(steps × points).

use nalgebra::{DMatrix, DMatrixView, DMatrixViewMut};

use super::{ModalBlock, Recorder};
use crate::error::Result;

/// Time steps projected at once: large enough for an efficient GEMM, small enough that the
/// block (points × steps) stays in cache.
pub const BLOCK_STEPS: usize = 256;

/// Above this size in every dimension (points, modes, steps) a block goes through
/// nalgebra's GEMM (matrixmultiply); at or below it nalgebra would multiply column by column,
/// which [`Projection::project`] does itself without the per-column call.
const SMALL_DIM: usize = 5;

/// The output-point shapes Ψ (points × modes) ready for projection.
#[derive(Debug, Clone)]
pub struct Projection {
    psi: DMatrix<f64>,
    /// Ψ `[point][mode]` row-major, for the small products.
    rows: Vec<f64>,
}

impl Projection {
    /// From `[point][mode]` shape rows.
    pub fn new(shapes: &[f64], n_points: usize, n_modes: usize) -> Self {
        Projection {
            psi: DMatrix::from_row_slice(n_points, n_modes, shapes),
            rows: shapes[..n_points * n_modes].to_vec(),
        }
    }

    /// Y = Ψ Q: the `[step][point]` projection `out` of a `[step][mode]` block (any number
    /// of steps). The same products, summed in the same order (mode by mode), as nalgebra's
    /// `gemm`: matrixmultiply above `SMALL_DIM` (5) in every dimension, else per point
    /// y = Ψ_p0 q_0 + Ψ_p1 q_1 + … as its column-by-column path.
    pub fn project(&self, block: &[f64], out: &mut [f64]) {
        let (np, nm) = (self.n_points(), self.n_modes());
        if np == 0 {
            return;
        }
        if nm == 0 {
            out.fill(0.0);
            return;
        }
        let nb = block.len() / nm;
        let out = &mut out[..nb * np];
        if np > SMALL_DIM && nm > SMALL_DIM && nb > SMALL_DIM {
            // `[step][mode]` row-major is modes × steps column-major.
            let q = DMatrixView::from_slice(block, nm, nb);
            DMatrixViewMut::from_slice(out, np, nb).gemm(1.0, &self.psi, &q, 0.0);
            return;
        }
        match nm {
            1 => small::<1>(&self.rows, block, out, np),
            2 => small::<2>(&self.rows, block, out, np),
            3 => small::<3>(&self.rows, block, out, np),
            4 => small::<4>(&self.rows, block, out, np),
            5 => small::<5>(&self.rows, block, out, np),
            _ => {
                for (qn, yn) in block.chunks_exact(nm).zip(out.chunks_exact_mut(np)) {
                    for (y, row) in yn.iter_mut().zip(self.rows.chunks_exact(nm)) {
                        let mut sum = row[0] * qn[0];
                        for (psi, q) in row[1..].iter().zip(&qn[1..]) {
                            sum += psi * q;
                        }
                        *y = sum;
                    }
                }
            }
        }
    }

    pub fn n_points(&self) -> usize {
        self.psi.nrows()
    }

    pub fn n_modes(&self) -> usize {
        self.psi.ncols()
    }

    /// A scratch buffer for [`Projection::max_abs_into`].
    pub fn buffer(&self) -> DMatrix<f64> {
        DMatrix::zeros(self.n_points(), BLOCK_STEPS)
    }

    /// `peaks[p] = max(peaks[p], max_t |Σ_j Ψ_pj q_j(t)|)` over a `[step][mode]` block of at
    /// most [`BLOCK_STEPS`] steps.
    pub fn max_abs_into(&self, block: &[f64], scratch: &mut DMatrix<f64>, peaks: &mut [f64]) {
        let (np, nm) = (self.n_points(), self.n_modes());
        if np == 0 {
            return;
        }
        let nb = block.len() / nm.max(1);
        debug_assert!(nb <= scratch.ncols());
        self.project(block, &mut scratch.as_mut_slice()[..nb * np]);
        // A compare-and-select rather than f64::max (whose NaN rule blocks vectorisation); the
        // modal states are checked finite, so the projections are too.
        for col in scratch.as_slice()[..nb * np].chunks_exact(np) {
            for (m, v) in peaks.iter_mut().zip(col) {
                let a = v.abs();
                *m = if a > *m { a } else { *m };
            }
        }
    }
}

/// The small product of [`Projection::project`] for `M` modes known at compile time (the loop
/// over the modes unrolled): y = Ψ_p0 q_0 + Ψ_p1 q_1 + … in that order.
fn small<const M: usize>(rows: &[f64], block: &[f64], out: &mut [f64], np: usize) {
    for (qn, yn) in block.chunks_exact(M).zip(out.chunks_exact_mut(np)) {
        for (y, row) in yn.iter_mut().zip(rows.chunks_exact(M)) {
            let mut sum = row[0] * qn[0];
            for j in 1..M {
                sum += row[j] * qn[j];
            }
            *y = sum;
        }
    }
}

/// The peaks of a passage per output point.
#[derive(Debug, Clone, PartialEq)]
pub struct Peaks {
    /// max_t |w(t)| (m).
    pub displacement: Vec<f64>,
    /// max_t |ẅ(t)| (m/s²) (after the low-pass, for [`super::LowpassPeakRecorder`]).
    pub acceleration: Vec<f64>,
}

/// Records max_t |w| and max_t |ẅ| per output point, block by block.
#[derive(Debug, Clone)]
pub struct PeakRecorder<'a> {
    projection: &'a Projection,
    scratch: DMatrix<f64>,
    peaks: Peaks,
}

impl<'a> PeakRecorder<'a> {
    pub fn new(projection: &'a Projection) -> Self {
        let np = projection.n_points();
        PeakRecorder {
            projection,
            scratch: projection.buffer(),
            peaks: Peaks {
                displacement: vec![0.0; np],
                acceleration: vec![0.0; np],
            },
        }
    }
}

impl Recorder for PeakRecorder<'_> {
    type Output = Peaks;

    fn record(&mut self, block: &ModalBlock<'_>) -> Result<()> {
        let chunk = BLOCK_STEPS * block.n_modes;
        for (q, a) in block.q.chunks(chunk).zip(block.qdd.chunks(chunk)) {
            let p = &mut self.peaks;
            self.projection
                .max_abs_into(q, &mut self.scratch, &mut p.displacement);
            self.projection
                .max_abs_into(a, &mut self.scratch, &mut p.acceleration);
        }
        Ok(())
    }

    fn finish(self) -> Result<Peaks> {
        Ok(self.peaks)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Blocked maxima equal the maxima of the full product computed directly.
    #[test]
    fn equals_direct_projection() {
        let (np, nm, nt) = (7, 5, 300);
        let shapes: Vec<f64> = (0..np * nm)
            .map(|i| ((i * 7 % 11) as f64 - 5.0) * 0.1)
            .collect();
        let q: Vec<f64> = (0..nt * nm).map(|i| (i as f64 * 0.013).sin()).collect();
        let proj = Projection::new(&shapes, np, nm);
        let mut scratch = proj.buffer();
        let mut peaks = vec![0.0; np];
        for block in q.chunks(BLOCK_STEPS * nm) {
            proj.max_abs_into(block, &mut scratch, &mut peaks);
        }
        for p in 0..np {
            let direct = (0..nt)
                .map(|n| {
                    (0..nm)
                        .map(|j| shapes[p * nm + j] * q[n * nm + j])
                        .sum::<f64>()
                        .abs()
                })
                .fold(0.0, f64::max);
            assert!(
                (peaks[p] - direct).abs() <= 1e-14 * direct.max(1.0),
                "{p}: {} vs {direct}",
                peaks[p]
            );
        }
    }
}
