//! misc3d's `drawScene` pipeline up to painting, in separate steps so that a user's lighting
//! function can run between them:
//!
//! 1. [`scene_ranges`] and [`make_view`]: data ranges and the view transform;
//! 2. [`prepare`]: vertices to view coordinates, `smooth` normals (misc3d's `lightTriangles`;
//!    flat normals, `smooth` 0, are computed later where they are used);
//! 3. [`Prepared::light_builtin`] (a built-in function, evaluated by `compose`) or
//!    [`Prepared::set_lit`] (colours from a user's function): one lit colour per triangle;
//! 4. [`Prepared::compose`]: lighting, perspective, depth cueing, wire colours → a [`Picture`].

use super::{Picture, PointLayer, TriLayer};
use crate::error::{Error, Result};
use crate::lighting::{
    self, check_len, pick, quantize, quantize4, Light, Lighter, LightingKind, Material,
};
use crate::mesh::Vec3;
use crate::view::{self, Axis, Mat4, Ranges, View};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};

/// Vertex coordinates in float64 or float32 (isosurfaces).
#[derive(Debug, Clone, Copy)]
pub enum Verts<'a> {
    /// float64 rows.
    F64(&'a [[f64; 3]]),
    /// float32 rows.
    F32(&'a [[f32; 3]]),
}

impl Verts<'_> {
    /// Number of vertices.
    pub fn len(&self) -> usize {
        match self {
            Verts::F64(v) => v.len(),
            Verts::F32(v) => v.len(),
        }
    }
    /// True when there are no vertices.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// One `Triangles3D` of the scene.
#[derive(Debug, Clone, Copy)]
pub struct MeshInput<'a> {
    /// Vertex positions (data coordinates).
    pub vertices: Verts<'a>,
    /// 0-based faces.
    pub faces: &'a [[u32; 3]],
    /// Front colours (1 or one per face), straight RGBA in [0, 1].
    pub color: &'a [[f64; 4]],
    /// Back colours (1 or one per face), or `None` for the front colours.
    pub color2: Option<&'a [[f64; 4]]>,
    /// Opacity (1 or one per face).
    pub alpha: &'a [f64],
    /// Filled (true) or a wire frame.
    pub fill: bool,
    /// Wire colour (1 or one per face), or `None`.
    pub col_mesh: Option<&'a [[f64; 4]]>,
    /// misc3d's `smooth`.
    pub smooth: u32,
    /// Lighting constants.
    pub material: Material,
}

/// One `Points3D` of the scene.
#[derive(Debug, Clone, Copy)]
pub struct PointsInput<'a> {
    /// Positions (data coordinates).
    pub positions: &'a [[f64; 3]],
    /// Colours (1 or one per point).
    pub colors: &'a [[f64; 4]],
    /// Opacities (1 or one per point).
    pub alphas: &'a [f64],
    /// Sprite radius in data units.
    pub radius: f64,
    /// Round sprites (true) or small dots.
    pub sprites: bool,
}

/// misc3d's `sceneRanges`: the data range of every axis over the referenced vertices and the
/// points, replaced by `xlim`/`ylim`/`zlim` where given.
pub fn scene_ranges(
    meshes: &[MeshInput<'_>],
    points: &[PointsInput<'_>],
    lims: [Option<[f64; 2]>; 3],
) -> Result<Ranges> {
    let mut r = [[f64::INFINITY, f64::NEG_INFINITY]; 3];
    let mut upd = |v: Vec3| {
        for k in 0..3 {
            if !v[k].is_nan() {
                r[k][0] = r[k][0].min(v[k]);
                r[k][1] = r[k][1].max(v[k]);
            }
        }
    };
    for (k, m) in meshes.iter().enumerate() {
        let nv = m.vertices.len();
        // Only referenced vertices count (misc3d ranges over v1, v2, v3). First the range of
        // all the vertices, with a vertex at each end of each axis; when the faces reference
        // those six (as a mesher's output does), it is the range. One pass over the faces
        // checks that and that every index is in range.
        const CHUNK: usize = 1 << 14;
        let (all, ends) = match m.vertices {
            Verts::F64(v) => full_range(v),
            Verts::F32(v) => full_range(v),
        };
        let (top, found) = m
            .faces
            .as_flattened()
            .par_chunks(3 * CHUNK)
            .map(|chunk| {
                // (per end a lane-wise "seen", so the loop vectorises)
                let mut top = 0u32;
                let mut seen = [false; 6];
                for &i in chunk {
                    top = top.max(i);
                    for k in 0..6 {
                        seen[k] |= i == ends[k];
                    }
                }
                let found = (0..6).fold(0u32, |f, k| f | (seen[k] as u32) << k);
                (top, found)
            })
            .reduce(|| (0, 0), |a, b| (a.0.max(b.0), a.1 | b.1));
        if !m.faces.is_empty() && top as usize >= nv {
            return Err(face_index_error(k));
        }
        // (an axis without numbers has no ends to find)
        let missing = ends
            .iter()
            .enumerate()
            .any(|(k, &e)| e != NO_END && found & (1 << k) == 0);
        let r = if m.faces.is_empty() {
            [[f64::INFINITY, f64::NEG_INFINITY]; 3]
        } else if !missing {
            all
        } else {
            // Some vertex at an end is not referenced: the referenced ones, marked in
            // parallel (relaxed stores of `true`: the order does not matter).
            let used: Vec<AtomicBool> = (0..nv).map(|_| AtomicBool::new(false)).collect();
            m.faces.par_chunks(CHUNK).for_each(|chunk| {
                for &i in chunk.iter().flatten() {
                    used[i as usize].store(true, Ordering::Relaxed);
                }
            });
            // In chunks with a plain loop each (per-vertex rayon items cost more than the
            // comparisons: 1.0 of 1.6 ms for 125k vertices on two threads).
            match m.vertices {
                Verts::F64(v) => used_range(v, &used, CHUNK),
                Verts::F32(v) => used_range(v, &used, CHUNK),
            }
        };
        // (an axis without referenced numbers leaves the range as it is: merging its empty
        // range `[inf, -inf]` as two points made it infinite)
        let end = |e: usize| {
            std::array::from_fn(|k| {
                if r[k][0] <= r[k][1] {
                    r[k][e]
                } else {
                    f64::NAN
                }
            })
        };
        upd(end(0));
        upd(end(1));
    }
    for p in points {
        for &v in p.positions {
            upd(v);
        }
    }
    for k in 0..3 {
        if let Some(l) = lims[k] {
            r[k] = l;
        } else if r[k][0] > r[k][1] {
            r[k] = [-1.0, 1.0]; // empty scene
        }
    }
    Ok(r)
}

/// [`full_range`]'s index where an axis has no numbers.
const NO_END: u32 = u32::MAX;

/// The range `[min, max]` of each axis over all `vertices` (NaN coordinates ignored), and the
/// index of a vertex at each end: `[min x, max x, min y, ..]` ([`NO_END`] for an axis without
/// numbers). The ranges of blocks of vertices first (a loop without branches), then the ends
/// within a block that has them.
fn full_range<T: Copy + Into<f64> + Sync>(vertices: &[[T; 3]]) -> ([[f64; 2]; 3], [u32; 6]) {
    const BLOCK: usize = 512;
    let empty = [[f64::INFINITY, f64::NEG_INFINITY]; 3];
    let blocks: Vec<[[f64; 2]; 3]> = vertices
        .par_chunks(BLOCK)
        .map(|vs| {
            let mut r = empty;
            for p in vs {
                for k in 0..3 {
                    // (comparisons are false for NaN, which is ignored; selects, not
                    // `f64::min`, which handles NaN in more instructions)
                    let x: f64 = p[k].into();
                    r[k][0] = if x < r[k][0] { x } else { r[k][0] };
                    r[k][1] = if x > r[k][1] { x } else { r[k][1] };
                }
            }
            r
        })
        .collect();
    let mut r = empty;
    for b in &blocks {
        for k in 0..3 {
            r[k][0] = r[k][0].min(b[k][0]);
            r[k][1] = r[k][1].max(b[k][1]);
        }
    }
    let mut ends = [NO_END; 6];
    for k in 0..3 {
        for (e, end) in [(0, r[k][0]), (1, r[k][1])] {
            if let Some(b) = blocks.iter().position(|b| b[k][e] == end) {
                let vs = &vertices[b * BLOCK..((b + 1) * BLOCK).min(vertices.len())];
                if let Some(i) = vs.iter().position(|p| p[k].into() == end) {
                    ends[2 * k + e] = (b * BLOCK + i) as u32;
                }
            }
        }
    }
    (r, ends)
}

/// The range `[min, max]` of each axis over the vertices marked in `used` (NaN coordinates
/// ignored), in chunks of `chunk` with a plain loop each, one loop per element type.
fn used_range<T: Copy + Into<f64> + Sync>(
    vertices: &[[T; 3]],
    used: &[AtomicBool],
    chunk: usize,
) -> [[f64; 2]; 3] {
    let empty = [[f64::INFINITY, f64::NEG_INFINITY]; 3];
    let merge = |mut a: [[f64; 2]; 3], b: [[f64; 2]; 3]| {
        for k in 0..3 {
            a[k][0] = a[k][0].min(b[k][0]);
            a[k][1] = a[k][1].max(b[k][1]);
        }
        a
    };
    vertices
        .par_chunks(chunk)
        .zip(used.par_chunks(chunk))
        .map(|(vs, us)| {
            let mut r = empty;
            for (p, u) in vs.iter().zip(us) {
                if u.load(Ordering::Relaxed) {
                    for k in 0..3 {
                        // (comparisons are false for NaN: NaN coordinates are ignored)
                        let x: f64 = p[k].into();
                        if x < r[k][0] {
                            r[k][0] = x;
                        }
                        if x > r[k][1] {
                            r[k][1] = x;
                        }
                    }
                }
            }
            r
        })
        .reduce(|| empty, merge)
}

/// How to build the view matrix.
#[derive(Debug, Clone)]
pub struct ViewSpec {
    /// Rotations in order.
    pub screen: Vec<(Axis, f64)>,
    /// misc3d's `scale`.
    pub scale: bool,
    /// misc3d's `aspect`.
    pub aspect: [f64; 2],
    /// misc3d's `R.mat`.
    pub r_mat: Mat4,
    /// With `add`, `r_mat` is the view matrix as is (misc3d's `rot.mat <- R.mat`).
    pub add: bool,
    /// Perspective distance in [0, 1].
    pub distance: f64,
}

/// The view misc3d's `drawScene` builds for `ranges`.
pub fn make_view(ranges: &Ranges, spec: &ViewSpec) -> Result<View> {
    if spec.r_mat.iter().flatten().any(|x| !x.is_finite()) {
        return Err(Error::value("r_mat", "entries must be finite"));
    }
    let m = if spec.add {
        spec.r_mat
    } else {
        view::view_transform(ranges, spec.scale, spec.aspect, &spec.screen, &spec.r_mat)?
    };
    View::new(ranges, m, spec.distance)
}

/// A mesh in view coordinates with the normals it is lit with.
#[derive(Debug, Clone)]
pub struct PreparedMesh {
    /// Geometry and normals (after `smooth`).
    pub shaded: lighting::Shaded,
    color: Vec<[f64; 4]>,
    color2: Option<Vec<[f64; 4]>>,
    alpha: Vec<f64>,
    fill: bool,
    col_mesh: Option<Vec<[f64; 4]>>,
    /// Lighting constants.
    pub material: Material,
    lit: Lit,
    /// `smooth` 0: the lighting normals are the face normals, computed when needed.
    flat: bool,
}

/// How a mesh is lit.
#[derive(Debug, Clone)]
enum Lit {
    /// Not yet.
    No,
    /// By a built-in function, evaluated while composing.
    Builtin(LightingKind, Light),
    /// Given colours, quantised.
    Colors(Vec<[u8; 4]>),
}

impl PreparedMesh {
    /// Number of triangles lit (after `smooth` subdivision).
    pub fn len(&self) -> usize {
        self.shaded.faces.len()
    }
    /// True without triangles.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The unit normal of every triangle lit (NaN for degenerate ones).
    pub fn normals(&self) -> std::borrow::Cow<'_, [Vec3]> {
        if self.flat {
            std::borrow::Cow::Owned(lighting::face_normals_nan(
                &self.shaded.vertices,
                &self.shaded.faces,
            ))
        } else {
            std::borrow::Cow::Borrowed(&self.shaded.normals)
        }
    }

    #[inline]
    fn src(&self, i: usize) -> usize {
        self.shaded.parent.as_ref().map_or(i, |p| p[i] as usize)
    }

    /// The lighting function's inputs, one row per triangle: front colours, back colours (the
    /// front ones where there are none) and alphas.
    pub fn lighting_inputs(&self) -> (Vec<[f64; 4]>, Vec<[f64; 4]>, Vec<f64>) {
        let n = self.len();
        let c: Vec<[f64; 4]> = (0..n).map(|i| self.front(i)).collect();
        let c2: Vec<[f64; 4]> = (0..n).map(|i| self.back(i)).collect();
        let a: Vec<f64> = (0..n).map(|i| pick(&self.alpha, self.src(i))).collect();
        (c, c2, a)
    }

    #[inline]
    fn front(&self, i: usize) -> [f64; 4] {
        match &self.shaded.color {
            Some(c) => c[i],
            None => pick(&self.color, i),
        }
    }
    #[inline]
    fn back(&self, i: usize) -> [f64; 4] {
        match (&self.shaded.color2, &self.color2) {
            (Some(c), _) => c[i],
            (None, Some(c2)) => pick(c2, i),
            (None, None) => pick(&self.color, i),
        }
    }
}

/// Points in view coordinates.
#[derive(Debug, Clone)]
pub struct PreparedPoints {
    view: Vec<Vec3>,
    colors: Vec<[f64; 4]>,
    alphas: Vec<f64>,
    radius: f64,
    sprites: bool,
}

/// The scene after [`prepare`].
#[derive(Debug, Clone)]
pub struct Prepared {
    /// The view.
    pub view: View,
    /// The meshes.
    pub meshes: Vec<PreparedMesh>,
    /// The point sets.
    pub points: Vec<PreparedPoints>,
}

/// `vertices` through the view matrix `mat` (`affine`: its last row is `(0, 0, 0, 1)`, so finite
/// vertices skip the divisions by w). One loop per element type (the vertex type is not
/// matched per vertex).
fn to_view<T: Copy + Into<f64> + Sync>(vertices: &[[T; 3]], mat: &Mat4, affine: bool) -> Vec<Vec3> {
    vertices
        .par_iter()
        .with_min_len(1 << 12)
        .map(|p| {
            let v = p.map(Into::into);
            if affine && v.iter().all(|x| x.is_finite()) {
                view::apply_affine(mat, v)
            } else {
                view::apply(mat, v)
            }
        })
        .collect()
}

/// Transforms every object into view coordinates and computes its lighting normals (for
/// `smooth` > 0; flat normals are computed when lighting, see [`PreparedMesh::normals`]).
pub fn prepare(
    meshes: &[MeshInput<'_>],
    points: &[PointsInput<'_>],
    view: View,
) -> Result<Prepared> {
    prepare_with(meshes, points, view, true)
}

/// [`scene_ranges`], [`make_view`] and [`prepare`] in one: what `drawScene` does before
/// lighting. The face indices are checked once (by the ranges).
pub fn prepare_scene(
    meshes: &[MeshInput<'_>],
    points: &[PointsInput<'_>],
    lims: [Option<[f64; 2]>; 3],
    spec: &ViewSpec,
) -> Result<Prepared> {
    let ranges = scene_ranges(meshes, points, lims)?;
    let view = make_view(&ranges, spec)?;
    prepare_with(meshes, points, view, false)
}

/// The error for a face index past mesh `k`'s vertices.
fn face_index_error(k: usize) -> Error {
    Error::value(
        "faces",
        format!("scene element {k}: a face index is out of range"),
    )
}

/// [`prepare`]; `check_faces` false where [`scene_ranges`] has checked the face indices.
fn prepare_with(
    meshes: &[MeshInput<'_>],
    points: &[PointsInput<'_>],
    view: View,
    check_faces: bool,
) -> Result<Prepared> {
    let mut out = Vec::with_capacity(meshes.len());
    for (k, m) in meshes.iter().enumerate() {
        let n = m.faces.len();
        check_len(m.color, n, "color")?;
        if let Some(c2) = m.color2 {
            check_len(c2, n, "color2")?;
        }
        check_len(m.alpha, n, "alpha")?;
        if let Some(cm) = m.col_mesh {
            check_len(cm, n, "col_mesh")?;
        }
        let nv = m.vertices.len();
        if check_faces
            && m.faces
                .par_chunks(1 << 14)
                .any(|c| c.iter().flatten().any(|&i| i as usize >= nv))
        {
            return Err(face_index_error(k));
        }
        let mat = view.matrix;
        // misc3d's view matrices are affine (w = 1 exactly): skip the divisions by w.
        let affine = mat[3] == [0.0, 0.0, 0.0, 1.0];
        let verts = match m.vertices {
            Verts::F64(v) => to_view(v, &mat, affine),
            Verts::F32(v) => to_view(v, &mat, affine),
        };
        // (collected in parallel straight into the new buffer: zeroing it first and copying
        // into it wrote it twice, 0.42 ms for 251k faces on one thread)
        let faces: Vec<[u32; 3]> = m.faces.par_iter().copied().with_min_len(1 << 14).collect();
        let flat = m.smooth == 0;
        let shaded = if flat {
            // Flat normals are computed when lighting (see `PreparedMesh::normals`).
            lighting::Shaded {
                vertices: verts,
                faces,
                normals: Vec::new(),
                color: None,
                color2: None,
                parent: None,
            }
        } else {
            lighting::shade(verts, faces, m.smooth, m.color, m.color2)
        };
        out.push(PreparedMesh {
            shaded,
            color: m.color.to_vec(),
            color2: m.color2.map(|c| c.to_vec()),
            alpha: m.alpha.to_vec(),
            fill: m.fill,
            col_mesh: m.col_mesh.map(|c| c.to_vec()),
            material: m.material,
            lit: Lit::No,
            flat,
        });
    }
    let mut pts = Vec::with_capacity(points.len());
    for p in points {
        let n = p.positions.len();
        check_len(p.colors, n, "colors")?;
        check_len(p.alphas, n, "alphas")?;
        let mat = view.matrix;
        pts.push(PreparedPoints {
            view: p
                .positions
                .par_iter()
                .map(|&v| view::apply(&mat, v))
                .collect(),
            colors: p.colors.to_vec(),
            alphas: p.alphas.to_vec(),
            radius: p.radius,
            sprites: p.sprites,
        });
    }
    Ok(Prepared {
        view,
        meshes: out,
        points: pts,
    })
}

/// A mesh while composing: the mean z of each face and, for filled meshes, the lit, quantised
/// colour of each face (before depth cueing).
type Staged = (Vec<f64>, Option<Vec<[u8; 4]>>);

/// Triangles per parallel item when lighting: a plain loop per chunk, not rayon's per-item
/// splitting.
const LIGHT_CHUNK: usize = 4096;

/// Options of [`Prepared::compose`].
#[derive(Debug, Clone, Copy)]
pub struct ComposeOptions {
    /// drawScene's `fill`: false draws every object as a wire frame in `col_mesh`.
    pub fill: bool,
    /// drawScene's `col_mesh` (used when `fill` is false).
    pub col_mesh: [f64; 4],
    /// Depth cueing amount in [0, 1].
    pub depth: f64,
    /// drawScene's `col_bg` (depth cueing blends towards its RGB).
    pub col_bg: [f64; 4],
}

impl Prepared {
    /// Lights every mesh with a built-in lighting function (evaluated by [`Prepared::compose`],
    /// one pass per mesh that lights, quantises and depth-cues).
    pub fn light_builtin(&mut self, kind: LightingKind, light: Light) -> Result<()> {
        for m in &mut self.meshes {
            m.lit = Lit::Builtin(kind, light);
        }
        Ok(())
    }

    /// Sets the lit colours of mesh `i` (from a user's lighting function): one straight RGBA row
    /// per triangle, in [0, 1].
    pub fn set_lit(&mut self, i: usize, colors: Vec<[f64; 4]>) -> Result<()> {
        let m = self
            .meshes
            .get_mut(i)
            .ok_or_else(|| Error::value("lighting", format!("no scene element {i}")))?;
        if colors.len() != m.len() {
            return Err(Error::shape(
                "lighting",
                format!(
                    "the lighting function must return one colour per triangle: expected ({}, 4), got ({}, 4)",
                    m.len(),
                    colors.len()
                ),
            ));
        }
        if colors.iter().flatten().any(|x| !(0.0..=1.0).contains(x)) {
            return Err(Error::value(
                "lighting",
                "the lighting function returned values outside [0, 1]",
            ));
        }
        m.lit = Lit::Colors(colors.into_iter().map(quantize4).collect());
        Ok(())
    }

    /// misc3d's perspective, `renderScene` colours and depth cueing: builds the [`Picture`].
    /// The faces move into the picture, so a prepared scene composes once.
    pub fn compose(&mut self, opts: &ComposeOptions) -> Result<Picture> {
        if !(0.0..=1.0).contains(&opts.depth) {
            return Err(Error::value(
                "depth",
                format!("must lie in [0, 1], got {}", opts.depth),
            ));
        }
        let d = self.view.distance;
        let project = |v: Vec3| -> Vec3 {
            let p = view::perspective(v, d);
            let key = if d > 0.0 && 1.0 / d - v[2] <= 0.0 {
                f64::NAN // behind the viewer
            } else {
                view::depth_key(v[2], d)
            };
            [p[0], p[1], key]
        };
        // Per mesh, in one pass over the faces where possible: the mean z of each face and its
        // lit, quantised colour (before depth cueing, which needs the scene's largest mean z).
        // Orthographic views without depth cueing need no mean z here: the picture's depth
        // keys are the view z, and `TriLayer::zmeans` computes it when asked (SVG).
        let lazy_z = d == 0.0 && opts.depth == 0.0;
        let mut staged: Vec<Staged> = Vec::with_capacity(self.meshes.len());
        for m in &mut self.meshes {
            let v = &m.shaded.vertices;
            let faces = &m.shaded.faces;
            let n = faces.len();
            let zmean = |f: &[u32; 3]| {
                (v[f[0] as usize][2] + v[f[1] as usize][2] + v[f[2] as usize][2]) / 3.0
            };
            let zms = || -> Vec<f64> {
                if lazy_z {
                    Vec::new()
                } else {
                    faces.par_iter().map(zmean).collect()
                }
            };
            if !(opts.fill && m.fill) {
                staged.push((zms(), None));
                continue;
            }
            let view = [0.0, 0.0, 1.0];
            match std::mem::replace(&mut m.lit, Lit::No) {
                Lit::No => return Err(Error::value("lighting", "the scene has not been lit")),
                Lit::Colors(lit) => staged.push((zms(), Some(lit))),
                Lit::Builtin(kind, light) if m.flat => {
                    // Face normal, lighting and quantising with the mean z.
                    let l = Lighter::with_count(
                        kind,
                        &[],
                        n,
                        view,
                        light,
                        &m.color,
                        m.color2.as_deref(),
                        &m.alpha,
                        m.material,
                    )?;
                    let mut zm = vec![0.0; if lazy_z { 0 } else { n }];
                    let mut q = vec![[0u8; 4]; n];
                    q.par_chunks_mut(LIGHT_CHUNK)
                        .zip(faces.par_chunks(LIGHT_CHUNK))
                        .enumerate()
                        .for_each(|(ci, (qc, fc))| {
                            if crate::cancel::requested() {
                                return; // a stop asked for: the picture is discarded
                            }
                            // A copy per chunk: its fields stay in registers across the loop.
                            let lit = l;
                            let i0 = ci * LIGHT_CHUNK;
                            lit.quantized_into(i0, qc, |j| {
                                let f = fc[j];
                                lighting::face_normal_nan(
                                    v[f[0] as usize],
                                    v[f[1] as usize],
                                    v[f[2] as usize],
                                )
                            });
                        });
                    if !lazy_z {
                        zm.par_iter_mut()
                            .zip(faces.par_iter())
                            .for_each(|(z, f)| *z = zmean(f));
                    }
                    staged.push((zm, Some(q)));
                }
                Lit::Builtin(kind, light) => {
                    // Subdivided meshes light the per-triangle inputs; others the object's own
                    // (1 or n) colours, without copies.
                    let normals = &m.shaded.normals;
                    let inputs = m.shaded.parent.as_ref().map(|_| m.lighting_inputs());
                    let l = match &inputs {
                        None => Lighter::new(
                            kind,
                            normals,
                            view,
                            light,
                            &m.color,
                            m.color2.as_deref(),
                            &m.alpha,
                            m.material,
                        )?,
                        Some((c, c2, a)) => {
                            Lighter::new(kind, normals, view, light, c, Some(c2), a, m.material)?
                        }
                    };
                    let mut q = vec![[0u8; 4]; n];
                    q.par_chunks_mut(LIGHT_CHUNK)
                        .enumerate()
                        .for_each(|(ci, qc)| {
                            if crate::cancel::requested() {
                                return; // a stop asked for: the picture is discarded
                            }
                            let i0 = ci * LIGHT_CHUNK;
                            l.quantized_into(i0, qc, |j| normals[i0 + j]);
                        });
                    staged.push((zms(), Some(q)));
                }
            }
        }
        let mut zmax = staged
            .iter()
            .map(|(zm, _)| {
                zm.par_iter()
                    .copied()
                    .filter(|z| !z.is_nan())
                    .reduce(|| f64::NEG_INFINITY, f64::max)
            })
            .fold(f64::NEG_INFINITY, f64::max);
        if !zmax.is_finite() {
            zmax = self
                .points
                .iter()
                .flat_map(|p| p.view.iter().map(|v| v[2]))
                .fold(f64::NEG_INFINITY, f64::max);
        }
        let depth = opts.depth;
        let bg = [
            quantize(opts.col_bg[0]) as f64 / 255.0,
            quantize(opts.col_bg[1]) as f64 / 255.0,
            quantize(opts.col_bg[2]) as f64 / 255.0,
        ];
        let cue = move |c: [u8; 4], z: f64| -> [u8; 4] {
            if depth > 0.0 {
                let s = (1.0 + depth * z) / (1.0 + depth * zmax);
                let q = |k: usize| quantize(c[k] as f64 / 255.0 * s + bg[k] * (1.0 - s));
                [q(0), q(1), q(2), c[3]]
            } else {
                c
            }
        };
        let mut pic = Picture::default();
        for (m, (zm, q)) in self.meshes.iter_mut().zip(staged) {
            // The view coordinates become the picture's (in place; a no-op without
            // perspective), the faces move into it.
            let mut verts = std::mem::take(&mut m.shaded.vertices);
            if d > 0.0 {
                verts.par_iter_mut().for_each(|v| *v = project(*v));
            }
            let faces = std::mem::take(&mut m.shaded.faces);
            let n = faces.len();
            let (fill, mesh) = if !opts.fill {
                (None, Some(vec![quantize4(opts.col_mesh)]))
            } else if let Some(mut fill) = q {
                if depth > 0.0 {
                    fill.par_iter_mut()
                        .zip(zm.par_iter())
                        .for_each(|(c, &z)| *c = cue(*c, z));
                }
                let mesh = m.col_mesh.as_ref().map(|cm| {
                    if cm.len() == 1 {
                        vec![quantize4(cm[0])]
                    } else {
                        (0..n).map(|i| quantize4(cm[m.src(i)])).collect()
                    }
                });
                (Some(fill), mesh)
            } else {
                // A wire frame in col_mesh, or in its colour when there is none (misc3d's
                // makeTriangles default `col.mesh = color`).
                let src = m.col_mesh.as_ref().unwrap_or(&m.color);
                let mesh = if src.len() == 1 {
                    vec![quantize4(src[0])]
                } else {
                    (0..n).map(|i| quantize4(src[m.src(i)])).collect()
                };
                (None, Some(mesh))
            };
            pic.tris.push(TriLayer {
                verts,
                faces,
                zmean: zm,
                fill,
                mesh,
            });
        }
        // Sprite radius: data units through the linear part of the view (geometric mean scale).
        let m = &self.view.matrix;
        let det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
        let lin = det.abs().cbrt();
        for p in &self.points {
            let pos: Vec<Vec3> = p.view.iter().map(|&v| project(v)).collect();
            let radius: Vec<f64> = if d > 0.0 {
                p.view
                    .iter()
                    .map(|v| p.radius * lin / (1.0 / d - v[2]))
                    .collect()
            } else {
                vec![p.radius * lin]
            };
            let n = p.view.len();
            let one = p.colors.len() == 1 && p.alphas.len() == 1 && depth == 0.0;
            let colors: Vec<[u8; 4]> = if one {
                let c = p.colors[0];
                vec![quantize4([c[0], c[1], c[2], c[3] * p.alphas[0]])]
            } else {
                (0..n)
                    .map(|i| {
                        let c = pick(&p.colors, i);
                        cue(
                            quantize4([c[0], c[1], c[2], c[3] * pick(&p.alphas, i)]),
                            p.view[i][2],
                        )
                    })
                    .collect()
            };
            pic.points.push(PointLayer {
                pos,
                z: p.view.iter().map(|v| v[2]).collect(),
                radius,
                colors,
                round: p.sprites,
            });
        }
        Ok(pic)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::view::IDENTITY;

    /// An opaque red flat mesh of `v` and `f`.
    fn red_mesh<'a>(v: &'a [[f64; 3]], f: &'a [[u32; 3]]) -> MeshInput<'a> {
        MeshInput {
            vertices: Verts::F64(v),
            faces: f,
            color: &[[1.0, 0.0, 0.0, 1.0]],
            color2: None,
            alpha: &[1.0],
            fill: true,
            col_mesh: None,
            smooth: 0,
            material: Material::DEFAULT,
        }
    }

    #[test]
    fn ranges_count_referenced_vertices_and_reject_bad_faces() {
        // The far vertex is not referenced: it does not widen the range.
        let v = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 1.0],
            [9.0, 9.0, 9.0],
        ];
        let r = scene_ranges(&[red_mesh(&v, &[[0, 1, 2]])], &[], [None; 3]).unwrap();
        assert_eq!(r, [[0.0, 1.0], [0.0, 1.0], [0.0, 1.0]]);
        let bad = [[0, 1, 2], [1, 2, 4]];
        let e = scene_ranges(&[red_mesh(&v, &bad)], &[], [None; 3]).unwrap_err();
        assert!(e.to_string().contains("faces"), "{e}");
    }

    #[test]
    fn ranges_equal_a_plain_loop_over_referenced_vertices() {
        // Meshes larger than a block, with NaN coordinates, repeated extreme values and
        // unreferenced vertices (at the ends or not), against the plain definition.
        let mut s = 7u64;
        let mut rnd = move || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 33) as u32
        };
        for case in 0..40 {
            let nv = 1 + rnd() as usize % 3000;
            let v: Vec<[f64; 3]> = (0..nv)
                .map(|_| {
                    std::array::from_fn(|_| match rnd() % 50 {
                        0 => f64::NAN,
                        1 => 5.0,
                        2 => -5.0,
                        _ => (rnd() % 1000) as f64 / 250.0 - 2.0,
                    })
                })
                .collect();
            // Some cases reference every vertex, others a random subset (or none).
            let nf = if case % 10 == 9 {
                0
            } else {
                rnd() as usize % 2000
            };
            let f: Vec<[u32; 3]> = if case % 3 == 0 {
                (0..nv.div_ceil(3))
                    .map(|j| std::array::from_fn(|e| ((3 * j + e) % nv) as u32))
                    .collect()
            } else {
                (0..nf)
                    .map(|_| std::array::from_fn(|_| rnd() % nv as u32))
                    .collect()
            };
            let mut want = [[f64::INFINITY, f64::NEG_INFINITY]; 3];
            for &i in f.iter().flatten() {
                for k in 0..3 {
                    let x = v[i as usize][k];
                    if !x.is_nan() {
                        want[k] = [want[k][0].min(x), want[k][1].max(x)];
                    }
                }
            }
            for w in &mut want {
                if w[0] > w[1] {
                    *w = [-1.0, 1.0];
                }
            }
            let got = scene_ranges(&[red_mesh(&v, &f)], &[], [None; 3]).unwrap();
            assert_eq!(got, want, "case {case}");
        }
    }

    #[test]
    fn pipeline_on_one_triangle() {
        let v = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 1.0]];
        let f = [[0u32, 1, 2]];
        let mesh = red_mesh(&v, &f);
        let r = scene_ranges(&[mesh], &[], [None; 3]).unwrap();
        assert_eq!(r[2], [0.0, 1.0]);
        let spec = ViewSpec {
            screen: vec![],
            scale: true,
            aspect: [1.0, 1.0],
            r_mat: IDENTITY,
            add: false,
            distance: 0.0,
        };
        let view = make_view(&r, &spec).unwrap();
        // `prepare_scene` does the three steps: the same view and mesh.
        let one = prepare_scene(&[mesh], &[], [None; 3], &spec).unwrap();
        assert_eq!(one.view.matrix, view.matrix);
        let mut p = prepare(&[mesh], &[], view).unwrap();
        assert_eq!(one.meshes[0].shaded.vertices, p.meshes[0].shaded.vertices);
        assert_eq!(one.meshes[0].shaded.faces, p.meshes[0].shaded.faces);
        // A bad index in the second mesh: named with its element, by either path.
        let bad = red_mesh(&v, &[[0, 1, 3]]);
        for e in [
            prepare_scene(&[mesh, bad], &[], [None; 3], &spec).unwrap_err(),
            prepare(&[mesh, bad], &[], make_view(&r, &spec).unwrap()).unwrap_err(),
        ] {
            assert!(e.to_string().contains("scene element 1"), "{e}");
        }
        p.light_builtin(
            LightingKind::Phong,
            Light::from_slice(&[0.0, 0.0, 1.0]).unwrap(),
        )
        .unwrap();
        let pic = p
            .compose(&ComposeOptions {
                fill: true,
                col_mesh: [0.0, 0.0, 0.0, 1.0],
                depth: 0.0,
                col_bg: [1.0, 1.0, 1.0, 0.0],
            })
            .unwrap();
        assert_eq!(pic.tris[0].verts[0], [-1.0, -1.0, -1.0]);
        assert_eq!(pic.tris[0].fill.as_ref().unwrap().len(), 1);
    }
}
