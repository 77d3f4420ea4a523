//! PyO3 glue for misc3d: registration only; one file a topic.
// Binding functions return tuples of numpy arrays; naming each tuple type would not help.
#![allow(clippy::type_complexity)]

use pyo3::prelude::*;

mod builders;
mod color;
mod convert;
mod errors;
mod export;
mod isosurface;
mod mesh;
mod render;
#[cfg(feature = "view")]
mod view;
mod volume;

/// The native module `misc3d._misc3d`.
#[pymodule]
fn _misc3d(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("HAS_VIEWER", cfg!(feature = "view"))?;
    mesh::register(m)?;
    color::register(m)?;
    builders::register(m)?;
    isosurface::register(m)?;
    render::register(m)?;
    export::register(m)?;
    volume::register(m)?;
    #[cfg(feature = "view")]
    view::register(m)?;
    Ok(())
}
