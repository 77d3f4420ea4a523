//! Volumes: image3d's point selection and slices3d's three-plane pictures.
//!
//! Volumes cross as numpy's own strided views in their own dtype (no copy, any memory order).

use misc3d_core::volume::{self as vol, Scalar, Voxels};
use numpy::ndarray::{ArrayView4, Axis as NdAxis, Ix4};
use numpy::{
    PyArray1, PyArray3, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArrayDyn,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::run_released;

/// A numpy volume viewed through the core's [`Voxels`] trait.
struct NdVox<'a, T> {
    view: ArrayView4<'a, T>,
    four_d: bool,
}

impl<T: Scalar> Voxels for NdVox<'_, T> {
    fn dims(&self) -> [usize; 4] {
        let s = self.view.shape();
        [s[0], s[1], s[2], s[3]]
    }
    #[inline]
    fn get(&self, i: usize, j: usize, k: usize, t: usize) -> f64 {
        self.view[[i, j, k, t]].to_f64()
    }
    fn is_4d(&self) -> bool {
        self.four_d
    }
    fn memory_order(&self) -> [usize; 3] {
        let s = self.view.strides();
        vol::order_from_strides([0, 1, 2].map(|a| s[a].unsigned_abs()))
    }
}

macro_rules! vol_enum {
    ($($v:ident => $t:ty),* $(,)?) => {
        /// A 3D or 4D numpy array of any supported dtype.
        enum Vol<'py> { $($v(PyReadonlyArrayDyn<'py, $t>)),* }

        impl<'py> Vol<'py> {
            fn extract(obj: &Bound<'py, PyAny>, arg: &str) -> PyResult<Self> {
                $(if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<'py, $t>>() {
                    return check_ndim(Vol::$v(a), arg);
                })*
                Err(PyTypeError::new_err(format!(
                    "{arg}: expected a numpy array of a real dtype, got {}",
                    obj.get_type().name()?
                )))
            }
            fn ndim(&self) -> usize {
                match self { $(Vol::$v(a) => a.ndim()),* }
            }
            fn voxels(&self) -> PyResult<Box<dyn Voxels + Send + '_>> {
                match self { $(Vol::$v(a) => Ok(Box::new(nd_vox(a.as_array())?))),* }
            }
        }
    };
}

vol_enum!(
    F64 => f64, F32 => f32, I8 => i8, I16 => i16, I32 => i32, I64 => i64,
    U8 => u8, U16 => u16, U32 => u32, U64 => u64, Bool => bool,
);

fn check_ndim<'py>(v: Vol<'py>, arg: &str) -> PyResult<Vol<'py>> {
    let n = v.ndim();
    if n == 3 || n == 4 {
        Ok(v)
    } else {
        Err(PyValueError::new_err(format!(
            "{arg}: expected a 3D or 4D array, got {n} dimensions"
        )))
    }
}

fn nd_vox<T>(a: numpy::ndarray::ArrayViewD<'_, T>) -> PyResult<NdVox<'_, T>> {
    let four_d = a.ndim() == 4;
    if a.shape().contains(&0) {
        return Err(PyValueError::new_err(format!(
            "vol: empty axis in shape {:?}",
            a.shape()
        )));
    }
    let a = if four_d { a } else { a.insert_axis(NdAxis(3)) };
    let view = a
        .into_dimensionality::<Ix4>()
        .map_err(|e| PyValueError::new_err(format!("vol: {e}")))?;
    Ok(NdVox { view, four_d })
}

fn colors(a: &PyReadonlyArray2<'_, f64>, arg: &str) -> PyResult<Vec<[f64; 4]>> {
    if a.shape()[1] != 4 || a.shape()[0] == 0 {
        return Err(PyValueError::new_err(format!(
            "{arg}: expected an (n, 4) RGBA array with n >= 1, got shape {:?}",
            a.shape()
        )));
    }
    let a = a.as_array();
    Ok(a.rows()
        .into_iter()
        .map(|r| [r[0], r[1], r[2], r[3]])
        .collect())
}

fn static_arg(arg: &str) -> &'static str {
    match arg {
        "rlim1" => "rlim1",
        "rlim2" => "rlim2",
        "vlim" => "vlim",
        _ => "lim",
    }
}

/// Quantiles (R's type 7) of the non-NaN values of a volume.
#[pyfunction]
fn volume_quantiles(py: Python<'_>, v: &Bound<'_, PyAny>, probs: Vec<f64>) -> PyResult<Vec<f64>> {
    let v = Vol::extract(v, "v")?;
    let vox = v.voxels()?;
    run_released(py, move || vol::quantiles(&*vox, &probs))
}

/// One plane of a volume, `(rows, cols)` float64 with row 0 at the top (the up axis grows
/// upward): the y-z plane at `x = index` for `axis = 0` (y across, z up), x-z for 1, x-y for 2.
#[pyfunction]
#[pyo3(signature = (v, axis, index, t=0))]
fn volume_slice<'py>(
    py: Python<'py>,
    v: &Bound<'py, PyAny>,
    axis: usize,
    index: usize,
    t: usize,
) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
    let ax = *vol::Axis::ALL
        .get(axis)
        .ok_or_else(|| PyValueError::new_err(format!("axis: expected 0, 1 or 2, got {axis}")))?;
    let v = Vol::extract(v, "v")?;
    let vox = v.voxels()?;
    let s = run_released(py, move || vol::extract_slice(&*vox, ax, index, t))?;
    PyArray1::from_vec(py, s.values).reshape([s.height, s.width])
}

/// `rlim` with infinite ends replaced by the volume's finite range.
#[pyfunction]
fn volume_limits(
    py: Python<'_>,
    v: &Bound<'_, PyAny>,
    rlim: (f64, f64),
    arg: &str,
) -> PyResult<(f64, f64)> {
    let arg = static_arg(arg);
    let v = Vol::extract(v, arg)?;
    let vox = v.voxels()?;
    run_released(py, move || vol::resolve_limits(rlim, &*vox, arg))
}

/// image3d's points: `(positions (K, 3) float64, bins (K,) int64)`.
#[pyfunction]
#[pyo3(signature = (v, x, y, z, vlim, ncol, breaks=None, seed=None))]
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
fn image3d_points<'py>(
    py: Python<'py>,
    v: &Bound<'py, PyAny>,
    x: PyReadonlyArray1<'py, f64>,
    y: PyReadonlyArray1<'py, f64>,
    z: PyReadonlyArray1<'py, f64>,
    vlim: (f64, f64),
    ncol: usize,
    breaks: Option<Vec<f64>>,
    seed: Option<u64>,
) -> PyResult<(Bound<'py, numpy::PyArray2<f64>>, Bound<'py, PyArray1<i64>>)> {
    let v = Vol::extract(v, "v")?;
    let vox = v.voxels()?;
    let (x, y, z) = (x.as_slice()?, y.as_slice()?, z.as_slice()?);
    let pts = run_released(py, move || {
        let bins = match &breaks {
            Some(b) => vol::Bins::breaks(b, ncol)?,
            None => vol::Bins::uniform(vlim, ncol, "vlim")?,
        };
        vol::image3d_points(&*vox, x, y, z, &bins, seed)
    })?;
    let bins: Vec<i64> = pts.bins.iter().map(|&b| i64::from(b)).collect();
    Ok((
        crate::convert::to_array3(py, pts.positions)?,
        PyArray1::from_vec(py, bins),
    ))
}

fn layout_dict<'py>(py: Python<'py>, lay: &vol::PlaneLayout) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("width", lay.width)?;
    d.set_item("height", lay.height)?;
    let r = |r: vol::Rect| (r.x, r.y, r.w, r.h);
    d.set_item("title", r(lay.title))?;
    d.set_item("info", r(lay.info))?;
    let planes: Vec<(usize, (f64, f64, f64, f64))> = lay
        .planes
        .iter()
        .map(|p| (p.axis.index(), r(p.rect)))
        .collect();
    d.set_item("planes", planes)?;
    Ok(d)
}

/// The three-plane geometry (`dict`: width, height, title, info, planes = [(axis, rect)]).
#[pyfunction]
fn slices3d_layout<'py>(
    py: Python<'py>,
    dims: [usize; 3],
    spacing: [f64; 3],
    layout: &str,
    width: u32,
    main: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let lay = vol::Layout::parse(layout).map_err(crate::errors::to_py)?;
    let th = vol::title_height(width, main);
    let l = vol::PlaneLayout::new(dims, spacing, lay, width, th).map_err(crate::errors::to_py)?;
    layout_dict(py, &l)
}

/// Draws the three-plane picture: `((H, W, 4) uint8, layout dict)`.
#[pyfunction]
#[pyo3(signature = (vol1, vol2, col1, rlim1, col2, rlim2, alpha, cross, main, bg, spacing, layout, width, index))]
#[allow(clippy::too_many_arguments)]
fn slices3d_render<'py>(
    py: Python<'py>,
    vol1: &Bound<'py, PyAny>,
    vol2: Option<&Bound<'py, PyAny>>,
    col1: PyReadonlyArray2<'py, f64>,
    rlim1: (f64, f64),
    col2: Option<PyReadonlyArray2<'py, f64>>,
    rlim2: Option<(f64, f64)>,
    alpha: f64,
    cross: bool,
    main: String,
    bg: [f64; 4],
    spacing: [f64; 3],
    layout: &str,
    width: u32,
    index: [usize; 4],
) -> PyResult<(Bound<'py, PyArray3<u8>>, Bound<'py, PyDict>)> {
    let v1 = Vol::extract(vol1, "vol1")?;
    let v2 = vol2.map(|v| Vol::extract(v, "vol2")).transpose()?;
    let c1 = colors(&col1, "col1")?;
    let c2 = col2.as_ref().map(|c| colors(c, "col2")).transpose()?;
    let layout = vol::Layout::parse(layout).map_err(crate::errors::to_py)?;
    let b1 = v1.voxels()?;
    let b2 = v2.as_ref().map(|v| v.voxels()).transpose()?;
    let (pic, lay) = run_released(py, move || {
        let scale1 = vol::ColorScale::new(c1, rlim1, "rlim1")?;
        let scale2 = match (c2, rlim2) {
            (Some(c), Some(l)) => Some(vol::ColorScale::new(c, l, "rlim2")?),
            _ => None,
        };
        let style = vol::SlicesStyle {
            scale1,
            scale2,
            alpha,
            cross,
            main,
            bg,
            spacing,
            layout,
            width,
        };
        vol::render_slices(&*b1, b2.as_deref().map(|b| b as &dyn Voxels), &style, index)
    })?;
    let (w, h) = (pic.width as usize, pic.height as usize);
    let arr = PyArray1::from_vec(py, pic.rgba).reshape([h, w, 4])?;
    Ok((arr, layout_dict(py, &lay)?))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(volume_quantiles, m)?)?;
    m.add_function(wrap_pyfunction!(volume_limits, m)?)?;
    m.add_function(wrap_pyfunction!(volume_slice, m)?)?;
    m.add_function(wrap_pyfunction!(image3d_points, m)?)?;
    m.add_function(wrap_pyfunction!(slices3d_layout, m)?)?;
    m.add_function(wrap_pyfunction!(slices3d_render, m)?)?;
    Ok(())
}
