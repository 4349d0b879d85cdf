//! A rail line: mode shapes sampled at nodes along x, evaluated anywhere by cubic Hermite
//! interpolation.
//!
//! Between two nodes the shape of each mode is the cubic Hermite polynomial through the nodal
//! values and slopes. Slopes come from the nodal rotations where the file has them
//! (dψ/dx = −θy, z up and y across), which makes the interpolation exact for the cubic
//! displacement field of an Euler–Bernoulli beam element. Without rotations the slopes are
//! estimated by second-order finite differences on the (possibly non-uniform) node spacing,
//! giving a C¹ curve whose error falls as h³ per segment. Outside the first and last node the
//! shape is zero: the axle is off the bridge.

use super::component::Component;
use super::mode_file::ModeFile;
use super::node_set::SetKind;
use crate::error::{Error, Result};

/// How the nodal slopes of a rail line were obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SlopeSource {
    /// From the nodal rotations θy of the mode file.
    Rotations,
    /// Estimated from the nodal values by finite differences.
    FiniteDifferences,
}

/// Mode shapes along one rail line, ready for evaluation at axle positions.
#[derive(Debug, Clone)]
pub struct RailLine {
    name: String,
    x: Vec<f64>,
    /// `[node][mode]` shape values.
    values: Vec<f64>,
    /// `[node][mode]` shape slopes dψ/dx.
    slopes: Vec<f64>,
    n_modes: usize,
    slope_source: SlopeSource,
}

/// Segment and Hermite weights of one position: ψ(x) = w0 ψ_i + w1 ψ'_i + w2 ψ_{i+1} + w3 ψ'_{i+1}.
#[derive(Debug, Clone, Copy)]
pub struct HermiteWeights {
    pub segment: usize,
    pub w: [f64; 4],
    /// Same for the slope dψ/dx.
    pub dw: [f64; 4],
}

impl RailLine {
    /// Builds a rail line from positions and `[node][mode]` values (and slopes, if known).
    ///
    /// Positions must be finite and strictly increasing.
    pub fn new(
        name: impl Into<String>,
        x: Vec<f64>,
        values: Vec<f64>,
        slopes: Option<Vec<f64>>,
        n_modes: usize,
    ) -> Result<Self> {
        let name = name.into();
        let n = x.len();
        if n < 2 {
            return Err(Error::invalid(
                format!("rail line {name}"),
                n,
                "needs at least two nodes",
            ));
        }
        if n_modes == 0 {
            return Err(Error::invalid(
                format!("rail line {name}"),
                0,
                "needs at least one mode",
            ));
        }
        if values.len() != n * n_modes {
            return Err(Error::invalid(
                format!("rail line {name} values"),
                values.len(),
                format!("expected {n} nodes × {n_modes} modes = {}", n * n_modes),
            ));
        }
        for i in 0..n {
            if !x[i].is_finite() {
                return Err(Error::invalid(
                    format!("rail line {name} x[{i}]"),
                    x[i],
                    "not finite",
                ));
            }
            if i > 0 && x[i] <= x[i - 1] {
                return Err(Error::invalid(
                    format!("rail line {name} x[{i}]"),
                    x[i],
                    format!(
                        "rail positions must increase strictly along the line (previous x = {})",
                        x[i - 1]
                    ),
                ));
            }
        }
        if let Some(bad) = values.iter().position(|v| !v.is_finite()) {
            return Err(Error::invalid(
                format!("rail line {name} value[{bad}]"),
                values[bad],
                "not finite",
            ));
        }
        let (slopes, slope_source) = match slopes {
            Some(s) => {
                if s.len() != values.len() {
                    return Err(Error::invalid(
                        format!("rail line {name} slopes"),
                        s.len(),
                        "length differs from values",
                    ));
                }
                if let Some(bad) = s.iter().position(|v| !v.is_finite()) {
                    return Err(Error::invalid(
                        format!("rail line {name} slope[{bad}]"),
                        s[bad],
                        "not finite",
                    ));
                }
                (s, SlopeSource::Rotations)
            }
            None => (
                finite_difference_slopes(&x, &values, n_modes),
                SlopeSource::FiniteDifferences,
            ),
        };
        Ok(RailLine {
            name,
            x,
            values,
            slopes,
            n_modes,
            slope_source,
        })
    }

    /// The rail line of a `rail` node set of a mode file.
    ///
    /// `use_rotations`: take the slopes from the `ry` component when the file has it.
    pub fn from_mode_file(file: &ModeFile, set_name: &str, use_rotations: bool) -> Result<Self> {
        let set = file.set(set_name)?;
        let parse_err = |reason: String| Error::Parse {
            file: file.source.clone(),
            line: set.line,
            field: format!("set {set_name}"),
            reason,
        };
        if set.kind != SetKind::Rail {
            return Err(parse_err(format!(
                "is a '{}' set, not a 'rail' set",
                set.kind.name()
            )));
        }
        let uz = file.uz_index()?;
        let ry = if use_rotations {
            file.component_index(Component::Ry)
        } else {
            None
        };
        let nm = file.n_modes();
        let mut x = Vec::with_capacity(set.node_ids.len());
        let mut values = Vec::with_capacity(set.node_ids.len() * nm);
        let mut slopes = ry.map(|_| Vec::with_capacity(set.node_ids.len() * nm));
        for (k, &id) in set.node_ids.iter().enumerate() {
            let node = file.set_node_index(set_name, id)?;
            let xi = file.nodes[node].x;
            if let Some(&prev) = x.last() {
                if xi <= prev {
                    return Err(parse_err(format!(
                        "rail nodes must be listed in strictly increasing x: node {id} (entry {}) at x = {xi} follows x = {prev}",
                        k + 1
                    )));
                }
            }
            x.push(xi);
            for mode in 0..nm {
                values.push(file.value(mode, node, uz));
                if let (Some(s), Some(c)) = (slopes.as_mut(), ry) {
                    s.push(-file.value(mode, node, c));
                }
            }
        }
        Self::new(set_name, x, values, slopes, nm)
    }

    pub fn name(&self) -> &str {
        &self.name
    }
    pub fn n_modes(&self) -> usize {
        self.n_modes
    }
    pub fn n_nodes(&self) -> usize {
        self.x.len()
    }
    pub fn positions(&self) -> &[f64] {
        &self.x
    }
    /// First node position (m).
    pub fn x_start(&self) -> f64 {
        self.x[0]
    }
    /// Last node position (m).
    pub fn x_end(&self) -> f64 {
        self.x[self.x.len() - 1]
    }
    pub fn slope_source(&self) -> SlopeSource {
        self.slope_source
    }

    /// Hermite weights at `x`, or `None` when `x` is off the line.
    #[inline]
    pub fn weights(&self, x: f64) -> Option<HermiteWeights> {
        let n = self.x.len();
        if !(x >= self.x[0] && x <= self.x[n - 1]) {
            return None;
        }
        // Index of the segment [x_i, x_{i+1}] holding x.
        let segment = (self.x.partition_point(|&xi| xi <= x)).clamp(1, n - 1) - 1;
        let h = self.x[segment + 1] - self.x[segment];
        let s = (x - self.x[segment]) / h;
        let (s2, s3) = (s * s, s * s * s);
        let w = [
            2.0 * s3 - 3.0 * s2 + 1.0,
            h * (s3 - 2.0 * s2 + s),
            -2.0 * s3 + 3.0 * s2,
            h * (s3 - s2),
        ];
        let dw = [
            (6.0 * s2 - 6.0 * s) / h,
            3.0 * s2 - 4.0 * s + 1.0,
            (-6.0 * s2 + 6.0 * s) / h,
            3.0 * s2 - 2.0 * s,
        ];
        Some(HermiteWeights { segment, w, dw })
    }

    /// Adds `scale · ψ_j(x)` to `out[j]` for every mode j (nothing when `x` is off the line).
    #[inline]
    pub fn accumulate(&self, x: f64, scale: f64, out: &mut [f64]) {
        if let Some(hw) = self.weights(x) {
            self.accumulate_weighted(&hw.w, hw.segment, scale, out);
        }
    }

    /// Adds `scale · Σ w_k basis_k` to `out` for the segment's nodal values and slopes.
    #[inline]
    pub fn accumulate_weighted(&self, w: &[f64; 4], segment: usize, scale: f64, out: &mut [f64]) {
        let nm = self.n_modes;
        let (i0, i1) = (segment * nm, (segment + 1) * nm);
        let (v0, v1) = (&self.values[i0..i0 + nm], &self.values[i1..i1 + nm]);
        let (d0, d1) = (&self.slopes[i0..i0 + nm], &self.slopes[i1..i1 + nm]);
        let w = [w[0] * scale, w[1] * scale, w[2] * scale, w[3] * scale];
        for j in 0..nm.min(out.len()) {
            out[j] += w[0] * v0[j] + w[1] * d0[j] + w[2] * v1[j] + w[3] * d1[j];
        }
    }

    /// Shape values ψ_j(x) of every mode (zeros off the line).
    pub fn shape_at(&self, x: f64) -> Vec<f64> {
        let mut out = vec![0.0; self.n_modes];
        self.accumulate(x, 1.0, &mut out);
        out
    }

    /// Shape slopes dψ_j/dx of every mode (zeros off the line).
    pub fn slope_at(&self, x: f64) -> Vec<f64> {
        let mut out = vec![0.0; self.n_modes];
        if let Some(hw) = self.weights(x) {
            self.accumulate_weighted(&hw.dw, hw.segment, 1.0, &mut out);
        }
        out
    }

    /// The same line keeping only the listed modes, in that order.
    pub fn select_modes(&self, modes: &[usize]) -> Result<Self> {
        if let Some(&bad) = modes.iter().find(|&&m| m >= self.n_modes) {
            return Err(Error::invalid(
                "mode index",
                bad,
                format!("the rail line has {} modes", self.n_modes),
            ));
        }
        let pick = |data: &[f64]| -> Vec<f64> {
            (0..self.x.len())
                .flat_map(|node| modes.iter().map(move |&m| data[node * self.n_modes + m]))
                .collect()
        };
        Ok(RailLine {
            name: self.name.clone(),
            x: self.x.clone(),
            values: pick(&self.values),
            slopes: pick(&self.slopes),
            n_modes: modes.len(),
            slope_source: self.slope_source,
        })
    }
}

/// Second-order finite-difference slopes on a non-uniform grid (one-sided at the ends).
fn finite_difference_slopes(x: &[f64], values: &[f64], nm: usize) -> Vec<f64> {
    let n = x.len();
    let mut slopes = vec![0.0; values.len()];
    let v = |i: usize, j: usize| values[i * nm + j];
    for i in 0..n {
        for j in 0..nm {
            slopes[i * nm + j] = if n == 2 {
                (v(1, j) - v(0, j)) / (x[1] - x[0])
            } else {
                // Derivative at x[i] of the parabola through three neighbouring nodes.
                let (a, b, c) = match i {
                    0 => (0, 1, 2),
                    i if i == n - 1 => (n - 3, n - 2, n - 1),
                    i => (i - 1, i, i + 1),
                };
                let (xa, xb, xc, xi) = (x[a], x[b], x[c], x[i]);
                v(a, j) * (2.0 * xi - xb - xc) / ((xa - xb) * (xa - xc))
                    + v(b, j) * (2.0 * xi - xa - xc) / ((xb - xa) * (xb - xc))
                    + v(c, j) * (2.0 * xi - xa - xb) / ((xc - xa) * (xc - xb))
            };
        }
    }
    slopes
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::modal::OutputPoints;
    use std::path::Path;

    /// The fields of a mode file are public, so a set changed after reading may name a node
    /// that is not there, or the uz column may be gone: an error, not a panic.
    #[test]
    fn a_mode_file_changed_after_reading_gives_errors() {
        let text = "tbi-modes 1\nunits SI\nnodes 2\n1 0 0 0\n2 10 0 0\n\
modes 1 components uz\n1 5.0 -\nshape 1\n1 0\n2 1\nset rail rail 2\n1 2\nend\n";
        let mut file = ModeFile::parse(text, Path::new("t.modes")).unwrap();
        assert!(RailLine::from_mode_file(&file, "rail", false).is_ok());
        file.sets[0].node_ids.push(99);
        let e = RailLine::from_mode_file(&file, "rail", false).unwrap_err();
        assert!(e.to_string().contains("99"), "{e}");
        let e = OutputPoints::from_mode_file(&file, "rail").unwrap_err();
        assert!(e.to_string().contains("99"), "{e}");
        file.components.clear();
        let e = RailLine::from_mode_file(&file, "rail", false).unwrap_err();
        assert!(e.to_string().contains("uz"), "{e}");
        let e = OutputPoints::from_mode_file(&file, "rail").unwrap_err();
        assert!(e.to_string().contains("uz"), "{e}");
    }

    /// A cubic is reproduced exactly by Hermite interpolation with exact slopes.
    #[test]
    fn hermite_is_exact_for_cubics() {
        let f = |x: f64| 0.3 * x * x * x - x * x + 2.0;
        let df = |x: f64| 0.9 * x * x - 2.0 * x;
        let x = vec![0.0, 0.7, 2.0, 2.5];
        let values: Vec<f64> = x.iter().map(|&x| f(x)).collect();
        let slopes: Vec<f64> = x.iter().map(|&x| df(x)).collect();
        let line = RailLine::new("r", x, values, Some(slopes), 1).unwrap();
        for &xe in &[0.0, 0.1, 0.69, 1.3, 2.0, 2.41, 2.5] {
            assert!((line.shape_at(xe)[0] - f(xe)).abs() < 1e-12);
            assert!((line.slope_at(xe)[0] - df(xe)).abs() < 1e-12);
        }
        assert_eq!(line.shape_at(-0.01)[0], 0.0);
        assert_eq!(line.shape_at(2.51)[0], 0.0);
    }

    /// Without slopes, a sine sampled at 50 nodes is interpolated to ~h³ accuracy.
    #[test]
    fn finite_difference_slopes_converge() {
        let l = 25.0;
        let err = |n: usize| {
            let x: Vec<f64> = (0..n).map(|i| l * i as f64 / (n - 1) as f64).collect();
            let values: Vec<f64> = x
                .iter()
                .map(|&x| (std::f64::consts::PI * x / l).sin())
                .collect();
            let line = RailLine::new("r", x, values, None, 1).unwrap();
            (0..1000)
                .map(|k| {
                    let xe = l * k as f64 / 999.0;
                    (line.shape_at(xe)[0] - (std::f64::consts::PI * xe / l).sin()).abs()
                })
                .fold(0.0, f64::max)
        };
        let (e1, e2) = (err(26), err(51));
        // One-sided end slopes err by ~h²|f'''|/3 = 6.6e-4 (h = 1 m); the Hermite weight h·H10
        // is at most 0.15 h, so the value error is bounded by ~1.0e-4 — allow 2e-4.
        assert!(e1 < 2e-4, "{e1}");
        assert!(
            e1 / e2 > 6.0,
            "expected ~h^3 convergence, ratio {}",
            e1 / e2
        );
    }

    #[test]
    fn rejects_unordered_positions() {
        let e = RailLine::new("r", vec![0.0, 2.0, 1.0], vec![0.0; 3], None, 1).unwrap_err();
        assert!(e.to_string().contains("increase strictly"), "{e}");
    }
}
