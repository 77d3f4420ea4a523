//! Closed surfaces: whether a mesh bounds solids, and which way its triangles face them.
//!
//! A viewer may skip the triangles of a closed, opaque surface that face away from the eye
//! when the eye is outside every solid the surface bounds: along any ray from such an eye
//! the first surface crossed is entered from outside, through a triangle that faces the eye.
//! [`closed_facing`] gives the facts that argument needs, checked exactly.

use rayon::prelude::*;

use crate::mesh::{find, vertex_union};

/// Which way the triangles of a closed surface face the solids it bounds (orientation as in
/// [`crate::mesh`]: the normal of `(a, b, c)` is `(b - a) × (c - b)`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Facing {
    /// Every component encloses a positive volume: normals point out of the solids.
    Outward,
    /// Every component encloses a negative volume: normals point into the solids.
    Inward,
}

/// A closed surface's facing, and whether vertices had to be welded to close it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Closed {
    /// Which way its triangles face.
    pub facing: Facing,
    /// Whether it is closed only with the vertices within `tol` of each other welded: it may
    /// then have holes up to about `tol · √3` across (a parametric sphere's poles and seam,
    /// computed in floating point, are such holes).
    pub welded: bool,
}

/// The facing of a closed surface: `Some` when the mesh (as indexed, else with the vertices
/// that fall in the same cell of a grid of step `tol` welded; `tol = 0` welds exactly equal
/// positions) has every edge used by exactly two triangles that traverse it in opposite
/// directions, and every connected component encloses a volume of the same sign that is not
/// negligible against its size (a flat, double-sided sheet encloses none). Triangles with a
/// repeated (welded) vertex have no area and are ignored. `None` otherwise, and for empty
/// meshes, non-finite vertices or out-of-range indices. Welding on a grid can miss two close
/// vertices on either side of a cell wall; the answer is then `None`, never a wrong facing.
///
/// Components are assumed not to cross each other or themselves (level sets and the
/// surfaces misc3d builds do not): a closed surface that intersects itself can show faces of
/// either orientation from outside.
pub fn closed_facing(vertices: &[[f32; 3]], faces: &[[u32; 3]], tol: f32) -> Option<Closed> {
    if faces.is_empty()
        || vertices.iter().flatten().any(|c| !c.is_finite())
        || faces
            .iter()
            .flatten()
            .any(|&k| k as usize >= vertices.len())
    {
        return None;
    }
    if let Some(facing) = facing_with(vertices, faces, None) {
        return Some(Closed {
            facing,
            welded: false,
        });
    }
    let ids = weld_ids(vertices, tol)?;
    facing_with(vertices, faces, Some(&ids)).map(|facing| Closed {
        facing,
        welded: true,
    })
}

/// For each vertex, the lowest index of the vertices in the same cell of a grid of step
/// `tol` rounded down to a power of two, its cells offset by an odd fraction, so that round
/// coordinates (a pole at 0, a seam at 1) sit inside a cell, not on its wall (exactly equal
/// positions when `tol = 0`; `-0.0` equals `0.0`); `None` when no two vertices share a cell
/// (welding changes nothing).
fn weld_ids(vertices: &[[f32; 3]], tol: f32) -> Option<Vec<u32>> {
    let step = if tol > 0.0 {
        2f64.powi(f64::from(tol).log2().floor() as i32)
    } else {
        0.0
    };
    let keys: Vec<[i64; 3]> = vertices
        .par_iter()
        .map(|v| {
            if step > 0.0 {
                v.map(|c| (f64::from(c) / step + 0.381_966_011_250_105).floor() as i64)
            } else {
                v.map(|c| i64::from(if c == 0.0 { 0u32 } else { c.to_bits() }))
            }
        })
        .collect();
    // Sort by a hash of the cell (cheap to compare); equal cells are then neighbours, and
    // a hash shared by two cells at worst leaves a weld undone (no answer, not a wrong one).
    let mix = |k: [i64; 3]| {
        let mut h = 0x9e37_79b9_7f4a_7c15u64;
        for c in k {
            h = (h ^ c as u64).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            h ^= h >> 31;
        }
        h
    };
    let mut order: Vec<(u64, u32)> = keys
        .par_iter()
        .enumerate()
        .map(|(i, &k)| (mix(k), i as u32))
        .collect();
    order.par_sort_unstable();
    let mut ids: Vec<u32> = (0..vertices.len() as u32).collect();
    let mut merged = false;
    for w in order.windows(2) {
        let (a, b) = (w[0].1 as usize, w[1].1 as usize);
        if w[0].0 == w[1].0 && keys[a] == keys[b] {
            ids[b] = ids[a];
            merged = true;
        }
    }
    merged.then_some(ids)
}

/// [`closed_facing`] with the vertex ids mapped through `ids`.
fn facing_with(vertices: &[[f32; 3]], faces: &[[u32; 3]], ids: Option<&[u32]>) -> Option<Facing> {
    let n = vertices.len();
    let map = |k: u32| ids.map_or(k, |m| m[k as usize]);
    let tris: Vec<[u32; 3]> = faces
        .par_iter()
        .map(|f| f.map(map))
        .filter(|f| f[0] != f[1] && f[1] != f[2] && f[0] != f[2])
        .collect();
    if tris.is_empty() {
        return None;
    }
    // Directed edges a -> b, grouped by a (compressed rows).
    let mut start = vec![0u32; n + 1];
    for f in &tris {
        for &a in f {
            start[a as usize + 1] += 1;
        }
    }
    for i in 0..n {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut to = vec![0u32; 3 * tris.len()];
    for f in &tris {
        for k in 0..3 {
            let (a, b) = (f[k] as usize, f[(k + 1) % 3]);
            to[fill[a] as usize] = b;
            fill[a] += 1;
        }
    }
    let out = |a: usize| &to[start[a] as usize..start[a + 1] as usize];
    // Each edge once in each direction: no repeated a -> b, and every a -> b has its b -> a.
    let paired = (0..n).into_par_iter().all(|a| {
        let o = out(a);
        o.iter()
            .enumerate()
            .all(|(i, &b)| !o[..i].contains(&b) && out(b as usize).contains(&(a as u32)))
    });
    if !paired {
        return None;
    }
    // Components (union-find over the vertices), and the volume each encloses, summed about
    // the middle of the box to keep the terms small.
    let mut parent = vertex_union(&tris, n);
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for v in vertices {
        for a in 0..3 {
            lo[a] = lo[a].min(f64::from(v[a]));
            hi[a] = hi[a].max(f64::from(v[a]));
        }
    }
    let mid: [f64; 3] = std::array::from_fn(|a| 0.5 * (lo[a] + hi[a]));
    let p = |k: u32| {
        let v = vertices[k as usize];
        [0, 1, 2].map(|a| f64::from(v[a]) - mid[a])
    };
    // (signed, absolute) sums of a · (b × c) per component root
    let mut vol = vec![(0.0f64, 0.0f64); n];
    for f in &tris {
        let (a, b, c) = (p(f[0]), p(f[1]), p(f[2]));
        let t = a[0] * (b[1] * c[2] - b[2] * c[1])
            + a[1] * (b[2] * c[0] - b[0] * c[2])
            + a[2] * (b[0] * c[1] - b[1] * c[0]);
        let r = find(&mut parent, f[0]) as usize;
        vol[r].0 += t;
        vol[r].1 += t.abs();
    }
    let mut facing = None;
    for &(v, abs) in vol.iter().filter(|c| c.1 > 0.0) {
        if v.abs() <= 1e-6 * abs {
            return None;
        }
        let f = if v > 0.0 {
            Facing::Outward
        } else {
            Facing::Inward
        };
        if facing.is_some_and(|g| g != f) {
            return None;
        }
        facing = Some(f);
    }
    facing
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{cube_mesh, uv_sphere};

    fn facing(v: &[[f32; 3]], f: &[[u32; 3]]) -> Option<Facing> {
        closed_facing(v, f, 1e-5).map(|c| c.facing)
    }

    fn flip(f: &mut [[u32; 3]]) {
        for t in f {
            t.swap(1, 2);
        }
    }

    #[test]
    fn spheres_face_out_or_in() {
        let (v, mut f) = uv_sphere([0.0; 3], 1.0, 24);
        assert_eq!(facing(&v, &f), Some(Facing::Outward));
        flip(&mut f);
        assert_eq!(facing(&v, &f), Some(Facing::Inward));
        // the south pole's vertices differ in the last bits (sin π in f32 is not 0): closed
        // only with them welded
        assert_eq!(closed_facing(&v, &f, 0.0), None);
        assert_eq!(
            closed_facing(&v, &f, 1e-5),
            Some(Closed {
                facing: Facing::Inward,
                welded: true
            })
        );
    }

    #[test]
    fn two_components_must_agree() {
        let (mut v, mut f) = uv_sphere([0.0; 3], 1.0, 12);
        let (v2, mut f2) = uv_sphere([3.0, 0.0, 0.0], 0.5, 12);
        let off = v.len() as u32;
        f2.iter_mut().flatten().for_each(|k| *k += off);
        v.extend(v2);
        let both = [f.clone(), f2.clone()].concat();
        assert_eq!(facing(&v, &both), Some(Facing::Outward));
        // one turned inside out: the pair faces both ways (a hollow shell does too)
        flip(&mut f2);
        f.extend(f2);
        assert_eq!(facing(&v, &f), None);
    }

    #[test]
    fn open_flat_and_inconsistent_meshes_are_not_closed() {
        let (v, f) = uv_sphere([0.0; 3], 1.0, 16);
        // a hole: one quad missing
        assert_eq!(facing(&v, &f[2..]), None);
        // one triangle wound the other way
        let mut g = f.clone();
        g[40].swap(1, 2);
        assert_eq!(facing(&v, &g), None);
        // a triangle used twice (an edge with four uses)
        let mut g = f.clone();
        g.push(f[40]);
        assert_eq!(facing(&v, &g), None);
        // a flat double-sided square: closed, encloses nothing
        let sq = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ];
        let sf = vec![[0, 1, 2], [0, 2, 3], [0, 2, 1], [0, 3, 2]];
        assert_eq!(facing(&sq, &sf), None);
        assert_eq!(facing(&v, &[]), None);
        let mut bad = v.clone();
        bad[3][0] = f32::NAN;
        assert_eq!(facing(&bad, &f), None);
    }

    #[test]
    fn the_cube_of_mesh_tests_faces_out() {
        let (v, f) = cube_mesh();
        let v: Vec<[f32; 3]> = v.iter().map(|p| p.map(|c| c as f32)).collect();
        assert_eq!(
            closed_facing(&v, &f, 0.0),
            Some(Closed {
                facing: Facing::Outward,
                welded: false
            })
        );
        // out-of-range indices are no surface at all
        let mut g = f.clone();
        g[0][0] = 8;
        assert_eq!(closed_facing(&v, &g, 0.0), None);
    }
}
