//! Mesh geometry: validation, normals, measures, transforms, welding, topology.

use misc3d_core::mesh;
use numpy::{PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{faces, faces_to_array, to_array3, vec3s};
use crate::errors::run_released;

#[pyfunction]
fn mesh_validate(
    py: Python<'_>,
    vertices: PyReadonlyArray2<'_, f64>,
    faces_: PyReadonlyArray2<'_, i32>,
) -> PyResult<()> {
    let v = vec3s(&vertices, "vertices")?;
    let f = faces(&faces_, "faces")?;
    run_released(py, || mesh::validate(v, f))
}

#[pyfunction]
fn mesh_face_normals<'py>(
    py: Python<'py>,
    vertices: PyReadonlyArray2<'py, f64>,
    faces_: PyReadonlyArray2<'py, i32>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let v = vec3s(&vertices, "vertices")?;
    let f = faces(&faces_, "faces")?;
    let n = run_released(py, || Ok(mesh::face_normals(v, f)))?;
    to_array3(py, n)
}

#[pyfunction]
fn mesh_vertex_normals<'py>(
    py: Python<'py>,
    vertices: PyReadonlyArray2<'py, f64>,
    faces_: PyReadonlyArray2<'py, i32>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let v = vec3s(&vertices, "vertices")?;
    let f = faces(&faces_, "faces")?;
    let n = run_released(py, || Ok(mesh::vertex_normals(v, f)))?;
    to_array3(py, n)
}

#[pyfunction]
fn mesh_area(
    py: Python<'_>,
    vertices: PyReadonlyArray2<'_, f64>,
    faces_: PyReadonlyArray2<'_, i32>,
) -> PyResult<f64> {
    let v = vec3s(&vertices, "vertices")?;
    let f = faces(&faces_, "faces")?;
    run_released(py, || Ok(mesh::area(v, f)))
}

#[pyfunction]
fn mesh_signed_volume(
    py: Python<'_>,
    vertices: PyReadonlyArray2<'_, f64>,
    faces_: PyReadonlyArray2<'_, i32>,
) -> PyResult<f64> {
    let v = vec3s(&vertices, "vertices")?;
    let f = faces(&faces_, "faces")?;
    run_released(py, || Ok(mesh::signed_volume(v, f)))
}

#[pyfunction]
fn mesh_transform<'py>(
    py: Python<'py>,
    vertices: PyReadonlyArray2<'py, f64>,
    matrix: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let v = vec3s(&vertices, "vertices")?;
    if matrix.shape() != [4, 4] {
        return Err(PyValueError::new_err(format!(
            "matrix: expected a 4x4 homogeneous matrix, got shape {:?}",
            matrix.shape()
        )));
    }
    let a = matrix.as_array();
    let m: [[f64; 4]; 4] = std::array::from_fn(|i| std::array::from_fn(|j| a[[i, j]]));
    let out = run_released(py, || Ok(mesh::transform(v, &m)))?;
    to_array3(py, out)
}

#[pyfunction]
fn mesh_weld<'py>(
    py: Python<'py>,
    corners: PyReadonlyArray2<'py, f64>,
) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<i32>>)> {
    let c = vec3s(&corners, "corners")?;
    if c.len() % 3 != 0 {
        return Err(PyValueError::new_err(format!(
            "v1: a triangle soup needs a multiple of 3 rows, got {}",
            c.len()
        )));
    }
    let (v, f) = run_released(py, || Ok(mesh::weld_exact(c)))?;
    Ok((to_array3(py, v)?, faces_to_array(py, f)?))
}

#[pyfunction]
fn mesh_gather<'py>(
    py: Python<'py>,
    vertices: PyReadonlyArray2<'py, f64>,
    faces_: PyReadonlyArray2<'py, i32>,
) -> PyResult<(
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
)> {
    let v = vec3s(&vertices, "vertices")?;
    let f = faces(&faces_, "faces")?;
    let [a, b, c] = run_released(py, || Ok(mesh::gather_corners(v, f)))?;
    Ok((to_array3(py, a)?, to_array3(py, b)?, to_array3(py, c)?))
}

#[pyfunction]
fn mesh_census<'py>(
    py: Python<'py>,
    faces_: PyReadonlyArray2<'py, i32>,
) -> PyResult<Bound<'py, PyDict>> {
    let f = faces(&faces_, "faces")?;
    let c = run_released(py, || Ok(mesh::edge_census(f)))?;
    let d = PyDict::new(py);
    d.set_item("vertices", c.vertices)?;
    d.set_item("edges", c.edges)?;
    d.set_item("faces", c.faces)?;
    d.set_item("boundary", c.boundary)?;
    d.set_item("manifold", c.manifold)?;
    d.set_item("nonmanifold", c.nonmanifold)?;
    d.set_item("inconsistent", c.inconsistent)?;
    d.set_item("duplicate_faces", c.duplicate_faces)?;
    d.set_item("euler", c.euler())?;
    Ok(d)
}

#[pyfunction]
fn mesh_components<'py>(
    py: Python<'py>,
    faces_: PyReadonlyArray2<'py, i32>,
    n_vertices: usize,
) -> PyResult<(Bound<'py, PyArray1<u32>>, usize)> {
    let f = faces(&faces_, "faces")?;
    let (lab, n) = run_released(py, || {
        if let Some(bad) = f.iter().flatten().find(|&&k| k as usize >= n_vertices) {
            return Err(misc3d_core::Error::value(
                "faces",
                format!("index {bad} beyond the {n_vertices} vertices"),
            ));
        }
        Ok(mesh::face_components(f, n_vertices))
    })?;
    Ok((PyArray1::from_vec(py, lab), n))
}

#[pyfunction]
fn mesh_submesh<'py>(
    py: Python<'py>,
    vertices: PyReadonlyArray2<'py, f64>,
    faces_: PyReadonlyArray2<'py, i32>,
    keep: PyReadonlyArray1<'py, bool>,
) -> PyResult<(
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<i32>>,
    Bound<'py, PyArray1<u32>>,
)> {
    let v = vec3s(&vertices, "vertices")?;
    let f = faces(&faces_, "faces")?;
    let k = keep.as_slice()?;
    if k.len() != f.len() {
        return Err(PyValueError::new_err("keep: one flag per face expected"));
    }
    let (sv, sf, old) = run_released(py, || {
        mesh::validate(v, f)?;
        Ok(mesh::submesh(v, f, |i| k[i]))
    })?;
    Ok((
        to_array3(py, sv)?,
        faces_to_array(py, sf)?,
        PyArray1::from_vec(py, old),
    ))
}

/// A grid mesh (surface_triangles, parametric3d): `points` is `(nx * ny, 3)` with `i` fastest
/// and may hold NaN; returns vertices, faces and the number of dropped triangles.
#[pyfunction]
fn grid_mesh<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f64>,
    nx: usize,
    ny: usize,
) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<i32>>, usize)> {
    let p = vec3s(&points, "points")?;
    let (v, f, dropped) = run_released(py, || misc3d_core::surface::grid_mesh(p, nx, ny))?;
    Ok((to_array3(py, v)?, faces_to_array(py, f)?, dropped))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(grid_mesh, m)?)?;
    m.add_function(wrap_pyfunction!(mesh_validate, m)?)?;
    m.add_function(wrap_pyfunction!(mesh_face_normals, m)?)?;
    m.add_function(wrap_pyfunction!(mesh_vertex_normals, m)?)?;
    m.add_function(wrap_pyfunction!(mesh_area, m)?)?;
    m.add_function(wrap_pyfunction!(mesh_signed_volume, m)?)?;
    m.add_function(wrap_pyfunction!(mesh_transform, m)?)?;
    m.add_function(wrap_pyfunction!(mesh_weld, m)?)?;
    m.add_function(wrap_pyfunction!(mesh_gather, m)?)?;
    m.add_function(wrap_pyfunction!(mesh_census, m)?)?;
    m.add_function(wrap_pyfunction!(mesh_components, m)?)?;
    m.add_function(wrap_pyfunction!(mesh_submesh, m)?)?;
    Ok(())
}
