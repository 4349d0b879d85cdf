//! One train passage with moving axle loads (the TLM model): the names at their old paths.
//!
//! The shared vocabulary of a passage lives in [`crate::run`], the moving-load engine in
//! [`crate::tlm`].

pub use crate::run::{passage_steps, PassageOptions, Response, Track};
pub(crate) use crate::run::{recover, validate};
pub use crate::tlm::{moving_load_forces, simulate_moving_loads};
