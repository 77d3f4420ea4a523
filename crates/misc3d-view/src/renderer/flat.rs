//! Flat uniform meshes laid out to be lit per face in the vertex stage (`vs_uni_face`).

use glam::Vec3;
use rayon::prelude::*;

/// Appends the faces of the flat uniform mesh `m` (its vertices at `base` in `pos` and `nrm`,
/// normals 0), laid out to be lit per face in the vertex stage (`vs_uni_face`): each face's
/// first (provoking) vertex carries its normal `(b - a) × (c - b)`, and flat interpolation hands
/// the lit colours to the whole face. Each vertex serves the first face that uses it: that face
/// takes it (rotated to the front, winding kept) when it has no earlier such corner; faces
/// without one get a copy of their first corner at the end of `pos` (about half the faces: a
/// closed mesh has half as many vertices as faces). Corner positions are unchanged, so the
/// storage paths (wire frames) see the same triangles.
pub(super) fn flat_faces(
    m: &crate::scene::Mesh,
    base: u32,
    pos: &mut Vec<f32>,
    nrm: &mut Vec<f32>,
    faces: &mut Vec<u32>,
) {
    use std::sync::atomic::{AtomicU32, Ordering::Relaxed};
    let normal = |f: &[u32; 3]| {
        let at = |k: u32| Vec3::from(m.vertices[k as usize]);
        let (a, b, c) = (at(f[0]), at(f[1]), at(f[2]));
        (b - a).cross(c - b).to_array()
    };
    // the first face of each vertex
    let first: Vec<AtomicU32> = (0..m.vertices.len())
        .into_par_iter()
        .map(|_| AtomicU32::new(u32::MAX))
        .collect();
    m.faces.par_iter().enumerate().for_each(|(i, f)| {
        for &v in f {
            first[v as usize].fetch_min(i as u32, Relaxed);
        }
    });
    let first: Vec<u32> = first.into_par_iter().map(AtomicU32::into_inner).collect();
    // per face, the corner it provokes from (3: none, a copy)
    let corner: Vec<u8> = m
        .faces
        .par_iter()
        .enumerate()
        .map(|(i, f)| {
            (0..3u8)
                .find(|&k| first[f[k as usize] as usize] == i as u32)
                .unwrap_or(3)
        })
        .collect();
    let own = &mut nrm[3 * base as usize..];
    own.par_chunks_mut(3).enumerate().for_each(|(v, n)| {
        let i = first[v] as usize;
        if let Some(f) = m.faces.get(i) {
            if corner[i] < 3 && f[corner[i] as usize] as usize == v {
                n.copy_from_slice(&normal(f));
            }
        }
    });
    let first_copy = (pos.len() / 3) as u32;
    let mut copied: Vec<u32> = Vec::new();
    faces.reserve(3 * m.faces.len());
    for (i, (f, &k)) in m.faces.iter().zip(&corner).enumerate() {
        if k < 3 {
            let k = k as usize;
            faces.extend([f[k], f[(k + 1) % 3], f[(k + 2) % 3]].map(|x| x + base));
        } else {
            faces.extend([first_copy + copied.len() as u32, f[1] + base, f[2] + base]);
            copied.push(i as u32);
        }
    }
    let face = |&i: &u32| &m.faces[i as usize];
    pos.reserve(3 * copied.len());
    pos.extend(
        copied
            .iter()
            .map(face)
            .flat_map(|f| m.vertices[f[0] as usize]),
    );
    let normals: Vec<[f32; 3]> = copied.par_iter().map(face).map(normal).collect();
    nrm.extend(normals.iter().flatten());
}

#[cfg(test)]
mod tests {
    use super::flat_faces;
    use glam::Vec3;

    #[test]
    fn flat_faces_provoke_from_distinct_vertices_with_their_normals() {
        // a fan of 8 triangles around vertex 0 plus a strip: many faces share vertices
        let mut v = vec![[0.0f32, 0.0, 0.0]];
        for k in 0..9 {
            let a = k as f32 * 0.7;
            v.push([a.cos(), a.sin(), 0.1 * k as f32]);
        }
        let mut f: Vec<[u32; 3]> = (1..9).map(|k| [0, k, k + 1]).collect();
        f.extend((1..8).map(|k| [k, k + 2, k + 1]));
        let m = crate::scene::Mesh::new(v.clone(), f.clone(), [1.0; 4]);
        // one mesh before it, so that `base` counts
        let base = 3u32;
        let mut pos = vec![9.0f32; 3 * base as usize];
        pos.extend(v.iter().flatten());
        let mut nrm = vec![0.0f32; pos.len()];
        let mut out = vec![];
        flat_faces(&m, base, &mut pos, &mut nrm, &mut out);
        assert_eq!(out.len(), 3 * f.len());
        let at = |buf: &[f32], k: u32| Vec3::from_slice(&buf[3 * k as usize..3 * k as usize + 3]);
        let mut provoking = std::collections::HashSet::new();
        let copies = (base as usize + v.len()) as u32;
        for (t, g) in out.chunks(3).zip(&f) {
            // the same triangle, same winding: a rotation of the input, the first corner
            // possibly a copy at the same place
            let p: Vec<Vec3> = t.iter().map(|&k| at(&pos, k)).collect();
            let q: Vec<Vec3> = g.iter().map(|&k| Vec3::from(v[k as usize])).collect();
            assert!(
                (0..3).any(|r| (0..3).all(|i| p[i] == q[(i + r) % 3])),
                "{t:?} is not a rotation of {g:?}"
            );
            assert!(t[1] < copies && t[2] < copies && t[1] >= base && t[2] >= base);
            // the provoking vertex carries the face normal, and provokes no other face
            let n = (q[1] - q[0]).cross(q[2] - q[1]);
            assert!((at(&nrm, t[0]) - n).length() < 1e-6, "{t:?}");
            assert!(provoking.insert(t[0]), "vertex {} provokes two faces", t[0]);
        }
        // the shared vertices that provoke nothing keep normal 0; copies follow the vertices
        let used: usize = out.chunks(3).filter(|t| t[0] < copies).count();
        assert!(
            used >= 8,
            "only {used} faces provoke from their own corners"
        );
        assert_eq!(pos.len() / 3, copies as usize + f.len() - used);
    }
}
