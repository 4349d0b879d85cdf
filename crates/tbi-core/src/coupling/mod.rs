//! Vehicle–bridge interaction (VBI): a multibody train coupled to the modal bridge through
//! wheel–rail contact, seed 002 Sect. 3.4 (Eqs. 4–13), integrated by Newmark-β.
//!
//! - [`vbi_train`]: [`VbiTrain`], a train's matrices (seed 002 Eq. 5), DOF map and static
//!   state, from catalogue parameters or from any matrices (e.g. a sprung mass);
//! - [`passage`]: [`simulate_vbi`], one passage with [`VbiOptions`], giving a [`VbiResponse`]
//!   (bridge response at the output points, vehicle DOF histories, car-body accelerations,
//!   wheel–rail forces, static wheel loads);
//! - [`stepper`]: [`VbiStepper`], the coupled step itself, written once over a
//!   `run_value::RunValue`: one run (`f64`, [`simulate_vbi`]) or a batch of runs side by side
//!   in SIMD lanes ([`LaneStepper`], the sweep kernel); [`operators`]: the constant blocks it needs, of which
//!   the train's ([`vehicle_operators`]) are built once per train and step and shared;
//! - [`newmark`], `sparse`, `sparse_cholesky`: Newmark constants, compressed train
//!   matrices and the sparse factor of the vehicle block.
//!
//! ```
//! use tbi_core::coupling::{simulate_vbi, VbiOptions, VbiTrain};
//! use tbi_core::irregularity::IrregularityProfile;
//! use tbi_core::modal::{ModalBridge, OutputPoints, RailLine};
//! use tbi_core::passage::Track;
//! use tbi_core::vehicle::data_file::catalogue_train;
//!
//! // One mode of a 20 m simply supported beam, ψ = sin(πx/L)/√(mL/2), m = 10 t/m.
//! let (l, m) = (20.0, 10e3);
//! let x: Vec<f64> = (0..=40).map(|i| i as f64 * 0.5).collect();
//! let a = 1.0 / (m * l / 2.0_f64).sqrt();
//! let psi: Vec<f64> = x.iter().map(|x| a * (std::f64::consts::PI * x / l).sin()).collect();
//! let rail = RailLine::new("rail", x, psi, None, 1)?;
//! let bridge = ModalBridge::new(vec![6.0], vec![0.01], vec![rail])?;
//! let outputs = OutputPoints::along_rail(&bridge.rails()[0], &[10.0])?;
//! let train = VbiTrain::from_params(&catalogue_train("HSLM-A1")?)?;
//! let r = simulate_vbi(&bridge, &train, Track::new(0, 0), 50.0, &outputs,
//!                      &IrregularityProfile::zero(), &VbiOptions::default())?;
//! assert!(r.bridge.displacement.iter().any(|w| *w < -1e-4)); // it deflects under the train
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! Equations, validation and measured cost: docs/vbi-coupling.md.

pub mod frequency_bound;
pub mod hinge_coordinates;
pub(crate) mod kernels;
pub mod newmark;
pub mod operators;
pub mod passage;
pub(crate) mod rail_table;
pub(crate) mod row_groups;
pub(crate) mod run_value;
pub(crate) mod sparse;
pub(crate) mod sparse_cholesky;
pub mod stepper;
pub mod vbi_train;
pub mod vehicle_operators;

pub use frequency_bound::CoupledFrequencyBound;
pub use newmark::NewmarkConstants;
pub use operators::CoupledOperators;
pub use passage::{
    simulate_vbi, ContactKinematics, VbiOptions, VbiResponse, VehicleHistory, STANDARD_HALF_GAUGE,
};
pub use stepper::{LaneRun, LaneStepper, RunGeometry, VbiStepper};
pub use vbi_train::VbiTrain;
pub use vehicle_operators::VehicleOperators;
