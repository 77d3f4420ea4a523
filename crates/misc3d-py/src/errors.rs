//! The one place that maps core errors (and panics) to Python exceptions.

use misc3d_core::Error;
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::PyErr;

/// Converts a core error into the Python exception a user expects.
pub(crate) fn to_py(e: Error) -> PyErr {
    match e {
        Error::Shape { .. } | Error::Value { .. } => PyValueError::new_err(e.to_string()),
        Error::Io(msg) => PyOSError::new_err(msg),
    }
}

/// Runs `f` without the GIL and turns a panic into a `RuntimeError` (no panic crosses the FFI
/// boundary; PyO3 would raise `PanicException`, which derives from `BaseException` and slips past
/// `except Exception`). The worker threads are first spread over the CPUs
/// ([`crate::threads::spread`]): for work that may run in parallel.
pub(crate) fn run_released<T: Send>(
    py: pyo3::Python<'_>,
    f: impl FnOnce() -> misc3d_core::Result<T> + Send,
) -> pyo3::PyResult<T> {
    released(py, true, f)
}

/// [`run_released`] for work that runs on the calling thread alone (the workers are left
/// where they are).
pub(crate) fn run_released_serial<T: Send>(
    py: pyo3::Python<'_>,
    f: impl FnOnce() -> misc3d_core::Result<T> + Send,
) -> pyo3::PyResult<T> {
    released(py, false, f)
}

fn released<T: Send>(
    py: pyo3::Python<'_>,
    parallel: bool,
    f: impl FnOnce() -> misc3d_core::Result<T> + Send,
) -> pyo3::PyResult<T> {
    let r = py.detach(|| {
        if parallel {
            crate::threads::spread();
        }
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
        if parallel {
            crate::threads::done();
        }
        r
    });
    match r {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(to_py(e)),
        Err(p) => {
            let msg = p
                .downcast_ref::<String>()
                .map(String::as_str)
                .or_else(|| p.downcast_ref::<&str>().copied())
                .unwrap_or("unknown panic");
            Err(PyRuntimeError::new_err(format!(
                "misc3d internal error (please report): {msg}"
            )))
        }
    }
}
