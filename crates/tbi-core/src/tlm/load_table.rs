//! The modal force of a moving train as a piecewise cubic in the position of its first axle.
//!
//! With the first axle at s, axle k is at s − a_k and the modal force is
//! f_j(s) = −Σ_k P_k Σ_rails share · ψ_j(s − a_k). Each ψ_j is a cubic Hermite polynomial on
//! every rail segment x_i ≤ x ≤ x_{i+1}, so f_j is a cubic in s between consecutive breakpoints
//! s = x_i + a_k. The table stores those cubics once per train and track; a run at any speed
//! then costs one cubic per mode and step (Horner) instead of one Hermite evaluation per mode,
//! axle on the bridge and rail — the bulk of a moving-load run before this table.
//!
//! The forces equal those of [`super::StepForces`] to rounding. Where a passage counts an
//! axle standing exactly on the end of a rail (closed interval) and the shape there is not
//! zero (elastic bearings), the table's pieces would not: within a few ulps of such an end the
//! step is evaluated axle by axle as [`super::StepForces`] does.
//!
//! Building the table costs about as much as evaluating one passage step by step (one piece
//! per node and axle, each summing the axles over it), so it pays for itself only when it
//! serves several speeds: the law of [`super::MovingLoadSweep`], not of a single passage.

use crate::modal::ModalBridge;
use crate::train::AxleTrain;

use super::forces::{add_axle_forces, ForceLaw, LoadLine};
use super::TrainOnTrack;

/// Piecewise-cubic modal force of one train on one track.
pub struct LoadTable {
    /// Sorted, distinct breakpoints s_p; piece p covers [s_p, s_{p+1}).
    breaks: Vec<f64>,
    /// `[piece][power][mode]` cubic in t = (s − s_p)/(s_{p+1} − s_p).
    coeffs: Vec<f64>,
    /// Sorted first-axle positions where some axle stands on the end of a rail.
    end_events: Vec<f64>,
    /// The loaded lines and the track extent, for the steps at the end events.
    lines: Vec<LoadLine>,
    extent: (f64, f64),
    nm: usize,
}

impl LoadTable {
    /// Builds the table of `train` on `bridge`.
    pub fn new(bridge: &ModalBridge, train: &TrainOnTrack) -> Self {
        let nm = bridge.n_modes();
        let track = train.track;
        let (left, right) = (&bridge.rails()[track.left], &bridge.rails()[track.right]);
        let lines = LoadLine::of_track(bridge, track);
        let axles = train.train.positions();
        let loads = train.train.loads();

        let mut breaks: Vec<f64> = lines
            .iter()
            .flat_map(|l| {
                l.x.iter()
                    .flat_map(|&xi| axles.iter().map(move |&a| xi + a))
            })
            .collect();
        breaks.sort_by(f64::total_cmp);
        breaks.dedup();
        let mut end_events: Vec<f64> = [left, right]
            .iter()
            .flat_map(|r| [r.x_start(), r.x_end()])
            .flat_map(|e| axles.iter().map(move |&a| e + a))
            .collect();
        end_events.sort_by(f64::total_cmp);
        end_events.dedup();

        let n_pieces = breaks.len().saturating_sub(1);
        let mut coeffs = vec![0.0; n_pieces * 4 * nm];
        for p in 0..n_pieces {
            let (sa, sb) = (breaks[p], breaks[p + 1]);
            let mid = 0.5 * (sa + sb);
            let out = &mut coeffs[p * 4 * nm..(p + 1) * 4 * nm];
            for line in &lines {
                let (x_first, x_last) = line.ends();
                // Axles on this line over the piece: x_first <= mid − a_k <= x_last.
                let first = axles.partition_point(|&a| a < mid - x_last);
                let last = axles.partition_point(|&a| a <= mid - x_first);
                for k in first..last {
                    let i = line.segment(mid - axles[k]);
                    let h = line.x[i + 1] - line.x[i];
                    // u = α + β t over the piece.
                    let alpha = (sa - axles[k] - line.x[i]) / h;
                    let beta = (sb - sa) / h;
                    add_substituted(line.cubic(i, nm), alpha, beta, -loads[k], nm, out);
                }
            }
        }
        LoadTable {
            breaks,
            coeffs,
            end_events,
            lines,
            extent: track.extent(bridge),
            nm,
        }
    }

    /// Bytes held by the table.
    pub fn size_bytes(&self) -> usize {
        8 * (self.breaks.len() + self.coeffs.len() + self.end_events.len())
    }

    /// Modal forces `[step][mode]` with the first axle at x0 + v·n·dt, n = 0..n_steps —
    /// the same samples as [`super::moving_load_forces`].
    pub fn forces(
        &self,
        train: &AxleTrain,
        speed: f64,
        x0: f64,
        dt: f64,
        n_steps: usize,
    ) -> Vec<f64> {
        let mut forces = vec![0.0; n_steps * self.nm];
        self.sampler(train, speed, x0, dt).fill(0, &mut forces);
        forces
    }

    /// A sampler of the forces of one run of `train` (the train the table was built for) at
    /// `speed` (m/s), first axle at `x0` (m) at t = 0, step `dt` (s).
    pub fn sampler<'a>(
        &'a self,
        train: &'a AxleTrain,
        speed: f64,
        x0: f64,
        dt: f64,
    ) -> ForceSampler<'a> {
        ForceSampler {
            table: self,
            train,
            speed,
            x0,
            dt,
            piece: 0,
            event: 0,
        }
    }
}

/// The forces of one run (a speed and a start) from a [`LoadTable`], with its cursors.
pub struct ForceSampler<'a> {
    table: &'a LoadTable,
    train: &'a AxleTrain,
    speed: f64,
    x0: f64,
    dt: f64,
    piece: usize,
    event: usize,
}

impl ForceLaw for ForceSampler<'_> {
    /// Blocks must come in increasing step order (the cursors only move forward).
    fn fill(&mut self, first: usize, out: &mut [f64]) {
        let t = self.table;
        let nm = t.nm;
        for (b, row) in out.chunks_exact_mut(nm).enumerate() {
            let n = first + b;
            row.fill(0.0);
            let s = self.x0 + self.speed * (n as f64 * self.dt);
            // An axle within a few ulps of a rail end: count it exactly as the passage does.
            let tol = 8.0 * f64::EPSILON * s.abs().max(1.0);
            while self.event < t.end_events.len() && t.end_events[self.event] < s - tol {
                self.event += 1;
            }
            if self.event < t.end_events.len() && t.end_events[self.event] <= s + tol {
                add_axle_forces(&t.lines, t.extent, self.train, s, row);
                continue;
            }
            if t.breaks.len() < 2 || s < t.breaks[0] || s >= t.breaks[t.breaks.len() - 1] {
                continue;
            }
            while t.breaks[self.piece + 1] <= s {
                self.piece += 1;
            }
            let (sa, sb) = (t.breaks[self.piece], t.breaks[self.piece + 1]);
            let u = (s - sa) / (sb - sa);
            let c = &t.coeffs[self.piece * 4 * nm..(self.piece + 1) * 4 * nm];
            let (c0, rest) = c.split_at(nm);
            let (c1, rest) = rest.split_at(nm);
            let (c2, c3) = rest.split_at(nm);
            for j in 0..nm {
                row[j] = c0[j] + u * (c1[j] + u * (c2[j] + u * c3[j]));
            }
        }
    }
}

/// out += scale · p(α + β t) for the `[mode][power]` cubic p, as a `[power][mode]` cubic in t.
fn add_substituted(p: &[f64], alpha: f64, beta: f64, scale: f64, nm: usize, out: &mut [f64]) {
    let (a2, a3) = (alpha * alpha, alpha * alpha * alpha);
    let (b2, b3) = (beta * beta, beta * beta * beta);
    for j in 0..nm {
        let (p0, p1, p2, p3) = (p[4 * j], p[4 * j + 1], p[4 * j + 2], p[4 * j + 3]);
        out[j] += scale * (p0 + p1 * alpha + p2 * a2 + p3 * a3);
        out[nm + j] += scale * beta * (p1 + 2.0 * p2 * alpha + 3.0 * p3 * a2);
        out[2 * nm + j] += scale * b2 * (p2 + 3.0 * p3 * alpha);
        out[3 * nm + j] += scale * b3 * p3;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::Track;
    use crate::tlm::moving_load_forces;

    use crate::test_support::sine_rail as rail;

    /// The table's forces equal the step-by-step forces to rounding, for rails that
    /// share their nodes and rails that do not, with non-zero shapes at the rail ends, and at
    /// speeds that put axles exactly on the ends.
    #[test]
    fn equals_passage_forces() {
        let nm = 4;
        let x: Vec<f64> = (0..=40).map(|i| 0.5 * i as f64).collect();
        let x_other: Vec<f64> = (0..=27).map(|i| 0.3 + 0.7 * i as f64).collect();
        for right_x in [x.clone(), x_other] {
            let bridge = ModalBridge::new(
                vec![2.0, 5.0, 9.0, 14.0],
                vec![0.01; 4],
                vec![rail("l", x.clone(), nm, 0.0), rail("r", right_x, nm, 0.4)],
            )
            .unwrap();
            let train = TrainOnTrack {
                train: AxleTrain::new(
                    "t",
                    vec![0.0, 2.5, 3.0, 11.0, 13.5, 30.0],
                    vec![1.0e5, 1.2e5, 0.9e5, 1.7e5, 1.7e5, 0.5e5],
                )
                .unwrap(),
                track: Track {
                    left: 0,
                    right: 1,
                    left_share: 0.3,
                },
            };
            let table = LoadTable::new(&bridge, &train);
            for (speed, dt, x0) in [
                (40.0, 1e-3, 0.0),
                (25.0, 2e-3, 0.0),
                (83.3, 1e-3, -3.0),
                (50.0, 1e-2, 0.0),
            ] {
                let n = 1500;
                let direct =
                    moving_load_forces(&bridge, &train.train, train.track, speed, x0, dt, n);
                let tabled = table.forces(&train.train, speed, x0, dt, n);
                let scale = direct.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
                let err = direct
                    .iter()
                    .zip(&tabled)
                    .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
                assert!(
                    err <= 1e-13 * scale,
                    "speed {speed}: error {err} of {scale}"
                );
            }
        }
    }
}
