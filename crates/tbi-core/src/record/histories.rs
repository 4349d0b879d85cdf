//! Full histories at the output points: w = Ψ ξ, ẇ = Ψ ξ̇, ẅ = Ψ ξ̈ at every step.

use nalgebra::DMatrix;

use super::{ModalBlock, Recorder};
use crate::error::{Error, Result};
use crate::modal::OutputPoints;

/// Modal coordinates over time, `[step][mode]` row-major.
#[derive(Debug, Clone, Default)]
pub struct ModalHistory {
    pub n_steps: usize,
    pub n_modes: usize,
    /// ξ_j(t_n) [m·√kg] (mass-normalised modal displacement).
    pub q: Vec<f64>,
    /// ξ̇_j(t_n).
    pub qd: Vec<f64>,
    /// ξ̈_j(t_n).
    pub qdd: Vec<f64>,
}

impl ModalHistory {
    /// An empty history with room for `n_steps` steps.
    pub fn with_capacity(n_steps: usize, n_modes: usize) -> Self {
        let n = n_steps * n_modes;
        ModalHistory {
            n_steps: 0,
            n_modes,
            q: Vec::with_capacity(n),
            qd: Vec::with_capacity(n),
            qdd: Vec::with_capacity(n),
        }
    }
}

/// The histories of a passage at the output points, `[step][point]` row-major.
#[derive(Debug, Clone)]
pub struct Histories {
    pub n_steps: usize,
    /// Vertical displacement [m] (+z up).
    pub displacement: Vec<f64>,
    /// Vertical velocity [m/s].
    pub velocity: Vec<f64>,
    /// Vertical acceleration [m/s²].
    pub acceleration: Vec<f64>,
    /// The modal coordinates, when asked for.
    pub modal: Option<ModalHistory>,
}

impl Histories {
    /// Projects a modal history onto the output points (Y = Ψ Q for ξ, ξ̇, ξ̈); keeps the
    /// modal history when `keep_modal`.
    pub fn project(modal: ModalHistory, outputs: &OutputPoints, keep_modal: bool) -> Self {
        let (nt, nm, np) = (modal.n_steps, modal.n_modes, outputs.len());
        // Column-major: Ψ is np × nm, Q is nm × nt, so Y = Ψ Q (np × nt) is [step][point]
        // row-major. The product goes through nalgebra's GEMM (matrixmultiply, vectorised and
        // blocked, when every dimension exceeds 5; else column by column).
        let psi = DMatrix::from_row_slice(np, nm, outputs.shapes());
        let project = |series: &[f64]| -> Vec<f64> {
            if np == 0 {
                return Vec::new();
            }
            let q = DMatrix::from_column_slice(nm, nt, series);
            (&psi * &q).data.into()
        };
        Histories {
            n_steps: nt,
            displacement: project(&modal.q),
            velocity: project(&modal.qd),
            acceleration: project(&modal.qdd),
            modal: keep_modal.then_some(modal),
        }
    }
}

/// Records the whole modal history and projects it onto the output points at the end.
#[derive(Debug, Clone)]
pub struct HistoryRecorder<'a> {
    outputs: &'a OutputPoints,
    keep_modal: bool,
    modal: ModalHistory,
}

impl<'a> HistoryRecorder<'a> {
    /// A recorder for `outputs`, with room for `n_steps` steps; `keep_modal` keeps the modal
    /// coordinates in [`Histories::modal`].
    pub fn new(outputs: &'a OutputPoints, keep_modal: bool, n_steps: usize) -> Self {
        HistoryRecorder {
            outputs,
            keep_modal,
            modal: ModalHistory::with_capacity(n_steps, outputs.n_modes()),
        }
    }
}

impl Recorder for HistoryRecorder<'_> {
    type Output = Histories;

    fn record(&mut self, block: &ModalBlock<'_>) -> Result<()> {
        let m = &mut self.modal;
        if block.n_modes != m.n_modes || block.first != m.n_steps {
            return Err(Error::invalid(
                "modal block",
                format!("step {} of {} modes", block.first, block.n_modes),
                format!(
                    "expected step {} of {} modes (blocks in step order)",
                    m.n_steps, m.n_modes
                ),
            ));
        }
        m.q.extend_from_slice(block.q);
        m.qd.extend_from_slice(block.qd);
        m.qdd.extend_from_slice(block.qdd);
        m.n_steps += block.n_steps();
        Ok(())
    }

    fn finish(self) -> Result<Histories> {
        Ok(Histories::project(self.modal, self.outputs, self.keep_modal))
    }
}
