//! A moving-load train: axle positions and static axle loads.

use crate::error::{Error, Result};

/// Axles of a train as moving vertical forces (the TLM model).
#[derive(Debug, Clone, PartialEq)]
pub struct AxleTrain {
    pub name: String,
    /// Distance of each axle behind the first axle (m): starts at 0, non-decreasing.
    positions: Vec<f64>,
    /// Static axle loads (N), positive (weight acting in −z).
    loads: Vec<f64>,
}

impl AxleTrain {
    pub fn new(name: impl Into<String>, positions: Vec<f64>, loads: Vec<f64>) -> Result<Self> {
        let name = name.into();
        if positions.is_empty() {
            return Err(Error::invalid(
                format!("train {name} axles"),
                0,
                "a train needs at least one axle",
            ));
        }
        if positions.len() != loads.len() {
            return Err(Error::invalid(
                format!("train {name} loads"),
                loads.len(),
                format!("expected one load per axle ({} axles)", positions.len()),
            ));
        }
        if positions[0] != 0.0 {
            return Err(Error::invalid(
                format!("train {name} positions[0]"),
                positions[0],
                "the first axle must be at 0",
            ));
        }
        for i in 1..positions.len() {
            if !(positions[i].is_finite() && positions[i] >= positions[i - 1]) {
                return Err(Error::invalid(
                    format!("train {name} positions[{i}]"),
                    positions[i],
                    "axle positions must be finite and non-decreasing",
                ));
            }
        }
        if let Some(i) = loads.iter().position(|p| !(p.is_finite() && *p >= 0.0)) {
            return Err(Error::invalid(
                format!("train {name} loads[{i}]"),
                loads[i],
                "axle loads must be finite and >= 0",
            ));
        }
        Ok(AxleTrain {
            name,
            positions,
            loads,
        })
    }

    pub fn positions(&self) -> &[f64] {
        &self.positions
    }
    pub fn loads(&self) -> &[f64] {
        &self.loads
    }
    pub fn n_axles(&self) -> usize {
        self.positions.len()
    }
    /// First to last axle (m).
    pub fn length(&self) -> f64 {
        self.positions[self.positions.len() - 1]
    }
}
