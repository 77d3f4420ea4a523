//! misc3d's `drawScene` pipeline up to painting, in separate steps so that a user's lighting
//! function can run between them:
//!
//! 1. [`scene_ranges`] and [`make_view`]: data ranges and the view transform;
//! 2. [`prepare`]: vertices to view coordinates, `smooth` normals (misc3d's `lightTriangles`;
//!    flat normals, `smooth` 0, are computed later where they are used);
//! 3. [`Prepared::light_builtin`] (a built-in function, evaluated by `compose`) or
//!    [`Prepared::set_lit`] (colours from a user's function): one lit colour per triangle;
//! 4. [`Prepared::compose`]: lighting, perspective, depth cueing, wire colours → a
//!    [`Picture`](super::Picture).
//!
//! | topic | file |
//! |---|---|
//! | the inputs ([`MeshInput`], [`PointsInput`]) and the prepared scene ([`Prepared`]) | `mod.rs` |
//! | [`scene_ranges`] (`xlim`, `ylim`, `zlim`), [`make_view`] ([`ViewSpec`]: `screen`, `scale`, `aspect`, `R.mat`, `distance`) | `ranges.rs` |
//! | [`prepare`], [`prepare_scene`] (view coordinates, `smooth`) | `prepare.rs` |
//! | [`Prepared::light_builtin`], [`Prepared::set_lit`], [`Prepared::compose`] ([`ComposeOptions`]: `fill`, `col.mesh`, `depth`, `col.bg`) | `compose.rs` |

use crate::error::Error;
use crate::lighting::{self, pick, Light, LightingKind, Material};
use crate::mesh::Vec3;
use crate::view::{Axis, Mat4, View};

mod compose;
mod prepare;
mod ranges;

pub use prepare::{prepare, prepare_scene};
pub use ranges::{make_view, scene_ranges};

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

    /// The mesh's own colours, opacities and material, for a [`lighting::Lighter`].
    pub fn paint(&self) -> lighting::Paint<'_> {
        lighting::Paint {
            color: &self.color,
            color2: self.color2.as_deref(),
            alpha: &self.alpha,
            material: self.material,
        }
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

impl Default for ComposeOptions {
    /// drawScene's defaults: filled, black wire frames, no depth cueing, a transparent white
    /// background.
    fn default() -> Self {
        Self {
            fill: true,
            col_mesh: [0.0, 0.0, 0.0, 1.0],
            depth: 0.0,
            col_bg: [1.0, 1.0, 1.0, 0.0],
        }
    }
}

/// The error for a face index past mesh `k`'s vertices.
fn face_index_error(k: usize) -> Error {
    Error::value(
        "faces",
        format!("scene element {k}: a face index is out of range"),
    )
}
