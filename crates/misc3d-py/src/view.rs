//! The viewer: `view_main(args)` runs `misc3d-view`'s code (the window, `--serve` for
//! `engine="view"`, headless screenshots) with the GIL released.

use pyo3::prelude::*;

/// Runs the viewer's command line; returns its exit code.
#[pyfunction]
fn view_main(py: Python<'_>, args: Vec<String>) -> i32 {
    py.detach(|| {
        std::panic::catch_unwind(|| misc3d_view::run(args)).unwrap_or_else(|_| {
            eprintln!("misc3d-view: internal error (please report)");
            70
        })
    })
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(view_main, m)?)?;
    Ok(())
}
