//! Full histories at the output points: w = Ψ ξ, ẇ = Ψ ξ̇, ẅ = Ψ ξ̈ at every step.

use super::{ModalBlock, Projection, Recorder};
use crate::error::{Error, Result};
use crate::modal::OutputPoints;

/// Modal coordinates over time, `[step][mode]` row-major.
#[derive(Debug, Clone, Default)]
pub struct ModalHistory {
    pub n_steps: usize,
    pub n_modes: usize,
    /// ξ_j(t_n) (m·√kg) (mass-normalised modal displacement).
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
    /// Vertical displacement (m) (+z up).
    pub displacement: Vec<f64>,
    /// Vertical velocity (m/s).
    pub velocity: Vec<f64>,
    /// Vertical acceleration (m/s²).
    pub acceleration: Vec<f64>,
    /// The modal coordinates, when asked for.
    pub modal: Option<ModalHistory>,
}

impl Histories {
    /// Projects a modal history onto the output points (Y = Ψ Q for ξ, ξ̇, ξ̈); keeps the
    /// modal history when `keep_modal`.
    pub fn project(modal: ModalHistory, outputs: &OutputPoints, keep_modal: bool) -> Self {
        let (nt, nm, np) = (modal.n_steps, modal.n_modes, outputs.len());
        let psi = Projection::new(outputs.shapes(), np, nm);
        let project = |series: &[f64]| -> Vec<f64> {
            let mut out = vec![0.0; nt * np];
            psi.project(series, &mut out);
            out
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

/// Projects every block onto the output points as it comes (and keeps the modal history when
/// asked).
#[derive(Debug, Clone)]
pub struct HistoryRecorder<'a> {
    outputs: &'a OutputPoints,
    projection: Projection,
    modal: Option<ModalHistory>,
    h: Histories,
}

impl<'a> HistoryRecorder<'a> {
    /// A recorder for `outputs`, with room for `n_steps` steps; `keep_modal` keeps the modal
    /// coordinates in [`Histories::modal`].
    pub fn new(outputs: &'a OutputPoints, keep_modal: bool, n_steps: usize) -> Self {
        let (np, nm) = (outputs.len(), outputs.n_modes());
        let series = || Vec::with_capacity(n_steps * np);
        HistoryRecorder {
            outputs,
            projection: Projection::new(outputs.shapes(), np, nm),
            modal: keep_modal.then(|| ModalHistory::with_capacity(n_steps, nm)),
            h: Histories {
                n_steps: 0,
                displacement: series(),
                velocity: series(),
                acceleration: series(),
                modal: None,
            },
        }
    }
}

impl Recorder for HistoryRecorder<'_> {
    type Output = Histories;

    fn record(&mut self, block: &ModalBlock<'_>) -> Result<()> {
        let nm = self.outputs.n_modes();
        if block.n_modes != nm || block.first != self.h.n_steps {
            return Err(Error::invalid(
                "modal block",
                format!("step {} of {} modes", block.first, block.n_modes),
                format!(
                    "expected step {} of {} modes (blocks in step order)",
                    self.h.n_steps, nm
                ),
            ));
        }
        let np = self.projection.n_points();
        let nb = block.n_steps();
        for (series, y) in [
            (block.q, &mut self.h.displacement),
            (block.qd, &mut self.h.velocity),
            (block.qdd, &mut self.h.acceleration),
        ] {
            let start = y.len();
            y.resize(start + nb * np, 0.0);
            self.projection.project(series, &mut y[start..]);
        }
        if let Some(m) = self.modal.as_mut() {
            m.q.extend_from_slice(block.q);
            m.qd.extend_from_slice(block.qd);
            m.qdd.extend_from_slice(block.qdd);
            m.n_steps += nb;
        }
        self.h.n_steps += nb;
        Ok(())
    }

    fn finish(mut self) -> Result<Histories> {
        self.h.modal = self.modal;
        Ok(self.h)
    }
}
