//! What only the tests call (built with the `test-hooks` feature, as `scripts/test.sh`
//! does; never in a released wheel).

use pyo3::prelude::*;

use crate::guard::{guard, interruptible};

/// Panics on purpose (on a worker thread with `in_worker`), so tests can check that a panic
/// becomes `nsil.errors.InternalError` and prints nothing.
#[pyfunction]
#[pyo3(signature = (in_worker=false))]
pub(crate) fn _panic_for_test(py: Python<'_>, in_worker: bool) -> PyResult<()> {
    guard(|| {
        if in_worker {
            interruptible(py, |_| -> () {
                panic!("deliberate panic in a worker for testing")
            })
        } else {
            panic!("deliberate panic for testing")
        }
    })
}
