//! The viewer: `view_main(args)` runs `misc3d-view`'s code (the window, `--serve` for
//! `engine="view"`, headless screenshots) with the GIL released.

use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// One mesh read from a file: vertices `(V, 3)`, faces `(N, 3)`, colours `(1 or N, 4)` and
/// opacities `(1 or N,)`.
type LoadedMesh<'py> = (
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray2<u32>>,
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray1<f32>>,
);

/// Reads a mesh file (`.ply`, `.off`, `.obj`, `.glb`) with the viewer's loaders; one tuple
/// per mesh. Errors (unreadable or malformed files) are `ValueError`s naming the file.
#[pyfunction]
fn load_mesh_file<'py>(
    py: Python<'py>,
    path: std::path::PathBuf,
) -> PyResult<Vec<LoadedMesh<'py>>> {
    let scene = py
        .detach(|| misc3d_view::loaders::load_mesh(&path))
        .map_err(PyValueError::new_err)?;
    let mut out = Vec::with_capacity(scene.meshes.len());
    for m in scene.meshes {
        let rows = |v: Vec<[f32; 3]>| v.into_iter().map(|r| r.to_vec()).collect::<Vec<_>>();
        let v = PyArray2::from_vec2(py, &rows(m.vertices))
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let f = PyArray2::from_vec2(
            py,
            &m.faces.into_iter().map(|r| r.to_vec()).collect::<Vec<_>>(),
        )
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let c = PyArray2::from_vec2(
            py,
            &m.color.into_iter().map(|r| r.to_vec()).collect::<Vec<_>>(),
        )
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let a = PyArray1::from_vec(py, m.alpha);
        out.push((v, f, c, a));
    }
    Ok(out)
}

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
    m.add_function(wrap_pyfunction!(load_mesh_file, m)?)?;
    Ok(())
}
