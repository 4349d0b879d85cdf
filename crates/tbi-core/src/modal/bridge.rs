//! The modal bridge a simulation integrates: frequencies, damping and rail lines.

use std::sync::Arc;

use super::mode_file::ModeFile;
use super::node_set::SetKind;
use super::rail_line::RailLine;
use crate::error::{Error, Result};

/// Default modal damping ratio where the mode file gives none [-].
///
/// EN 1991-2 Table 6.6 gives ζ by span and deck type (1.0 % for prestressed concrete beyond
/// 20 m, 1.5 % for steel-concrete composite, ...); tbi cannot know the deck type, so callers
/// should pass their own. This value is the lower, conservative end of that table.
pub const DEFAULT_DAMPING_RATIO: f64 = 0.01;

/// Mass-normalised modes of a bridge as the integrators see them.
///
/// Cloning is cheap: the rail lines are shared. Variants for sweeps and model updating
/// (damping, frequency scale, a subset of modes) are built with the `with_*` methods
/// without touching the shapes.
#[derive(Debug, Clone)]
pub struct ModalBridge {
    frequencies_hz: Vec<f64>,
    damping: Vec<f64>,
    rails: Vec<Arc<RailLine>>,
}

impl ModalBridge {
    /// From frequencies in Hz, damping ratios and rail lines with the same number of modes.
    pub fn new(frequencies_hz: Vec<f64>, damping: Vec<f64>, rails: Vec<RailLine>) -> Result<Self> {
        let nm = frequencies_hz.len();
        if nm == 0 {
            return Err(Error::invalid(
                "frequencies_hz",
                "[]",
                "a bridge needs at least one mode",
            ));
        }
        validate_frequencies(&frequencies_hz)?;
        validate_damping(&damping, nm)?;
        if rails.is_empty() {
            return Err(Error::invalid(
                "rails",
                "[]",
                "a bridge needs at least one rail line",
            ));
        }
        for r in &rails {
            if r.n_modes() != nm {
                return Err(Error::invalid(
                    format!("rail line {}", r.name()),
                    r.n_modes(),
                    format!("has a different number of modes than the {nm} frequencies"),
                ));
            }
        }
        Ok(ModalBridge {
            frequencies_hz,
            damping,
            rails: rails.into_iter().map(Arc::new).collect(),
        })
    }

    /// All `rail` sets of a mode file; damping from the file, else `default_damping`.
    pub fn from_mode_file(
        file: &ModeFile,
        default_damping: f64,
        use_rotations: bool,
    ) -> Result<Self> {
        let names = file.set_names(SetKind::Rail);
        if names.is_empty() {
            return Err(Error::Parse {
                file: file.source.clone(),
                line: 0,
                field: "set".into(),
                reason: "the file has no 'rail' node set: name the nodes the wheels run over"
                    .into(),
            });
        }
        let rails = names
            .iter()
            .map(|n| RailLine::from_mode_file(file, n, use_rotations))
            .collect::<Result<Vec<_>>>()?;
        let damping = file
            .damping
            .iter()
            .map(|d| d.unwrap_or(default_damping))
            .collect();
        Self::new(file.frequencies_hz.clone(), damping, rails)
    }

    pub fn n_modes(&self) -> usize {
        self.frequencies_hz.len()
    }
    pub fn frequencies_hz(&self) -> &[f64] {
        &self.frequencies_hz
    }
    pub fn damping(&self) -> &[f64] {
        &self.damping
    }
    pub fn rails(&self) -> &[Arc<RailLine>] {
        &self.rails
    }

    /// Index of the rail line called `name`.
    pub fn rail_index(&self, name: &str) -> Result<usize> {
        self.rails
            .iter()
            .position(|r| r.name() == name)
            .ok_or_else(|| {
                let known: Vec<&str> = self.rails.iter().map(|r| r.name()).collect();
                Error::invalid(
                    "rail",
                    name,
                    format!("no such rail line (known: {})", known.join(", ")),
                )
            })
    }

    /// Circular frequencies ω_j [rad/s].
    pub fn omegas(&self) -> Vec<f64> {
        self.frequencies_hz
            .iter()
            .map(|f| 2.0 * std::f64::consts::PI * f)
            .collect()
    }

    /// The same bridge with other modal damping ratios.
    pub fn with_damping(&self, damping: Vec<f64>) -> Result<Self> {
        validate_damping(&damping, self.n_modes())?;
        Ok(ModalBridge {
            damping,
            ..self.clone()
        })
    }

    /// The same bridge with every frequency multiplied by `scale` (a stiffness change of
    /// scale², shapes unchanged).
    pub fn with_frequency_scale(&self, scale: f64) -> Result<Self> {
        if !(scale.is_finite() && scale > 0.0) {
            return Err(Error::invalid(
                "frequency scale",
                scale,
                "must be finite and positive",
            ));
        }
        let frequencies_hz = self.frequencies_hz.iter().map(|f| f * scale).collect();
        Ok(ModalBridge {
            frequencies_hz,
            ..self.clone()
        })
    }

    /// The same bridge with other frequencies in Hz (same shapes).
    pub fn with_frequencies(&self, frequencies_hz: Vec<f64>) -> Result<Self> {
        if frequencies_hz.len() != self.n_modes() {
            return Err(Error::invalid(
                "frequencies_hz",
                frequencies_hz.len(),
                format!("expected {} values", self.n_modes()),
            ));
        }
        validate_frequencies(&frequencies_hz)?;
        Ok(ModalBridge {
            frequencies_hz,
            ..self.clone()
        })
    }

    /// Keeps only the listed modes, in that order.
    pub fn select_modes(&self, modes: &[usize]) -> Result<Self> {
        if modes.is_empty() {
            return Err(Error::invalid("modes", "[]", "select at least one mode"));
        }
        let rails = self
            .rails
            .iter()
            .map(|r| r.select_modes(modes))
            .collect::<Result<Vec<_>>>()?;
        Self::new(
            modes.iter().map(|&m| self.frequencies_hz[m]).collect(),
            modes.iter().map(|&m| self.damping[m]).collect(),
            rails,
        )
    }

    /// Indices of the modes with frequency ≤ `max_hz`.
    pub fn modes_up_to(&self, max_hz: f64) -> Vec<usize> {
        (0..self.n_modes())
            .filter(|&m| self.frequencies_hz[m] <= max_hz)
            .collect()
    }
}

fn validate_frequencies(f: &[f64]) -> Result<()> {
    if let Some(i) = f.iter().position(|f| !(f.is_finite() && *f > 0.0)) {
        return Err(Error::invalid(
            format!("frequencies_hz[{i}]"),
            f[i],
            "must be finite and positive",
        ));
    }
    Ok(())
}

fn validate_damping(d: &[f64], nm: usize) -> Result<()> {
    if d.len() != nm {
        return Err(Error::invalid(
            "damping",
            d.len(),
            format!("expected {nm} ratios, one per mode"),
        ));
    }
    if let Some(i) = d
        .iter()
        .position(|z| !(z.is_finite() && (0.0..1.0).contains(z)))
    {
        return Err(Error::invalid(
            format!("damping[{i}]"),
            d[i],
            "damping ratio must be in [0, 1)",
        ));
    }
    Ok(())
}
