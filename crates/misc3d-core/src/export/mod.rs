//! Writing scenes to mesh files: misc3d's OFF, IDTF (U3D source) and ASY (Asymptote), plus
//! binary PLY, OBJ + MTL, binary STL and binary glTF (`.glb`).
//!
//! A scene is a slice of [`ExportMesh`]: indexed geometry, per-vertex normals and one colour or
//! one colour per face (RGBA in [0, 1], the alpha being the opacity). How each format carries
//! colours:
//!
//! | format | geometry | colours |
//! |---|---|---|
//! | OFF | all meshes merged | per face, `r g b a` floats after the indices |
//! | IDTF | one MODEL per mesh, vertex normals | material diffuse + opacity from the first face; per-face colours as a diffuse colour list |
//! | ASY | all meshes merged | one `material` per face, `rgb()` in 0–1, `opacity()` when some alpha < 1 |
//! | PLY | merged, binary little-endian, float32; point sets as extra vertices | per vertex `uchar` RGBA; vertices split per face where faces differ in colour |
//! | OBJ | one `o` per mesh, `vn` normals | one MTL material per distinct colour (`Kd`, `d`) |
//! | STL | merged, binary | none (the format has no standard colour) |
//! | GLB | one glTF mesh per mesh; point sets as `POINTS` primitives | `baseColorFactor` for one colour, else per-vertex `COLOR_0` with vertices split per face so colours stay exact; `alphaMode` `BLEND` where alpha < 1 |

use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::atomic;
use crate::error::{Error, Result};
use crate::mesh::Vec3;

mod asy;
mod glb;
mod idtf;
mod obj;
mod off;
mod ply;
mod stl;

/// One mesh of a scene as the exporters see it.
#[derive(Debug, Clone, Copy)]
pub struct ExportMesh<'a> {
    /// Vertex positions.
    pub vertices: &'a [Vec3],
    /// 0-based vertex indices; normal of `(a, b, c)` is `(b − a) × (c − b)`.
    pub faces: &'a [[u32; 3]],
    /// Unit vertex normals, one per vertex.
    pub normals: &'a [Vec3],
    /// RGBA colours in [0, 1]: one for the whole mesh or one per face. Alpha is the opacity.
    pub colors: &'a [[f64; 4]],
    /// Material constants `(ambient, diffuse, specular, exponent, sr)`.
    pub material: [f64; 5],
}

impl ExportMesh<'_> {
    /// The colour of face `f`.
    pub fn color(&self, f: usize) -> [f64; 4] {
        if self.colors.len() == 1 {
            self.colors[0]
        } else {
            self.colors[f]
        }
    }

    /// True when every face has the same colour.
    pub fn is_uniform(&self) -> bool {
        self.colors.windows(2).all(|w| w[0] == w[1])
    }

    /// The distinct colours in order of first use, and each face's index into them.
    pub fn palette(&self) -> (Vec<[f64; 4]>, Vec<u32>) {
        let mut map: HashMap<[u64; 4], u32> = HashMap::new();
        let mut pal = Vec::new();
        let idx = (0..self.faces.len())
            .map(|f| {
                let c = self.color(f);
                *map.entry(c.map(f64::to_bits)).or_insert_with(|| {
                    pal.push(c);
                    (pal.len() - 1) as u32
                })
            })
            .collect();
        if pal.is_empty() && !self.colors.is_empty() {
            pal.push(self.colors[0]);
        }
        (pal, idx)
    }
}

/// A set of coloured points (misc3d's `image3d` output), for the formats that hold points.
#[derive(Debug, Clone, Copy)]
pub struct ExportPoints<'a> {
    /// Point positions.
    pub positions: &'a [Vec3],
    /// RGBA colours in [0, 1]: one for all points or one per point.
    pub colors: &'a [[f64; 4]],
}

impl ExportPoints<'_> {
    /// The colour of point `i`.
    pub fn color(&self, i: usize) -> [f64; 4] {
        if self.colors.len() == 1 {
            self.colors[0]
        } else {
            self.colors[i]
        }
    }
}

/// The file formats [`export_scene`] writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Object File Format (text).
    Off,
    /// Intermediate Data Text Format, the source of U3D (for PDF 3D).
    Idtf,
    /// An Asymptote program.
    Asy,
    /// Stanford PLY, binary little-endian.
    Ply,
    /// Wavefront OBJ with an MTL material file beside it.
    Obj,
    /// Binary STL.
    Stl,
    /// glTF 2.0 binary.
    Glb,
}

impl Format {
    /// Every format, in documentation order.
    pub const ALL: [Format; 7] = [
        Format::Off,
        Format::Idtf,
        Format::Asy,
        Format::Ply,
        Format::Obj,
        Format::Stl,
        Format::Glb,
    ];

    /// The format named `name` (case-insensitive, with or without a leading dot).
    pub fn from_name(name: &str) -> Option<Format> {
        let n = name.trim_start_matches('.').to_ascii_lowercase();
        Format::ALL.into_iter().find(|f| f.extension() == n)
    }

    /// The format a path's suffix names.
    pub fn from_path(path: &Path) -> Option<Format> {
        path.extension()
            .and_then(|e| e.to_str())
            .and_then(Format::from_name)
    }

    /// True for the formats that can hold point sets (PLY, GLB).
    pub fn supports_points(self) -> bool {
        matches!(self, Format::Ply | Format::Glb)
    }

    /// The file extension, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            Format::Off => "off",
            Format::Idtf => "idtf",
            Format::Asy => "asy",
            Format::Ply => "ply",
            Format::Obj => "obj",
            Format::Stl => "stl",
            Format::Glb => "glb",
        }
    }
}

fn check_colors(colors: &[[f64; 4]], what: &str) -> Result<()> {
    if colors
        .iter()
        .flatten()
        .any(|c| !(c.is_finite() && (0.0..=1.0).contains(c)))
    {
        return Err(Error::value(
            "scene",
            format!("{what}: colour components must lie in [0, 1]"),
        ));
    }
    Ok(())
}

/// Checks point sets: finite positions, one colour or one per point, values in [0, 1].
///
/// # Errors
/// `Error::Value` for a non-finite position or a colour value outside [0, 1]; `Error::Shape`
/// for a colour count that is neither 1 nor one per point.
pub fn validate_points(points: &[ExportPoints<'_>]) -> Result<()> {
    for (k, p) in points.iter().enumerate() {
        if let Some(i) = p
            .positions
            .iter()
            .position(|v| !v.iter().all(|c| c.is_finite()))
        {
            return Err(Error::value(
                "scene",
                format!(
                    "point set {k}: point {i} is not finite ({:?})",
                    p.positions[i]
                ),
            ));
        }
        let nc = p.colors.len();
        if nc != 1 && nc != p.positions.len() {
            return Err(Error::shape(
                "scene",
                format!(
                    "point set {k}: {nc} colours; expected 1 or one per point ({})",
                    p.positions.len()
                ),
            ));
        }
        check_colors(p.colors, &format!("point set {k}"))?;
    }
    Ok(())
}

/// Checks a scene before writing: finite vertices, indices in range, one normal per vertex,
/// one colour or one per face, colour values in [0, 1].
///
/// # Errors
/// `Error::Value` for a non-finite vertex, a face index out of range or a colour value outside
/// [0, 1]; `Error::Shape` for a normal or colour count that does not match.
pub fn validate(meshes: &[ExportMesh<'_>]) -> Result<()> {
    for (m, mesh) in meshes.iter().enumerate() {
        let nv = mesh.vertices.len();
        if let Some(i) = mesh
            .vertices
            .iter()
            .position(|v| !v.iter().all(|c| c.is_finite()))
        {
            return Err(Error::value(
                "scene",
                format!(
                    "mesh {m}: vertex {i} is not finite ({:?})",
                    mesh.vertices[i]
                ),
            ));
        }
        if let Some(f) = mesh
            .faces
            .iter()
            .position(|f| f.iter().any(|&k| k as usize >= nv))
        {
            return Err(Error::value(
                "scene",
                format!(
                    "mesh {m}: face {f} {:?} indexes beyond its {nv} vertices",
                    mesh.faces[f]
                ),
            ));
        }
        if mesh.normals.len() != nv {
            return Err(Error::shape(
                "scene",
                format!("mesh {m}: {} normals for {nv} vertices", mesh.normals.len()),
            ));
        }
        let nc = mesh.colors.len();
        if nc != 1 && nc != mesh.faces.len() {
            return Err(Error::shape(
                "scene",
                format!(
                    "mesh {m}: {nc} colours; expected 1 or one per face ({})",
                    mesh.faces.len()
                ),
            ));
        }
        check_colors(mesh.colors, &format!("mesh {m}"))?;
    }
    Ok(())
}

/// The file a format writes besides the main one (OBJ's `.mtl`).
pub fn companion_path(path: &Path, format: Format) -> Option<PathBuf> {
    (format == Format::Obj).then(|| path.with_extension("mtl"))
}

/// Writes a scene in `format` to `path` (and, for OBJ, the `.mtl` beside it). Returns the
/// paths written, the main file first. `points` must be empty unless
/// [`Format::supports_points`].
///
/// # Errors
/// [`validate`]'s and [`validate_points`]' errors, point sets for a format without points;
/// [`Error::Io`] (naming the path) when a file cannot be written.
pub fn export_scene(
    path: &Path,
    format: Format,
    meshes: &[ExportMesh<'_>],
    points: &[ExportPoints<'_>],
) -> Result<Vec<PathBuf>> {
    validate(meshes)?;
    validate_points(points)?;
    if !points.is_empty() && !format.supports_points() {
        return Err(Error::value(
            "scene",
            format!(
                "{} files cannot hold point sets (Points3D); use .ply or .glb, or leave them out",
                format.extension().to_uppercase()
            ),
        ));
    }
    let mut written = vec![path.to_path_buf()];
    // (a device or pipe gets the OBJ alone: no `.mtl` is made beside `/dev/stdout`)
    match companion_path(path, format).filter(|_| !atomic::is_special(path)) {
        Some(mtl_path) => {
            let name = mtl_path
                .file_name()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            // The material file is small: made with the OBJ, written after it, and both
            // renamed into place together.
            let mtl = std::cell::RefCell::new(Vec::new());
            atomic::write_files(&mut [
                (path, &mut |mut w: &mut dyn Write| {
                    obj::write(&mut w, &mut *mtl.borrow_mut(), &name, meshes)
                }),
                (&mtl_path, &mut |w: &mut dyn Write| {
                    w.write_all(&mtl.borrow())
                }),
            ])?;
            written.push(mtl_path);
        }
        None => atomic::write_files(&mut [(path, &mut |mut w: &mut dyn Write| {
            write_to(&mut w, format, meshes, points)
        })])?,
    }
    Ok(written)
}

/// Writes a single-file format to `w` (for OBJ, only the `.obj` part, naming `scene.mtl`).
/// Point sets are written by PLY and GLB and ignored by the other formats.
///
/// # Errors
/// As [`validate`] and [`validate_points`]; `Error::Io` when writing to `w` fails.
pub fn write_to<W: Write>(
    w: &mut W,
    format: Format,
    meshes: &[ExportMesh<'_>],
    points: &[ExportPoints<'_>],
) -> std::io::Result<()> {
    match format {
        Format::Off => off::write(w, meshes),
        Format::Idtf => idtf::write(w, meshes),
        Format::Asy => asy::write(w, meshes),
        Format::Ply => ply::write(w, meshes, points),
        Format::Obj => obj::write(w, &mut std::io::sink(), "scene.mtl", meshes),
        Format::Stl => stl::write(w, meshes),
        Format::Glb => glb::write(w, meshes, points),
    }
}

/// The shortest text that reads back as the same `f64` (no exponent for ordinary magnitudes).
pub(crate) fn num(x: f64) -> String {
    let x = if x == 0.0 { 0.0 } else { x };
    format!("{x:?}")
}

/// A colour component as a byte.
pub(crate) fn byte(c: f64) -> u8 {
    (c * 255.0).round().clamp(0.0, 255.0) as u8
}

/// A mesh with one colour per vertex: the mesh itself (every vertex in its colour) when it has
/// one colour, else its faces with three vertices each (positions and normals copied), so each
/// triangle keeps its exact colour where a format has only vertex colours.
pub(crate) struct VertexColored {
    pub(crate) vertices: Vec<Vec3>,
    pub(crate) normals: Vec<Vec3>,
    pub(crate) faces: Vec<[u32; 3]>,
    pub(crate) colors: Vec<[f64; 4]>,
}

pub(crate) fn vertex_colored(m: &ExportMesh<'_>) -> VertexColored {
    if m.is_uniform() {
        let c = m.colors.first().copied().unwrap_or([1.0; 4]);
        return VertexColored {
            vertices: m.vertices.to_vec(),
            normals: m.normals.to_vec(),
            faces: m.faces.to_vec(),
            colors: vec![c; m.vertices.len()],
        };
    }
    let corners = m.faces.iter().flatten();
    VertexColored {
        vertices: corners.clone().map(|&k| m.vertices[k as usize]).collect(),
        normals: corners.map(|&k| m.normals[k as usize]).collect(),
        faces: (0..m.faces.len() as u32)
            .map(|f| [3 * f, 3 * f + 1, 3 * f + 2])
            .collect(),
        colors: (0..m.faces.len()).flat_map(|f| [m.color(f); 3]).collect(),
    }
}

/// Iterates `(vertex offset, mesh)` for writers that merge a scene into one vertex list.
pub(crate) fn offsets<'a>(
    meshes: &'a [ExportMesh<'a>],
) -> impl Iterator<Item = (u32, &'a ExportMesh<'a>)> {
    meshes.iter().scan(0u32, |off, m| {
        let o = *off;
        *off += m.vertices.len() as u32;
        Some((o, m))
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A unit tetrahedron (outward) with per-face colours, and a one-triangle mesh.
    pub(crate) struct Scene {
        pub v: Vec<Vec3>,
        pub f: Vec<[u32; 3]>,
        pub n: Vec<Vec3>,
        pub c: Vec<[f64; 4]>,
        pub v2: Vec<Vec3>,
        pub f2: Vec<[u32; 3]>,
        pub n2: Vec<Vec3>,
        pub c2: Vec<[f64; 4]>,
    }

    pub(crate) fn scene() -> Scene {
        let v = vec![[0., 0., 0.], [1., 0., 0.], [0., 1., 0.], [0., 0., 1.]];
        let f = vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]];
        let n = crate::mesh::vertex_normals(&v, &f);
        let c = vec![
            [1., 0., 0., 1.],
            [0., 1., 0., 0.5],
            [0., 0., 1., 1.],
            [1., 0., 0., 1.],
        ];
        Scene {
            v,
            f,
            n,
            c,
            v2: vec![[2., 0., 0.], [3., 0., 0.], [2., 1., 0.]],
            f2: vec![[0, 1, 2]],
            n2: vec![[0., 0., 1.]; 3],
            c2: vec![[0.2, 0.4, 0.6, 1.0]],
        }
    }

    impl Scene {
        pub(crate) fn meshes(&self) -> Vec<ExportMesh<'_>> {
            let mat = [0.3, 0.7, 0.1, 10.0, 0.0];
            vec![
                ExportMesh {
                    vertices: &self.v,
                    faces: &self.f,
                    normals: &self.n,
                    colors: &self.c,
                    material: mat,
                },
                ExportMesh {
                    vertices: &self.v2,
                    faces: &self.f2,
                    normals: &self.n2,
                    colors: &self.c2,
                    material: mat,
                },
            ]
        }
    }

    #[test]
    fn formats_by_name_and_path() {
        assert_eq!(Format::from_name("OFF"), Some(Format::Off));
        assert_eq!(Format::from_name(".glb"), Some(Format::Glb));
        assert_eq!(Format::from_name("gltf"), None);
        assert_eq!(Format::from_path(Path::new("a/b.Ply")), Some(Format::Ply));
        assert_eq!(Format::from_path(Path::new("a/b")), None);
    }

    #[test]
    fn palette_dedups_in_order() {
        let s = scene();
        let m = s.meshes();
        let (pal, idx) = m[0].palette();
        assert_eq!(pal.len(), 3);
        assert_eq!(idx, vec![0, 1, 2, 0]);
        assert!(!m[0].is_uniform() && m[1].is_uniform());
    }

    #[test]
    fn validation_catches_bad_meshes() {
        let s = scene();
        let mut m = s.meshes();
        let bad_faces = [[0u32, 1, 9]];
        m[1].faces = &bad_faces;
        assert!(validate(&m).is_err());
        let mut m = s.meshes();
        let bad_c = [[0.0, 0.0, 2.0, 1.0]];
        m[1].colors = &bad_c;
        assert!(validate(&m).is_err());
        let mut m = s.meshes();
        m[0].colors = &s.c[..2];
        assert!(validate(&m).is_err());
        assert!(validate(&s.meshes()).is_ok());
    }

    #[test]
    fn every_format_writes() {
        let s = scene();
        for f in Format::ALL {
            let mut out = Vec::new();
            write_to(&mut out, f, &s.meshes(), &[]).unwrap();
            assert!(out.len() > 50, "{f:?}");
        }
    }

    #[test]
    fn unwritable_path_is_an_io_error() {
        let s = scene();
        let e = export_scene(
            Path::new("/nonexistent-dir/x.off"),
            Format::Off,
            &s.meshes(),
            &[],
        )
        .unwrap_err();
        assert!(matches!(e, Error::Io(_)), "{e:?}");
    }

    #[test]
    fn points_only_where_the_format_holds_them() {
        let s = scene();
        let pos = [[0.0, 1.0, 2.0]];
        let col = [[1.0, 0.0, 0.0, 0.5]];
        let pts = [ExportPoints {
            positions: &pos,
            colors: &col,
        }];
        let dir = std::env::temp_dir();
        let e =
            export_scene(&dir.join("misc3d-pts.off"), Format::Off, &s.meshes(), &pts).unwrap_err();
        assert!(e.to_string().contains("Points3D"), "{e}");
        let bad = [[2.0, 0.0, 0.0, 1.0]];
        let bad_pts = [ExportPoints {
            positions: &pos,
            colors: &bad,
        }];
        assert!(validate_points(&bad_pts).is_err());
        assert!(validate_points(&pts).is_ok());
    }

    #[test]
    fn numbers_round_trip() {
        for x in [0.1, 1.0, -2.5e-9, 1e22, 123_456.789, -0.0] {
            let s = num(x);
            assert_eq!(s.parse::<f64>().unwrap(), if x == 0.0 { 0.0 } else { x });
        }
    }
}
