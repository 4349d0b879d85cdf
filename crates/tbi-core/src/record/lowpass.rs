//! Zero-phase IIR low-pass: a cascade of second-order sections run forward and backward.
//!
//! This is the filter the codes' deck-acceleration check applies (EN 1990 A2.4.4.2.1(5):
//! frequencies up to max(30 Hz, 1.5 f₁, f₃)); tbi designs it as a Butterworth in SciPy and
//! passes the sections in. The forward–backward pass reproduces `scipy.signal.sosfiltfilt`
//! with its defaults: odd extension of `3·(2·n_sections + 1 − z)` samples at each end (z the
//! number of trailing-zero sections, as SciPy counts them) and the step-response initial state
//! of `sosfilt_zi` scaled by the first sample of each pass.

use nalgebra::DMatrix;

use super::peaks::{Peaks, Projection, BLOCK_STEPS};
use super::{ModalBlock, Recorder};
use crate::error::{Error, Result};

/// One biquad in the SciPy `sos` layout: `[b0, b1, b2, 1, a1, a2]` (a0 = 1).
pub type Section = [f64; 6];

/// A cascade of second-order sections with its steady-state initial conditions.
#[derive(Debug, Clone, PartialEq)]
pub struct SosFilter {
    sections: Vec<Section>,
    /// `[section][2]` state of the transposed direct form II for a unit step in steady state.
    zi: Vec<[f64; 2]>,
    /// Samples of odd extension at each end of a zero-phase pass.
    padlen: usize,
}

impl SosFilter {
    /// From SciPy-style sections `[b0, b1, b2, a0, a1, a2]` with a0 = 1 and a stable,
    /// finite denominator.
    pub fn new(sections: Vec<Section>) -> Result<Self> {
        if sections.is_empty() {
            return Err(Error::invalid(
                "lowpass sections",
                0,
                "need at least one section",
            ));
        }
        for (i, s) in sections.iter().enumerate() {
            if let Some(bad) = s.iter().position(|v| !v.is_finite()) {
                return Err(Error::invalid(
                    format!("lowpass section[{i}][{bad}]"),
                    s[bad],
                    "not finite",
                ));
            }
            if s[3] != 1.0 {
                return Err(Error::invalid(
                    format!("lowpass section[{i}] a0"),
                    s[3],
                    "sections must be normalised to a0 = 1",
                ));
            }
            if s[3] + s[4] + s[5] == 0.0 {
                return Err(Error::invalid(
                    format!("lowpass section[{i}]"),
                    format!("{s:?}"),
                    "a pole at z = 1: no steady state",
                ));
            }
        }
        let zi = steady_state(&sections);
        // SciPy: ntaps = 2 n + 1 − min(#(b2 == 0), #(a2 == 0)), padlen = 3 ntaps.
        let zero_b2 = sections.iter().filter(|s| s[2] == 0.0).count();
        let zero_a2 = sections.iter().filter(|s| s[5] == 0.0).count();
        let ntaps = 2 * sections.len() + 1 - zero_b2.min(zero_a2);
        Ok(SosFilter {
            sections,
            zi,
            padlen: 3 * ntaps,
        })
    }

    pub fn sections(&self) -> &[Section] {
        &self.sections
    }

    /// Steady-state initial conditions for a unit step, as `scipy.signal.sosfilt_zi`.
    pub fn zi(&self) -> &[[f64; 2]] {
        &self.zi
    }

    /// Samples of odd extension at each end; signals must be longer than this.
    pub fn padlen(&self) -> usize {
        self.padlen
    }

    /// Zero-phase filtering of `n_channels` signals stored `[sample][channel]` row-major,
    /// in place. Equals `scipy.signal.sosfiltfilt(sos, x, axis=0)`.
    pub fn filtfilt_rows(&self, data: &mut [f64], n_channels: usize) -> Result<()> {
        let nc = n_channels;
        if nc == 0 || data.len() % nc != 0 {
            return Err(Error::invalid(
                "lowpass data",
                data.len(),
                format!("not a whole number of samples × {nc} channels"),
            ));
        }
        let n = data.len() / nc;
        let pad = self.padlen;
        if n <= pad {
            return Err(Error::invalid(
                "lowpass signal length",
                n,
                format!("must be greater than the filter's padlen {pad} samples"),
            ));
        }
        let ns = self.sections.len();
        // Odd extension: 2 x[0] − x[pad..0], x, 2 x[n−1] − x[n−2..n−2−pad].
        let n_ext = n + 2 * pad;
        let mut ext = vec![0.0; n_ext * nc];
        for k in 0..pad {
            for c in 0..nc {
                ext[k * nc + c] = 2.0 * data[c] - data[(pad - k) * nc + c];
                ext[(pad + n + k) * nc + c] =
                    2.0 * data[(n - 1) * nc + c] - data[(n - 2 - k) * nc + c];
            }
        }
        ext[pad * nc..(pad + n) * nc].copy_from_slice(data);

        let mut state = vec![[0.0_f64; 2]; ns * nc];
        // Forward pass from the first extended sample's steady state.
        self.init_state(&mut state, &ext[..nc], nc);
        for k in 0..n_ext {
            self.step_row(&mut ext[k * nc..(k + 1) * nc], &mut state, nc);
        }
        // Backward pass from the last forward output's steady state.
        let last = (n_ext - 1) * nc;
        let y0: Vec<f64> = ext[last..last + nc].to_vec();
        self.init_state(&mut state, &y0, nc);
        for k in (0..n_ext).rev() {
            self.step_row(&mut ext[k * nc..(k + 1) * nc], &mut state, nc);
        }
        data.copy_from_slice(&ext[pad * nc..(pad + n) * nc]);
        Ok(())
    }

    fn init_state(&self, state: &mut [[f64; 2]], x0: &[f64], nc: usize) {
        for (s, zi) in self.zi.iter().enumerate() {
            for c in 0..nc {
                state[s * nc + c] = [zi[0] * x0[c], zi[1] * x0[c]];
            }
        }
    }

    /// One sample of every channel through the cascade (transposed direct form II, as
    /// SciPy's `sosfilt`).
    #[inline]
    fn step_row(&self, row: &mut [f64], state: &mut [[f64; 2]], nc: usize) {
        for (s, sec) in self.sections.iter().enumerate() {
            let [b0, b1, b2, _, a1, a2] = *sec;
            let st = &mut state[s * nc..(s + 1) * nc];
            for (x, z) in row.iter_mut().zip(st.iter_mut()) {
                let xin = *x;
                let y = b0 * xin + z[0];
                z[0] = b1 * xin - a1 * y + z[1];
                z[1] = b2 * xin - a2 * y;
                *x = y;
            }
        }
    }
}

/// `sosfilt_zi`: each section's `lfilter_zi`, scaled by the DC gain of the sections before it.
///
/// For one section, the steady state (z₀, z₁) under a unit input solves
/// (1 + a₁) z₀ − z₁ = b₁ − a₁ b₀ and a₂ z₀ + z₁ = b₂ − a₂ b₀.
fn steady_state(sections: &[Section]) -> Vec<[f64; 2]> {
    let mut scale = 1.0;
    sections
        .iter()
        .map(|&[b0, b1, b2, _, a1, a2]| {
            let (r0, r1) = (b1 - a1 * b0, b2 - a2 * b0);
            let z0 = (r0 + r1) / (1.0 + a1 + a2);
            let z1 = r1 - a2 * z0;
            let zi = [scale * z0, scale * z1];
            scale *= (b0 + b1 + b2) / (1.0 + a1 + a2);
            zi
        })
        .collect()
}

/// Records max_t |w| and the peaks of the low-passed acceleration max_t |(h ∗ ẅ)(t)| per
/// output point (h the zero-phase filter).
///
/// The filter is linear and time-invariant, so filtering the m modal accelerations ξ̈_j and
/// projecting equals filtering every output point (and is cheaper when points outnumber
/// modes). The forward–backward pass needs the whole signal: the recorder keeps ξ̈ of the
/// passage (steps × modes) and filters it in [`Recorder::finish`].
#[derive(Debug, Clone)]
pub struct LowpassPeakRecorder<'a> {
    projection: &'a Projection,
    filter: &'a SosFilter,
    scratch: DMatrix<f64>,
    displacement: Vec<f64>,
    n_modes: usize,
    qdd: Vec<f64>,
}

impl<'a> LowpassPeakRecorder<'a> {
    /// A recorder with room for `n_steps` steps of modal accelerations.
    pub fn new(projection: &'a Projection, filter: &'a SosFilter, n_steps: usize) -> Self {
        let nm = projection.n_modes();
        LowpassPeakRecorder {
            projection,
            filter,
            scratch: projection.buffer(),
            displacement: vec![0.0; projection.n_points()],
            n_modes: nm,
            qdd: Vec::with_capacity(n_steps * nm),
        }
    }
}

impl Recorder for LowpassPeakRecorder<'_> {
    type Output = Peaks;

    fn record(&mut self, block: &ModalBlock<'_>) -> Result<()> {
        for q in block.q.chunks(BLOCK_STEPS * block.n_modes) {
            self.projection
                .max_abs_into(q, &mut self.scratch, &mut self.displacement);
        }
        self.qdd.extend_from_slice(block.qdd);
        Ok(())
    }

    fn finish(mut self) -> Result<Peaks> {
        self.filter.filtfilt_rows(&mut self.qdd, self.n_modes)?;
        let mut acceleration = vec![0.0; self.projection.n_points()];
        for block in self.qdd.chunks(BLOCK_STEPS * self.n_modes) {
            self.projection
                .max_abs_into(block, &mut self.scratch, &mut acceleration);
        }
        Ok(Peaks {
            displacement: self.displacement,
            acceleration,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::test_support::BUTTER4_30HZ_1KHZ;

    /// scipy.signal.sosfilt_zi of the sections above.
    const ZI_SCIPY: [[f64; 2]; 2] = [
        [0.008201409602167236, -0.005762421783384346],
        [0.9917362034142828, -0.8579166498569513],
    ];

    /// The steady state equals scipy.signal.sosfilt_zi of the same sections (printed with repr).
    #[test]
    fn steady_state_matches_scipy() {
        let f = SosFilter::new(BUTTER4_30HZ_1KHZ.to_vec()).unwrap();
        let scipy = [ZI_SCIPY[0], ZI_SCIPY[1]];
        for (z, e) in f.zi().iter().zip(scipy) {
            for k in 0..2 {
                assert!((z[k] - e[k]).abs() < 1e-14, "{z:?} vs {e:?}");
            }
        }
    }

    /// A constant signal passes unchanged: the steady-state start and unit DC gain.
    #[test]
    fn constant_passes_unchanged() {
        let f = SosFilter::new(BUTTER4_30HZ_1KHZ.to_vec()).unwrap();
        let mut x = vec![2.5; 200];
        f.filtfilt_rows(&mut x, 1).unwrap();
        for v in &x {
            assert!((v - 2.5).abs() < 1e-12, "{v}");
        }
    }

    /// Channels are filtered independently: two interleaved channels equal two single runs.
    #[test]
    fn channels_are_independent() {
        let f = SosFilter::new(BUTTER4_30HZ_1KHZ.to_vec()).unwrap();
        let a: Vec<f64> = (0..300).map(|k| (k as f64 * 0.3).sin()).collect();
        let b: Vec<f64> = (0..300)
            .map(|k| (k as f64 * 0.05).cos() + 0.1 * k as f64)
            .collect();
        let mut both: Vec<f64> = a.iter().zip(&b).flat_map(|(x, y)| [*x, *y]).collect();
        let (mut a1, mut b1) = (a.clone(), b.clone());
        f.filtfilt_rows(&mut both, 2).unwrap();
        f.filtfilt_rows(&mut a1, 1).unwrap();
        f.filtfilt_rows(&mut b1, 1).unwrap();
        for k in 0..300 {
            assert_eq!(both[2 * k], a1[k]);
            assert_eq!(both[2 * k + 1], b1[k]);
        }
    }

    /// A sine well below the cut-off keeps its amplitude; one well above it is removed
    /// (|H|² of a 4th-order Butterworth at 10× the cut-off is 1e-16).
    #[test]
    fn passes_low_and_stops_high_frequencies() {
        let f = SosFilter::new(BUTTER4_30HZ_1KHZ.to_vec()).unwrap();
        let n = 4000;
        let low: Vec<f64> = (0..n)
            .map(|k| (2.0 * std::f64::consts::PI * 3.0 * k as f64 * 1e-3).sin())
            .collect();
        let high: Vec<f64> = (0..n)
            .map(|k| (2.0 * std::f64::consts::PI * 300.0 * k as f64 * 1e-3).sin())
            .collect();
        let (mut l, mut h) = (low.clone(), high);
        f.filtfilt_rows(&mut l, 1).unwrap();
        f.filtfilt_rows(&mut h, 1).unwrap();
        // |H(3 Hz)|² = 1/(1 + (3/30)^8) ≈ 1 − 1e-8 (forward–backward squares the gain).
        let mid = 1000..3000;
        let err = mid
            .clone()
            .map(|k| (l[k] - low[k]).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-6, "low-frequency error {err}");
        let rest = mid.map(|k| h[k].abs()).fold(0.0, f64::max);
        assert!(rest < 1e-6, "high-frequency residue {rest}");
    }

    #[test]
    fn rejects_bad_sections_and_short_signals() {
        let mut bad = BUTTER4_30HZ_1KHZ.to_vec();
        bad[0][3] = 2.0;
        assert!(SosFilter::new(bad).is_err());
        let f = SosFilter::new(BUTTER4_30HZ_1KHZ.to_vec()).unwrap();
        assert_eq!(f.padlen(), 15);
        let mut short = vec![1.0; 15];
        assert!(f.filtfilt_rows(&mut short, 1).is_err());
    }
}
