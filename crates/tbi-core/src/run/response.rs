//! The response of one passage at the output points.

use crate::record::{Histories, ModalHistory};
use crate::rules::Warning;

/// The response of one passage at the output points, `[step][point]` row-major, t_n = n·dt.
#[non_exhaustive]
#[derive(Debug, Clone)]
pub struct Response {
    pub dt: f64,
    pub n_steps: usize,
    pub labels: Vec<String>,
    /// Vertical displacement (m) (+z up; negative under the train's weight).
    pub displacement: Vec<f64>,
    /// Vertical velocity (m/s).
    pub velocity: Vec<f64>,
    /// Vertical acceleration (m/s²).
    pub acceleration: Vec<f64>,
    /// Modal coordinates, when asked for.
    pub modal: Option<ModalHistory>,
    /// Time the last axle leaves the track extent (s).
    pub t_exit: f64,
    pub warnings: Vec<Warning>,
}

impl Response {
    /// The response from the recorded histories.
    pub fn from_histories(
        h: Histories,
        labels: Vec<String>,
        dt: f64,
        t_exit: f64,
        warnings: Vec<Warning>,
    ) -> Self {
        Response {
            dt,
            n_steps: h.n_steps,
            labels,
            displacement: h.displacement,
            velocity: h.velocity,
            acceleration: h.acceleration,
            modal: h.modal,
            t_exit,
            warnings,
        }
    }

    pub fn n_points(&self) -> usize {
        self.labels.len()
    }

    /// Maximum |value| per output point of a `[step][point]` series.
    pub fn max_abs(series: &[f64], n_points: usize) -> Vec<f64> {
        let mut out = vec![0.0_f64; n_points];
        for row in series.chunks_exact(n_points) {
            for (o, v) in out.iter_mut().zip(row) {
                *o = o.max(v.abs());
            }
        }
        out
    }
}
