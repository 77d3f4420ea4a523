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
/// `except Exception`).
pub(crate) fn run_released<T: Send>(
    py: pyo3::Python<'_>,
    f: impl FnOnce() -> misc3d_core::Result<T> + Send,
) -> pyo3::PyResult<T> {
    let r = py.detach(|| std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)));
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
