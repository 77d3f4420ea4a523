//! Builders: points/lines tetrahedra and the 3-D kernel density estimate.

use misc3d_core::{kde, tetra};
use numpy::{PyArray1, PyArray2, PyArray3, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;

use crate::convert::{faces_to_array, to_array3, vec3s};
use crate::errors::{run_interruptible, run_released};

type Mesh<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<i32>>);

/// Tetrahedra centred on `points` (`(K, 3)`), `size` a multiple of the range per axis.
#[pyfunction]
fn tetra_points<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f64>,
    size: [f64; 3],
) -> PyResult<Mesh<'py>> {
    let p = vec3s(&points, "x, y, z")?;
    let (v, f) = run_released(py, || tetra::points_tetrahedra(p, size))?;
    Ok((to_array3(py, v)?, faces_to_array(py, f)?))
}

/// Tetrahedra along segments `starts[k] → ends[k]` (both `(K, 3)`).
#[pyfunction]
#[pyo3(signature = (starts, ends, lwd, delta=None))]
fn tetra_lines<'py>(
    py: Python<'py>,
    starts: PyReadonlyArray2<'py, f64>,
    ends: PyReadonlyArray2<'py, f64>,
    lwd: [f64; 3],
    delta: Option<[f64; 3]>,
) -> PyResult<Mesh<'py>> {
    let s = vec3s(&starts, "x, y, z")?;
    let e = vec3s(&ends, "x, y, z")?;
    let (v, f) = run_released(py, || tetra::lines_tetrahedra(s, e, delta, lwd))?;
    Ok((to_array3(py, v)?, faces_to_array(py, f)?))
}

/// The Bresenham points along segments (what `tetra_lines` centres its tetrahedra on).
#[pyfunction]
#[pyo3(signature = (starts, ends, delta=None))]
fn tetra_line_points<'py>(
    py: Python<'py>,
    starts: PyReadonlyArray2<'py, f64>,
    ends: PyReadonlyArray2<'py, f64>,
    delta: Option<[f64; 3]>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let s = vec3s(&starts, "x, y, z")?;
    let e = vec3s(&ends, "x, y, z")?;
    let p = run_released(py, || tetra::line_points(s, e, delta))?;
    to_array3(py, p)
}

type KdeOut<'py> = (
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray3<f64>>,
    [f64; 3],
);

/// misc3d's kde3d: `(gx, gy, gz, d, h)`, `d` of shape `n`.
#[pyfunction]
#[pyo3(signature = (x, y, z, n, h=None, lims=None))]
fn kde3d_grid<'py>(
    py: Python<'py>,
    x: PyReadonlyArray1<'py, f64>,
    y: PyReadonlyArray1<'py, f64>,
    z: PyReadonlyArray1<'py, f64>,
    n: [usize; 3],
    h: Option<[f64; 3]>,
    lims: Option<[f64; 6]>,
) -> PyResult<KdeOut<'py>> {
    let (xs, ys, zs) = (x.as_slice()?, y.as_slice()?, z.as_slice()?);
    // points x grid points: Ctrl-C stops the large estimates
    let work = xs
        .len()
        .saturating_mul(n[0].saturating_mul(n[1]).saturating_mul(n[2]));
    let k = run_interruptible(py, work >= 1 << 24, "kde3d", || {
        kde::kde3d(xs, ys, zs, h, n, lims)
    })?;
    let d = PyArray1::from_vec(py, k.d).reshape([n[0], n[1], n[2]])?;
    Ok((
        PyArray1::from_vec(py, k.x),
        PyArray1::from_vec(py, k.y),
        PyArray1::from_vec(py, k.z),
        d,
        k.h,
    ))
}

/// MASS's `bandwidth.nrd` of a 1-D array.
#[pyfunction]
fn kde_bandwidth_nrd(py: Python<'_>, x: PyReadonlyArray1<'_, f64>) -> PyResult<f64> {
    let xs = x.as_slice()?;
    run_released(py, || {
        if xs.len() < 2 || xs.iter().any(|v| !v.is_finite()) {
            return Err(misc3d_core::Error::value(
                "x",
                "need at least 2 finite values",
            ));
        }
        Ok(kde::bandwidth_nrd(xs))
    })
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(tetra_points, m)?)?;
    m.add_function(wrap_pyfunction!(tetra_lines, m)?)?;
    m.add_function(wrap_pyfunction!(tetra_line_points, m)?)?;
    m.add_function(wrap_pyfunction!(kde3d_grid, m)?)?;
    m.add_function(wrap_pyfunction!(kde_bandwidth_nrd, m)?)?;
    Ok(())
}
