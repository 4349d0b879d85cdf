//! The constant parts of the coupled Newmark system, built once per (train, bridge, step).
//!
//! With y = [x_v; ξ] and x_w = Φ ξ + T η (seed 002 Eqs. 6–8), the Newmark matrix
//! S = K + a0 M + a1 C of Eq. 8 has the blocks
//!
//! ```text
//! S_vv = K_v + a0 M_v + a1 C_v                     (constant)
//! S_vb = A Φ,           A = K_vw + a1 C_vw         (A constant)
//! S_bb = D_b + Φᵀ W Φ,  W = K_w + a0 M_w + a1 C_w, D_b = diag(ω² + a0 + a1 2ζω)
//! ```
//!
//! Eliminating x_v (Schur complement onto the modes) leaves
//! `(D_b + Φᵀ E Φ) ξ = R_b − Φᵀ Aᵀ S_vv⁻¹ R_v` with the constant `E = W − Aᵀ S_vv⁻¹ A`
//! (n_w × n_w) and `x_v = S_vv⁻¹ (R_v − A Φ ξ)`. Only the rows of Φ of the wheelsets on the
//! bridge are non-zero, so per step only those enter. With the sparse factor
//! P S_vv Pᵀ = L Lᵀ and F = L⁻¹ P A (a few entries per column): y = L⁻¹ P R_v,
//! Aᵀ S_vv⁻¹ R_v = Fᵀ y, x_v = Pᵀ L⁻ᵀ (y − F Φ ξ) and E = W − Fᵀ F, one solve per step.
//!
//! Every vehicle block acts on the hinge coordinates q, x_v = T q
//! ([`super::hinge_coordinates`]; T = I for trains without hinges): M_v, C_v, K_v stand for
//! Tᵀ(·)T, K_vw, C_vw for Tᵀ(·), P_v for Tᵀ P_v.
//!
//! The vehicle blocks ([`VehicleOperators`]) do not depend on the bridge and are shared
//! between runs of the same train and step; a run adds its bridge's modal terms.

use std::sync::Arc;

use super::hinge_coordinates::HingeCoordinates;
use super::newmark::NewmarkConstants;
use super::vbi_train::VbiTrain;
use super::vehicle_operators::VehicleOperators;
use crate::error::Result;
use crate::modal::ModalBridge;

/// Constant matrices of one coupled run (everything that does not depend on the position).
#[derive(Debug, Clone)]
pub struct CoupledOperators {
    pub(crate) newmark: NewmarkConstants,
    /// The train's blocks (shared by every run of the train with these step constants).
    pub(crate) vehicle: Arc<VehicleOperators>,
    pub(crate) n_v: usize,
    pub(crate) n_w: usize,
    pub(crate) n_m: usize,
    /// Modal damping 2ζω (unit modal mass).
    pub(crate) c_b: Vec<f64>,
    /// 1 / (ω² + a0 + a1 2ζω).
    pub(crate) d_b_inv: Vec<f64>,
}

impl CoupledOperators {
    /// The constant blocks for `train` on `bridge` with the step constants `newmark`; the
    /// vehicle blocks come from the train's cache ([`VbiTrain::vehicle_operators`]).
    ///
    /// # Errors
    /// `InvalidParameter` if S_vv or E is not positive definite (cannot happen for a valid
    /// [`VbiTrain`]; reported rather than assumed).
    pub fn new(train: &VbiTrain, bridge: &ModalBridge, newmark: NewmarkConstants) -> Result<Self> {
        Ok(Self::on_bridge(train.vehicle_operators(newmark)?, bridge))
    }

    /// As [`CoupledOperators::new`] with the vehicle blocks built afresh in the coordinates
    /// `coords` (identity: the seed's DOFs, the reference of the tests).
    #[cfg(test)]
    pub(crate) fn in_coordinates(
        train: &VbiTrain,
        bridge: &ModalBridge,
        newmark: NewmarkConstants,
        coords: HingeCoordinates,
    ) -> Result<Self> {
        let vehicle = VehicleOperators::new(train, newmark, coords)?;
        Ok(Self::on_bridge(Arc::new(vehicle), bridge))
    }

    /// The vehicle blocks `vehicle` with the modal terms of `bridge`.
    pub fn on_bridge(vehicle: Arc<VehicleOperators>, bridge: &ModalBridge) -> Self {
        let (a0, a1) = (vehicle.newmark.a0, vehicle.newmark.a1);
        let omega = bridge.omegas();
        let c_b: Vec<f64> = omega
            .iter()
            .zip(bridge.damping())
            .map(|(w, z)| 2.0 * z * w)
            .collect();
        let d_b_inv = omega
            .iter()
            .zip(&c_b)
            .map(|(w, c)| 1.0 / (w * w + a0 + a1 * c))
            .collect();
        CoupledOperators {
            newmark: vehicle.newmark,
            n_v: vehicle.n_v,
            n_w: vehicle.n_w,
            n_m: bridge.n_modes(),
            vehicle,
            c_b,
            d_b_inv,
        }
    }

    /// Stored entries of [M_v C_v], [K_vwᵀ C_vwᵀ], Aᵀ, [K_w C_w M_w] and of the factor L of
    /// S_vv (off-diagonal): the per-step work of the vehicle part.
    pub fn nnz_summary(&self) -> [usize; 5] {
        self.vehicle.nnz_summary()
    }

    /// The vehicle coordinates the blocks act on, x_v = T q.
    pub fn coordinates(&self) -> &HingeCoordinates {
        &self.vehicle.coords
    }
}
