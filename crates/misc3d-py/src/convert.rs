//! Array conversions between numpy and the core's slice types, without copies where the
//! memory layout allows.

use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// Views a C-contiguous `(n, N)` array as `&[[T; N]]`; `kind` names its rows in the message
/// (`""`, `" index"`, `" RGBA"`).
pub(crate) fn rows<'a, T: numpy::Element, const N: usize>(
    a: &'a PyReadonlyArray2<'_, T>,
    arg: &str,
    kind: &str,
) -> PyResult<&'a [[T; N]]> {
    if a.shape()[1] != N {
        return Err(PyValueError::new_err(format!(
            "{arg}: expected an (n, {N}){kind} array, got shape {:?}",
            a.shape()
        )));
    }
    let s = a
        .as_slice()
        .map_err(|_| PyValueError::new_err(format!("{arg}: array must be C-contiguous")))?;
    Ok(s.as_chunks::<N>().0)
}

/// Views a C-contiguous `(n, 3)` float64 array as `&[[f64; 3]]`.
pub(crate) fn vec3s<'a>(a: &'a PyReadonlyArray2<'_, f64>, arg: &str) -> PyResult<&'a [[f64; 3]]> {
    rows(a, arg, "")
}

/// Views a C-contiguous `(n, 4)` float64 array of RGBA colours as `&[[f64; 4]]`.
pub(crate) fn rgba_rows<'a>(
    a: &'a PyReadonlyArray2<'_, f64>,
    arg: &str,
) -> PyResult<&'a [[f64; 4]]> {
    rows(a, arg, " RGBA")
}

/// Views a C-contiguous `(n, 3)` int32 array of non-negative indices as `&[[u32; 3]]`.
pub(crate) fn faces<'a>(a: &'a PyReadonlyArray2<'_, i32>, arg: &str) -> PyResult<&'a [[u32; 3]]> {
    let s = rows::<i32, 3>(a, arg, " index")?.as_flattened();
    // The OR of all indices is negative iff one is (a loop that vectorises); then find it.
    if s.iter().fold(0i32, |acc, &k| acc | k) < 0 {
        let i = s.iter().position(|&k| k < 0).unwrap_or(0);
        return Err(PyValueError::new_err(format!(
            "{arg}: indices must be non-negative, found {} at flat position {i}",
            s[i]
        )));
    }
    let u: &[u32] = bytemuck::cast_slice(s);
    Ok(u.as_chunks::<3>().0)
}

/// Moves `(n, 3)` rows into a new numpy array without copying the buffer.
pub(crate) fn to_array3<'py, T: numpy::Element>(
    py: Python<'py>,
    v: Vec<[T; 3]>,
) -> PyResult<Bound<'py, PyArray2<T>>> {
    to_rows(py, v)
}

/// Moves `(n, N)` rows into a new numpy array without copying the buffer.
pub(crate) fn to_rows<'py, T: numpy::Element, const N: usize>(
    py: Python<'py>,
    v: Vec<[T; N]>,
) -> PyResult<Bound<'py, PyArray2<T>>> {
    let n = v.len();
    PyArray1::from_vec(py, v.into_flattened()).reshape([n, N])
}

/// Moves faces into a new `(n, 3)` int32 numpy array without copying the buffer.
pub(crate) fn faces_to_array<'py>(
    py: Python<'py>,
    f: Vec<[u32; 3]>,
) -> PyResult<Bound<'py, PyArray2<i32>>> {
    let n = f.len();
    let flat: Vec<i32> = bytemuck::cast_vec(f.into_flattened());
    PyArray1::from_vec(py, flat).reshape([n, 3])
}
