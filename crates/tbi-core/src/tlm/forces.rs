//! The modal force of a train of moving axle loads, evaluated step by step.
//!
//! Axle k (load P_k (N), a_k (m) behind the first axle) stands at x_k = s − a_k when the first
//! axle is at s = x₀ + v·t_n, and pushes each rail of the track down with its share of P_k:
//! f_j(t_n) = −Σ_k P_k Σ_rails share · ψ_j(x_k), over the axles on the track, x_a ≤ x_k ≤ x_b
//! (the closed extent of both rails), each rail counting only the axles on it.
//!
//! Each ψ_j is a cubic Hermite polynomial on every rail segment x_i ≤ x ≤ x_{i+1}; a
//! [`LoadLine`] stores those cubics once per track in monomial form, with the rail shares
//! folded in (one line when both rails share their nodes, else one per rail), so an axle costs
//! four multiply-adds per mode. Two force laws read the lines:
//! - [`StepForces`], this file: every step, every axle on the bridge, with a segment cursor
//!   per axle (axles only move forward) — the law of a single passage;
//! - [`super::LoadTable`]: f_j as a piecewise cubic in s, built once per train and sampled
//!   at every speed — the law of a sweep (building it costs about as much as one passage).

use crate::modal::{ModalBridge, RailLine};
use crate::run::Track;
use crate::train::AxleTrain;

/// A source of modal forces for an engine, sampled block by block in increasing step order.
pub trait ForceLaw {
    /// Overwrites `out` with the `[step][mode]` forces of steps `first..first + out.len()/m`.
    fn fill(&mut self, first: usize, out: &mut [f64]);
}

/// Monomial weights of the Hermite basis (v₀, h·v₀', v₁, h·v₁') for u⁰..u³, per unit h:
/// ψ(u) = Σ_m u^m Σ_b W_mb·basis_b with the slope entries scaled by h.
const MONOMIAL_WEIGHTS: [[f64; 4]; 4] = [
    [1.0, 0.0, 0.0, 0.0],
    [0.0, 1.0, 0.0, 0.0],
    [-3.0, -2.0, 3.0, -1.0],
    [2.0, 1.0, -2.0, 1.0],
];

/// Segment cubics of one loaded line: a rail, or both rails when they share their nodes.
#[derive(Debug, Clone)]
pub struct LoadLine {
    pub(crate) x: Vec<f64>,
    /// 1/h_i of each segment (1/m).
    inv_h: Vec<f64>,
    /// `[segment][mode][power]`: Σ_rails share·ψ_j on the segment as a cubic in
    /// u = (x − x_i)/h_i.
    pub(crate) cubics: Vec<f64>,
}

impl LoadLine {
    fn new(rails: &[(&RailLine, f64)], nm: usize) -> Self {
        let x = rails[0].0.positions().to_vec();
        let n_seg = x.len() - 1;
        let mut cubics = vec![0.0; n_seg * 4 * nm];
        let mut power = vec![0.0; nm];
        for i in 0..n_seg {
            let h = x[i + 1] - x[i];
            for (m, w) in MONOMIAL_WEIGHTS.iter().enumerate() {
                let w = [w[0], w[1] * h, w[2], w[3] * h];
                power.fill(0.0);
                for (rail, share) in rails {
                    rail.accumulate_weighted(&w, i, *share, &mut power);
                }
                for (j, c) in power.iter().enumerate() {
                    cubics[(i * nm + j) * 4 + m] = *c;
                }
            }
        }
        let inv_h = x.windows(2).map(|s| 1.0 / (s[1] - s[0])).collect();
        LoadLine { x, inv_h, cubics }
    }

    /// The lines of `track`: one when both rails have the same nodes, else one per rail.
    pub fn of_track(bridge: &ModalBridge, track: Track) -> Vec<LoadLine> {
        let nm = bridge.n_modes();
        let (left, right) = (&bridge.rails()[track.left], &bridge.rails()[track.right]);
        let (s_left, s_right) = (track.left_share, 1.0 - track.left_share);
        if left.positions() == right.positions() {
            vec![LoadLine::new(&[(left, s_left), (right, s_right)], nm)]
        } else {
            vec![
                LoadLine::new(&[(left, s_left)], nm),
                LoadLine::new(&[(right, s_right)], nm),
            ]
        }
    }

    /// First and last node (m).
    pub(crate) fn ends(&self) -> (f64, f64) {
        (self.x[0], self.x[self.x.len() - 1])
    }

    /// Segment holding x (a node starts the segment to its right; the last node is in the
    /// last segment).
    pub(crate) fn segment(&self, x: f64) -> usize {
        let n = self.x.len();
        self.x.partition_point(|&xi| xi <= x).clamp(1, n - 1) - 1
    }

    /// The cubic of `segment`, `[mode][power]`.
    pub(crate) fn cubic(&self, segment: usize, nm: usize) -> &[f64] {
        &self.cubics[segment * 4 * nm..(segment + 1) * 4 * nm]
    }

    /// out += scale · f(x) for x in `segment`, f the line's cubic there.
    #[inline]
    fn add(&self, segment: usize, x: f64, scale: f64, out: &mut [f64]) {
        let u = (x - self.x[segment]) * self.inv_h[segment];
        let p = [scale, scale * u, scale * u * u, scale * u * u * u];
        let cubic = self.cubic(segment, out.len());
        for (o, c) in out.iter_mut().zip(cubic.chunks_exact(4)) {
            *o += p[0] * c[0] + p[1] * c[1] + p[2] * c[2] + p[3] * c[3];
        }
    }
}

/// Adds the modal force of `train` with its first axle at `front` (m) to `row` (one step,
/// without cursors).
pub(crate) fn add_axle_forces(
    lines: &[LoadLine],
    extent: (f64, f64),
    train: &AxleTrain,
    front: f64,
    row: &mut [f64],
) {
    let (positions, loads) = (train.positions(), train.loads());
    let (xa, xb) = extent;
    // Axles with xa <= front - a_k <= xb, i.e. a_k in [front - xb, front - xa].
    let first = positions.partition_point(|&a| a < front - xb);
    let last = positions.partition_point(|&a| a <= front - xa);
    // Line by line, axle by axle: the order of StepForces.
    for line in lines {
        let (x_first, x_last) = line.ends();
        for k in first..last {
            let x = front - positions[k];
            if x >= x_first && x <= x_last {
                line.add(line.segment(x), x, -loads[k], row);
            }
        }
    }
}

/// The modal forces of one run evaluated step by step: first axle at x₀ + v·n·dt.
#[derive(Debug, Clone)]
pub struct StepForces<'a> {
    lines: Vec<LoadLine>,
    nm: usize,
    extent: (f64, f64),
    positions: &'a [f64],
    loads: &'a [f64],
    speed: f64,
    x0: f64,
    dt: f64,
    /// Axles `first..last` are on the track at the last step filled.
    first: usize,
    last: usize,
    /// `[line][axle]`: the segment of each axle on each line (a cursor moving forward).
    segments: Vec<Vec<usize>>,
    next: usize,
}

impl<'a> StepForces<'a> {
    /// The forces of `train` on `track` at `speed` (m/s), first axle at `x0` (m) at t = 0,
    /// step `dt` (s).
    pub fn new(
        bridge: &ModalBridge,
        train: &'a AxleTrain,
        track: Track,
        speed: f64,
        x0: f64,
        dt: f64,
    ) -> Self {
        let lines = LoadLine::of_track(bridge, track);
        let segments = vec![vec![0; train.n_axles()]; lines.len()];
        StepForces {
            lines,
            nm: bridge.n_modes(),
            extent: track.extent(bridge),
            positions: train.positions(),
            loads: train.loads(),
            speed,
            x0,
            dt,
            first: 0,
            last: 0,
            segments,
            next: 0,
        }
    }
}

impl ForceLaw for StepForces<'_> {
    fn fill(&mut self, first: usize, out: &mut [f64]) {
        let nm = self.nm;
        if first < self.next {
            // Stepping back: the cursors only move forward, restart them.
            self.first = 0;
            self.last = 0;
            self.segments.iter_mut().for_each(|s| s.fill(0));
        }
        let (xa, xb) = self.extent;
        let (positions, loads) = (self.positions, self.loads);
        let na = positions.len();
        for (b, row) in out.chunks_exact_mut(nm).enumerate() {
            let n = first + b;
            row.fill(0.0);
            let front = self.x0 + self.speed * (n as f64 * self.dt);
            // Axles with xa <= front - a_k <= xb (positions sorted, front increasing).
            while self.first < na && positions[self.first] < front - xb {
                self.first += 1;
            }
            while self.last < na && positions[self.last] <= front - xa {
                self.last += 1;
            }
            for (line, segs) in self.lines.iter().zip(&mut self.segments) {
                let (x_first, x_last) = line.ends();
                let n_seg = line.x.len() - 1;
                for k in self.first..self.last {
                    let x = front - positions[k];
                    if !(x >= x_first && x <= x_last) {
                        continue;
                    }
                    let s = &mut segs[k];
                    while *s + 1 < n_seg && line.x[*s + 1] <= x {
                        *s += 1;
                    }
                    line.add(*s, x, -loads[k], row);
                }
            }
        }
        self.next = first + out.len() / nm;
    }
}

/// Modal forces `[step][mode]` of a train of moving axle loads on a track, first axle at
/// `x0` + `speed`·n·`dt` for n = 0..`n_steps`.
pub fn moving_load_forces(
    bridge: &ModalBridge,
    train: &AxleTrain,
    track: Track,
    speed: f64,
    x0: f64,
    dt: f64,
    n_steps: usize,
) -> Vec<f64> {
    let mut forces = vec![0.0; n_steps * bridge.n_modes()];
    StepForces::new(bridge, train, track, speed, x0, dt).fill(0, &mut forces);
    forces
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::test_support::sine_rail as rail;

    /// The forces of every axle on the track through the rails' own Hermite interpolation
    /// ([`RailLine::accumulate`]), step by step: an independent evaluation of the force law.
    fn by_rail(bridge: &ModalBridge, train: &AxleTrain, track: Track, front: f64, row: &mut [f64]) {
        let (left, right) = (&bridge.rails()[track.left], &bridge.rails()[track.right]);
        let (xa, xb) = track.extent(bridge);
        for (&a, &p) in train.positions().iter().zip(train.loads()) {
            let x = front - a;
            if x >= xa && x <= xb {
                left.accumulate(x, -p * track.left_share, row);
                right.accumulate(x, -p * (1.0 - track.left_share), row);
            }
        }
    }

    /// Step-by-step forces, filled in blocks of any size and again from the start, equal the
    /// rails' Hermite interpolation to rounding: rails sharing their nodes and rails that do
    /// not, unequal shares, a start before the bridge, axles exactly on the rail ends.
    #[test]
    fn equal_the_rails_interpolation() {
        let nm = 3;
        let x: Vec<f64> = (0..=40).map(|i| 0.5 * i as f64).collect();
        let x_other: Vec<f64> = (0..=27).map(|i| 0.3 + 0.7 * i as f64).collect();
        for right_x in [x.clone(), x_other] {
            let bridge = ModalBridge::new(
                vec![2.0, 5.0, 9.0],
                vec![0.01; 3],
                vec![rail("l", x.clone(), nm, 0.0), rail("r", right_x, nm, 0.4)],
            )
            .unwrap();
            let train = AxleTrain::new(
                "t",
                vec![0.0, 2.5, 3.0, 11.0, 13.5, 30.0],
                vec![1.0e5, 1.2e5, 0.9e5, 1.7e5, 1.7e5, 0.5e5],
            )
            .unwrap();
            let track = Track {
                left: 0,
                right: 1,
                left_share: 0.3,
            };
            for (speed, dt, x0) in [(40.0, 1e-3, 0.0), (50.0, 1e-2, 0.0), (83.3, 1e-3, -3.0)] {
                let n = 1500;
                let mut law = StepForces::new(&bridge, &train, track, speed, x0, dt);
                let mut got = vec![0.0; n * nm];
                let mut start = 0;
                for nb in [1usize, 7, 300, 1192] {
                    law.fill(start, &mut got[start * nm..(start + nb) * nm]);
                    start += nb;
                }
                let mut again = vec![0.0; 10 * nm];
                law.fill(0, &mut again);
                assert_eq!(again, got[..10 * nm]);
                let mut want = vec![0.0; n * nm];
                for (i, row) in want.chunks_exact_mut(nm).enumerate() {
                    by_rail(&bridge, &train, track, x0 + speed * (i as f64 * dt), row);
                }
                let scale = want.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
                let err = want
                    .iter()
                    .zip(&got)
                    .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
                assert!(err <= 1e-14 * scale, "speed {speed}: {err:e} of {scale:e}");
                let mut row = vec![0.0; nm];
                let s = x0 + speed * (777.0 * dt);
                add_axle_forces(&law.lines, law.extent, &train, s, &mut row);
                assert_eq!(row, got[777 * nm..778 * nm]);
            }
        }
    }
}
