//! One block of a chunked volume (Dask tasks): its cells contoured exactly as the whole
//! volume's, with each vertex's global key (see `misc3d_core::isosurface::block`).

use misc3d_core::isosurface::block::{contour_block, BlockShare};
use numpy::{PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray3};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;

use crate::convert::{faces_to_array, to_array3};
use crate::errors::run_released_serial;

type BlockArrays<'py> = (
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray2<i32>>,
    Bound<'py, PyArray1<u64>>,
    Bound<'py, PyArray1<u64>>,
    Bound<'py, PyArray1<i64>>,
);

/// The share `(vertices, normals, faces, foreign, seam_keys, seam_ranks)` of the mesh of the
/// cells `cells[a][0]..cells[a][1]` (block point indices per axis) of `vol`, a block with its
/// halo whose first point is the volume's point `origin`, in a volume of `dims` points (see
/// `BlockShare`: the owned vertices, faces whose ids past them index `foreign`, the sorted keys
/// of the vertices other blocks own, and the sorted keys and ids of the owned vertices other
/// blocks make). `x, y, z` are the block's grid values. Runs on the calling thread alone (a
/// Dask task is one thread's work), without the GIL.
#[pyfunction]
#[pyo3(signature = (vol, level, x, y, z, mask, cells, origin, dims))]
#[allow(clippy::too_many_arguments)]
fn contour3d_block<'py>(
    py: Python<'py>,
    vol: &Bound<'py, PyAny>,
    level: f64,
    x: PyReadonlyArray1<'py, f64>,
    y: PyReadonlyArray1<'py, f64>,
    z: PyReadonlyArray1<'py, f64>,
    mask: Option<PyReadonlyArray3<'py, bool>>,
    cells: [[usize; 2]; 3],
    origin: [usize; 3],
    dims: [usize; 3],
) -> PyResult<BlockArrays<'py>> {
    let (gx, gy, gz) = (x.as_slice()?, y.as_slice()?, z.as_slice()?);
    let m = mask.as_ref().map(|m| m.as_array());
    macro_rules! dispatch {
        ($($t:ty),*) => {
            $(
                if let Ok(a) = vol.extract::<PyReadonlyArray3<'py, $t>>() {
                    let v = a.as_array();
                    let mesh = run_released_serial(py, || {
                        contour_block(v, level, [gx, gy, gz], m, cells, origin, dims)
                            .map(|b| b.share())
                    })?;
                    return arrays(py, mesh);
                }
            )*
        };
    }
    dispatch!(f64, f32, u8, bool, i32, i64, i16, i8, u16, u32, u64);
    Err(PyTypeError::new_err(
        "f: expected a 3D array of a real dtype (float32/64, integers or bool) in native byte order",
    ))
}

fn arrays(py: Python<'_>, m: BlockShare) -> PyResult<BlockArrays<'_>> {
    Ok((
        to_array3(py, m.vertices)?,
        to_array3(py, m.normals)?,
        faces_to_array(py, m.faces)?,
        PyArray1::from_vec(py, m.foreign),
        PyArray1::from_vec(py, m.seam_keys),
        PyArray1::from_vec(py, m.seam_ranks.into_iter().map(i64::from).collect()),
    ))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(contour3d_block, m)?)?;
    Ok(())
}
