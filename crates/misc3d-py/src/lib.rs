//! PyO3 glue for misc3d: registration only; one file a topic.
// Binding functions return tuples of numpy arrays; naming each tuple type would not help.
#![allow(clippy::type_complexity)]

use pyo3::prelude::*;

mod block;
mod builders;
mod color;
mod convert;
mod errors;
mod export;
mod isosurface;
mod mesh;
mod render;
mod threads;
#[cfg(feature = "view")]
mod view;
mod volume;

/// The native module `misc3d._misc3d`.
#[pymodule]
fn _misc3d(m: &Bound<'_, PyModule>) -> PyResult<()> {
    keep_freed_pages();
    m.add("PINNED_THREADS", threads::configure())?;
    m.add("SPREAD_THREADS", threads::spreads())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("HAS_VIEWER", cfg!(feature = "view"))?;
    m.add_function(wrap_pyfunction!(errors::set_progress_hook, m)?)?;
    mesh::register(m)?;
    color::register(m)?;
    builders::register(m)?;
    isosurface::register(m)?;
    block::register(m)?;
    render::register(m)?;
    export::register(m)?;
    volume::register(m)?;
    #[cfg(feature = "view")]
    view::register(m)?;
    Ok(())
}

/// The extension's Rust allocations (meshes, pictures, the renderer's bins) go to mimalloc, not
/// the C library's malloc: glibc hands the renderer's large buffers back to the kernel when they
/// are freed, so every repeated `draw_scene` faulted its pages in again; mimalloc keeps freed
/// pages for reuse a while (see
/// [`keep_freed_pages`]). Python's and numpy's own allocations are not affected.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// mimalloc's `mi_option_purge_delay`, the option just before `mi_option_use_numa_nodes` in
/// mimalloc.h's numbering (libmimalloc-sys exports the latter, not the former).
const MI_OPTION_PURGE_DELAY: libmimalloc_sys::mi_option_t =
    libmimalloc_sys::mi_option_use_numa_nodes - 1;
/// How long freed pages stay with mimalloc before they go back to the kernel, in ms: 10 s, as
/// jemalloc's default decay: mimalloc's own 1 s lets pictures redrawn at a user's pace (a
/// second or two apart) fault their buffers in again.
const PURGE_DELAY_MS: std::ffi::c_long = 10_000;

/// Sets mimalloc's purge delay to [`PURGE_DELAY_MS`] (a user's `MIMALLOC_PURGE_DELAY` in the
/// environment wins).
fn keep_freed_pages() {
    // SAFETY: `mi_option_set_default` writes one entry of mimalloc's table of options, and
    // only if neither the environment nor an earlier call has set it. It is not thread safe:
    // it runs in the module's initialisation, under the GIL, before misc3d has started any
    // thread, and this mimalloc is linked into this extension alone (no other library's
    // threads use it).
    #[allow(unsafe_code)]
    unsafe {
        libmimalloc_sys::mi_option_set_default(MI_OPTION_PURGE_DELAY, PURGE_DELAY_MS)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn purge_delay_option_is_mimallocs_purge_delay() {
        let get = || {
            // SAFETY: reads one entry of mimalloc's table of options; this test alone touches
            // the options.
            #[allow(unsafe_code)]
            unsafe {
                libmimalloc_sys::mi_option_get(MI_OPTION_PURGE_DELAY)
            }
        };
        // mimalloc v3's default purge delay, 1000 ms, is the only option whose default is
        // 1000: the option number is the purge delay's.
        if std::env::var_os("MIMALLOC_PURGE_DELAY").is_none() {
            assert_eq!(get(), 1000);
        }
        keep_freed_pages();
        if std::env::var_os("MIMALLOC_PURGE_DELAY").is_none() {
            assert_eq!(get(), PURGE_DELAY_MS);
        }
    }
}
