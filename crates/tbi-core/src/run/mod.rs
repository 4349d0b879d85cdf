//! The vocabulary every passage shares, whatever the model (moving loads or vehicle–bridge
//! interaction): the rails a train runs on, the options of a run, the number of steps, the
//! checks of the inputs and the response at the output points.

pub mod options;
pub mod response;
pub mod steps;
pub mod track;

pub use options::PassageOptions;
pub use response::Response;
pub use steps::passage_steps;
pub(crate) use steps::recover;
pub(crate) use steps::validate;
pub use track::Track;
