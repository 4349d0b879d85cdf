//! The vehicle–bridge interaction run kernel: one multibody passage (seed 002 Eqs. 6–13, with
//! a track-irregularity realisation) reduced to deck peaks and vehicle peaks.
//!
//! A run keeps only the peaks: max |w| and max |a| per output point (the acceleration
//! low-passed through the modal accelerations when a filter is set, as for moving loads),
//! max |a| of each car body, and the largest wheel unloading ΔP/P̄ = max_t (P̄ − P(t))/P̄ and
//! the smallest force min_t P(t) of each wheel (seed 001 Eq. 17). On request
//! ([`VbiSweep::with_car_body_series`]) a run also keeps its car-body accelerations, the one
//! history the vehicle indices of a whole record need (Sperling's Wz, computed by the caller).
//!
//! A sweep computes the runs of a train `LANES` at a time ([`RunKernel::run_group`]: one
//! [`LaneStepper`] over the train's [`CoupledOperators`], built once per train and kept until
//! its last run), reducing every step to the peaks as it goes; [`RunKernel::run`] computes one
//! run through [`crate::coupling::simulate_vbi`] (the same stepper with one run: the group
//! path is tested to give its peaks bit for bit).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use crate::coupling::passage::plan_run;
use crate::coupling::run_value::{Lanes, LANES, ZERO};
use crate::coupling::sparse::SparseRows;
use crate::coupling::{simulate_vbi, CoupledOperators, NewmarkConstants, VbiOptions, VbiTrain};
use crate::coupling::{LaneRun, LaneStepper};
use crate::error::{Error, Result};
use crate::irregularity::IrregularityProfile;
use crate::modal::{ModalBridge, OutputPoints};
use crate::passage::{passage_steps, PassageOptions, Response, Track};

use super::lowpass::SosFilter;
use super::peaks::{Projection, BLOCK_STEPS};
use super::run::{check_run_spec, RunKernel, RunRecord, RunSpec, VehiclePeaks};

/// VBI runs of a fleet of multibody trains over one bridge, one irregularity profile per
/// realisation ([`RunSpec::realisation`] indexes `profiles`).
pub struct VbiSweep<'a> {
    bridge: &'a ModalBridge,
    outputs: &'a OutputPoints,
    trains: &'a [Arc<VbiTrain>],
    profiles: &'a [Arc<IrregularityProfile>],
    track: Track,
    opts: VbiOptions,
    lowpass: Option<&'a SosFilter>,
    projection: Projection,
    /// The constant blocks of each train, built at its first group and dropped after its last.
    operators: Vec<Mutex<Option<Arc<CoupledOperators>>>>,
    /// Keep each run's car-body acceleration history in its record.
    car_body_series: bool,
}

impl<'a> VbiSweep<'a> {
    pub fn new(
        bridge: &'a ModalBridge,
        outputs: &'a OutputPoints,
        trains: &'a [Arc<VbiTrain>],
        profiles: &'a [Arc<IrregularityProfile>],
        track: Track,
        opts: &VbiOptions,
        lowpass: Option<&'a SosFilter>,
    ) -> Result<Self> {
        if trains.is_empty() {
            return Err(Error::invalid(
                "trains",
                0,
                "a sweep needs at least one train",
            ));
        }
        if profiles.is_empty() {
            return Err(Error::invalid(
                "irregularity profiles",
                0,
                "give one profile per realisation (IrregularityProfile::zero() for smooth rails)",
            ));
        }
        let mut opts = opts.clone();
        opts.record_vehicle = false;
        opts.record_modal = lowpass.is_some();
        Ok(VbiSweep {
            bridge,
            outputs,
            trains,
            profiles,
            track,
            opts,
            lowpass,
            projection: Projection::new(outputs.shapes(), outputs.len(), outputs.n_modes()),
            operators: trains.iter().map(|_| Mutex::new(None)).collect(),
            car_body_series: false,
        })
    }

    /// Records also carry the car-body acceleration of every step
    /// ([`VehiclePeaks::car_body_acceleration`]; steps × car bodies × 8 bytes a run).
    pub fn with_car_body_series(mut self, keep: bool) -> Self {
        self.car_body_series = keep;
        self
    }
}

impl RunKernel for VbiSweep<'_> {
    fn cost(&self, run: &RunSpec) -> f64 {
        let Some(train) = self.trains.get(run.train) else {
            return 0.0;
        };
        let Ok(axles) = train.axle_train() else {
            return 0.0;
        };
        if !(run.speed.is_finite() && run.speed > 0.0) {
            return 0.0;
        }
        let (xa, xb) = self.track.extent(self.bridge);
        let popts = PassageOptions {
            dt: self.opts.dt,
            tail_s: self.opts.tail_s,
            ..PassageOptions::default()
        };
        let x0 = self.opts.x_start.unwrap_or(xa);
        (passage_steps(&axles, x0, xb, run.speed, &popts).0 * train.n_vehicle_dofs()) as f64
    }

    fn run(&self, run: &RunSpec, cancel: &AtomicBool) -> Result<Option<RunRecord>> {
        check_run_spec(run, self.trains.len())?;
        let profile = self.profile(run.realisation)?;
        if cancel.load(Ordering::Relaxed) {
            return Ok(None);
        }
        let r = simulate_vbi(
            self.bridge,
            &self.trains[run.train],
            self.track,
            run.speed,
            self.outputs,
            profile,
            &self.opts,
        )?;
        let np = self.outputs.len();
        let max_displacement = Response::max_abs(&r.bridge.displacement, np);
        let max_acceleration = match (self.lowpass, r.bridge.modal.as_ref()) {
            (Some(filter), Some(modal)) => {
                let mut qdd = modal.qdd.clone();
                filter.filtfilt_rows(&mut qdd, modal.n_modes)?;
                let mut scratch = self.projection.buffer();
                let mut peaks = vec![0.0; np];
                for block in qdd.chunks(BLOCK_STEPS * modal.n_modes) {
                    self.projection
                        .max_abs_into(block, &mut scratch, &mut peaks);
                }
                peaks
            }
            _ => Response::max_abs(&r.bridge.acceleration, np),
        };
        let n_bodies = r.car_body_labels.len();
        let n_wheels = 2 * r.n_wheelsets();
        let max_car_body_acceleration = Response::max_abs(&r.car_body_acceleration, n_bodies);
        let (mut lo, mut hi) = (
            vec![f64::INFINITY; n_wheels],
            vec![f64::NEG_INFINITY; n_wheels],
        );
        for row in r.wheel_forces.chunks_exact(n_wheels) {
            for ((lo, hi), &f) in lo.iter_mut().zip(&mut hi).zip(row) {
                *lo = lo.min(f);
                *hi = hi.max(f);
            }
        }
        let max_wheel_unloading = (0..n_wheels)
            .map(|k| peak_unloading(r.static_wheel_loads[k], lo[k], hi[k]))
            .collect();
        let n_steps = r.n_steps();
        Ok(Some(RunRecord {
            max_acceleration,
            max_displacement,
            n_steps,
            t_exit: r.bridge.t_exit,
            vehicle: Some(VehiclePeaks {
                max_car_body_acceleration,
                max_wheel_unloading,
                min_wheel_force: lo.into_iter().map(finite_or_nan).collect(),
                car_body_acceleration: self.car_body_series.then_some(r.car_body_acceleration),
            }),
        }))
    }

    fn done_with_train(&self, train: usize) {
        if let Some(slot) = self.operators.get(train) {
            *slot.lock().unwrap_or_else(|e| e.into_inner()) = None;
        }
    }

    fn group_size(&self) -> usize {
        LANES
    }

    fn run_group(&self, runs: &[RunSpec], cancel: &AtomicBool) -> Option<Vec<Result<RunRecord>>> {
        let mut out: Vec<Option<Result<RunRecord>>> = runs.iter().map(|_| None).collect();
        let mut planned = Vec::with_capacity(runs.len());
        for (i, run) in runs.iter().enumerate() {
            match self.plan(run, runs[0].train) {
                Ok(plan) => planned.push((i, plan)),
                Err(e) => out[i] = Some(Err(e)),
            }
        }
        if !planned.is_empty() {
            let train = &self.trains[runs[0].train];
            match self.operators_of(runs[0].train, planned[0].1.newmark) {
                Ok(ops) => {
                    let records = self.run_lanes(&ops, train, &planned, cancel)?;
                    for ((i, _), record) in planned.iter().zip(records) {
                        out[*i] = Some(record);
                    }
                }
                Err(e) => {
                    let message = e.to_string();
                    for (i, _) in &planned {
                        out[*i] = Some(Err(Error::invalid("train", train.name(), message.clone())));
                    }
                }
            }
        }
        // Invariant of the loop above, not of input: every planned index got Some(outcome).
        #[allow(clippy::expect_used)]
        Some(
            out.into_iter()
                .map(|r| r.expect("every run has an outcome"))
                .collect(),
        )
    }
}

/// A run of a group, checked: its geometry, profile and length.
struct PlannedRun<'a> {
    newmark: NewmarkConstants,
    geo: crate::coupling::RunGeometry<'a>,
    profile: &'a IrregularityProfile,
    n_steps: usize,
    t_exit: f64,
}

/// The peaks of one lane, accumulated step by step.
struct LanePeaks {
    q_block: Vec<f64>,
    qdd_block: Vec<f64>,
    qdd_all: Vec<f64>,
    displacement: Vec<f64>,
    acceleration: Vec<f64>,
    /// `[step][body]`, when the sweep keeps the car-body series.
    car_body: Vec<f64>,
}

impl<'a> VbiSweep<'a> {
    /// The irregularity profile of realisation `r`.
    fn profile(&self, r: usize) -> Result<&'a IrregularityProfile> {
        self.profiles.get(r).map(|p| &**p).ok_or_else(|| {
            Error::invalid(
                "run realisation",
                r,
                format!(
                    "the sweep has {} irregularity profiles",
                    self.profiles.len()
                ),
            )
        })
    }

    fn plan(&self, run: &RunSpec, train: usize) -> Result<PlannedRun<'a>> {
        check_run_spec(run, self.trains.len())?;
        if run.train != train {
            return Err(Error::invalid(
                "run train index",
                run.train,
                "the runs of a group must be of one train",
            ));
        }
        let profile = self.profile(run.realisation)?;
        let plan = plan_run(
            self.bridge,
            &self.trains[run.train],
            self.track,
            run.speed,
            self.outputs,
            profile,
            &self.opts,
        )?;
        Ok(PlannedRun {
            newmark: plan.newmark,
            geo: plan.geo,
            profile,
            n_steps: plan.n_steps,
            t_exit: plan.t_exit,
        })
    }

    fn operators_of(
        &self,
        train: usize,
        newmark: NewmarkConstants,
    ) -> Result<Arc<CoupledOperators>> {
        let mut slot = self.operators[train]
            .lock()
            .unwrap_or_else(|e| e.into_inner());
        if let Some(ops) = slot.as_ref() {
            return Ok(ops.clone());
        }
        let ops = Arc::new(CoupledOperators::new(
            &self.trains[train],
            self.bridge,
            newmark,
        )?);
        *slot = Some(ops.clone());
        Ok(ops)
    }

    /// The planned runs stepped together, reduced to their records; `None` if cancelled.
    fn run_lanes(
        &self,
        ops: &CoupledOperators,
        train: &VbiTrain,
        planned: &[(usize, PlannedRun<'a>)],
        cancel: &AtomicBool,
    ) -> Option<Vec<Result<RunRecord>>> {
        let lane_runs: Vec<LaneRun> = planned
            .iter()
            .map(|(_, p)| LaneRun {
                geo: p.geo,
                profile: p.profile,
            })
            .collect();
        let mut stepper = match LaneStepper::batch(ops, train, &lane_runs) {
            Ok(s) => s,
            Err(e) => {
                let message = e.to_string();
                return Some(
                    planned
                        .iter()
                        .map(|_| Err(Error::invalid("lane batch", planned.len(), message.clone())))
                        .collect(),
                );
            }
        };
        let (np, nm) = (self.outputs.len(), ops.n_m);
        let map = train.dof_map();
        let bodies = train.car_bodies();
        // Car-body heights as rows over q̈ in the stepper's coordinates and order (q̈ is at
        // hand every step), the rows simulate_vbi takes.
        let rank = &ops.vehicle.elimination_rank;
        let mut heights = nalgebra::DMatrix::zeros(bodies.len(), ops.n_v);
        for (row, &b) in bodies.iter().enumerate() {
            for (i, c) in ops.coordinates().bounce_expression(map, b) {
                heights[(row, rank[i] as usize)] += c;
            }
        }
        let (body_rows, no_offset) = (SparseRows::from_dense(&heights), vec![0.0; bodies.len()]);
        let mut body_acc = vec![ZERO; bodies.len()];
        let n_wheels = 2 * train.n_wheelsets();
        let static_loads: Vec<f64> = train
            .static_wheel_loads(self.opts.half_gauge)
            .into_iter()
            .flat_map(|(r, l)| [r, l])
            .collect();
        let mut peaks: Vec<LanePeaks> = planned
            .iter()
            .map(|(_, p)| LanePeaks {
                q_block: Vec::with_capacity(BLOCK_STEPS * nm),
                qdd_block: Vec::with_capacity(BLOCK_STEPS * nm),
                qdd_all: Vec::with_capacity(if self.lowpass.is_some() {
                    p.n_steps * nm
                } else {
                    0
                }),
                displacement: vec![0.0; np],
                acceleration: vec![0.0; np],
                car_body: Vec::with_capacity(if self.car_body_series {
                    p.n_steps * bodies.len()
                } else {
                    0
                }),
            })
            .collect();
        let mut scratch = self.projection.buffer();
        let mut forces: Vec<Lanes> = vec![ZERO; n_wheels];
        let mut body_max = vec![ZERO; bodies.len()];
        // Extreme wheel forces of each lane; ΔP/P̄ = (P̄ − P)/P̄ is monotone in P, so its peak
        // follows from them at the end (no division per wheel and step; the same value).
        let mut force_min = vec![[f64::INFINITY; LANES]; n_wheels];
        let mut force_max = vec![[f64::NEG_INFINITY; LANES]; n_wheels];
        let n_max = planned.iter().map(|(_, p)| p.n_steps).max().unwrap_or(0);
        for n in 0..n_max {
            if n > 0 {
                // A batch keeps its failures per lane (lane_error below) and returns Ok.
                let _ = stepper.advance();
            }
            if n % BLOCK_STEPS == 0 && cancel.load(Ordering::Relaxed) {
                return None;
            }
            stepper.wheel_forces(&mut forces);
            let (xi, _, ai) = stepper.modal_state();
            body_rows.mul_offset_runs(stepper.hinge_acceleration(), &no_offset, &mut body_acc);
            let mut live = [false; LANES];
            for (l, (_, plan)) in planned.iter().enumerate() {
                live[l] = n < plan.n_steps && stepper.lane_error(l).is_none();
            }
            // Car-body and wheel-unloading peaks of all lanes at once.
            for (m, a) in body_max.iter_mut().zip(&body_acc) {
                for l in 0..LANES {
                    let v = a[l].abs();
                    if live[l] && v > m[l] {
                        m[l] = v;
                    }
                }
                if self.car_body_series {
                    for (l, pk) in peaks.iter_mut().enumerate() {
                        if live[l] {
                            pk.car_body.push(a[l]);
                        }
                    }
                }
            }
            for ((lo, hi), f) in force_min.iter_mut().zip(&mut force_max).zip(&forces) {
                // Selects rather than f64::min/max (whose NaN rules keep them scalar): a NaN
                // force fails its lane anyway (check_finite).
                for l in 0..LANES {
                    lo[l] = if live[l] && f[l] < lo[l] { f[l] } else { lo[l] };
                    hi[l] = if live[l] && f[l] > hi[l] { f[l] } else { hi[l] };
                }
            }
            let mut ended = [false; LANES];
            for (l, ((_, plan), pk)) in planned.iter().zip(&mut peaks).enumerate() {
                if !live[l] {
                    continue;
                }
                pk.q_block.extend(xi.iter().map(|v| v[l]));
                pk.qdd_block.extend(ai.iter().map(|v| v[l]));
                if self.lowpass.is_some() {
                    pk.qdd_all.extend(ai.iter().map(|v| v[l]));
                }
                if pk.q_block.len() == BLOCK_STEPS * nm || n + 1 == plan.n_steps {
                    self.projection
                        .max_abs_into(&pk.q_block, &mut scratch, &mut pk.displacement);
                    if self.lowpass.is_none() {
                        self.projection.max_abs_into(
                            &pk.qdd_block,
                            &mut scratch,
                            &mut pk.acceleration,
                        );
                    }
                    pk.q_block.clear();
                    pk.qdd_block.clear();
                }
                ended[l] = n + 1 == plan.n_steps;
            }
            for (l, _) in ended.iter().enumerate().filter(|(_, &e)| e) {
                stepper.freeze(l);
            }
        }
        let mut records = Vec::with_capacity(planned.len());
        for (l, ((_, plan), mut pk)) in planned.iter().zip(peaks).enumerate() {
            if let Some(e) = stepper.lane_error(l) {
                records.push(Err(Error::invalid(
                    format!("VBI run at {:.3} m/s", plan.geo.speed),
                    "coupled step",
                    e.to_string(),
                )));
                continue;
            }
            if let Some(filter) = self.lowpass {
                if let Err(e) = filter.filtfilt_rows(&mut pk.qdd_all, nm) {
                    records.push(Err(e));
                    continue;
                }
                for block in pk.qdd_all.chunks(BLOCK_STEPS * nm) {
                    self.projection
                        .max_abs_into(block, &mut scratch, &mut pk.acceleration);
                }
            }
            records.push(Ok(RunRecord {
                max_acceleration: pk.acceleration,
                max_displacement: pk.displacement,
                n_steps: plan.n_steps,
                t_exit: plan.t_exit,
                vehicle: Some(VehiclePeaks {
                    max_car_body_acceleration: body_max.iter().map(|v| v[l]).collect(),
                    max_wheel_unloading: static_loads
                        .iter()
                        .zip(force_min.iter().zip(&force_max))
                        .map(|(p0, (lo, hi))| peak_unloading(*p0, lo[l], hi[l]))
                        .collect(),
                    min_wheel_force: force_min.iter().map(|lo| finite_or_nan(lo[l])).collect(),
                    car_body_acceleration: self.car_body_series.then_some(pk.car_body),
                }),
            }));
        }
        Some(records)
    }
}

/// An extreme that never saw a step (±∞) as NaN, as [`peak_unloading`] reports it.
fn finite_or_nan(v: f64) -> f64 {
    if v.is_finite() {
        v
    } else {
        f64::NAN
    }
}

/// The peak wheel unloading max_t (P̄ − P(t))/P̄ from the extreme forces of the run [N]: the
/// ratio falls as P rises when P̄ > 0, so the peak is at the smallest force (and at the largest
/// for P̄ < 0); NaN for P̄ = 0 or a run without steps.
fn peak_unloading(p_static: f64, force_min: f64, force_max: f64) -> f64 {
    let extreme = if p_static > 0.0 {
        force_min
    } else if p_static < 0.0 {
        force_max
    } else {
        return f64::NAN;
    };
    if extreme.is_finite() {
        (p_static - extreme) / p_static
    } else {
        f64::NAN
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::run_batch;
    use crate::vehicle::data_file::catalogue_train;
    use std::sync::Mutex;

    /// A 25 m simply supported span with three exact modes on one rail line used for both rails.
    fn span() -> (ModalBridge, OutputPoints) {
        let rail = crate::test_support::ss_span_rail("rail", 25.0, 1.5e4, 3, 51);
        let bridge =
            ModalBridge::new(vec![5.0, 20.0, 45.0], vec![0.01; 3], vec![rail.clone()]).unwrap();
        let outputs = OutputPoints::along_rail(&rail, &[6.25, 12.5]).unwrap();
        (bridge, outputs)
    }

    /// Largest relative difference of two peak lists.
    fn rel_diff(a: &[f64], b: &[f64]) -> f64 {
        assert_eq!(a.len(), b.len());
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs() / y.abs().max(1e-300))
            .fold(0.0, f64::max)
    }

    /// Each record of a sweep (runs stepped four at a time in lanes, of different lengths,
    /// smooth and irregular rails, one lane left empty) holds the peaks of the full VBI response
    /// of the same run computed alone, its smallest wheel forces and (asked for) its car-body
    /// acceleration history, bit for bit: a lane does exactly the single run's operations in
    /// the same order (one stepper for both, see `coupling::stepper`), the car bodies are the
    /// same rows over q̈, and the deck peaks are max |Ψ q| of the same q.
    #[test]
    fn records_equal_peaks_of_simulate_vbi() {
        let (bridge, outputs) = span();
        let train = Arc::new(VbiTrain::from_params(&catalogue_train("HSLM-A1").unwrap()).unwrap());
        let trains = vec![train.clone()];
        let rough = crate::irregularity::spectral_profile(
            &crate::irregularity::TrackSpectra::german_low(),
            &crate::irregularity::SpectralProfileOptions::new(-500.0, 600.0, 7),
        )
        .unwrap();
        let profiles = vec![Arc::new(IrregularityProfile::zero()), Arc::new(rough)];
        let track = Track::new(0, 0);
        let opts = VbiOptions::default();
        let kernel = VbiSweep::new(&bridge, &outputs, &trains, &profiles, track, &opts, None)
            .unwrap()
            .with_car_body_series(true);
        let runs: Vec<RunSpec> = [(250.0, 0), (324.0, 0), (180.0, 1), (300.0, 0), (290.0, 1)]
            .iter()
            .map(|&(v, realisation)| RunSpec {
                train: 0,
                speed: v / 3.6,
                realisation,
            })
            .collect();
        let got = Mutex::new(Vec::new());
        let cancel = AtomicBool::new(false);
        run_batch(&kernel, &runs, Some(2), &cancel, &|i, r| {
            got.lock().unwrap().push((i, r.unwrap()))
        })
        .unwrap();
        let got = got.into_inner().unwrap();
        assert_eq!(got.len(), runs.len());
        let mut worst = 0.0_f64;
        for (i, rec) in got {
            let r = simulate_vbi(
                &bridge,
                &train,
                track,
                runs[i].speed,
                &outputs,
                &profiles[runs[i].realisation],
                &opts,
            )
            .unwrap();
            assert_eq!(rec.n_steps, r.n_steps());
            let v = rec.vehicle.unwrap();
            let nw = 2 * r.n_wheelsets();
            let unloading: Vec<f64> = (0..nw)
                .map(|w| {
                    let p0 = r.static_wheel_loads[w];
                    (0..r.n_steps())
                        .map(|n| (p0 - r.wheel_forces[n * nw + w]) / p0)
                        .fold(f64::NEG_INFINITY, f64::max)
                })
                .collect();
            let min_force: Vec<f64> = (0..nw)
                .map(|w| {
                    (0..r.n_steps())
                        .map(|n| r.wheel_forces[n * nw + w])
                        .fold(f64::INFINITY, f64::min)
                })
                .collect();
            // The series, relative to each body's peak (its samples cross zero).
            let nb = r.car_body_labels.len();
            let series = v.car_body_acceleration.as_ref().expect("series asked for");
            assert_eq!(series.len(), r.car_body_acceleration.len());
            let body_peaks = Response::max_abs(&r.car_body_acceleration, nb);
            let series_diff = series
                .iter()
                .zip(&r.car_body_acceleration)
                .enumerate()
                .map(|(k, (a, b))| (a - b).abs() / body_peaks[k % nb])
                .fold(0.0, f64::max);
            let diffs = [
                rel_diff(
                    &rec.max_acceleration,
                    &Response::max_abs(&r.bridge.acceleration, 2),
                ),
                rel_diff(
                    &rec.max_displacement,
                    &Response::max_abs(&r.bridge.displacement, 2),
                ),
                rel_diff(
                    &v.max_car_body_acceleration,
                    &Response::max_abs(&r.car_body_acceleration, r.car_body_labels.len()),
                ),
                rel_diff(&v.max_wheel_unloading, &unloading),
                rel_diff(&v.min_wheel_force, &min_force),
                series_diff,
            ];
            worst = diffs.iter().fold(worst, |a, &b| a.max(b));
            assert_eq!(
                diffs, [0.0; 6],
                "run {i}: deck, car bodies, unloading, min force, series"
            );
            // On smooth rails the unloading stays well below the limits of seed 001 Eq. 17.
            if runs[i].realisation == 0 {
                assert!(v.max_wheel_unloading.iter().all(|&u| u < 0.6));
            }
        }
        eprintln!("lane records vs simulate_vbi: worst relative difference {worst:.2e}");
        // A run that cannot be done fails alone; the other runs of its group complete.
        let bad = RunSpec {
            train: 0,
            speed: 70.0,
            realisation: 2,
        };
        assert!(kernel.run(&bad, &cancel).is_err());
        let group = [runs[0], bad, runs[2]];
        let outcomes = kernel.run_group(&group, &cancel).unwrap();
        assert!(outcomes[0].is_ok() && outcomes[2].is_ok());
        let message = outcomes[1].as_ref().unwrap_err().to_string();
        assert!(message.contains("realisation"), "{message}");
        // Without the request a record keeps no series, in a group and alone; the peaks are
        // the same bits.
        let plain =
            VbiSweep::new(&bridge, &outputs, &trains, &profiles, track, &opts, None).unwrap();
        let lean = plain.run_group(&runs[..2], &cancel).unwrap();
        let full = kernel.run_group(&runs[..2], &cancel).unwrap();
        for (a, b) in lean.into_iter().zip(full) {
            let (a, b) = (a.unwrap(), b.unwrap());
            let (va, vb) = (a.vehicle.unwrap(), b.vehicle.unwrap());
            assert!(va.car_body_acceleration.is_none());
            assert_eq!(va.min_wheel_force, vb.min_wheel_force);
            assert_eq!(va.max_car_body_acceleration, vb.max_car_body_acceleration);
            assert_eq!(a.max_acceleration, b.max_acceleration);
        }
        let single = plain.run(&runs[0], &cancel).unwrap().unwrap();
        assert!(single.vehicle.unwrap().car_body_acceleration.is_none());
        let single = kernel.run(&runs[0], &cancel).unwrap().unwrap();
        let series = single.vehicle.unwrap().car_body_acceleration.unwrap();
        assert_eq!(series.len(), single.n_steps * train.car_bodies().len());
    }
}
