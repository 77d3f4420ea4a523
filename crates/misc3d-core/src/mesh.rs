//! Indexed triangle meshes: validation, welding, transforms, normals, measures and topology.
//!
//! A mesh is a vertex array `&[[f64; 3]]` and a face array `&[[u32; 3]]` of 0-based indices.
//! Triangle orientation follows misc3d: the normal of `(a, b, c)` is `(b - a) × (c - b)`.

use std::collections::{HashMap, HashSet};

use crate::error::{Error, Result};

/// A point or vector in 3D.
pub type Vec3 = [f64; 3];

#[inline]
pub(crate) fn sub(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[inline]
pub(crate) fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[inline]
pub(crate) fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline]
pub(crate) fn norm(a: Vec3) -> f64 {
    dot(a, a).sqrt()
}

/// `a / |a|`, or `a` itself when it has zero length.
#[inline]
pub fn normalize(a: Vec3) -> Vec3 {
    let n = norm(a);
    if n > 0.0 {
        [a[0] / n, a[1] / n, a[2] / n]
    } else {
        a
    }
}

/// Checks that every vertex is finite and every index is below `vertices.len()`.
///
/// # Errors
/// `Error::Value` naming `vertices` for a non-finite vertex, or `faces` for an index past the
/// vertices.
pub fn validate(vertices: &[Vec3], faces: &[[u32; 3]]) -> Result<()> {
    if let Some(i) = vertices
        .iter()
        .position(|v| !(v[0].is_finite() && v[1].is_finite() && v[2].is_finite()))
    {
        return Err(Error::value(
            "vertices",
            format!(
                "vertex {i} is not finite ({:?}); vertices must be finite",
                vertices[i]
            ),
        ));
    }
    let n = vertices.len();
    if let Some((i, f)) = faces
        .iter()
        .enumerate()
        .find(|(_, f)| f.iter().any(|&k| k as usize >= n))
    {
        return Err(Error::value(
            "faces",
            format!("face {i} = {f:?} refers to a vertex beyond the {n} given"),
        ));
    }
    Ok(())
}

/// The raw (unnormalised) normal `(b - a) × (c - b)` of each face; its length is twice the area.
pub fn face_cross(vertices: &[Vec3], faces: &[[u32; 3]]) -> Vec<Vec3> {
    faces
        .iter()
        .map(|f| {
            let (a, b, c) = corners(vertices, f);
            cross(sub(b, a), sub(c, b))
        })
        .collect()
}

#[inline]
fn corners(vertices: &[Vec3], f: &[u32; 3]) -> (Vec3, Vec3, Vec3) {
    (
        vertices[f[0] as usize],
        vertices[f[1] as usize],
        vertices[f[2] as usize],
    )
}

/// Unit face normals (zero for degenerate triangles).
pub fn face_normals(vertices: &[Vec3], faces: &[[u32; 3]]) -> Vec<Vec3> {
    face_cross(vertices, faces)
        .into_iter()
        .map(normalize)
        .collect()
}

/// Per-vertex normals: the normalised sum of the area-weighted normals of the faces around each
/// vertex. Vertices on no face get `(0, 0, 0)`.
pub fn vertex_normals(vertices: &[Vec3], faces: &[[u32; 3]]) -> Vec<Vec3> {
    let mut acc = vec![[0.0; 3]; vertices.len()];
    for (f, n) in faces.iter().zip(face_cross(vertices, faces)) {
        for &k in f {
            let a = &mut acc[k as usize];
            a[0] += n[0];
            a[1] += n[1];
            a[2] += n[2];
        }
    }
    acc.into_iter().map(normalize).collect()
}

/// Total surface area.
pub fn area(vertices: &[Vec3], faces: &[[u32; 3]]) -> f64 {
    face_cross(vertices, faces)
        .iter()
        .map(|n| 0.5 * norm(*n))
        .sum()
}

/// Signed enclosed volume `Σ a · (b × c) / 6`: positive when normals point outwards.
pub fn signed_volume(vertices: &[Vec3], faces: &[[u32; 3]]) -> f64 {
    faces
        .iter()
        .map(|f| {
            let (a, b, c) = corners(vertices, f);
            dot(a, cross(b, c))
        })
        .sum::<f64>()
        / 6.0
}

/// Applies a 4×4 homogeneous matrix (row-major, acting on column vectors) to each vertex and
/// divides by `w`, as misc3d's `transformTriangles` does.
pub fn transform(vertices: &[Vec3], m: &[[f64; 4]; 4]) -> Vec<Vec3> {
    vertices
        .iter()
        .map(|v| {
            let h = |r: &[f64; 4]| r[0] * v[0] + r[1] * v[1] + r[2] * v[2] + r[3];
            let w = h(&m[3]);
            [h(&m[0]) / w, h(&m[1]) / w, h(&m[2]) / w]
        })
        .collect()
}

/// Merges exactly equal vertices of a triangle soup (`3N` corners, rows in threes); `-0.0` and
/// `0.0` are equal. Returns the unique vertices in order of first appearance and the faces.
pub fn weld_exact(corners: &[Vec3]) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let key = |v: &Vec3| v.map(|c| if c == 0.0 { 0u64 } else { c.to_bits() });
    let mut map: HashMap<[u64; 3], u32> = HashMap::with_capacity(corners.len() / 2);
    let mut verts = Vec::with_capacity(corners.len() / 2);
    let mut idx = Vec::with_capacity(corners.len());
    for v in corners {
        let id = *map.entry(key(v)).or_insert_with(|| {
            verts.push(*v);
            (verts.len() - 1) as u32
        });
        idx.push(id);
    }
    let faces = idx.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    (verts, faces)
}

/// Gathers the corner arrays `v1, v2, v3` (misc3d's triangle-soup form).
pub fn gather_corners(vertices: &[Vec3], faces: &[[u32; 3]]) -> [Vec<Vec3>; 3] {
    let g = |k: usize| faces.iter().map(|f| vertices[f[k] as usize]).collect();
    [g(0), g(1), g(2)]
}

/// The edge census of a mesh: how many edges have one, two or more triangles, and how many
/// two-triangle edges are traversed in the same direction by both (inconsistent winding).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct EdgeCensus {
    /// Distinct vertices used by the non-degenerate faces.
    pub vertices: usize,
    /// Distinct edges.
    pub edges: usize,
    /// Non-degenerate faces (three distinct indices).
    pub faces: usize,
    /// Edges used by exactly one face.
    pub boundary: usize,
    /// Edges used by exactly two faces.
    pub manifold: usize,
    /// Edges used by more than two faces.
    pub nonmanifold: usize,
    /// Two-face edges that both faces traverse in the same direction.
    pub inconsistent: usize,
    /// Faces whose vertex set repeats an earlier face's.
    pub duplicate_faces: usize,
}

impl EdgeCensus {
    /// The Euler characteristic `V - E + F`.
    pub fn euler(&self) -> i64 {
        self.vertices as i64 - self.edges as i64 + self.faces as i64
    }

    /// True when every edge is shared by exactly two consistently wound faces.
    pub fn is_closed_manifold(&self) -> bool {
        self.boundary == 0 && self.nonmanifold == 0 && self.inconsistent == 0
    }
}

/// Counts edges by use, ignoring degenerate faces (a repeated index).
pub fn edge_census(faces: &[[u32; 3]]) -> EdgeCensus {
    // Each undirected edge: (uses, forward uses) where forward means traversed low -> high.
    let mut edges: HashMap<(u32, u32), (u32, u32)> = HashMap::with_capacity(faces.len() * 2);
    let mut seen_faces: HashSet<[u32; 3]> = HashSet::with_capacity(faces.len());
    let mut verts: HashSet<u32> = HashSet::new();
    let mut census = EdgeCensus::default();
    for f in faces {
        if f[0] == f[1] || f[1] == f[2] || f[0] == f[2] {
            continue;
        }
        census.faces += 1;
        let mut s = *f;
        s.sort_unstable();
        if !seen_faces.insert(s) {
            census.duplicate_faces += 1;
        }
        for k in 0..3 {
            verts.insert(f[k]);
            let (a, b) = (f[k], f[(k + 1) % 3]);
            let e = edges.entry((a.min(b), a.max(b))).or_insert((0, 0));
            e.0 += 1;
            if a < b {
                e.1 += 1;
            }
        }
    }
    census.vertices = verts.len();
    census.edges = edges.len();
    for &(uses, fwd) in edges.values() {
        match uses {
            1 => census.boundary += 1,
            2 => {
                census.manifold += 1;
                if fwd != 1 {
                    census.inconsistent += 1;
                }
            }
            _ => census.nonmanifold += 1,
        }
    }
    census
}

/// The root of `x` in the union-find forest `p` (halving the paths it walks).
pub(crate) fn find(p: &mut [u32], mut x: u32) -> u32 {
    while p[x as usize] != x {
        let g = p[p[x as usize] as usize];
        p[x as usize] = g;
        x = g;
    }
    x
}

/// A union-find forest of the vertices in which the vertices of each face are joined (roots
/// through [`find`]).
pub(crate) fn vertex_union(faces: &[[u32; 3]], n_vertices: usize) -> Vec<u32> {
    let mut parent: Vec<u32> = (0..n_vertices as u32).collect();
    for f in faces {
        let r0 = find(&mut parent, f[0]);
        for &k in &f[1..] {
            let r = find(&mut parent, k);
            if r != r0 {
                parent[r as usize] = r0;
            }
        }
    }
    parent
}

/// Labels each face with its connected component (faces sharing a vertex are connected),
/// numbered from 0 in order of first appearance. Returns the labels and the component count.
pub fn face_components(faces: &[[u32; 3]], n_vertices: usize) -> (Vec<u32>, usize) {
    let mut parent = vertex_union(faces, n_vertices);
    let mut label: HashMap<u32, u32> = HashMap::new();
    let labels = faces
        .iter()
        .map(|f| {
            let r = find(&mut parent, f[0]);
            let next = label.len() as u32;
            *label.entry(r).or_insert(next)
        })
        .collect();
    (labels, label.len())
}

/// Keeps the faces selected by `keep` and the vertices they use, renumbered in order.
/// Returns the new vertices, faces and, for each new vertex, its old index.
pub fn submesh(
    vertices: &[Vec3],
    faces: &[[u32; 3]],
    keep: impl Fn(usize) -> bool,
) -> (Vec<Vec3>, Vec<[u32; 3]>, Vec<u32>) {
    let mut remap = vec![u32::MAX; vertices.len()];
    let mut old = Vec::new();
    let mut out = Vec::new();
    for (i, f) in faces.iter().enumerate() {
        if !keep(i) {
            continue;
        }
        out.push(f.map(|k| {
            let r = &mut remap[k as usize];
            if *r == u32::MAX {
                *r = old.len() as u32;
                old.push(k);
            }
            *r
        }));
    }
    let verts = old.iter().map(|&k| vertices[k as usize]).collect();
    (verts, out, old)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::cube_mesh;

    #[test]
    fn cube_measures_and_topology() {
        let (v, f) = cube_mesh();
        assert!((area(&v, &f) - 6.0).abs() < 1e-12);
        assert!((signed_volume(&v, &f) - 1.0).abs() < 1e-12);
        let c = edge_census(&f);
        assert_eq!(c.edges, 18);
        assert!(c.is_closed_manifold());
        assert_eq!(c.euler(), 2);
        let n = vertex_normals(&v, &f);
        // Vertex 6 = (1,1,1) touches two faces of x = 1 and z = 1 and one of y = 1.
        let e = normalize([2.0, 1.0, 2.0]);
        assert!(n[6].iter().zip(e).all(|(c, e)| (c - e).abs() < 1e-12));
    }

    #[test]
    fn flipped_face_is_inconsistent() {
        let (_, mut f) = cube_mesh();
        f[0].swap(1, 2);
        let c = edge_census(&f);
        assert_eq!(c.inconsistent, 3);
    }

    #[test]
    fn weld_merges_only_equal() {
        let c = [
            [0., 0., 0.],
            [1., 0., 0.],
            [0., 1., 0.],
            [-0.0, 0., 0.],
            [0., 1., 0.],
            [1e-300, 0., 0.],
        ];
        let (v, f) = weld_exact(&c);
        assert_eq!(v.len(), 4);
        assert_eq!(f, vec![[0, 1, 2], [0, 2, 3]]);
    }

    #[test]
    fn transform_divides_by_w() {
        let m = [
            [2., 0., 0., 1.],
            [0., 2., 0., 0.],
            [0., 0., 2., 0.],
            [0., 0., 0., 2.],
        ];
        assert_eq!(transform(&[[1., 1., 1.]], &m), vec![[1.5, 1., 1.]]);
    }

    #[test]
    fn components_and_submesh() {
        let f = vec![[0, 1, 2], [3, 4, 5], [2, 1, 6]];
        let (lab, n) = face_components(&f, 7);
        assert_eq!((lab, n), (vec![0, 1, 0], 2));
        let v: Vec<Vec3> = (0..7).map(|i| [f64::from(i), 0., 0.]).collect();
        let (sv, sf, old) = submesh(&v, &f, |i| i != 1);
        assert_eq!(sf, vec![[0, 1, 2], [2, 1, 3]]);
        assert_eq!(old, vec![0, 1, 2, 6]);
        assert_eq!(sv[3], [6., 0., 0.]);
    }

    #[test]
    fn validate_reports_argument() {
        let e = validate(&[[0., f64::NAN, 0.]], &[]).unwrap_err();
        assert!(e.to_string().starts_with("vertices:"));
        let e = validate(&[[0.; 3]], &[[0, 0, 1]]).unwrap_err();
        assert!(e.to_string().starts_with("faces:"));
    }
}
