//! The moving-load (TLM) run kernel: one passage reduced to deck peaks.
//!
//! Same loads and integration as [`crate::passage::simulate_moving_loads`], with the response
//! projected block by block onto the output points (see [`super::peaks`]). With a low-pass,
//! the modal accelerations of the whole run are filtered first (the filter is linear and
//! time-invariant, so filtering the m modal signals and projecting equals filtering every
//! output point) and then projected.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use crate::error::{Error, Result};
use crate::integrate::Method;
use crate::modal::{ModalBridge, OutputPoints};
use crate::passage::{moving_load_forces, passage_steps, PassageOptions, Track};
use crate::rules::{check_run, Warning};
use crate::train::AxleTrain;

use crate::record::{
    LowpassPeakRecorder, ModalBlock, PeakRecorder, Projection, Recorder, SosFilter, BLOCK_STEPS,
};

use super::load_table::LoadTable;
use super::modal_stepper::{ModalStepCoefficients, ModalStepper};
use super::run::{check_run_spec, RunKernel, RunRecord, RunSpec};

/// A train and the rails it runs on (each train may carry its own rail share).
#[derive(Debug, Clone)]
pub struct TrainOnTrack {
    pub train: AxleTrain,
    pub track: Track,
}

/// Moving-load runs of a fleet over one bridge, reduced to peaks at the output points.
pub struct MovingLoadSweep<'a> {
    bridge: &'a ModalBridge,
    trains: &'a [TrainOnTrack],
    opts: PassageOptions,
    lowpass: Option<&'a SosFilter>,
    steps: ModalStepCoefficients,
    projection: Projection,
    warnings: Vec<Warning>,
    /// Per train, its force table while runs of it remain (built by the first run).
    tables: Vec<Mutex<Option<Arc<LoadTable>>>>,
}

impl<'a> MovingLoadSweep<'a> {
    /// Validates the bridge, outputs, fleet and options once for all runs.
    /// `opts.record_modal` is ignored (a sweep keeps peaks only).
    pub fn new(
        bridge: &'a ModalBridge,
        outputs: &OutputPoints,
        trains: &'a [TrainOnTrack],
        opts: &PassageOptions,
        lowpass: Option<&'a SosFilter>,
    ) -> Result<Self> {
        validate_options(opts, bridge)?;
        if outputs.n_modes() != bridge.n_modes() {
            return Err(Error::invalid(
                "outputs",
                outputs.n_modes(),
                format!(
                    "output shapes have a different number of modes than the bridge ({})",
                    bridge.n_modes()
                ),
            ));
        }
        if trains.is_empty() {
            return Err(Error::invalid(
                "trains",
                0,
                "a sweep needs at least one train",
            ));
        }
        for t in trains {
            validate_track(&t.track, bridge, &t.train.name)?;
        }
        Ok(MovingLoadSweep {
            bridge,
            trains,
            opts: opts.clone(),
            lowpass,
            steps: ModalStepCoefficients::new(bridge, opts.method, opts.dt),
            projection: Projection::new(outputs.shapes(), outputs.len(), outputs.n_modes()),
            warnings: check_run(bridge.frequencies_hz(), opts.dt),
            tables: trains.iter().map(|_| Mutex::new(None)).collect(),
        })
    }

    /// The force table of train `i`, built on first use.
    fn table(&self, i: usize) -> Arc<LoadTable> {
        // A poisoned lock only means another run panicked while building; rebuild.
        let mut slot = self.tables[i].lock().unwrap_or_else(|p| p.into_inner());
        slot.get_or_insert_with(|| Arc::new(LoadTable::new(self.bridge, &self.trains[i])))
            .clone()
    }

    /// Code-rule warnings of the runs (mode cut-off, time step); the same for every run.
    pub fn warnings(&self) -> &[Warning] {
        &self.warnings
    }

    /// Steps run `run` (first axle at `x0`, `nt` steps) and feeds the modal state to
    /// `recorder`; `None` when cancelled.
    fn step<R: Recorder>(
        &self,
        run: &RunSpec,
        x0: f64,
        nt: usize,
        mut recorder: R,
        cancel: &AtomicBool,
    ) -> Result<Option<R::Output>> {
        let t = &self.trains[run.train];
        let dt = self.opts.dt;
        let table = self.table(run.train);
        let mut sampler = table.sampler(self.bridge, t, run.speed, x0, dt);
        let nm = self.bridge.n_modes();
        let mut stepper = ModalStepper::new(&self.steps);
        let mut qb = vec![0.0; BLOCK_STEPS * nm];
        let (mut vb, mut ab) = (qb.clone(), qb.clone());
        // Forces of a block: the step before it (row 0, kept in `last`), then its own steps.
        let mut fb = vec![0.0; (BLOCK_STEPS + 1) * nm];
        let mut last = vec![0.0; nm];
        let mut start = 0;
        while start < nt {
            if cancel.load(Ordering::Relaxed) {
                return Ok(None);
            }
            let nb = BLOCK_STEPS.min(nt - start);
            let (first, rows) = if start == 0 {
                (0, 0..nb)
            } else {
                fb[..nm].copy_from_slice(&last);
                (start - 1, 1..nb + 1)
            };
            sampler.fill(start, &mut fb[rows.start * nm..rows.end * nm]);
            last.copy_from_slice(&fb[(rows.end - 1) * nm..rows.end * nm]);
            let (q, v, a) = (&mut qb[..nb * nm], &mut vb[..nb * nm], &mut ab[..nb * nm]);
            stepper.advance(&fb, first, q, v, a)?;
            recorder.record(&ModalBlock {
                first: start,
                n_modes: nm,
                q,
                qd: v,
                qdd: a,
            })?;
            start += nb;
        }
        recorder.finish().map(Some)
    }

    fn layout(&self, run: &RunSpec) -> (f64, usize, f64) {
        let t = &self.trains[run.train];
        let (xa, xb) = t.track.extent(self.bridge);
        let x0 = self.opts.x_start.unwrap_or(xa);
        let (n, t_exit) = passage_steps(&t.train, x0, xb, run.speed, &self.opts);
        (x0, n, t_exit)
    }
}

impl RunKernel for MovingLoadSweep<'_> {
    fn cost(&self, run: &RunSpec) -> f64 {
        if check_run_spec(run, self.trains.len()).is_err() {
            return 0.0;
        }
        self.layout(run).1 as f64
    }

    fn run(&self, run: &RunSpec, cancel: &AtomicBool) -> Result<Option<RunRecord>> {
        check_run_spec(run, self.trains.len())?;
        if run.realisation != 0 {
            return Err(Error::invalid(
                "run realisation",
                run.realisation,
                "moving loads have no track irregularities: use realisation 0",
            ));
        }
        let (x0, nt, t_exit) = self.layout(run);
        let peaks = match self.lowpass {
            None => self.step(run, x0, nt, PeakRecorder::new(&self.projection), cancel)?,
            Some(filter) => {
                let rec = LowpassPeakRecorder::new(&self.projection, filter, nt);
                self.step(run, x0, nt, rec, cancel)?
            }
        };
        let Some(peaks) = peaks else {
            return Ok(None);
        };
        Ok(Some(RunRecord {
            max_acceleration: peaks.acceleration,
            max_displacement: peaks.displacement,
            n_steps: nt,
            t_exit,
            vehicle: None,
        }))
    }

    fn done_with_train(&self, train: usize) {
        if let Some(slot) = self.tables.get(train) {
            *slot.lock().unwrap_or_else(|p| p.into_inner()) = None;
        }
    }
}

/// Peak quasi-static deflection |Ψ K⁻¹ f(x)| per output point over all positions of a train,
/// stepped by `dx` [m] from `x_start` (default: the start of the track) until the last axle
/// leaves: q_j = f_j/ω_j², the static response in the same modal basis as the dynamic one,
/// so that the dynamic amplification max|w_dyn| / max|w_stat| compares like with like.
pub fn quasi_static_peaks(
    bridge: &ModalBridge,
    outputs: &OutputPoints,
    train: &TrainOnTrack,
    dx: f64,
    x_start: Option<f64>,
) -> Result<Vec<f64>> {
    if !(dx.is_finite() && dx > 0.0) {
        return Err(Error::invalid("dx", dx, "must be finite and positive [m]"));
    }
    validate_track(&train.track, bridge, &train.train.name)?;
    if outputs.n_modes() != bridge.n_modes() {
        return Err(Error::invalid(
            "outputs",
            outputs.n_modes(),
            "output shapes have a different number of modes than the bridge",
        ));
    }
    let (xa, xb) = train.track.extent(bridge);
    let x0 = x_start.unwrap_or(xa);
    // Positions x0 + n dx: a "passage" at 1 m/s with step dx and no free vibration.
    let opts = PassageOptions {
        dt: dx,
        tail_s: 0.0,
        ..PassageOptions::default()
    };
    let (n, _) = passage_steps(&train.train, x0, xb, 1.0, &opts);
    let mut forces = moving_load_forces(bridge, &train.train, train.track, 1.0, x0, dx, n);
    let k: Vec<f64> = bridge.omegas().iter().map(|w| w * w).collect();
    let nm = bridge.n_modes();
    for row in forces.chunks_exact_mut(nm) {
        for (f, kj) in row.iter_mut().zip(&k) {
            *f /= kj;
        }
    }
    let projection = Projection::new(outputs.shapes(), outputs.len(), nm);
    let mut scratch = projection.buffer();
    let mut peaks = vec![0.0; outputs.len()];
    for block in forces.chunks(BLOCK_STEPS * nm) {
        projection.max_abs_into(block, &mut scratch, &mut peaks);
    }
    Ok(peaks)
}

fn validate_track(track: &Track, bridge: &ModalBridge, train: &str) -> Result<()> {
    let n = bridge.rails().len();
    for (name, i) in [("left rail", track.left), ("right rail", track.right)] {
        if i >= n {
            return Err(Error::invalid(
                format!("train {train} track {name}"),
                i,
                format!("the bridge has {n} rail lines"),
            ));
        }
    }
    if !(0.0..=1.0).contains(&track.left_share) {
        return Err(Error::invalid(
            format!("train {train} left_share"),
            track.left_share,
            "must be in [0, 1]",
        ));
    }
    Ok(())
}

fn validate_options(opts: &PassageOptions, bridge: &ModalBridge) -> Result<()> {
    if !(opts.dt.is_finite() && opts.dt > 0.0) {
        return Err(Error::invalid(
            "dt",
            opts.dt,
            "must be finite and positive [s]",
        ));
    }
    if !(opts.tail_s.is_finite() && opts.tail_s >= 0.0) {
        return Err(Error::invalid(
            "tail_s",
            opts.tail_s,
            "must be finite and >= 0 [s]",
        ));
    }
    if let Some(x) = opts.x_start {
        if !x.is_finite() {
            return Err(Error::invalid("x_start", x, "must be finite [m]"));
        }
    }
    if let Method::Newmark { gamma, beta } = opts.method {
        crate::passage::check_newmark_step(bridge, gamma, beta, opts.dt)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::modal::RailLine;
    use crate::passage::simulate_moving_loads;
    use crate::passage::Response;

    /// A simply supported span sampled at 51 nodes: ψ_n = sin(nπx/L), three modes.
    fn span() -> (ModalBridge, OutputPoints) {
        let (l, nm, nn) = (20.0_f64, 3usize, 51usize);
        let x: Vec<f64> = (0..nn).map(|i| l * i as f64 / (nn - 1) as f64).collect();
        let scale = (2.0 / (1.2e4 * l)).sqrt();
        let mut values = Vec::new();
        let mut slopes = Vec::new();
        for &xi in &x {
            for n in 1..=nm {
                let k = n as f64 * std::f64::consts::PI / l;
                values.push(scale * (k * xi).sin());
                slopes.push(scale * k * (k * xi).cos());
            }
        }
        let rail = RailLine::new("rail", x, values, Some(slopes), nm).unwrap();
        let bridge =
            ModalBridge::new(vec![6.0, 24.0, 54.0], vec![0.02; 3], vec![rail.clone()]).unwrap();
        let outputs = OutputPoints::along_rail(&rail, &[5.0, 10.0, 13.0]).unwrap();
        (bridge, outputs)
    }

    fn fleet() -> Vec<TrainOnTrack> {
        let train = AxleTrain::new("t", vec![0.0, 2.5, 18.0, 20.5], vec![1.7e5; 4]).unwrap();
        vec![TrainOnTrack {
            train,
            track: Track::new(0, 0),
        }]
    }

    /// The peaks equal those of the full passage history (to the rounding of the projection).
    #[test]
    fn peaks_equal_full_passage() {
        let (bridge, outputs) = span();
        let trains = fleet();
        let opts = PassageOptions::default();
        let kernel = MovingLoadSweep::new(&bridge, &outputs, &trains, &opts, None).unwrap();
        let cancel = AtomicBool::new(false);
        for speed in [30.0, 55.0, 83.0] {
            let run = RunSpec {
                train: 0,
                speed,
                realisation: 0,
            };
            let rec = kernel.run(&run, &cancel).unwrap().unwrap();
            let full = simulate_moving_loads(
                &bridge,
                &trains[0].train,
                trains[0].track,
                speed,
                &outputs,
                &opts,
            )
            .unwrap();
            let acc = Response::max_abs(&full.acceleration, 3);
            let disp = Response::max_abs(&full.displacement, 3);
            assert_eq!(rec.n_steps, full.n_steps);
            for p in 0..3 {
                assert!(
                    (rec.max_acceleration[p] - acc[p]).abs() <= 1e-13 * acc[p],
                    "{p}"
                );
                assert!(
                    (rec.max_displacement[p] - disp[p]).abs() <= 1e-13 * disp[p],
                    "{p}"
                );
            }
        }
    }

    /// A raised cancel flag stops a run without a record.
    #[test]
    fn cancelled_run_gives_none() {
        let (bridge, outputs) = span();
        let trains = fleet();
        let kernel =
            MovingLoadSweep::new(&bridge, &outputs, &trains, &PassageOptions::default(), None)
                .unwrap();
        let cancel = AtomicBool::new(true);
        let run = RunSpec {
            train: 0,
            speed: 40.0,
            realisation: 0,
        };
        assert!(kernel.run(&run, &cancel).unwrap().is_none());
    }

    /// Quasi-static midspan deflection of one axle P on the simply supported span: the modal
    /// sum Σ_n P ψ_n(L/2)²/ω_n² (modes 1 and 3; the load passes the midspan node, where the
    /// Hermite interpolation is exact) to 1e-12, and the beam formula P L³/(48 EI) to 0.3 %
    /// (the truncated odd series 1 + 3⁻⁴ of π⁴/96 falls 0.23 % short; EI = ω₁² m L⁴/π⁴).
    #[test]
    fn quasi_static_midspan_deflection() {
        let (bridge, _) = span();
        let rail = bridge.rails()[0].clone();
        let outputs = OutputPoints::along_rail(&rail, &[10.0]).unwrap();
        let train = TrainOnTrack {
            train: AxleTrain::new("p", vec![0.0], vec![1e5]).unwrap(),
            track: Track::new(0, 0),
        };
        let peaks = quasi_static_peaks(&bridge, &outputs, &train, 0.01, None).unwrap();
        let (l, m, p) = (20.0_f64, 1.2e4, 1e5);
        let pi = std::f64::consts::PI;
        let w: Vec<f64> = bridge.omegas();
        let psi = |n: f64| (2.0 / (m * l)).sqrt() * (n * pi / 2.0).sin();
        let series: f64 = (1..=3)
            .map(|n| p * psi(n as f64).powi(2) / w[n - 1].powi(2))
            .sum();
        assert!(
            (peaks[0] - series).abs() < 1e-12 * series,
            "{} vs {series}",
            peaks[0]
        );
        let ei = w[0] * w[0] * m * l.powi(4) / pi.powi(4);
        let beam = p * l.powi(3) / (48.0 * ei);
        assert!(
            (peaks[0] - beam).abs() < 3e-3 * beam,
            "{} vs {beam}",
            peaks[0]
        );
    }

    #[test]
    fn rejects_bad_runs() {
        let (bridge, outputs) = span();
        let trains = fleet();
        let kernel =
            MovingLoadSweep::new(&bridge, &outputs, &trains, &PassageOptions::default(), None)
                .unwrap();
        let cancel = AtomicBool::new(false);
        for run in [
            RunSpec {
                train: 1,
                speed: 40.0,
                realisation: 0,
            },
            RunSpec {
                train: 0,
                speed: -1.0,
                realisation: 0,
            },
            RunSpec {
                train: 0,
                speed: 40.0,
                realisation: 2,
            },
        ] {
            assert!(kernel.run(&run, &cancel).is_err(), "{run:?}");
        }
        let opts = PassageOptions {
            dt: 0.0,
            ..PassageOptions::default()
        };
        assert!(MovingLoadSweep::new(&bridge, &outputs, &trains, &opts, None).is_err());
    }
}
