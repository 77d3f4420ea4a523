//! PyO3 glue for misc3d: registration only; one file a topic.

use pyo3::prelude::*;

/// The native module `misc3d._misc3d`.
#[pymodule]
fn _misc3d(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
