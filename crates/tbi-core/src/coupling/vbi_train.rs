//! A multibody train ready for coupling: its matrices (seed 002 Eq. 5), DOF map and static
//! state on rigid, level rails.

use std::sync::{Arc, Mutex};

use nalgebra::DMatrix;

use super::hinge_coordinates::HingeCoordinates;
use super::newmark::NewmarkConstants;
use super::vehicle_operators::VehicleOperators;
use crate::train::AxleTrain;
use crate::vehicle::{
    build_dof_map, closed_form_matrices, static_equilibrium_on_rigid_rails, BodyInfo, BodyKind,
    DofInfo, DofKind, DofMap, StaticEquilibrium, TrainParams, VehicleError, VehicleInfo,
    VehicleKind, VehicleMatrices, WheelsetInfo,
};

/// Relative asymmetry tolerated in the symmetric blocks (they are exact formulas; anything
/// larger is an input error, not round-off).
const SYMMETRY_TOLERANCE: f64 = 1e-9;

/// A train of rigid bodies on spring–dashpot units, as the coupled integrator uses it.
///
/// Built from catalogue parameters ([`VbiTrain::from_params`]) or from any matrices with a
/// DOF map that says where the wheelsets are ([`VbiTrain::new`], e.g. a single sprung mass
/// for validation). Immutable and `Send + Sync`: one train serves many runs.
#[derive(Debug)]
pub struct VbiTrain {
    name: String,
    matrices: VehicleMatrices,
    map: DofMap,
    rest: StaticEquilibrium,
    max_frequency_hz: f64,
    /// The vehicle blocks built so far, most recent last (at most
    /// [`VbiTrain::OPERATOR_CACHE`] step constants).
    operators: Mutex<Vec<Arc<VehicleOperators>>>,
}

impl Clone for VbiTrain {
    fn clone(&self) -> Self {
        VbiTrain {
            name: self.name.clone(),
            matrices: self.matrices.clone(),
            map: self.map.clone(),
            rest: self.rest.clone(),
            max_frequency_hz: self.max_frequency_hz,
            // The blocks are the train's (immutable): a clone may share them.
            operators: Mutex::new(self.cached_operators().clone()),
        }
    }
}

impl VbiTrain {
    /// The closed-form model of seed 002 Appendix 2 for `params`.
    ///
    /// # Errors
    /// Any [`VehicleError`] of the parameters or the model.
    pub fn from_params(params: &TrainParams) -> Result<Self, VehicleError> {
        let map = build_dof_map(params)?;
        let matrices = closed_form_matrices(params)?;
        Self::new(params.name(), matrices, map)
    }

    /// A train from its matrices and DOF map.
    ///
    /// Requirements (checked): block sizes agree with `map`; M, C, K blocks are finite and
    /// symmetric; `M_v` and `M_w` are positive definite (every DOF has inertia, which makes the
    /// coupled Newmark matrix positive definite); `K_v` is positive definite (the train stands
    /// on its wheelsets); every wheelset names two distinct `x_w` DOFs and wheelsets are listed
    /// front to rear (non-decreasing `distance_from_front`).
    ///
    /// # Errors
    /// [`VehicleError::InvalidModel`] or [`VehicleError::NotPositiveDefinite`] saying which.
    pub fn new(
        name: impl Into<String>,
        matrices: VehicleMatrices,
        map: DofMap,
    ) -> Result<Self, VehicleError> {
        let name = name.into();
        let bad = |reason: String| VehicleError::InvalidModel {
            reason: format!("train `{name}`: {reason}"),
        };
        let (nv, nw) = (matrices.n_vehicle_dofs(), matrices.n_wheelset_dofs());
        if nv != map.n_vehicle_dofs || nw != map.n_wheelset_dofs {
            return Err(bad(format!(
                "matrices have {nv}+{nw} DOFs, the DOF map {}+{}",
                map.n_vehicle_dofs, map.n_wheelset_dofs
            )));
        }
        if map.wheelsets.is_empty() {
            return Err(bad("a train needs at least one wheelset".into()));
        }
        let shapes = [
            ("M_v", &matrices.mass_v, (nv, nv)),
            ("C_v", &matrices.damping_v, (nv, nv)),
            ("K_v", &matrices.stiffness_v, (nv, nv)),
            ("C_vw", &matrices.damping_vw, (nv, nw)),
            ("K_vw", &matrices.stiffness_vw, (nv, nw)),
            ("M_w", &matrices.mass_w, (nw, nw)),
            ("C_w", &matrices.damping_w, (nw, nw)),
            ("K_w", &matrices.stiffness_w, (nw, nw)),
        ];
        for (label, m, shape) in shapes {
            if m.shape() != shape {
                return Err(bad(format!(
                    "{label} is {:?}, expected {shape:?}",
                    m.shape()
                )));
            }
            if let Some(v) = m.iter().find(|v| !v.is_finite()) {
                return Err(bad(format!("{label} has a non-finite entry {v}")));
            }
            if shape.0 == shape.1 && asymmetry(m) > SYMMETRY_TOLERANCE {
                return Err(bad(format!(
                    "{label} is not symmetric (relative asymmetry {:.1e})",
                    asymmetry(m)
                )));
            }
        }
        if matrices.gravity_v.len() != nv || matrices.gravity_w.len() != nw {
            return Err(bad("gravity vectors do not match the DOF counts".into()));
        }
        if matrices
            .gravity_v
            .iter()
            .chain(matrices.gravity_w.iter())
            .any(|v| !v.is_finite())
        {
            return Err(bad("gravity vectors must be finite".into()));
        }
        let mut seen = vec![false; nw];
        let mut previous = f64::NEG_INFINITY;
        for (k, w) in map.wheelsets.iter().enumerate() {
            for d in [w.bounce_dof, w.roll_dof] {
                if d >= nw || seen[d] {
                    return Err(bad(format!(
                        "wheelset {k}: x_w index {d} is out of range or used twice"
                    )));
                }
                seen[d] = true;
            }
            if !(w.distance_from_front.is_finite() && w.distance_from_front >= previous) {
                return Err(bad(format!(
                    "wheelset {k}: distance_from_front = {} m; wheelsets must be listed front to rear",
                    w.distance_from_front
                )));
            }
            previous = w.distance_from_front;
        }
        if seen.iter().any(|s| !s) {
            return Err(bad("every x_w DOF must belong to a wheelset".into()));
        }
        for (label, m) in [("M_v", &matrices.mass_v), ("M_w", &matrices.mass_w)] {
            if m.clone().cholesky().is_none() {
                return Err(VehicleError::NotPositiveDefinite { matrix: label });
            }
        }
        let rest = static_equilibrium_on_rigid_rails(&matrices, &map)?;
        let max_frequency_hz = highest_frequency_on_rigid_track(&matrices)?;
        Ok(VbiTrain {
            name,
            matrices,
            map,
            rest,
            max_frequency_hz,
            operators: Mutex::new(Vec::new()),
        })
    }

    /// A train from its matrices alone, with a plain DOF map: every x_v DOF is its own
    /// body (a bounce DOF labelled by `labels[i]`), `car_bodies` lists the x_v DOFs whose
    /// accelerations are reported as car-body accelerations, and wheelset k has the x_w DOFs
    /// 2k (z) and 2k + 1 (θx) at `axle_distances[k]` behind the front (non-decreasing).
    /// For validation models (a sprung mass, a quarter car) and user-built vehicles.
    ///
    /// # Errors
    /// [`VehicleError::InvalidModel`] for inconsistent sizes, labels or indices; any error of
    /// [`VbiTrain::new`].
    pub fn from_matrices(
        name: impl Into<String>,
        matrices: VehicleMatrices,
        axle_distances: &[f64],
        labels: Vec<String>,
        car_bodies: &[usize],
    ) -> Result<Self, VehicleError> {
        let name = name.into();
        let (nv, nw) = (matrices.n_vehicle_dofs(), matrices.n_wheelset_dofs());
        let bad = |reason: String| VehicleError::InvalidModel {
            reason: format!("train `{name}`: {reason}"),
        };
        if labels.len() != nv {
            return Err(bad(format!(
                "{} labels for {nv} vehicle DOFs",
                labels.len()
            )));
        }
        if nw != 2 * axle_distances.len() {
            return Err(bad(format!(
                "{nw} wheelset DOFs for {} axles (2 per wheelset: z, θx)",
                axle_distances.len()
            )));
        }
        if let Some(&c) = car_bodies.iter().find(|&&c| c >= nv) {
            return Err(bad(format!(
                "car body DOF {c} is not a vehicle DOF (n_v = {nv})"
            )));
        }
        let mut bodies: Vec<BodyInfo> = labels
            .into_iter()
            .enumerate()
            .map(|(i, label)| BodyInfo {
                label,
                kind: if car_bodies.contains(&i) {
                    BodyKind::CarBody
                } else {
                    BodyKind::Bogie
                },
                vehicle: 0,
                distance_from_front: 0.0,
                bounce: Some(i),
                roll: None,
                pitch: None,
                parent: None,
            })
            .collect();
        let mut dofs: Vec<DofInfo> = (0..nv)
            .map(|i| DofInfo {
                body: i,
                kind: DofKind::Bounce,
            })
            .collect();
        let mut wheelsets = Vec::with_capacity(axle_distances.len());
        for (k, &d) in axle_distances.iter().enumerate() {
            let body = bodies.len();
            bodies.push(BodyInfo {
                label: format!("wheelset{}", k + 1),
                kind: BodyKind::Wheelset,
                vehicle: 0,
                distance_from_front: d,
                bounce: Some(nv + 2 * k),
                roll: Some(nv + 2 * k + 1),
                pitch: None,
                parent: None,
            });
            dofs.push(DofInfo {
                body,
                kind: DofKind::Bounce,
            });
            dofs.push(DofInfo {
                body,
                kind: DofKind::Roll,
            });
            wheelsets.push(WheelsetInfo {
                body,
                bounce_dof: 2 * k,
                roll_dof: 2 * k + 1,
                distance_from_front: d,
            });
        }
        let map = DofMap {
            n_vehicle_dofs: nv,
            n_wheelset_dofs: nw,
            dofs,
            bodies,
            wheelsets,
            vehicles: vec![VehicleInfo {
                label: name.clone(),
                kind: VehicleKind::ConventionalCar,
            }],
            hinges: Vec::new(),
        };
        Self::new(name, matrices, map)
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    /// How many sets of step constants [`VbiTrain::vehicle_operators`] keeps.
    pub const OPERATOR_CACHE: usize = 4;

    /// The vehicle blocks of the coupled system for the step constants `newmark`, in the
    /// hinge coordinates of the steppers: built on first use and kept (for the last
    /// [`VbiTrain::OPERATOR_CACHE`] step constants), so repeated runs of this train — other
    /// speeds, other bridges, other irregularities — do not assemble them again.
    ///
    /// # Errors
    /// As [`VehicleOperators`]' construction (a matrix that must be positive definite is not).
    pub fn vehicle_operators(
        &self,
        newmark: NewmarkConstants,
    ) -> crate::Result<Arc<VehicleOperators>> {
        let mut cache = self.cached_operators();
        if let Some(ops) = cache.iter().find(|ops| ops.newmark == newmark) {
            return Ok(ops.clone());
        }
        let coords = HingeCoordinates::new(&self.map);
        let ops = Arc::new(VehicleOperators::new(self, newmark, coords)?);
        if cache.len() == Self::OPERATOR_CACHE {
            cache.remove(0);
        }
        cache.push(ops.clone());
        Ok(ops)
    }

    /// The cache, also after a panic elsewhere poisoned its lock (its entries are complete
    /// values either way: one is pushed only once built).
    fn cached_operators(&self) -> std::sync::MutexGuard<'_, Vec<Arc<VehicleOperators>>> {
        self.operators.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The blocks of seed 002 Eq. 5.
    pub fn matrices(&self) -> &VehicleMatrices {
        &self.matrices
    }

    /// What every DOF is; where the wheelsets are.
    pub fn dof_map(&self) -> &DofMap {
        &self.map
    }

    /// Static state on rigid, level rails (x_v under gravity, axle forces).
    pub fn static_state(&self) -> &StaticEquilibrium {
        &self.rest
    }

    pub fn n_vehicle_dofs(&self) -> usize {
        self.map.n_vehicle_dofs
    }

    pub fn n_wheelset_dofs(&self) -> usize {
        self.map.n_wheelset_dofs
    }

    pub fn n_wheelsets(&self) -> usize {
        self.map.n_wheelsets()
    }

    /// Highest natural frequency on rigid track (wheelsets held) \[Hz\], for the time-step rule.
    pub fn max_frequency_hz(&self) -> f64 {
        self.max_frequency_hz
    }

    /// Axle distances behind the train's front reference point (m), front to rear.
    pub fn axle_distances_from_front(&self) -> Vec<f64> {
        self.map.axle_distances_from_front()
    }

    /// Static axle loads on rigid, level rails (N, positive), front to rear.
    pub fn static_axle_loads(&self) -> Vec<f64> {
        self.rest.axle_loads()
    }

    /// Static wheel loads `(right, left)` (N) for contact points at ∓`half_gauge` (m): the P̄
    /// of ΔP/P̄.
    pub fn static_wheel_loads(&self, half_gauge: f64) -> Vec<(f64, f64)> {
        self.rest
            .contacts
            .iter()
            .map(|c| c.rail_forces(half_gauge))
            .collect()
    }

    /// Indices into [`DofMap::bodies`] of the car bodies, front to rear.
    pub fn car_bodies(&self) -> Vec<usize> {
        (0..self.map.bodies.len())
            .filter(|&b| self.map.bodies[b].kind == BodyKind::CarBody)
            .collect()
    }

    /// Labels of the bodies, e.g. `P1.body`, `A3.bogie_rear`, `A1.wheelset2`.
    pub fn body_labels(&self) -> Vec<String> {
        self.map.bodies.iter().map(|b| b.label.clone()).collect()
    }

    /// The same train as moving axle loads (TLM): axle positions behind the first axle and
    /// the static axle loads, for comparisons on the same bridge.
    ///
    /// # Errors
    /// Only if the static axle loads are negative (a train lifted off its rails).
    pub fn axle_train(&self) -> crate::Result<AxleTrain> {
        let d = self.axle_distances_from_front();
        let first = d[0];
        AxleTrain::new(
            self.name.clone(),
            d.iter().map(|x| x - first).collect(),
            self.static_axle_loads(),
        )
    }
}

/// √(λ_max(K_v, M_v))/2π from the symmetric problem L⁻¹ K_v L⁻ᵀ, M_v = L Lᵀ.
fn highest_frequency_on_rigid_track(m: &VehicleMatrices) -> Result<f64, VehicleError> {
    let l = m
        .mass_v
        .clone()
        .cholesky()
        .ok_or(VehicleError::NotPositiveDefinite { matrix: "M_v" })?
        .l();
    let l_inv = l
        .solve_lower_triangular(&DMatrix::identity(l.nrows(), l.ncols()))
        .ok_or(VehicleError::NotPositiveDefinite { matrix: "M_v" })?;
    let a = &l_inv * &m.stiffness_v * l_inv.transpose();
    let a = (&a + a.transpose()) * 0.5;
    let lambda = a.symmetric_eigenvalues().max();
    Ok(lambda.max(0.0).sqrt() / (2.0 * std::f64::consts::PI))
}

/// max |A − Aᵀ| / max |A| (0 for a zero matrix).
fn asymmetry(m: &DMatrix<f64>) -> f64 {
    let scale = m.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
    if scale == 0.0 {
        return 0.0;
    }
    let mut worst = 0.0_f64;
    for i in 0..m.nrows() {
        for j in 0..i {
            worst = worst.max((m[(i, j)] - m[(j, i)]).abs());
        }
    }
    worst / scale
}
