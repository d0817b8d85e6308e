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

// Python functions take their options as keyword arguments, as numpy and mujoco do: a Rust
// function per Python signature has one parameter per keyword.
#![allow(clippy::too_many_arguments)]

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::Duration;

use pyo3::prelude::*;

mod arrays;
mod experiment;
mod fuzzy;
mod identify;
mod render;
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

/// The engine named `name` (an `engine=` argument), or a ValueError naming the choices.
pub(crate) fn engine_kind(name: &str) -> PyResult<armsim_arm::engine::EngineKind> {
    use armsim_arm::engine::EngineKind;
    [EngineKind::Rapier, EngineKind::Featherstone]
        .into_iter()
        .find(|k| k.name() == name)
        .ok_or_else(|| {
            pyo3::exceptions::PyValueError::new_err(format!(
                "engine = {name:?}: expected \"rapier\" or \"featherstone\""
            ))
        })
}

/// Runs `work` on a thread of its own while this one waits with the GIL released, looking for
/// Ctrl-C every 100 ms. A Ctrl-C sets the flag `work` is given (it stops at its next check and
/// returns) and is raised as KeyboardInterrupt once `work` has returned; `work`'s own error is
/// raised as ArmsimError.
pub(crate) fn interruptible<T: Send>(
    py: Python<'_>,
    work: impl FnOnce(&AtomicBool) -> Result<T, String> + Send,
) -> PyResult<T> {
    let cancel = AtomicBool::new(false);
    let (tx, rx) = mpsc::channel();
    let mut interrupt = None;
    let outcome = std::thread::scope(|scope| {
        let cancel = &cancel;
        scope.spawn(move || {
            let _ = tx.send(work(cancel));
        });
        let mut rx = rx;
        loop {
            let (back, got) = py.detach(move || {
                let got = rx.recv_timeout(Duration::from_millis(100));
                (rx, got)
            });
            rx = back;
            match got {
                Ok(r) => break r,
                Err(mpsc::RecvTimeoutError::Timeout) => {
                    if let Err(e) = py.check_signals() {
                        cancel.store(true, Ordering::Relaxed);
                        interrupt.get_or_insert(e);
                    }
                }
                Err(mpsc::RecvTimeoutError::Disconnected) => {
                    break Err("the work's thread ended without a result".to_string())
                }
            }
        }
    });
    match (outcome, interrupt) {
        (_, Some(e)) => Err(e),
        (Ok(v), None) => Ok(v),
        (Err(message), None) => Err(armsim_error(message)),
    }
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
    m.add_class::<render::Camera>()?;
    m.add_class::<fuzzy::FuzzyGain>()?;
    m.add_class::<sim::Sim>()?;
    m.add_class::<sim::JointCompensator>()?;
    m.add_function(wrap_pyfunction!(identify::identify, m)?)?;
    m.add_function(wrap_pyfunction!(identify::synthesize_log, m)?)?;
    m.add_function(wrap_pyfunction!(_panic_for_test, m)?)?;
    Ok(())
}
