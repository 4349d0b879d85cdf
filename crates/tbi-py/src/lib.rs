//! Python bindings of tbi-core: array conversion, error mapping and GIL release only.
//! No physics lives here; the public Python API is the `tbi` package around this module.

mod constants;
mod errors;
mod irregularity;
mod modal;
mod options;
mod output;
mod passage;
mod record;
mod sweep;
mod vbi;

use pyo3::prelude::*;

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    modal::register(m)?;
    passage::register(m)?;
    sweep::register(m)?;
    irregularity::register(m)?;
    vbi::register(m)?;
    errors::register(m)?;
    constants::register(m)?;
    output::register(m)?;
    record::register(m)?;
    Ok(())
}
