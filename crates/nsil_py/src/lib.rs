//! `nsil._core`: the Python bindings of the nsil Rust crates.
//!
//! A thin layer: it converts arguments, releases the GIL around long computations, and turns
//! every Rust error into an exception of `nsil.errors`. No Rust panic crosses into Python:
//! each entry point runs under [`guard`], which converts a panic into `nsil.errors.InternalError`,
//! and the module installs a panic hook that prints nothing, so not even a bug writes a
//! backtrace to the user's terminal (the message and its place go into the exception).
//!
//! Long computations (planning, state graphs, isomorphism, minimisation) run through
//! [`interruptible`]: on a worker thread, while the calling thread checks Python's signals, so
//! Ctrl-C stops them within a fraction of a second. Every time limit is converted once, by
//! [`limit_for`], into a [`Limit`] that bounds the whole call. Attributes travel as JSON
//! text; the Python package (`python/nsil`) wraps this module in the typed, documented API
//! users call.

mod errors;
mod graph;
mod guard;
mod planner;
#[cfg(feature = "test-hooks")]
mod test_hooks;

use pyo3::prelude::*;

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    guard::install_quiet_panic_hook();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<graph::PyGraph>()?;
    m.add_class::<planner::PlanResult>()?;
    m.add_function(wrap_pyfunction!(graph::minimise, m)?)?;
    m.add_function(wrap_pyfunction!(graph::is_minimal, m)?)?;
    m.add_function(wrap_pyfunction!(graph::bisimilar, m)?)?;
    m.add_function(wrap_pyfunction!(graph::isomorphism, m)?)?;
    m.add_function(wrap_pyfunction!(graph::random_graph, m)?)?;
    m.add_function(wrap_pyfunction!(graph::replicated_graph, m)?)?;
    m.add_function(wrap_pyfunction!(planner::plan, m)?)?;
    m.add_function(wrap_pyfunction!(planner::validate, m)?)?;
    m.add_function(wrap_pyfunction!(planner::benchmark_task, m)?)?;
    m.add_function(wrap_pyfunction!(planner::state_graph, m)?)?;
    #[cfg(feature = "test-hooks")]
    m.add_function(wrap_pyfunction!(test_hooks::_panic_for_test, m)?)?;
    Ok(())
}
