//! What a stepping engine keeps of a passage: the bridge's modal state, handed over block by
//! block, projected onto the output points and reduced.
//!
//! An engine (moving loads in [`crate::tlm`], the coupled vehicle–bridge stepper) integrates
//! the bridge's modal coordinates ξ_j(t_n), t_n = n·dt, and hands them to a [`Recorder`] in
//! [`ModalBlock`]s: consecutive steps of ξ, ξ̇, ξ̈ stored `[step][mode]`, in step order from
//! step 0, each at most [`BLOCK_STEPS`] steps long (engines that advance one step at a time
//! collect them in a [`BlockBuffer`]). The response at output point p is the projection
//! w_p = Σ_j Ψ_pj ξ_j (Ψ the output shapes [`crate::modal::OutputPoints::shapes`]) and the
//! same for ẇ_p and ẅ_p. The recorders:
//!
//! - [`HistoryRecorder`] → [`Histories`]: w (m), ẇ (m/s), ẅ (m/s²) at every step and point,
//!   optionally with the modal coordinates themselves ([`ModalHistory`]);
//! - [`PeakRecorder`] → [`Peaks`]: max_t |w| and max_t |ẅ| per point, without storing the
//!   point histories (O(block × points) memory);
//! - [`LowpassPeakRecorder`] → [`Peaks`]: the same with ẅ low-passed first by a zero-phase
//!   [`SosFilter`] (the EN 1990 A2.4.4.2.1(5) deck-acceleration check); it keeps the modal
//!   accelerations of the whole passage, since a forward–backward filter is not causal.
//!
//! Channels that only one model has (the vehicle peaks of a VBI run) stay with that engine.

pub mod histories;
pub mod lowpass;
pub mod peaks;

pub use histories::{Histories, HistoryRecorder, ModalHistory};
pub use lowpass::{LowpassPeakRecorder, SosFilter};
pub use peaks::{PeakRecorder, Peaks, Projection, BLOCK_STEPS};

use crate::error::Result;

/// Consecutive steps of the bridge's modal state, `[step][mode]` row-major.
#[derive(Debug, Clone, Copy)]
pub struct ModalBlock<'a> {
    /// Index of the block's first step (t = first·dt).
    pub first: usize,
    pub n_modes: usize,
    /// ξ_j(t_n), modal displacements (mass-normalised: (m·√kg)).
    pub q: &'a [f64],
    /// ξ̇_j(t_n).
    pub qd: &'a [f64],
    /// ξ̈_j(t_n).
    pub qdd: &'a [f64],
}

impl ModalBlock<'_> {
    /// Number of steps in the block.
    pub fn n_steps(&self) -> usize {
        self.q.len() / self.n_modes.max(1)
    }
}

/// What an engine records of a passage: fed the modal state block by block, it gives its
/// [`Recorder::Output`] at the end.
pub trait Recorder {
    /// The record of a whole passage.
    type Output;

    /// Takes the next block. Blocks come in step order, the first one at step 0, each with
    /// at most [`BLOCK_STEPS`] steps.
    fn record(&mut self, block: &ModalBlock<'_>) -> Result<()>;

    /// The record of the passage, after its last block.
    fn finish(self) -> Result<Self::Output>;
}

/// Collects the modal state of an engine that advances one step at a time into blocks of
/// [`BLOCK_STEPS`] steps and hands each full block to a recorder.
#[derive(Debug, Clone)]
pub struct BlockBuffer {
    n_modes: usize,
    first: usize,
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
}

impl BlockBuffer {
    /// An empty buffer whose next step is step 0.
    pub fn new(n_modes: usize) -> Self {
        let cap = BLOCK_STEPS * n_modes;
        BlockBuffer {
            n_modes,
            first: 0,
            q: Vec::with_capacity(cap),
            qd: Vec::with_capacity(cap),
            qdd: Vec::with_capacity(cap),
        }
    }

    /// Appends the next step (ξ, ξ̇, ξ̈ of every mode); a full block goes to `recorder`.
    pub fn push<R: Recorder>(
        &mut self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        recorder: &mut R,
    ) -> Result<()> {
        self.push_with(
            |qs, vs, as_| {
                qs.copy_from_slice(q);
                vs.copy_from_slice(qd);
                as_.copy_from_slice(qdd);
            },
            recorder,
        )
    }

    /// Appends the next step written by `fill(ξ, ξ̇, ξ̈)` into three rows of `n_modes`
    /// (for engines whose state is not stored as plain slices, e.g. lanes of several runs).
    pub fn push_with<R: Recorder>(
        &mut self,
        fill: impl FnOnce(&mut [f64], &mut [f64], &mut [f64]),
        recorder: &mut R,
    ) -> Result<()> {
        let (start, nm) = (self.q.len(), self.n_modes);
        self.q.resize(start + nm, 0.0);
        self.qd.resize(start + nm, 0.0);
        self.qdd.resize(start + nm, 0.0);
        fill(
            &mut self.q[start..],
            &mut self.qd[start..],
            &mut self.qdd[start..],
        );
        if self.q.len() == BLOCK_STEPS * nm {
            self.flush(recorder)?;
        }
        Ok(())
    }

    /// Hands the steps collected so far (if any) to `recorder`; call after the last step.
    pub fn flush<R: Recorder>(&mut self, recorder: &mut R) -> Result<()> {
        if self.q.is_empty() {
            return Ok(());
        }
        let block = ModalBlock {
            first: self.first,
            n_modes: self.n_modes,
            q: &self.q,
            qd: &self.qd,
            qdd: &self.qdd,
        };
        recorder.record(&block)?;
        self.first += block.n_steps();
        self.q.clear();
        self.qd.clear();
        self.qdd.clear();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::modal::OutputPoints;

    /// Output points with arbitrary shapes (`np` points, `nm` modes).
    fn points(np: usize, nm: usize) -> OutputPoints {
        let shapes = (0..np * nm)
            .map(|i| ((i * 7 % 11) as f64 - 5.0) * 1e-3)
            .collect();
        OutputPoints::new((0..np).map(|p| format!("p{p}")).collect(), shapes, nm).unwrap()
    }

    /// A modal history of decaying sines, `[step][mode]`.
    fn history(nt: usize, nm: usize) -> ModalHistory {
        let wave = |d: usize| -> Vec<f64> {
            (0..nt * nm)
                .map(|i| {
                    let (n, j) = ((i / nm) as f64, (i % nm) as f64);
                    (0.02 * n * (j + 1.0) + d as f64).sin() * (-1e-3 * n).exp() * (1.0 + j)
                })
                .collect()
        };
        ModalHistory {
            n_steps: nt,
            n_modes: nm,
            q: wave(0),
            qd: wave(1),
            qdd: wave(2),
        }
    }

    /// Feeds `h` to `rec` one step at a time through a [`BlockBuffer`].
    fn feed<R: Recorder>(h: &ModalHistory, mut rec: R) -> R::Output {
        let nm = h.n_modes;
        let mut buf = BlockBuffer::new(nm);
        for n in 0..h.n_steps {
            let r = n * nm..(n + 1) * nm;
            buf.push(&h.q[r.clone()], &h.qd[r.clone()], &h.qdd[r], &mut rec)
                .unwrap();
        }
        buf.flush(&mut rec).unwrap();
        rec.finish().unwrap()
    }

    fn max_abs(series: &[f64], np: usize) -> Vec<f64> {
        let mut out = vec![0.0_f64; np];
        for row in series.chunks_exact(np) {
            for (o, v) in out.iter_mut().zip(row) {
                *o = o.max(v.abs());
            }
        }
        out
    }

    /// The history recorder projects the whole history: blocks fed step by step give the same
    /// bits as the projection of the history in one piece, and keep ξ when asked.
    #[test]
    fn histories_equal_the_projection_of_the_whole_history() {
        let (np, nm, nt) = (4, 3, 700);
        let (out, h) = (points(np, nm), history(nt, nm));
        let got = feed(&h, HistoryRecorder::new(&out, true, nt));
        let want = Histories::project(h.clone(), &out, false);
        assert_eq!(got.n_steps, nt);
        assert_eq!(got.displacement, want.displacement);
        assert_eq!(got.velocity, want.velocity);
        assert_eq!(got.acceleration, want.acceleration);
        assert!(want.modal.is_none());
        // w at one point and step, summed by hand.
        let (p, n) = (2, 333);
        let w: f64 = (0..nm)
            .map(|j| out.shapes()[p * nm + j] * h.q[n * nm + j])
            .sum();
        assert!((got.displacement[n * np + p] - w).abs() <= 1e-15 * w.abs().max(1e-3));
        let m = got.modal.unwrap();
        assert_eq!((m.q, m.qd, m.qdd), (h.q, h.qd, h.qdd));
    }

    /// The peak recorder equals the maxima of the history recorder's output, bit for bit: the
    /// same products in the same order (a few points and modes: nalgebra multiplies column by
    /// column; 8 × 8: matrixmultiply, whose sum over the modes does not depend on the number
    /// of columns).
    #[test]
    fn peaks_equal_maxima_of_histories() {
        for (np, nm, nt) in [(1, 3, 1000), (4, 3, 517), (8, 8, 777), (75, 25, 600)] {
            let (out, h) = (points(np, nm), history(nt, nm));
            let projection = Projection::new(out.shapes(), np, nm);
            let peaks = feed(&h, PeakRecorder::new(&projection));
            let full = feed(&h, HistoryRecorder::new(&out, false, nt));
            assert_eq!(
                peaks.displacement,
                max_abs(&full.displacement, np),
                "{np} x {nm}"
            );
            assert_eq!(
                peaks.acceleration,
                max_abs(&full.acceleration, np),
                "{np} x {nm}"
            );
        }
    }

    /// The low-pass recorder equals filtering the acceleration history of every output point
    /// and taking its maxima, to the round-off of the reordered sums (filtering the modes and
    /// projecting is the same linear map); the displacement peaks are not filtered.
    #[test]
    fn lowpass_peaks_equal_filtered_histories() {
        let filter = SosFilter::new(crate::test_support::BUTTER4_30HZ_1KHZ.to_vec()).unwrap();
        for (np, nm, nt) in [(1, 3, 1000), (9, 6, 800)] {
            let (out, h) = (points(np, nm), history(nt, nm));
            let projection = Projection::new(out.shapes(), np, nm);
            let got = feed(&h, LowpassPeakRecorder::new(&projection, &filter, nt));
            let full = feed(&h, HistoryRecorder::new(&out, false, nt));
            let mut acc = full.acceleration.clone();
            filter.filtfilt_rows(&mut acc, np).unwrap();
            let want = max_abs(&acc, np);
            for (p, (g, w)) in got.acceleration.iter().zip(&want).enumerate() {
                let d = (g - w).abs();
                assert!(d <= 1e-13 * w, "{np} x {nm}, point {p}: {d:e}");
            }
            assert_eq!(got.displacement, max_abs(&full.displacement, np));
            // The filter did something: the raw peaks differ.
            assert_ne!(got.acceleration, max_abs(&full.acceleration, np));
        }
    }

    /// Blocks out of order or of another number of modes are refused.
    #[test]
    fn history_recorder_refuses_blocks_out_of_order() {
        let out = points(2, 3);
        let mut rec = HistoryRecorder::new(&out, false, 10);
        let z = [0.0; 6];
        let block = |first| ModalBlock {
            first,
            n_modes: 3,
            q: &z,
            qd: &z,
            qdd: &z,
        };
        rec.record(&block(0)).unwrap();
        assert!(rec.record(&block(5)).is_err());
        rec.record(&block(2)).unwrap();
        assert_eq!(rec.finish().unwrap().n_steps, 4);
    }
}
