//! Output points: where the response is recovered from the modal coordinates.

use super::mode_file::ModeFile;
use super::node_set::SetKind;
use super::rail_line::RailLine;
use crate::error::{Error, Result};

/// The mode-shape rows of a set of output points: the response there is `Ψ_out · q`.
#[derive(Debug, Clone)]
pub struct OutputPoints {
    labels: Vec<String>,
    /// `[point][mode]` vertical shape values.
    shapes: Vec<f64>,
    n_modes: usize,
}

impl OutputPoints {
    /// From labels and `[point][mode]` shape values.
    pub fn new(labels: Vec<String>, shapes: Vec<f64>, n_modes: usize) -> Result<Self> {
        if shapes.len() != labels.len() * n_modes {
            return Err(Error::invalid(
                "output shapes",
                shapes.len(),
                format!("expected {} points × {n_modes} modes", labels.len()),
            ));
        }
        if let Some(bad) = shapes.iter().position(|v| !v.is_finite()) {
            return Err(Error::invalid(
                format!("output shape[{bad}]"),
                shapes[bad],
                "not finite",
            ));
        }
        Ok(OutputPoints {
            labels,
            shapes,
            n_modes,
        })
    }

    /// The vertical (uz) shapes at the nodes of a node set of a mode file.
    pub fn from_mode_file(file: &ModeFile, set_name: &str) -> Result<Self> {
        let set = file.set(set_name)?;
        if set.kind == SetKind::Rail && set.node_ids.is_empty() {
            return Err(Error::invalid(format!("set {set_name}"), 0, "empty set"));
        }
        let uz = file.uz_index()?;
        let nm = file.n_modes();
        let mut shapes = Vec::with_capacity(set.node_ids.len() * nm);
        let mut labels = Vec::with_capacity(set.node_ids.len());
        for &id in &set.node_ids {
            let node = file.set_node_index(set_name, id)?;
            labels.push(format!("{set_name}:{id}"));
            shapes.extend((0..nm).map(|m| file.value(m, node, uz)));
        }
        Self::new(labels, shapes, nm)
    }

    /// Points at positions along a rail line, shapes interpolated as the loads are.
    pub fn along_rail(rail: &RailLine, positions: &[f64]) -> Result<Self> {
        let mut shapes = Vec::with_capacity(positions.len() * rail.n_modes());
        let mut labels = Vec::with_capacity(positions.len());
        for &x in positions {
            if !(x >= rail.x_start() && x <= rail.x_end()) {
                return Err(Error::invalid(
                    format!("output position on {}", rail.name()),
                    x,
                    format!(
                        "outside the rail line [{}, {}] m",
                        rail.x_start(),
                        rail.x_end()
                    ),
                ));
            }
            labels.push(format!("{}@{x}", rail.name()));
            shapes.extend(rail.shape_at(x));
        }
        Self::new(labels, shapes, rail.n_modes())
    }

    pub fn labels(&self) -> &[String] {
        &self.labels
    }
    pub fn len(&self) -> usize {
        self.labels.len()
    }
    pub fn is_empty(&self) -> bool {
        self.labels.is_empty()
    }
    pub fn n_modes(&self) -> usize {
        self.n_modes
    }
    /// `[point][mode]` shape values.
    pub fn shapes(&self) -> &[f64] {
        &self.shapes
    }

    /// The same points keeping only the listed modes, in that order.
    pub fn select_modes(&self, modes: &[usize]) -> Result<Self> {
        if let Some(&bad) = modes.iter().find(|&&m| m >= self.n_modes) {
            return Err(Error::invalid(
                "mode index",
                bad,
                format!("the output points have {} modes", self.n_modes),
            ));
        }
        let shapes = (0..self.len())
            .flat_map(|p| {
                modes
                    .iter()
                    .map(move |&m| self.shapes[p * self.n_modes + m])
            })
            .collect();
        Ok(OutputPoints {
            labels: self.labels.clone(),
            shapes,
            n_modes: modes.len(),
        })
    }
}
