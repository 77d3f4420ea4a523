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

/// [`run_released`] that Ctrl-C can stop, for work that may run long: where `big`, `f` runs on
/// a helper thread while the calling thread waits without the GIL and, every 20 ms, takes it
/// to run Python's signal handlers (`check_signals`, which only the main thread can). A
/// pending `KeyboardInterrupt` (or any exception a handler raises) asks the core to stop
/// ([`misc3d_core::cancel`]: its loops look between chunks), waits for the helper to return
/// what it has, discards it and raises the exception: within a chunk's time (well under
/// 0.2 s), with nothing half-made handed to Python. Small work (`big` false) runs as
/// [`run_released`] does, without the thread's start-up (tens of microseconds).
///
/// While it waits it also calls the progress hook (see [`set_progress_hook`]) with `label` and
/// the core's count of chunks done.
pub(crate) fn run_interruptible<T: Send>(
    py: pyo3::Python<'_>,
    big: bool,
    label: &str,
    f: impl FnOnce() -> misc3d_core::Result<T> + Send,
) -> pyo3::PyResult<T> {
    if !big {
        return released(py, true, f);
    }
    misc3d_core::cancel::begin(0); // no progress until the call's loop starts
                                   // the helper's "done" flag and the condition the waiting thread sleeps on (both Sync)
    let state = (std::sync::Mutex::new(false), std::sync::Condvar::new());
    let state = &state;
    let wait = |timeout: Option<std::time::Duration>| -> bool {
        let (lock, cv) = state;
        let g = lock
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let g = match timeout {
            Some(t) => {
                cv.wait_timeout_while(g, t, |done| !*done)
                    .unwrap_or_else(std::sync::PoisonError::into_inner)
                    .0
            }
            None => cv
                .wait_while(g, |done| !*done)
                .unwrap_or_else(std::sync::PoisonError::into_inner),
        };
        *g
    };
    std::thread::scope(|s| {
        let worker = s.spawn(move || {
            crate::threads::spread();
            let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
            crate::threads::done();
            let (lock, cv) = state;
            *lock
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner) = true;
            cv.notify_all();
            r
        });
        let mut interrupted = None;
        loop {
            let finished = py.detach(|| wait(Some(std::time::Duration::from_millis(20))));
            if finished {
                break;
            }
            let hooked = report(py, label, false);
            if let Err(e) = py.check_signals().and(hooked) {
                misc3d_core::cancel::request();
                py.detach(|| wait(None));
                interrupted = Some(e);
                break;
            }
        }
        let r = worker.join().unwrap_or_else(Err);
        if let Some(e) = interrupted {
            misc3d_core::cancel::clear();
            let _ = report(py, label, true);
            return Err(e);
        }
        report(py, label, true)?;
        outcome(r)
    })
}

/// The Python function `hook(label, done, total, finished)` that long calls report their
/// progress to (`None`: none).
static PROGRESS_HOOK: std::sync::Mutex<Option<pyo3::Py<pyo3::PyAny>>> = std::sync::Mutex::new(None);

/// Sets (or with `None` clears) the progress hook: `hook(label, done, total, finished)` is
/// called about every 20 ms from the thread that waits for a long native call (one that
/// Ctrl-C can stop), with the chunks done of the loop that runs, and once at its end with
/// `finished=True`. An exception it raises stops the call as Ctrl-C does.
#[pyo3::pyfunction]
#[pyo3(signature = (hook=None))]
pub(crate) fn set_progress_hook(hook: Option<pyo3::Py<pyo3::PyAny>>) {
    let mut h = PROGRESS_HOOK
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    *h = hook;
}

/// Calls the progress hook, if one is set.
fn report(py: pyo3::Python<'_>, label: &str, finished: bool) -> pyo3::PyResult<()> {
    let hook = {
        let h = PROGRESS_HOOK
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        h.as_ref().map(|h| h.clone_ref(py))
    };
    let Some(hook) = hook else { return Ok(()) };
    let (done, total) = misc3d_core::cancel::progress();
    if total == 0 {
        return Ok(());
    }
    let done = if finished { total } else { done };
    hook.call1(py, (label, done, total, finished)).map(|_| ())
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
    outcome(r)
}

/// The result of `f`, its error or its panic as the Python exception.
fn outcome<T>(r: std::thread::Result<misc3d_core::Result<T>>) -> pyo3::PyResult<T> {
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
