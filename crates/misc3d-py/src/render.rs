//! The software renderer: view transform, lighting, composing and rasterising, PNG/SVG.
//!
//! The pipeline is split so a Python lighting function can run between the steps:
//! `render_prepare` → `Prepared.light_builtin` or `Prepared.lighting_inputs` + `Prepared.set_lit`
//! → `Prepared.compose` → `Picture.raster` / `Picture.svg`.

use misc3d_core::lighting::{self, Light, LightingKind, Material, Paint};
use misc3d_core::raster::scene::{
    self, ComposeOptions, MeshInput, PointsInput, Prepared as CorePrepared, Verts, ViewSpec,
};
use misc3d_core::raster::{self, svg, Picture as CorePicture, RasterOptions};
use misc3d_core::view::{Axis, Frame, Framing, Mat4};
use numpy::{
    PyArray1, PyArray2, PyArray3, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2,
    PyReadonlyArray3, PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};

use crate::convert::{faces, rgba_rows, to_array3, to_rows, vec3s};
use crate::errors::{run_interruptible, run_released, run_released_serial};

/// Work (triangles, pixels) from which a call can be stopped with Ctrl-C: below it a call
/// takes a few milliseconds and skips the helper thread that watches for signals.
const BIG_WORK: usize = 1 << 20;

fn slice1<'a>(a: &'a PyReadonlyArray1<'_, f64>, arg: &str) -> PyResult<&'a [f64]> {
    a.as_slice()
        .map_err(|_| PyValueError::new_err(format!("{arg}: array must be contiguous")))
}

fn material_of(t: (f64, f64, f64, f64, f64)) -> Material {
    Material::new(t.0, t.1, t.2, t.3, t.4)
}

fn kind_of(s: &str) -> PyResult<LightingKind> {
    match s {
        "phong" => Ok(LightingKind::Phong),
        "persp" => Ok(LightingKind::Persp),
        _ => Err(PyValueError::new_err(format!(
            "lighting: unknown built-in {s:?}"
        ))),
    }
}

enum VArr<'py> {
    F64(PyReadonlyArray2<'py, f64>),
    F32(PyReadonlyArray2<'py, f32>),
}

struct MeshArrays<'py> {
    v: VArr<'py>,
    f: PyReadonlyArray2<'py, i32>,
    color: PyReadonlyArray2<'py, f64>,
    color2: Option<PyReadonlyArray2<'py, f64>>,
    alpha: PyReadonlyArray1<'py, f64>,
    fill: bool,
    col_mesh: Option<PyReadonlyArray2<'py, f64>>,
    smooth: u32,
    material: Material,
}

fn get<'py, T: FromPyObjectOwned<'py>>(d: &Bound<'py, PyDict>, k: &str) -> PyResult<T> {
    match d.get_item(k)? {
        Some(v) => v
            .extract::<T>()
            .map_err(|_| PyTypeError::new_err(format!("scene: bad {k}"))),
        None => Err(PyValueError::new_err(format!("scene: missing {k}"))),
    }
}

fn mesh_arrays<'py>(d: &Bound<'py, PyDict>) -> PyResult<MeshArrays<'py>> {
    let vo = d
        .get_item("vertices")?
        .ok_or_else(|| PyValueError::new_err("scene: missing vertices"))?;
    let v = if let Ok(a) = vo.extract::<PyReadonlyArray2<'py, f64>>() {
        VArr::F64(a)
    } else {
        VArr::F32(vo.extract::<PyReadonlyArray2<'py, f32>>().map_err(|_| {
            PyTypeError::new_err("vertices: expected an (n, 3) float64 or float32 array")
        })?)
    };
    Ok(MeshArrays {
        v,
        f: get(d, "faces")?,
        color: get(d, "color")?,
        color2: get(d, "color2")?,
        alpha: get(d, "alpha")?,
        fill: get(d, "fill")?,
        col_mesh: get(d, "col_mesh")?,
        smooth: get(d, "smooth")?,
        material: material_of(get(d, "material")?),
    })
}

fn verts_of<'a>(v: &'a VArr<'_>) -> PyResult<Verts<'a>> {
    match v {
        VArr::F64(a) => Ok(Verts::F64(vec3s(a, "vertices")?)),
        VArr::F32(a) => {
            if a.shape()[1] != 3 {
                return Err(PyValueError::new_err("vertices: expected an (n, 3) array"));
            }
            let s = a
                .as_slice()
                .map_err(|_| PyValueError::new_err("vertices: array must be C-contiguous"))?;
            Ok(Verts::F32(s.as_chunks::<3>().0))
        }
    }
}

fn mat4(a: &PyReadonlyArray2<'_, f64>, arg: &str) -> PyResult<Mat4> {
    if a.shape() != [4, 4] {
        return Err(PyValueError::new_err(format!(
            "{arg}: expected a 4x4 matrix, got shape {:?}",
            a.shape()
        )));
    }
    let mut m = [[0.0; 4]; 4];
    let v = a.as_array();
    for i in 0..4 {
        for j in 0..4 {
            m[i][j] = v[[i, j]];
        }
    }
    Ok(m)
}

fn mat_to_py<'py>(py: Python<'py>, m: &Mat4) -> PyResult<Bound<'py, PyArray2<f64>>> {
    to_rows(py, m.to_vec())
}

/// A scene in view coordinates, lit or waiting for its colours.
#[pyclass(module = "misc3d._misc3d")]
struct Prepared {
    inner: CorePrepared,
}

/// Builds the view and prepares every object (misc3d's `drawScene` up to lighting).
#[pyfunction]
#[pyo3(signature = (meshes, points, lims, screen, scale, aspect, r_mat, add, distance))]
#[allow(clippy::too_many_arguments)]
fn render_prepare(
    py: Python<'_>,
    meshes: Vec<Bound<'_, PyDict>>,
    points: Vec<Bound<'_, PyDict>>,
    lims: [Option<(f64, f64)>; 3],
    screen: Vec<(String, f64)>,
    scale: bool,
    aspect: (f64, f64),
    r_mat: PyReadonlyArray2<'_, f64>,
    add: bool,
    distance: f64,
) -> PyResult<Prepared> {
    let arrays: Vec<MeshArrays<'_>> = meshes.iter().map(mesh_arrays).collect::<PyResult<_>>()?;
    let mut inputs = Vec::with_capacity(arrays.len());
    for a in &arrays {
        inputs.push(MeshInput {
            vertices: verts_of(&a.v)?,
            faces: faces(&a.f, "faces")?,
            color: rgba_rows(&a.color, "color")?,
            color2: a
                .color2
                .as_ref()
                .map(|c| rgba_rows(c, "color2"))
                .transpose()?,
            alpha: slice1(&a.alpha, "alpha")?,
            fill: a.fill,
            col_mesh: a
                .col_mesh
                .as_ref()
                .map(|c| rgba_rows(c, "col_mesh"))
                .transpose()?,
            smooth: a.smooth,
            material: a.material,
        });
    }
    type PArr<'py> = (
        PyReadonlyArray2<'py, f64>,
        PyReadonlyArray2<'py, f64>,
        PyReadonlyArray1<'py, f64>,
        f64,
        bool,
    );
    let parr: Vec<PArr<'_>> = points
        .iter()
        .map(|d| {
            Ok((
                get(d, "positions")?,
                get(d, "colors")?,
                get(d, "alphas")?,
                get(d, "radius")?,
                get(d, "sprites")?,
            ))
        })
        .collect::<PyResult<_>>()?;
    let mut pin = Vec::with_capacity(parr.len());
    for p in &parr {
        pin.push(PointsInput {
            positions: vec3s(&p.0, "positions")?,
            colors: rgba_rows(&p.1, "colors")?,
            alphas: slice1(&p.2, "alphas")?,
            radius: p.3,
            sprites: p.4,
        });
    }
    let screen: Vec<(Axis, f64)> = screen
        .iter()
        .map(|(a, d)| {
            if !d.is_finite() {
                return Err(misc3d_core::Error::value("screen", "angles must be finite"));
            }
            Ok((Axis::parse(a)?, *d))
        })
        .collect::<misc3d_core::Result<_>>()
        .map_err(crate::errors::to_py)?;
    let spec = ViewSpec {
        screen,
        scale,
        aspect: [aspect.0, aspect.1],
        r_mat: mat4(&r_mat, "r_mat")?,
        add,
        distance,
    };
    let lims = lims.map(|l| l.map(|(a, b)| [a, b]));
    // smooth > 1 subdivides (4^(smooth - 1) triangles each): long for large meshes
    let work: usize = inputs
        .iter()
        .map(|m| m.faces.len() << (2 * m.smooth.saturating_sub(1).min(12) as usize))
        .sum();
    let inner = run_interruptible(py, work >= BIG_WORK, "draw_scene: prepare", || {
        scene::prepare_scene(&inputs, &pin, lims, &spec)
    })?;
    Ok(Prepared { inner })
}

#[pymethods]
impl Prepared {
    /// The view matrix before perspective (4×4, column vectors).
    fn view_matrix<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        mat_to_py(py, &self.inner.view.matrix)
    }
    /// The matrix misc3d returns, `t(persp · rot.mat)`.
    fn returned_matrix<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        mat_to_py(py, &self.inner.view.returned())
    }
    /// `range(box)`.
    fn plot_range(&self) -> (f64, f64) {
        (self.inner.view.range[0], self.inner.view.range[1])
    }
    /// The perspective distance.
    fn distance(&self) -> f64 {
        self.inner.view.distance
    }
    /// Number of meshes.
    fn n_meshes(&self) -> usize {
        self.inner.meshes.len()
    }
    /// `(normals, color, color2, alpha)` of mesh `i`, one row per lit triangle.
    #[allow(clippy::type_complexity)]
    fn lighting_inputs<'py>(
        &self,
        py: Python<'py>,
        i: usize,
    ) -> PyResult<(
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray1<f64>>,
    )> {
        let m = self
            .inner
            .meshes
            .get(i)
            .ok_or_else(|| PyValueError::new_err(format!("no scene element {i}")))?;
        let (n, (c, c2, a)) = py.detach(|| (m.normals().into_owned(), m.lighting_inputs()));
        Ok((
            to_array3(py, n)?,
            to_rows(py, c)?,
            to_rows(py, c2)?,
            PyArray1::from_vec(py, a),
        ))
    }
    /// Lights every mesh with `"phong"` or `"persp"`.
    fn light_builtin(&mut self, py: Python<'_>, kind: &str, light: Vec<f64>) -> PyResult<()> {
        let kind = kind_of(kind)?;
        let inner = &mut self.inner;
        run_released_serial(py, || inner.light_builtin(kind, Light::from_slice(&light)?))
    }
    /// Sets the lit colours of mesh `i`: an `(n, 4)` float array in [0, 1].
    fn set_lit(
        &mut self,
        py: Python<'_>,
        i: usize,
        colors: PyReadonlyArray2<'_, f64>,
    ) -> PyResult<()> {
        let c = rgba_rows(&colors, "lighting")?.to_vec();
        let inner = &mut self.inner;
        run_released_serial(py, || inner.set_lit(i, c))
    }
    /// Perspective, colours and depth cueing: the picture's content.
    fn compose(
        &mut self,
        py: Python<'_>,
        fill: bool,
        col_mesh: [f64; 4],
        depth: f64,
        col_bg: [f64; 4],
    ) -> PyResult<Picture> {
        let opts = ComposeOptions {
            fill,
            col_mesh,
            depth,
            col_bg,
        };
        let inner = &mut self.inner;
        let n: usize = inner.meshes.iter().map(|m| m.shaded.faces.len()).sum();
        let pic = run_interruptible(py, n >= BIG_WORK, "draw_scene: lighting", || {
            inner.compose(&opts)
        })?;
        Ok(Picture { inner: pic })
    }
}

/// What a picture contains (lit, projected triangles, lines and splats).
#[pyclass(module = "misc3d._misc3d")]
#[derive(Clone)]
struct Picture {
    inner: CorePicture,
}

fn raster_opts(
    width: u32,
    height: u32,
    frame: &str,
    range: (f64, f64),
    background: [u8; 4],
    line_width: f64,
) -> PyResult<RasterOptions> {
    let frame = match frame {
        "standard" => Frame::Standard,
        "grid" => Frame::Grid,
        _ => {
            return Err(PyValueError::new_err(format!(
                "engine: unknown frame {frame:?}"
            )))
        }
    };
    if width == 0 || height == 0 || width > raster::MAX_SIDE || height > raster::MAX_SIDE {
        return Err(PyValueError::new_err(format!(
            "width, height: must lie in [1, {}], got {width} x {height}",
            raster::MAX_SIDE
        )));
    }
    Ok(RasterOptions {
        width,
        height,
        framing: Framing::new([range.0, range.1], width, height, frame),
        background,
        line_width,
    })
}

#[pymethods]
impl Picture {
    /// A picture holding this one's content followed by `other`'s.
    fn combined(&self, other: &Picture) -> Picture {
        let mut p = self.inner.clone();
        p.extend(other.inner.clone());
        Picture { inner: p }
    }
    /// Number of triangles.
    fn n_triangles(&self) -> usize {
        self.inner.n_triangles()
    }
    /// Rasterises into an `(height, width, 4)` uint8 array.
    #[pyo3(signature = (width, height, frame, range, background, line_width, underlay=None))]
    #[allow(clippy::too_many_arguments)]
    fn raster<'py>(
        &self,
        py: Python<'py>,
        width: u32,
        height: u32,
        frame: &str,
        range: (f64, f64),
        background: [u8; 4],
        line_width: f64,
        underlay: Option<PyReadonlyArray3<'py, u8>>,
    ) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let opts = raster_opts(width, height, frame, range, background, line_width)?;
        let under =
            match &underlay {
                Some(u) => Some(u.as_slice().map_err(|_| {
                    PyValueError::new_err("image: the underlay must be C-contiguous")
                })?),
                None => None,
            };
        let inner = &self.inner;
        let big = width as usize * height as usize >= BIG_WORK;
        let px = run_interruptible(py, big, "draw_scene: raster", || {
            raster::rasterize(inner, &opts, under)
        })?;
        PyArray1::from_vec(py, px).reshape([height as usize, width as usize, 4])
    }
    /// The SVG document of the picture.
    #[allow(clippy::too_many_arguments)]
    fn svg(
        &self,
        py: Python<'_>,
        width: u32,
        height: u32,
        frame: &str,
        range: (f64, f64),
        background: [u8; 4],
        line_width: f64,
    ) -> PyResult<String> {
        let opts = raster_opts(width, height, frame, range, background, line_width)?;
        let inner = &self.inner;
        run_released_serial(py, || Ok(svg::to_svg(inner, &opts)))
    }
    /// Every filled or wire triangle in misc3d's painter's order (mean z ascending, stable):
    /// a dict of `xy` `(n, 6)` plot coordinates, `zmean` `(n,)`, `fill` `(n, 4)` uint8 (alpha 0
    /// for wire frames) and `mesh` `(n, 4)` uint8 (alpha 0 where none).
    fn polygons<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let inner = &self.inner;
        let (xy, z, fill, mesh) = py.detach(|| {
            let mut items: Vec<(f64, usize, usize)> = Vec::new();
            for (li, l) in inner.tris.iter().enumerate() {
                for (fi, z) in l.zmeans().iter().enumerate() {
                    if !z.is_nan() {
                        items.push((*z, li, fi));
                    }
                }
            }
            items.sort_by(|a, b| a.0.total_cmp(&b.0));
            let mut xy = Vec::with_capacity(items.len());
            let mut zs = Vec::with_capacity(items.len());
            let mut fill = Vec::with_capacity(items.len());
            let mut mesh = Vec::with_capacity(items.len());
            for (z, li, fi) in items {
                let l = &inner.tris[li];
                let f = l.faces[fi];
                let v = f.map(|k| l.verts[k as usize]);
                xy.push([v[0][0], v[0][1], v[1][0], v[1][1], v[2][0], v[2][1]]);
                zs.push(z);
                fill.push(l.fill.as_ref().map_or([0, 0, 0, 0], |c| c[fi]));
                mesh.push(l.mesh.as_ref().map_or([0, 0, 0, 0], |m| {
                    if m.len() == 1 {
                        m[0]
                    } else {
                        m[fi]
                    }
                }));
            }
            (xy, zs, fill, mesh)
        });
        let d = PyDict::new(py);
        d.set_item("xy", to_rows(py, xy)?)?;
        d.set_item("zmean", PyArray1::from_vec(py, z))?;
        d.set_item("fill", to_rows(py, fill)?)?;
        d.set_item("mesh", to_rows(py, mesh)?)?;
        Ok(d)
    }
}

/// misc3d's `phongLighting` / `perspLighting` on arrays: `(n, 4)` straight RGBA in [0, 1].
#[pyfunction]
#[pyo3(signature = (kind, normals, view, light, color, color2, alpha, material))]
#[allow(clippy::too_many_arguments)]
fn lighting_eval<'py>(
    py: Python<'py>,
    kind: &str,
    normals: PyReadonlyArray2<'py, f64>,
    view: [f64; 3],
    light: Vec<f64>,
    color: PyReadonlyArray2<'py, f64>,
    color2: Option<PyReadonlyArray2<'py, f64>>,
    alpha: PyReadonlyArray1<'py, f64>,
    material: (f64, f64, f64, f64, f64),
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let kind = kind_of(kind)?;
    let n = vec3s(&normals, "normals")?;
    let c = rgba_rows(&color, "color")?;
    let c2 = color2
        .as_ref()
        .map(|c| rgba_rows(c, "color2"))
        .transpose()?;
    let a = slice1(&alpha, "alpha")?;
    let m = material_of(material);
    let out = run_released(py, || {
        let paint = Paint {
            color: c,
            color2: c2,
            alpha: a,
            material: m,
        };
        lighting::light(kind, n, view, Light::from_slice(&light)?, paint)
    })?;
    to_rows(py, out)
}

/// PNG bytes of an `(h, w, 4)` uint8 array.
#[pyfunction]
fn png_encode<'py>(
    py: Python<'py>,
    rgba: PyReadonlyArray3<'py, u8>,
) -> PyResult<Bound<'py, PyBytes>> {
    let sh = rgba.shape();
    if sh[2] != 4 {
        return Err(PyValueError::new_err(format!(
            "rgba: expected an (h, w, 4) uint8 array, got shape {sh:?}"
        )));
    }
    let (h, w) = (sh[0] as u32, sh[1] as u32);
    let s = rgba
        .as_slice()
        .map_err(|_| PyValueError::new_err("rgba: array must be C-contiguous"))?;
    let png = run_released_serial(py, || raster::encode_png(s, w, h))?;
    Ok(PyBytes::new(py, &png))
}

/// The `(h, w, 4)` uint8 pixels of PNG bytes.
#[pyfunction]
fn png_decode<'py>(py: Python<'py>, data: &[u8]) -> PyResult<Bound<'py, PyArray3<u8>>> {
    let (w, h, px) = run_released_serial(py, || raster::decode_png(data))?;
    PyArray1::from_vec(py, px).reshape([h as usize, w as usize, 4])
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Prepared>()?;
    m.add_class::<Picture>()?;
    m.add_function(wrap_pyfunction!(render_prepare, m)?)?;
    m.add_function(wrap_pyfunction!(lighting_eval, m)?)?;
    m.add_function(wrap_pyfunction!(png_encode, m)?)?;
    m.add_function(wrap_pyfunction!(png_decode, m)?)?;
    Ok(())
}
