//! # armsim-py
//!
//! The native module `armsim._native` of the Python package `armsim` (python/): robots and their
//! rigid-body dynamics with numpy arrays in and out ([`robot::Robot`]), and arm experiments that
//! give the same summary as `armsim run` on the same spec and seed ([`experiment::Experiment`]).
//! Every error armsim reports becomes `armsim.ArmsimError` with the CLI's message; a panic inside
//! Rust becomes `pyo3_runtime.PanicException`, never a crash of the interpreter.
//!
//! It is **not** a second implementation of anything: every number comes from the workspace's
//! crates. The package's Python side (python/armsim/__init__.py) adds the stubs and conveniences.

use pyo3::prelude::*;

mod arrays;
mod experiment;
mod robot;
mod sim;

pyo3::create_exception!(
    _native,
    ArmsimError,
    pyo3::exceptions::PyException,
    "An input armsim refuses or a run that stopped; the message is the CLI's (file, line, field, what was expected)."
);

/// `ArmsimError` with `error`'s message.
pub(crate) fn armsim_error(error: impl std::fmt::Display) -> PyErr {
    ArmsimError::new_err(error.to_string())
}

/// Panics inside Rust, for the test that a panic becomes a Python exception.
#[pyfunction]
fn _panic_for_test() {
    panic!("a deliberate panic inside armsim's native module");
}

/// The native module.
#[pymodule]
#[pyo3(name = "_native")]
fn native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("ArmsimError", m.py().get_type::<ArmsimError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<robot::Robot>()?;
    m.add_class::<experiment::Experiment>()?;
    m.add_class::<experiment::Run>()?;
    m.add_class::<sim::Sim>()?;
    m.add_class::<sim::JointCompensator>()?;
    m.add_function(wrap_pyfunction!(_panic_for_test, m)?)?;
    Ok(())
}
