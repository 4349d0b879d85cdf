//! The moving-load sweep kernel: the engine of [`super::step_passage`] with the forces of a
//! [`LoadTable`] (one per train, shared by its speeds) and a peak recorder — plain peaks, or
//! peaks after the low-pass ([`crate::record`]).

use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};

use super::engine::step_passage;
use super::forces::moving_load_forces;
use super::load_table::LoadTable;
use super::TrainOnTrack;
use crate::error::{Error, Result};
use crate::integrate::ModalStepCoefficients;
use crate::modal::{ModalBridge, OutputPoints};
use crate::record::{LowpassPeakRecorder, PeakRecorder, Projection, SosFilter, BLOCK_STEPS};
use crate::rules::{check_run, Warning};
use crate::run::steps::check_outputs;
use crate::run::{passage_steps, PassageOptions};
use crate::sweep::run::{check_run_spec, RunKernel, RunRecord, RunSpec};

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
        opts.validate(bridge)?;
        check_outputs(bridge, outputs)?;
        if trains.is_empty() {
            return Err(Error::invalid(
                "trains",
                0,
                "a sweep needs at least one train",
            ));
        }
        for t in trains {
            t.track
                .validate(bridge, &format!("train {} track", t.train.name))?;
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

    /// The passage of `run` (first axle at `x0`, `nt` steps) recorded by `recorder`;
    /// `None` when cancelled.
    fn step<R: crate::record::Recorder>(
        &self,
        run: &RunSpec,
        x0: f64,
        nt: usize,
        recorder: R,
        cancel: &AtomicBool,
    ) -> Result<Option<R::Output>> {
        let table = self.table(run.train);
        let train = &self.trains[run.train].train;
        let mut forces = table.sampler(train, run.speed, x0, self.opts.dt);
        step_passage(&self.steps, &mut forces, nt, recorder, Some(cancel))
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
        let t = &self.trains[run.train];
        crate::limits::check_run(&crate::limits::RunExtent {
            speed: run.speed,
            dt: self.opts.dt,
            tail_s: self.opts.tail_s,
            loaded_length: t.track.extent(self.bridge).1 - t.track.extent(self.bridge).0,
            n_modes: self.bridge.n_modes(),
            stored_per_step: 0,
        })?;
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
/// stepped by `dx` (m) from `x_start` (default: the start of the track) until the last axle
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
    train
        .track
        .validate(bridge, &format!("train {} track", train.train.name))?;
    check_outputs(bridge, outputs)?;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::{Response, Track};
    use crate::tlm::simulate_moving_loads;
    use crate::train::AxleTrain;

    /// A simply supported span sampled at 51 nodes: ψ_n = sin(nπx/L), three modes.
    fn span() -> (ModalBridge, OutputPoints) {
        let rail = crate::test_support::ss_span_rail("rail", 20.0, 1.2e4, 3, 51);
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
