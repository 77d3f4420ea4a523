//! Isosurfaces: the marching cubes 33 kernel on a numpy volume of any real dtype and layout.

use misc3d_core::isosurface::{contour_parts, count_vertices, reuse, Contoured};
use misc3d_core::IsoMesh;
use numpy::ndarray::ArrayView2;
use numpy::{PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray3};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;

use crate::convert::to_array3;
use crate::errors::{run_interruptible, run_released};

type MeshArrays<'py> = (
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray2<i32>>,
);

/// `(vertices, normals, faces)` of the isosurface `vol = level`: float32 `(V, 3)` vertices
/// mapped through the grids, float32 unit normals toward decreasing values, int32 faces.
/// `vol` is read in place (its own dtype and strides, memmaps included); the GIL is released.
#[pyfunction]
#[pyo3(signature = (vol, level, x, y, z, mask=None))]
fn contour3d_mesh<'py>(
    py: Python<'py>,
    vol: &Bound<'py, PyAny>,
    level: f64,
    x: PyReadonlyArray1<'py, f64>,
    y: PyReadonlyArray1<'py, f64>,
    z: PyReadonlyArray1<'py, f64>,
    mask: Option<PyReadonlyArray3<'py, bool>>,
) -> PyResult<MeshArrays<'py>> {
    let (gx, gy, gz) = (x.as_slice()?, y.as_slice()?, z.as_slice()?);
    let m = mask.as_ref().map(|m| m.as_array());
    macro_rules! dispatch {
        ($($t:ty),*) => {
            $(
                if let Ok(a) = vol.extract::<PyReadonlyArray3<'py, $t>>() {
                    let v = a.as_array();
                    // Ctrl-C stops volumes of 2M cells and more (a few ms below that)
                    let big = v.len() >= 1 << 21;
                    let parts = run_interruptible(py, big, "contour3d", || contour_parts(v, level, [gx, gy, gz], m))?;
                    return finish(py, parts);
                }
            )*
        };
    }
    dispatch!(f64, f32, u8, bool, i32, i64, i16, i8, u16, u32, u64);
    Err(PyTypeError::new_err(
        "f: expected a 3D array of a real dtype (float32/64, integers or bool) in native byte order",
    ))
}

/// The number of vertices the isosurfaces at all `levels` have together (see
/// `misc3d_core::isosurface::count_vertices`): the estimate `contour3d` checks against the
/// output limit before it makes large outputs. The GIL is released.
#[pyfunction]
fn contour_vertex_count<'py>(
    py: Python<'py>,
    vol: &Bound<'py, PyAny>,
    levels: PyReadonlyArray1<'py, f64>,
) -> PyResult<u64> {
    let lv = levels.as_slice()?;
    macro_rules! dispatch {
        ($($t:ty),*) => {
            $(
                if let Ok(a) = vol.extract::<PyReadonlyArray3<'py, $t>>() {
                    let v = a.as_array();
                    // interruptible as contouring is: Ctrl-C stops the count too
                    let big = v.len() >= 1 << 21;
                    return run_interruptible(py, big, "contour3d", || Ok(count_vertices(v, lv)));
                }
            )*
        };
    }
    dispatch!(f64, f32, u8, bool, i32, i64, i16, i8, u16, u32, u64);
    Err(PyTypeError::new_err(
        "f: expected a 3D array of a real dtype (float32/64, integers or bool) in native byte order",
    ))
}

/// The mesh as numpy arrays. A mesh past 4 MiB, gathered by the kernel as it was made, is
/// handed over as it is (no copy); a small one is gathered into arrays that numpy allocates
/// (it asks the kernel for huge pages for large arrays, so that writing a mesh costs few page
/// faults), filled without the GIL.
fn finish(py: Python<'_>, parts: Contoured) -> PyResult<MeshArrays<'_>> {
    if let Contoured::Mesh(mesh) = parts {
        return owned(py, mesh);
    }
    let (nv, nf) = parts.counts();
    let vertices = huge_zeros::<f32>(py, nv)?;
    let normals = huge_zeros::<f32>(py, nv)?;
    let faces = huge_zeros::<i32>(py, nf)?;
    {
        let (mut v, mut n, mut f) = (vertices.readwrite(), normals.readwrite(), faces.readwrite());
        let (v, n, f) = (v.as_slice_mut()?, n.as_slice_mut()?, f.as_slice_mut()?);
        let f: &mut [u32] = bytemuck::cast_slice_mut(f);
        let (v, n, f) = (
            v.as_chunks_mut::<3>().0,
            n.as_chunks_mut::<3>().0,
            f.as_chunks_mut::<3>().0,
        );
        run_released(py, || parts.fill(v, n, f))?;
    }
    Ok((vertices, normals, faces))
}

/// A zeroed `(n, 3)` numpy array. A large one is a view into a slightly larger array (which
/// numpy backs with huge pages where it can), starting at its first 2 MiB boundary: then every
/// page the mesh touches is a huge page, where numpy's own array would begin and end with up to
/// 2 MiB of small pages each (about a thousand page faults per array when the memory is
/// fresh; a 256^3 sphere's call went from 2535 to 80 faults).
fn huge_zeros<T: numpy::Element>(py: Python<'_>, n: usize) -> PyResult<Bound<'_, PyArray2<T>>> {
    const HUGE: usize = 2 << 20;
    let row = 3 * std::mem::size_of::<T>();
    if n * row < HUGE {
        return Ok(PyArray2::<T>::zeros(py, [n, 3], false));
    }
    // Rows of slack before and after: the first boundary lies within the first 2 MiB, and the
    // last huge page the view touches ends within the array. (Made through numpy's Python
    // API, so that a failed allocation is a MemoryError, not a panic.)
    let slack = HUGE.div_ceil(row) + 1;
    let np = py.import("numpy")?;
    let dtype = numpy::dtype::<T>(py);
    let big = np
        .call_method1("zeros", ((n + 2 * slack, 3), dtype))?
        .cast_into::<PyArray2<T>>()?;
    let at = big.data() as usize;
    let skip = (at.next_multiple_of(HUGE) - at).div_ceil(row);
    let view = big.get_item(pyo3::types::PySlice::new(
        py,
        skip as isize,
        (skip + n) as isize,
        1,
    ))?;
    Ok(view.cast_into::<PyArray2<T>>()?)
}

/// Hands the mesh's own buffers to numpy (no copy); large ones go back to the kernel's
/// shelves when numpy frees them (see `misc3d_core::isosurface::reuse`).
fn owned(py: Python<'_>, mesh: IsoMesh) -> PyResult<MeshArrays<'_>> {
    let faces: Vec<[i32; 3]> = bytemuck::cast_vec(mesh.faces);
    Ok((
        lent(py, mesh.vertices)?,
        lent(py, mesh.normals)?,
        lent(py, faces)?,
    ))
}

/// The owner of a large mesh array lent to numpy: it gives the array back for reuse when
/// numpy lets go of it.
#[pyclass(frozen, module = "misc3d._misc3d")]
struct LentRows {
    /// The rows' bits (float32 vertices or normals, or int32 faces: 12 bytes a row).
    bits: Vec<[u32; 3]>,
    /// Float32 rows, which go back to the vertex shelf (else to the face shelf).
    float: bool,
}

impl Drop for LentRows {
    fn drop(&mut self) {
        let bits = std::mem::take(&mut self.bits);
        if self.float {
            reuse::give::<[f32; 3]>(bytemuck::cast_vec(bits));
        } else {
            reuse::give(bits);
        }
    }
}

/// `v` as an `(n, 3)` numpy array over its own buffer: large ones owned by a [`LentRows`],
/// small ones by numpy's usual owner (freed as usual).
fn lent<T: numpy::Element + bytemuck::Pod>(
    py: Python<'_>,
    v: Vec<[T; 3]>,
) -> PyResult<Bound<'_, PyArray2<T>>> {
    if v.capacity() * 3 * std::mem::size_of::<T>() < reuse::MIN_BYTES {
        return to_array3(py, v);
    }
    let float = std::any::TypeId::of::<T>() == std::any::TypeId::of::<f32>();
    let owner = Bound::new(
        py,
        LentRows {
            bits: bytemuck::cast_vec(v),
            float,
        },
    )?;
    let rows: &[T] = bytemuck::cast_slice(&owner.get().bits);
    let view = ArrayView2::from_shape((rows.len() / 3, 3), rows)
        .map_err(|e| PyValueError::new_err(format!("mesh array: {e}")))?;
    #[allow(unsafe_code)]
    // SAFETY: numpy's array points into the buffer of the `Vec` that `owner` holds, and
    // `owner` becomes the array's base object: the buffer lives as long as the array (it
    // leaves `owner` only in `Drop`, when numpy has released the array and every view of
    // it). `owner` is frozen and the `Vec` is never resized or read through Rust while
    // lent, so writes from Python into the array alias nothing Rust relies on.
    let a = unsafe { PyArray2::borrow_from_array(&view, owner.clone().into_any()) };
    Ok(a)
}

/// The bytes of large mesh arrays kept for reuse now (see `misc3d_core::isosurface::reuse`);
/// with `release`, frees them first. For tests.
#[pyfunction]
#[pyo3(signature = (release=false))]
fn _kept_mesh_bytes(release: bool) -> usize {
    if release {
        reuse::release();
    }
    reuse::kept_bytes()
}

/// Sets the mesh size (bytes, projected from the chunks made so far) past which the kernel
/// gathers a mesh into its own arrays as it makes it, instead of holding the chunks for
/// numpy's arrays (default 4 MiB), and returns the previous one. For tests: both ways give
/// the same mesh.
#[pyfunction]
fn _set_contour_hold_limit(bytes: usize) -> usize {
    misc3d_core::isosurface::set_hold_limit(bytes)
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(contour3d_mesh, m)?)?;
    m.add_function(wrap_pyfunction!(contour_vertex_count, m)?)?;
    m.add_function(wrap_pyfunction!(_set_contour_hold_limit, m)?)?;
    m.add_function(wrap_pyfunction!(_kept_mesh_bytes, m)?)?;
    m.add_class::<LentRows>()?;
    Ok(())
}
