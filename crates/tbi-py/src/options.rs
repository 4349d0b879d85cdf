//! The core's option structs from the keyword arguments of the binding's entry points, built in
//! one place so that a single passage and a sweep of the same model read their options alike.

use pyo3::prelude::*;
use tbi_core::coupling::{ContactKinematics, VbiOptions};

use crate::errors::to_py;

/// The options a VBI passage and a VBI sweep share: Newmark (γ, β), step `dt` [s], `tail_s` [s]
/// after the last axle leaves, the start `x_start` [m] of the first axle (None: at the rail
/// start), the half gauge [m] of the contact points and the wheel–rail contact kinematics by
/// name (one of `CONTACT_KINEMATICS`, parsed by the core).
#[allow(clippy::too_many_arguments)]
pub fn vbi_options(
    py: Python<'_>,
    dt: f64,
    gamma: f64,
    beta: f64,
    tail_s: f64,
    x_start: Option<f64>,
    half_gauge: f64,
    kinematics: &str,
) -> PyResult<VbiOptions> {
    let kinematics = ContactKinematics::from_name(kinematics).map_err(|e| to_py(py, e))?;
    Ok(VbiOptions::default()
        .with_dt(dt)
        .with_gamma(gamma)
        .with_beta(beta)
        .with_tail_s(tail_s)
        .with_x_start(x_start)
        .with_half_gauge(half_gauge)
        .with_kinematics(kinematics))
}
