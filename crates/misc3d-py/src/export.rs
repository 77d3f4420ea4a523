//! export_scene: writes a scene to OFF, IDTF, ASY, PLY, OBJ + MTL, STL or GLB.

use std::path::PathBuf;

use misc3d_core::export::{self, ExportMesh, ExportPoints, Format};
use numpy::PyReadonlyArray2;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::convert::{faces, vec3s};
use crate::errors::{run_released, run_released_serial};

type MeshArgs<'py> = (
    PyReadonlyArray2<'py, f64>,
    PyReadonlyArray2<'py, i32>,
    PyReadonlyArray2<'py, f64>,
    PyReadonlyArray2<'py, f64>,
    [f64; 5],
);

type PointArgs<'py> = (PyReadonlyArray2<'py, f64>, PyReadonlyArray2<'py, f64>);

/// Writes `meshes` (tuples `(vertices, faces, normals, colors, material)`, colours `(1, 4)` or
/// `(N, 4)` RGBA with alpha = opacity) and `points` (tuples `(positions, colors)`) to `path` in
/// `format`; returns the paths written.
#[pyfunction]
#[pyo3(signature = (path, format, meshes, points=Vec::new()))]
fn export_write(
    py: Python<'_>,
    path: PathBuf,
    format: &str,
    meshes: Vec<MeshArgs<'_>>,
    points: Vec<PointArgs<'_>>,
) -> PyResult<Vec<String>> {
    let fmt = Format::from_name(format)
        .ok_or_else(|| PyValueError::new_err(format!("format: unknown format {format:?}")))?;
    let mut views = Vec::with_capacity(meshes.len());
    for (v, f, n, c, mat) in &meshes {
        views.push(ExportMesh {
            vertices: vec3s(v, "vertices")?,
            faces: faces(f, "faces")?,
            normals: vec3s(n, "normals")?,
            colors: crate::convert::rgba_rows(c, "colors")?,
            material: *mat,
        });
    }
    let mut pviews = Vec::with_capacity(points.len());
    for (p, c) in &points {
        pviews.push(ExportPoints {
            positions: vec3s(p, "positions")?,
            colors: crate::convert::rgba_rows(c, "colors")?,
        });
    }
    let written = run_released(py, || export::export_scene(&path, fmt, &views, &pviews))?;
    Ok(written
        .into_iter()
        .map(|p| p.to_string_lossy().into_owned())
        .collect())
}

/// Writes `data` to `path` whole or not at all (`misc3d_core::atomic`): a regular file
/// through a temporary file beside it, renamed into place; a device or pipe in place. Errors
/// are `OSError`s naming the path. The GIL is released while the bytes are written.
#[pyfunction]
fn write_file(py: Python<'_>, path: PathBuf, data: pyo3::pybacked::PyBackedBytes) -> PyResult<()> {
    run_released_serial(py, || misc3d_core::atomic::write_bytes(&path, &data))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(export_write, m)?)?;
    m.add_function(wrap_pyfunction!(write_file, m)?)?;
    Ok(())
}
