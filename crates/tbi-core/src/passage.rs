//! One train passage with moving axle loads (the TLM model) over a modal bridge.
//!
//! Axle k is at x_k(t) = x₀ + v t − a_k (a_k its distance behind the first axle) and pushes
//! each rail of the track down with its share of the axle load. The modal force is
//! f_j(t) = −Σ_k P_k [s ψ_j^left(x_k) + (1 − s) ψ_j^right(x_k)], with s the left-rail share.

use nalgebra::DMatrix;

use crate::error::{Error, Result};
use crate::integrate::stability::check_step;
use crate::integrate::{integrate_modal, Method, ModalHistory};
use crate::modal::{ModalBridge, OutputPoints};
use crate::rules::{check_run, Warning};
use crate::train::AxleTrain;

/// The two rails a train runs on, by index in [`ModalBridge::rails`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Track {
    pub left: usize,
    pub right: usize,
    /// Fraction of each axle load carried by the left rail (0.5 = shared equally).
    pub left_share: f64,
}

impl Track {
    /// A track whose two rails are the given rail lines, loads shared equally.
    pub fn new(left: usize, right: usize) -> Self {
        Track {
            left,
            right,
            left_share: 0.5,
        }
    }

    fn validate(&self, bridge: &ModalBridge) -> Result<()> {
        let n = bridge.rails().len();
        for (name, i) in [
            ("track left rail", self.left),
            ("track right rail", self.right),
        ] {
            if i >= n {
                return Err(Error::invalid(
                    name,
                    i,
                    format!("the bridge has {n} rail lines"),
                ));
            }
        }
        if !(0.0..=1.0).contains(&self.left_share) {
            return Err(Error::invalid(
                "track left_share",
                self.left_share,
                "must be in [0, 1]",
            ));
        }
        Ok(())
    }

    /// Start and end of the loaded length [m]: the span of both rails.
    pub fn extent(&self, bridge: &ModalBridge) -> (f64, f64) {
        let (l, r) = (&bridge.rails()[self.left], &bridge.rails()[self.right]);
        (l.x_start().min(r.x_start()), l.x_end().max(r.x_end()))
    }
}

/// Options of one passage. `Default` gives dt = 1 ms, average-acceleration Newmark, 1 s of
/// free vibration after the last axle leaves, the first axle at the start of the rails at t = 0.
#[derive(Debug, Clone, PartialEq)]
pub struct PassageOptions {
    /// Time step [s].
    pub dt: f64,
    pub method: Method,
    /// Free vibration after the last axle has left the bridge [s].
    pub tail_s: f64,
    /// Keep the modal coordinates in the response.
    pub record_modal: bool,
    /// Position of the first axle at t = 0 [m]; `None` = the start of the track.
    pub x_start: Option<f64>,
}

impl Default for PassageOptions {
    fn default() -> Self {
        PassageOptions {
            dt: 1e-3,
            method: Method::default(),
            tail_s: 1.0,
            record_modal: false,
            x_start: None,
        }
    }
}

/// The response of one passage at the output points, `[step][point]` row-major, t_n = n·dt.
#[derive(Debug, Clone)]
pub struct Response {
    pub dt: f64,
    pub n_steps: usize,
    pub labels: Vec<String>,
    /// Vertical displacement [m] (+z up; negative under the train's weight).
    pub displacement: Vec<f64>,
    /// Vertical velocity [m/s].
    pub velocity: Vec<f64>,
    /// Vertical acceleration [m/s²].
    pub acceleration: Vec<f64>,
    /// Modal coordinates, when asked for.
    pub modal: Option<ModalHistory>,
    /// Time the last axle leaves the track extent [s].
    pub t_exit: f64,
    pub warnings: Vec<Warning>,
}

impl Response {
    pub fn n_points(&self) -> usize {
        self.labels.len()
    }

    /// Maximum |value| per output point of a `[step][point]` series.
    pub fn max_abs(series: &[f64], n_points: usize) -> Vec<f64> {
        let mut out = vec![0.0_f64; n_points];
        for row in series.chunks_exact(n_points) {
            for (o, v) in out.iter_mut().zip(row) {
                *o = o.max(v.abs());
            }
        }
        out
    }
}

/// Number of steps for a passage: first axle at `x0` at t = 0 until the last axle passes `x1`,
/// plus the free-vibration tail (t_end = (x1 − x0 + L_train)/v + tail, n = ⌊t_end/dt⌋ + 1).
pub fn passage_steps(
    train: &AxleTrain,
    x0: f64,
    x1: f64,
    speed: f64,
    opts: &PassageOptions,
) -> (usize, f64) {
    let t_exit = (x1 - x0 + train.length()) / speed;
    let n = ((t_exit + opts.tail_s) / opts.dt + 1e-9).floor() as usize + 1;
    (n, t_exit)
}

/// Modal forces `[step][mode]` of a train of moving axle loads on a track.
pub fn moving_load_forces(
    bridge: &ModalBridge,
    train: &AxleTrain,
    track: Track,
    speed: f64,
    x0: f64,
    dt: f64,
    n_steps: usize,
) -> Vec<f64> {
    let nm = bridge.n_modes();
    let (left, right) = (&bridge.rails()[track.left], &bridge.rails()[track.right]);
    let (xa, xb) = track.extent(bridge);
    let (s_left, s_right) = (track.left_share, 1.0 - track.left_share);
    let positions = train.positions();
    let loads = train.loads();
    let mut forces = vec![0.0; n_steps * nm];
    for n in 0..n_steps {
        let front = x0 + speed * (n as f64 * dt);
        // Axles with xa <= front - a_k <= xb, i.e. a_k in [front - xb, front - xa].
        let first = positions.partition_point(|&a| a < front - xb);
        let last = positions.partition_point(|&a| a <= front - xa);
        let row = &mut forces[n * nm..(n + 1) * nm];
        for k in first..last {
            let x = front - positions[k];
            left.accumulate(x, -loads[k] * s_left, row);
            right.accumulate(x, -loads[k] * s_right, row);
        }
    }
    forces
}

/// Simulates one passage of `train` at `speed` [m/s] with moving axle loads.
pub fn simulate_moving_loads(
    bridge: &ModalBridge,
    train: &AxleTrain,
    track: Track,
    speed: f64,
    outputs: &OutputPoints,
    opts: &PassageOptions,
) -> Result<Response> {
    validate(bridge, track, speed, outputs, opts)?;
    let (xa, xb) = track.extent(bridge);
    let x0 = opts.x_start.unwrap_or(xa);
    let (n_steps, t_exit) = passage_steps(train, x0, xb, speed, opts);
    let forces = moving_load_forces(bridge, train, track, speed, x0, opts.dt, n_steps);
    let modal = integrate_modal(
        &forces,
        bridge.n_modes(),
        &bridge.omegas(),
        bridge.damping(),
        opts.dt,
        opts.method,
    )?;
    Ok(recover(
        modal,
        outputs,
        opts,
        t_exit,
        check_run(bridge.frequencies_hz(), opts.dt),
    ))
}

/// The moving-load modal equations are uncoupled: Newmark with (γ, β) is stable when the
/// highest bridge mode is, so a conditionally stable pair (β = 1/12 …) is checked against
/// ω_max (crate::integrate::stability).
pub(crate) fn check_newmark_step(
    bridge: &ModalBridge,
    gamma: f64,
    beta: f64,
    dt: f64,
) -> Result<()> {
    let f_max = bridge
        .frequencies_hz()
        .iter()
        .fold(0.0_f64, |a, &f| a.max(f));
    check_step(
        gamma,
        beta,
        dt,
        2.0 * std::f64::consts::PI * f_max,
        &format!("the highest bridge mode ({f_max:.2} Hz)"),
    )
}

pub(crate) fn validate(
    bridge: &ModalBridge,
    track: Track,
    speed: f64,
    outputs: &OutputPoints,
    opts: &PassageOptions,
) -> Result<()> {
    track.validate(bridge)?;
    if !(speed.is_finite() && speed > 0.0) {
        return Err(Error::invalid(
            "speed",
            speed,
            "must be finite and positive [m/s]",
        ));
    }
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
    crate::limits::check_run(&crate::limits::RunExtent {
        speed,
        dt: opts.dt,
        tail_s: opts.tail_s,
        loaded_length: track.extent(bridge).1 - track.extent(bridge).0,
        n_modes: bridge.n_modes(),
        stored_per_step: 4 * bridge.n_modes() + 3 * outputs.len(),
    })?;
    if let Method::Newmark { gamma, beta } = opts.method {
        check_newmark_step(bridge, gamma, beta, opts.dt)?;
    }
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
    Ok(())
}

/// Response at the output points from the modal history: Y = Q Ψᵀ for q, q̇, q̈.
pub(crate) fn recover(
    modal: ModalHistory,
    outputs: &OutputPoints,
    opts: &PassageOptions,
    t_exit: f64,
    warnings: Vec<Warning>,
) -> Response {
    let (nt, nm, np) = (modal.n_steps, modal.n_modes, outputs.len());
    // Column-major: Ψ is np × nm, Q is nm × nt, so Y = Ψ Q (np × nt) is [step][point] row-major.
    // The product goes through nalgebra's GEMM (matrixmultiply), vectorised and blocked.
    let psi = DMatrix::from_row_slice(np, nm, outputs.shapes());
    let project = |series: &[f64]| -> Vec<f64> {
        if np == 0 {
            return Vec::new();
        }
        let q = DMatrix::from_column_slice(nm, nt, series);
        (&psi * &q).data.into()
    };
    Response {
        dt: opts.dt,
        n_steps: nt,
        labels: outputs.labels().to_vec(),
        displacement: project(&modal.q),
        velocity: project(&modal.qd),
        acceleration: project(&modal.qdd),
        modal: opts.record_modal.then_some(modal),
        t_exit,
        warnings,
    }
}
