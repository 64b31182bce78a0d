//! The native module `cosim._native`: Python bindings over the workspace's library API. It
//! holds no simulation logic: loading is `cosim_ssp::load`, stepping, names, overrides and
//! snapshots are `cosim_core::Session`, loaded FMUs are shared through `cosim_core::FmuCache`,
//! sweeps are `cosim_study`'s plans run by `cosim_study::memory`.
//! The Python side (`pysrc/cosim/`) adds the exception classes and the result's conversions.

mod errors;
mod fmu_log;
mod run;
mod simulation;
mod sweep;
mod system;
mod variables;
mod wait;

use pyo3::prelude::*;

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // FMU messages go to Python's `logging` (`cosim.fmu.<component>`), not to stderr.
    fmi_import::logger::forward_messages(true);
    m.add_class::<system::System>()?;
    m.add_class::<simulation::Simulation>()?;
    m.add_class::<simulation::Snapshot>()?;
    m.add_class::<variables::Variable>()?;
    m.add_function(wrap_pyfunction!(variables::read_model_description, m)?)?;
    m.add_function(wrap_pyfunction!(system::load, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(run::run_scenario, m)?)?;
    Ok(())
}
