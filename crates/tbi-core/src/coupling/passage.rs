//! One passage of a multibody train over a modal bridge (the VBI model of seed 002).

use nalgebra::DMatrix;

use super::frequency_bound::CoupledFrequencyBound;
use super::newmark::NewmarkConstants;
use super::operators::CoupledOperators;
use super::sparse::SparseRows;
use super::stepper::{RunGeometry, VbiStepper};
use super::vbi_train::VbiTrain;
use crate::error::{Error, Result};
use crate::integrate::stability::NewmarkStability;
use crate::integrate::{Method, ModalHistory};
use crate::irregularity::IrregularityProfile;
use crate::modal::{ModalBridge, OutputPoints};
use crate::passage::{passage_steps, recover, PassageOptions, Response, Track};
use crate::rules::{check_run, recommended_dt, Warning};

/// Half the distance between the wheel–rail contact points of standard gauge, b₁ \[m\]
/// (DESIGN.md; seed 002 Table 4).
pub const STANDARD_HALF_GAUGE: f64 = 0.7175;

/// How the wheels follow the deflected rail (docs/vbi-coupling.md §2).
///
/// A wheel at x(t) on the rail w_c = Φ(x) ξ + r(x) moves with
/// ẇ_c = Φ ξ̇ + v Φ′ ξ + v r′ and ẅ_c = Φ ξ̈ + 2 v Φ′ ξ̇ + (v² Φ″ + v̇ Φ′) ξ + v² r″.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ContactKinematics {
    /// All the terms above (v̇ = 0: the passage runs at constant speed). The convective
    /// bridge terms v Φ′ ξ and 2 v Φ′ ξ̇ + v² Φ″ ξ enter each step from the Newmark predictor
    /// of the modal state (docs/vbi-coupling.md §2, "Exact contact kinematics").
    #[default]
    Exact,
    /// Seed 002 Eq. 6: ẋ_w = Φ ξ̇ + v r′, ẍ_w = Φ ξ̈ + v² r″ (the change of the mode shapes
    /// under a moving wheel, Φ̇, neglected).
    Seed002,
}

impl ContactKinematics {
    /// The names accepted by [`ContactKinematics::from_name`], default first.
    pub const NAMES: [&'static str; 2] = ["exact", "seed002"];

    /// `"exact"` or `"seed002"`.
    ///
    /// # Errors
    /// `InvalidParameter` naming the accepted values for any other name.
    pub fn from_name(name: &str) -> Result<Self> {
        match name {
            "exact" => Ok(Self::Exact),
            "seed002" => Ok(Self::Seed002),
            other => Err(Error::invalid(
                "kinematics",
                format!("{other:?}"),
                "must be \"exact\" or \"seed002\"",
            )),
        }
    }

    /// The name [`ContactKinematics::from_name`] reads.
    pub fn name(self) -> &'static str {
        match self {
            Self::Exact => "exact",
            Self::Seed002 => "seed002",
        }
    }
}

/// Options of one VBI passage. `Default`: dt = 1 ms, average acceleration (γ = 1/2,
/// β = 1/4), 1 s tail, first axle at the start of the track, standard gauge, exact contact
/// kinematics; neither the vehicle DOF histories nor the modal coordinates are kept
/// (car-body accelerations and wheel forces always are).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct VbiOptions {
    /// Time step \[s\].
    pub dt: f64,
    /// Newmark γ ≥ 1/2 and β > 0: β ≥ (γ + 1/2)²/4 is unconditionally stable; a smaller β
    /// (Fox–Goodwin 1/12: fourth-order phase) needs a step within the stability limit of
    /// the coupled system (crate::coupling::frequency_bound), checked by [`simulate_vbi`].
    pub gamma: f64,
    pub beta: f64,
    /// Free vibration after the last axle has left the bridge \[s\].
    pub tail_s: f64,
    /// Position of the first axle at t = 0 \[m\]; `None` = the start of the track. A value
    /// before the bridge gives an approach on rigid track (seed 002 models 15 m of track on
    /// either side), where the vehicle settles on the irregularity before the bridge.
    pub x_start: Option<f64>,
    /// Half the distance between the contact points of the two rails, l_v/2 \[m\].
    pub half_gauge: f64,
    /// Keep the modal coordinates ξ, ξ̇, ξ̈ in the response.
    pub record_modal: bool,
    /// Keep x_v, ẋ_v, ẍ_v of every vehicle DOF (n_steps × n_v each; 14 MB for HSLM-A10
    /// over 6.6 s at 1 ms).
    pub record_vehicle: bool,
    /// The wheel–rail kinematics ([`ContactKinematics::Exact`] by default).
    pub kinematics: ContactKinematics,
}

impl Default for VbiOptions {
    fn default() -> Self {
        VbiOptions {
            dt: 1e-3,
            gamma: 0.5,
            beta: 0.25,
            tail_s: 1.0,
            x_start: None,
            half_gauge: STANDARD_HALF_GAUGE,
            record_modal: false,
            record_vehicle: false,
            kinematics: ContactKinematics::Exact,
        }
    }
}

// Builders: `VbiOptions::default().with_dt(5e-4)…`.
with_setters!(VbiOptions {
    /// Sets `dt` (time step in s).
    with_dt => dt: f64,
    /// Sets `gamma` (Newmark γ).
    with_gamma => gamma: f64,
    /// Sets `beta` (Newmark β).
    with_beta => beta: f64,
    /// Sets `tail_s` (free vibration after the train in s).
    with_tail_s => tail_s: f64,
    /// Sets `x_start` (first axle at t = 0, in m).
    with_x_start => x_start: Option<f64>,
    /// Sets `half_gauge` (l_v/2 in m).
    with_half_gauge => half_gauge: f64,
    /// Sets `record_modal` (keep ξ, ξ̇, ξ̈).
    with_record_modal => record_modal: bool,
    /// Sets `record_vehicle` (keep x_v, ẋ_v, ẍ_v).
    with_record_vehicle => record_vehicle: bool,
    /// Sets `kinematics` (the wheel–rail contact kinematics).
    with_kinematics => kinematics: ContactKinematics,
});

/// Vehicle DOF histories, `[step][dof]` row-major over x_v.
#[non_exhaustive]
#[derive(Debug, Clone, Default)]
pub struct VehicleHistory {
    pub n_dofs: usize,
    /// x_v [m, rad].
    pub displacement: Vec<f64>,
    /// ẋ_v [m/s, rad/s].
    pub velocity: Vec<f64>,
    /// ẍ_v [m/s², rad/s²].
    pub acceleration: Vec<f64>,
}

/// The response of one VBI passage.
#[non_exhaustive]
#[derive(Debug, Clone)]
pub struct VbiResponse {
    /// Bridge response at the output points (same layout as the TLM [`Response`]).
    pub bridge: Response,
    /// Vehicle DOF histories, when asked for.
    pub vehicle: Option<VehicleHistory>,
    /// Labels of the car bodies (e.g. `P1.body`, `A3.body`), front to rear.
    pub car_body_labels: Vec<String>,
    /// Vertical acceleration of each car body's reference point (midpoint between its
    /// bogies) [m/s²], `[step][car body]`; hinged bodies by seed 002 Eq. 14.
    pub car_body_acceleration: Vec<f64>,
    /// Labels of the wheelsets, front to rear.
    pub wheelset_labels: Vec<String>,
    /// Wheel–rail contact forces \[N\], `[step][wheelset][side]`, side 0 = right rail (r₁,
    /// y = −l_v/2), side 1 = left rail (r₂); positive = the rail pushes the wheel up.
    pub wheel_forces: Vec<f64>,
    /// Static wheel loads P̄ on rigid, level rails \[N\], `[wheelset][side]` as above.
    pub static_wheel_loads: Vec<f64>,
    /// Seed of the irregularity profile, for spectral profiles.
    pub irregularity_seed: Option<u64>,
}

impl VbiResponse {
    pub fn n_steps(&self) -> usize {
        self.bridge.n_steps
    }

    pub fn n_wheelsets(&self) -> usize {
        self.wheelset_labels.len()
    }
}

/// Simulates one passage of the multibody `train` at constant `speed` [m/s] over `bridge`,
/// coupled through wheel–rail contact on the rails of `track` (seed 002 Eqs. 6–13), with the
/// irregularity `profile` (use [`IrregularityProfile::zero`] for smooth rails). The track's
/// `left_share` is a moving-load setting and is not used.
///
/// # Errors
/// `InvalidParameter` for a bad speed, step, tail, track, output set or Newmark pair, or an
/// irregularity profile that does not cover every wheelset position of the run;
/// `NonFinite` if the integration diverges.
pub fn simulate_vbi(
    bridge: &ModalBridge,
    train: &VbiTrain,
    track: Track,
    speed: f64,
    outputs: &OutputPoints,
    profile: &IrregularityProfile,
    opts: &VbiOptions,
) -> Result<VbiResponse> {
    simulate_with(
        bridge,
        train,
        track,
        speed,
        outputs,
        profile,
        opts,
        |newmark| CoupledOperators::new(train, bridge, newmark),
    )
}

/// [`simulate_vbi`] stepping the vehicle in the coordinates `coords` (the identity gives the
/// seed's DOFs: the reference of the hinge-coordinate tests), its blocks built afresh.
#[cfg(test)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn simulate_vbi_in(
    bridge: &ModalBridge,
    train: &VbiTrain,
    track: Track,
    speed: f64,
    outputs: &OutputPoints,
    profile: &IrregularityProfile,
    opts: &VbiOptions,
    coords: super::hinge_coordinates::HingeCoordinates,
) -> Result<VbiResponse> {
    simulate_with(
        bridge,
        train,
        track,
        speed,
        outputs,
        profile,
        opts,
        |newmark| CoupledOperators::in_coordinates(train, bridge, newmark, coords),
    )
}

/// One passage with the operators `operators(newmark)` for the run's step constants.
#[allow(clippy::too_many_arguments)]
fn simulate_with(
    bridge: &ModalBridge,
    train: &VbiTrain,
    track: Track,
    speed: f64,
    outputs: &OutputPoints,
    profile: &IrregularityProfile,
    opts: &VbiOptions,
    operators: impl FnOnce(NewmarkConstants) -> Result<CoupledOperators>,
) -> Result<VbiResponse> {
    let plan = plan_run(bridge, train, track, speed, outputs, profile, opts)?;
    let ops = operators(plan.newmark)?;
    let (geo, n_steps, t_exit, popts) = (plan.geo, plan.n_steps, plan.t_exit, plan.popts);
    let mut stepper = VbiStepper::new(&ops, train, geo, profile)?;

    let (n_v, n_m, n_ws) = (ops.n_v, ops.n_m, train.n_wheelsets());
    let bodies = train.car_bodies();
    let map = train.dof_map();
    // Car-body heights as rows over q̈ in the stepper's coordinates and order (q̈, not x_v,
    // is at hand every step): one sparse product a step.
    let rank = &ops.vehicle.elimination_rank;
    let mut heights = DMatrix::zeros(bodies.len(), n_v);
    for (row, &b) in bodies.iter().enumerate() {
        for (i, c) in ops.coordinates().bounce_expression(map, b) {
            heights[(row, rank[i] as usize)] += c;
        }
    }
    let (body_rows, no_offset) = (SparseRows::from_dense(&heights), vec![0.0; bodies.len()]);
    let mut modal = ModalHistory {
        n_steps,
        n_modes: n_m,
        q: Vec::with_capacity(n_steps * n_m),
        qd: Vec::with_capacity(n_steps * n_m),
        qdd: Vec::with_capacity(n_steps * n_m),
    };
    let mut vehicle = opts.record_vehicle.then(|| VehicleHistory {
        n_dofs: n_v,
        displacement: Vec::with_capacity(n_steps * n_v),
        velocity: Vec::with_capacity(n_steps * n_v),
        acceleration: Vec::with_capacity(n_steps * n_v),
    });
    let mut car_body_acceleration = Vec::with_capacity(n_steps * bodies.len());
    let mut wheel_forces = vec![0.0; n_steps * 2 * n_ws];

    for n in 0..n_steps {
        if n > 0 {
            stepper.advance()?;
        }
        let (xi, vi, ai) = stepper.modal_state();
        modal.q.extend_from_slice(xi);
        modal.qd.extend_from_slice(vi);
        modal.qdd.extend_from_slice(ai);
        if let Some(h) = vehicle.as_mut() {
            let (xv, vv, av) = stepper.vehicle_state();
            h.displacement.extend_from_slice(xv);
            h.velocity.extend_from_slice(vv);
            h.acceleration.extend_from_slice(av);
        }
        let av = stepper.hinge_acceleration();
        let start = car_body_acceleration.len();
        car_body_acceleration.resize(start + bodies.len(), 0.0);
        body_rows.mul_offset(av, &no_offset, &mut car_body_acceleration[start..]);
        stepper.wheel_forces(&mut wheel_forces[n * 2 * n_ws..(n + 1) * 2 * n_ws]);
    }

    let mut warnings = check_run(bridge.frequencies_hz(), opts.dt);
    warnings.extend(vehicle_step_warning(train, opts.dt));
    let static_wheel_loads = train
        .static_wheel_loads(opts.half_gauge)
        .into_iter()
        .flat_map(|(r, l)| [r, l])
        .collect();
    Ok(VbiResponse {
        bridge: recover(modal, outputs, &popts, t_exit, warnings),
        vehicle,
        car_body_labels: bodies
            .iter()
            .map(|&b| map.bodies[b].label.clone())
            .collect(),
        car_body_acceleration,
        wheelset_labels: map
            .wheelsets
            .iter()
            .map(|w| map.bodies[w.body].label.clone())
            .collect(),
        wheel_forces,
        static_wheel_loads,
        irregularity_seed: profile.seed(),
    })
}

/// The step constants; a conditionally stable (γ, β) (β = 1/12 …) only for a step within the
/// limit of the coupled system's frequency bound ([`CoupledFrequencyBound`]).
fn newmark_constants(
    bridge: &ModalBridge,
    train: &VbiTrain,
    track: Track,
    opts: &VbiOptions,
) -> Result<NewmarkConstants> {
    let (h, gamma, beta) = (opts.dt, opts.gamma, opts.beta);
    if NewmarkStability::of(gamma, beta)? == NewmarkStability::Unconditional {
        return NewmarkConstants::new(h, gamma, beta);
    }
    let bound = CoupledFrequencyBound::new(train, bridge, track, opts.half_gauge)?;
    NewmarkConstants::for_system(h, gamma, beta, bound.omega_max, &bound.describe())
}

/// A checked run: its step constants, geometry and length.
pub(crate) struct RunPlan<'a> {
    pub newmark: NewmarkConstants,
    pub geo: RunGeometry<'a>,
    pub n_steps: usize,
    pub t_exit: f64,
    pub popts: PassageOptions,
}

/// Checks the inputs of one run (speed, step, tail, track, outputs, Newmark pair, half gauge,
/// irregularity coverage) and lays out where the train runs.
pub(crate) fn plan_run<'a>(
    bridge: &'a ModalBridge,
    train: &VbiTrain,
    track: Track,
    speed: f64,
    outputs: &OutputPoints,
    profile: &IrregularityProfile,
    opts: &VbiOptions,
) -> Result<RunPlan<'a>> {
    let popts = PassageOptions {
        dt: opts.dt,
        method: Method::Newmark {
            gamma: opts.gamma,
            beta: opts.beta,
        },
        tail_s: opts.tail_s,
        record_modal: opts.record_modal,
        x_start: opts.x_start,
    };
    crate::passage::validate(bridge, track, speed, outputs, &popts)?;
    if !(opts.half_gauge.is_finite() && opts.half_gauge > 0.0) {
        return Err(Error::invalid(
            "half_gauge",
            opts.half_gauge,
            "must be finite and positive [m]",
        ));
    }
    let newmark = newmark_constants(bridge, train, track, opts)?;
    let (xa, xb) = track.extent(bridge);
    let x0 = opts.x_start.unwrap_or(xa);
    let axles = train.axle_train()?;
    let (n_steps, t_exit) = passage_steps(&axles, x0, xb, speed, &popts);
    let distances = train.axle_distances_from_front();
    let front0 = x0 + distances[0];
    check_profile_range(
        profile,
        x0 - axles.length(),
        x0 + speed * (n_steps - 1) as f64 * opts.dt,
    )?;

    let rails = bridge.rails();
    let geo = RunGeometry {
        right: &rails[track.right],
        left: &rails[track.left],
        extent: (xa, xb),
        front_at_start: front0,
        speed,
        half_gauge: opts.half_gauge,
        kinematics: opts.kinematics,
    };
    Ok(RunPlan {
        newmark,
        geo,
        n_steps,
        t_exit,
        popts,
    })
}

/// The profile must cover every wheelset position of the run, [x_first, x_last] [m].
fn check_profile_range(profile: &IrregularityProfile, x_first: f64, x_last: f64) -> Result<()> {
    let (a, b) = profile.x_range();
    if a <= x_first && x_last <= b {
        return Ok(());
    }
    Err(Error::invalid(
        "irregularity profile",
        format!("[{a}, {b}] m"),
        format!(
            "must cover every wheelset position of the run, [{x_first:.3}, {x_last:.3}] m \
             (last axle at t = 0 to first axle at the end)"
        ),
    ))
}

/// Warns when dt resolves the vehicle's highest natural frequency on rigid track with fewer
/// than the steps per period the bridge modes get.
fn vehicle_step_warning(train: &VbiTrain, dt: f64) -> Option<Warning> {
    let f = train.max_frequency_hz();
    let dt_max = recommended_dt(f);
    (dt > dt_max * (1.0 + 1e-9)).then(|| Warning {
        code: "dt-too-large-for-vehicle",
        message: format!(
            "dt = {:.3} ms resolves the vehicle's highest natural frequency on rigid track ({f:.2} Hz) with {:.1} steps per period; use dt <= {:.3} ms",
            dt * 1e3,
            1.0 / (dt * f),
            dt_max * 1e3
        ),
    })
}
