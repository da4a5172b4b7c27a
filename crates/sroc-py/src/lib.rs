//! # sroc-py — Python bindings of sroc
//!
//! The extension module `sroc._sroc` (PyO3, numpy); the Python package `sroc`
//! (`python/sroc/`) re-exports it and adds the controller classes with their generated help.
//! Built with maturin (`pip install ./crates/sroc-py`); see this crate's `README.md` for the
//! build set-up and `python/sroc/_sroc.pyi` for the Python API.
//!
//! Layout: [`convert`] (numpy in and out, shape and finiteness checks, errors), [`robot`]
//! (`Robot`: kinematics, dynamics, singularities, batch forms), [`control`] (controllers,
//! `TaskReference`, `Diagnostics`), [`sim`] (`Scenario`, `Recorder`, `simulate`).
#![forbid(unsafe_code)]

pub mod control;
pub mod convert;
pub mod robot;
pub mod sim;

use pyo3::prelude::*;

/// Singularity-robust operational-space control of serial manipulators (the Rust extension;
/// import `sroc`, not this module).
#[pymodule]
fn _sroc(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("SrocError", py.get_type::<convert::SrocError>())?;
    m.add("ModelError", py.get_type::<convert::ModelError>())?;
    m.add("OptionsError", py.get_type::<convert::OptionsError>())?;
    m.add("RobotFileError", py.get_type::<convert::RobotFileError>())?;
    m.add("ScenarioError", py.get_type::<convert::ScenarioError>())?;
    m.add("DynamicsError", py.get_type::<convert::DynamicsError>())?;
    m.add_class::<robot::Robot>()?;
    m.add_class::<robot::Limits>()?;
    m.add_class::<robot::SingularityDecl>()?;
    m.add_class::<robot::Measures>()?;
    m.add_class::<robot::Singularities>()?;
    m.add_class::<robot::SingularityEntry>()?;
    m.add_class::<control::Controller>()?;
    m.add_class::<control::TaskReference>()?;
    m.add_class::<control::Preview>()?;
    m.add_class::<control::Diagnostics>()?;
    m.add_class::<sim::Scenario>()?;
    m.add_class::<sim::Recorder>()?;
    m.add_function(wrap_pyfunction!(control::controller_names, m)?)?;
    m.add_function(wrap_pyfunction!(control::controller_summary, m)?)?;
    m.add_function(wrap_pyfunction!(control::controller_options, m)?)?;
    m.add_function(wrap_pyfunction!(robot::builtin_robots, m)?)?;
    m.add_function(wrap_pyfunction!(sim::simulate, m)?)?;
    Ok(())
}
