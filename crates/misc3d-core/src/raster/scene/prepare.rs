//! The scene into view coordinates, with `smooth`'s normals (misc3d's `lightTriangles`).

use rayon::prelude::*;

use super::ranges::{make_view, scene_ranges};
use super::{
    face_index_error, Lit, MeshInput, PointsInput, Prepared, PreparedMesh, PreparedPoints, Verts,
    ViewSpec,
};
use crate::error::Result;
use crate::lighting::{self, check_len};
use crate::mesh::Vec3;
use crate::view::{self, Mat4, View};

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
///
/// # Errors
/// `Error::Value` naming `faces` for a face index out of range; `Error::Shape` for colour or
/// alpha counts that are neither 1 nor one per face.
pub fn prepare(
    meshes: &[MeshInput<'_>],
    points: &[PointsInput<'_>],
    view: View,
) -> Result<Prepared> {
    prepare_with(meshes, points, view, true)
}

/// [`scene_ranges`], [`make_view`] and [`prepare`] in one: what `drawScene` does before
/// lighting. The face indices are checked once (by the ranges).
///
/// # Errors
/// As [`scene_ranges`], [`make_view`] and [`prepare`].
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
        // into it would write it twice)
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
            color2: m.color2.map(<[[f64; 4]]>::to_vec),
            alpha: m.alpha.to_vec(),
            fill: m.fill,
            col_mesh: m.col_mesh.map(<[[f64; 4]]>::to_vec),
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
