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

/// The extension's Rust allocations (meshes, pictures, the renderer's bins) go to mimalloc, not
/// the C library's malloc: glibc hands the renderer's large buffers back to the kernel when they
/// are freed, so every repeated `draw_scene` faulted its pages in again (about 1100 page faults
/// and 2 ms per 251k-triangle picture); mimalloc keeps freed pages for reuse a while.
/// Python's and numpy's own allocations are not affected.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;
