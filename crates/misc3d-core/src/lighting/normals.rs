//! The normals the standard engine lights: face normals (`smooth` 0), vertex normals (`smooth`
//! 1) and misc3d's subdivision of each triangle for `smooth` k > 1.

use std::collections::HashMap;

use rayon::prelude::*;

use super::{dot, pick, quantize, unit};
use crate::mesh::Vec3;

/// The normal `(b - a) × (c - b)` normalised (NaN for a degenerate triangle, as in misc3d).
#[inline]
pub fn face_normal_nan(a: Vec3, b: Vec3, c: Vec3) -> Vec3 {
    let x = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let y = [c[0] - b[0], c[1] - b[1], c[2] - b[2]];
    let z = [
        x[1] * y[2] - x[2] * y[1],
        x[2] * y[0] - x[0] * y[2],
        x[0] * y[1] - x[1] * y[0],
    ];
    // One division (the components differ from three divisions by at most an ulp); a zero
    // normal gives 0 · ∞ = NaN as 0 / 0 would.
    let r = 1.0 / dot(z, z).sqrt();
    [z[0] * r, z[1] * r, z[2] * r]
}

/// Face normals `(v2 - v1) × (v3 - v2)` normalised (NaN for degenerate triangles, as in misc3d).
pub fn face_normals_nan(vertices: &[Vec3], faces: &[[u32; 3]]) -> Vec<Vec3> {
    faces
        .par_iter()
        .map(|f| {
            face_normal_nan(
                vertices[f[0] as usize],
                vertices[f[1] as usize],
                vertices[f[2] as usize],
            )
        })
        .collect()
}

/// misc3d's `t2ve` welding of the corners of `faces`: returns the welded vertex positions (the
/// first corner with each key, corners taken as all first corners, then all second, then all
/// third) and the faces re-indexed into them. The key is
/// `floor(((1-1/S)(v - min)/(max - min)) · (S, S², S³))` with `S = 1e5` and min/max global over
/// all coordinates, exactly as misc3d computes it.
pub fn t2ve(vertices: &[Vec3], faces: &[[u32; 3]]) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    const S: f64 = 1e5;
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for f in faces {
        for &k in f {
            for &x in &vertices[k as usize] {
                lo = lo.min(x);
                hi = hi.max(x);
            }
        }
    }
    let key = |v: Vec3| -> u64 {
        let sc = |x: f64| (1.0 - 1.0 / S) * (x - lo) / (hi - lo);
        let s = sc(v[0]) * S + sc(v[1]) * (S * S) + sc(v[2]) * (S * S * S);
        s.floor().to_bits()
    };
    let mut map: HashMap<u64, u32> = HashMap::with_capacity(vertices.len());
    let mut vb: Vec<Vec3> = Vec::with_capacity(vertices.len());
    let mut ib = vec![[0u32; 3]; faces.len()];
    // Vertices already keyed (an indexed mesh repeats them): cache per input index.
    let mut cache: Vec<u32> = vec![u32::MAX; vertices.len()];
    for c in 0..3 {
        for (t, f) in faces.iter().enumerate() {
            let k = f[c] as usize;
            let id = if cache[k] == u32::MAX {
                let v = vertices[k];
                let id = *map.entry(key(v)).or_insert_with(|| {
                    vb.push(v);
                    (vb.len() - 1) as u32
                });
                cache[k] = id;
                id
            } else {
                cache[k]
            };
            ib[t][c] = id;
        }
    }
    (vb, ib)
}

/// misc3d's `vertexNormals`: per welded vertex, the normalised mean of the unit normals of its
/// triangles (one entry per corner; NaN components ignored; an undefined result is (1, 0, 0)).
fn vertex_normals_mean(n_vertices: usize, ib: &[[u32; 3]], fnorm: &[Vec3]) -> Vec<Vec3> {
    let mut sum = vec![[0.0f64; 3]; n_vertices];
    let mut cnt = vec![[0u32; 3]; n_vertices];
    for (t, f) in ib.iter().enumerate() {
        let n = fnorm[t];
        for &k in f {
            for d in 0..3 {
                if !n[d].is_nan() {
                    sum[k as usize][d] += n[d];
                    cnt[k as usize][d] += 1;
                }
            }
        }
    }
    sum.iter()
        .zip(&cnt)
        .map(|(s, c)| {
            let z = [
                s[0] / f64::from(c[0]),
                s[1] / f64::from(c[1]),
                s[2] / f64::from(c[2]),
            ];
            let u = unit(z);
            if u.iter().any(|x| x.is_nan()) {
                [1.0, 0.0, 0.0]
            } else {
                u
            }
        })
        .collect()
}

#[inline]
fn mean_unit3(a: Vec3, b: Vec3, c: Vec3) -> Vec3 {
    unit([
        (a[0] + b[0] + c[0]) / 3.0,
        (a[1] + b[1] + c[1]) / 3.0,
        (a[2] + b[2] + c[2]) / 3.0,
    ])
}

/// The triangles misc3d lights for one object with a given `smooth` level.
#[derive(Debug, Clone)]
pub struct Shaded {
    /// Vertex positions (view coordinates).
    pub vertices: Vec<Vec3>,
    /// Faces into `vertices`.
    pub faces: Vec<[u32; 3]>,
    /// One unit normal per face (NaN for degenerate faces).
    pub normals: Vec<Vec3>,
    /// Replacement front colours (smooth > 1 interpolates them), else `None`.
    pub color: Option<Vec<[f64; 4]>>,
    /// Replacement back colours (smooth > 1), else `None`.
    pub color2: Option<Vec<[f64; 4]>>,
    /// For each output face, the input face it came from.
    pub parent: Option<Vec<u32>>,
}

/// Computes the normals misc3d lights with for `smooth` (0 flat; 1 averaged vertex normals over
/// `t2ve`-welded vertices; k > 1 each triangle split 1 → 4 k−1 times at edge midpoints, with
/// interpolated normals and colours, as misc3d's `triangleNormalsPhongEX`).
/// `vertices` must already be in view coordinates.
pub fn shade(
    vertices: Vec<Vec3>,
    faces: Vec<[u32; 3]>,
    smooth: u32,
    color: &[[f64; 4]],
    color2: Option<&[[f64; 4]]>,
) -> Shaded {
    let fnorm = face_normals_nan(&vertices, &faces);
    if smooth == 0 || faces.is_empty() {
        return Shaded {
            vertices,
            faces,
            normals: fnorm,
            color: None,
            color2: None,
            parent: None,
        };
    }
    let (mut vb, mut ib) = t2ve(&vertices, &faces);
    let mut vn = vertex_normals_mean(vb.len(), &ib, &fnorm);
    if smooth == 1 {
        let normals = ib
            .iter()
            .map(|f| mean_unit3(vn[f[0] as usize], vn[f[1] as usize], vn[f[2] as usize]))
            .collect();
        return Shaded {
            vertices,
            faces,
            normals,
            color: None,
            color2: None,
            parent: None,
        };
    }
    // Vertex colours: mean of col2rgb (0..255 integers) over incident corners; alpha kept too.
    let n_tri = ib.len();
    let to255 = |c: [f64; 4]| -> [f64; 4] {
        [
            f64::from(quantize(c[0])),
            f64::from(quantize(c[1])),
            f64::from(quantize(c[2])),
            c[3],
        ]
    };
    let vcol = |cols: &dyn Fn(usize) -> [f64; 4]| -> Vec<[f64; 4]> {
        let mut s = vec![[0.0f64; 4]; vb.len()];
        let mut c = vec![0u32; vb.len()];
        for (t, f) in ib.iter().enumerate() {
            let col = to255(cols(t));
            for &k in f {
                for d in 0..4 {
                    s[k as usize][d] += col[d];
                }
                c[k as usize] += 1;
            }
        }
        s.iter()
            .zip(&c)
            .map(|(s, &c)| {
                let c = f64::from(c.max(1));
                [s[0] / c, s[1] / c, s[2] / c, s[3] / c]
            })
            .collect()
    };
    let mut vc = vcol(&|t| pick(color, t));
    let mut vc2 = vcol(&|t| color2.map_or_else(|| pick(color, t), |c2| pick(c2, t)));
    let mut parent: Vec<u32> = (0..n_tri as u32).collect();
    // A stop asked for (Ctrl-C): an empty result, which the caller discards. Looked at every
    // 64Ki triangles or edges of the subdivision (serial, the slow part of smooth > 1).
    let stopped = |i: usize| i.trailing_zeros() >= 16 && crate::cancel::requested();
    let empty = || Shaded {
        vertices: Vec::new(),
        faces: Vec::new(),
        normals: Vec::new(),
        color: None,
        color2: None,
        parent: None,
    };
    for _ in 1..smooth {
        // Unique edges (min, max), in misc3d's order of first appearance.
        let mut edge_id: HashMap<(u32, u32), u32> = HashMap::with_capacity(ib.len() * 2);
        let mut edges: Vec<(u32, u32)> = Vec::with_capacity(ib.len() * 2);
        for pass in [(0usize, 1usize), (1, 2), (2, 0)] {
            for (i, f) in ib.iter().enumerate() {
                if stopped(i) {
                    return empty();
                }
                let (a, b) = (f[pass.0], f[pass.1]);
                let e = (a.min(b), a.max(b));
                edge_id.entry(e).or_insert_with(|| {
                    edges.push(e);
                    (edges.len() - 1) as u32
                });
            }
        }
        let n_ver = vb.len() as u32;
        for (i, &(a, b)) in edges.iter().enumerate() {
            if stopped(i) {
                return empty();
            }
            let (a, b) = (a as usize, b as usize);
            let pa = vb[a];
            let pb = vb[b];
            vb.push([
                (pa[0] + pb[0]) / 2.0,
                (pa[1] + pb[1]) / 2.0,
                (pa[2] + pb[2]) / 2.0,
            ]);
            let (na, nb) = (vn[a], vn[b]);
            vn.push(unit([na[0] + nb[0], na[1] + nb[1], na[2] + nb[2]]));
            let mid = |v: &Vec<[f64; 4]>| -> [f64; 4] {
                let (x, y) = (v[a], v[b]);
                [
                    (x[0] + y[0]) / 2.0,
                    (x[1] + y[1]) / 2.0,
                    (x[2] + y[2]) / 2.0,
                    (x[3] + y[3]) / 2.0,
                ]
            };
            let m1 = mid(&vc);
            let m2 = mid(&vc2);
            vc.push(m1);
            vc2.push(m2);
        }
        let mut nib = Vec::with_capacity(ib.len() * 4);
        let mut npar = Vec::with_capacity(ib.len() * 4);
        for (t, f) in ib.iter().enumerate() {
            if stopped(t) {
                return empty();
            }
            let m = |a: u32, b: u32| n_ver + edge_id[&(a.min(b), a.max(b))];
            let (m1, m2, m3) = (m(f[0], f[1]), m(f[1], f[2]), m(f[2], f[0]));
            nib.push([f[0], m1, m3]);
            nib.push([m1, f[1], m2]);
            nib.push([m2, f[2], m3]);
            nib.push([m1, m2, m3]);
            npar.extend_from_slice(&[parent[t]; 4]);
        }
        ib = nib;
        parent = npar;
    }
    let normals = ib
        .iter()
        .map(|f| mean_unit3(vn[f[0] as usize], vn[f[1] as usize], vn[f[2] as usize]))
        .collect();
    let tri_col = |v: &Vec<[f64; 4]>| -> Vec<[f64; 4]> {
        ib.iter()
            .map(|f| {
                let (a, b, c) = (v[f[0] as usize], v[f[1] as usize], v[f[2] as usize]);
                let q = |d: usize| {
                    let x = (a[d] + b[d] + c[d]) / 3.0;
                    // rgb(..., maxColorValue = 255) coerces to integer: truncation.
                    x.trunc().clamp(0.0, 255.0) / 255.0
                };
                [q(0), q(1), q(2), (a[3] + b[3] + c[3]) / 3.0]
            })
            .collect()
    };
    let color = tri_col(&vc);
    let color2 = tri_col(&vc2);
    Shaded {
        vertices: vb,
        faces: ib,
        normals,
        color: Some(color),
        color2: Some(color2),
        parent: Some(parent),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smooth_two_splits_in_four() {
        let v = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [1.0, 1.0, 0.5],
        ];
        let f = vec![[0, 1, 2], [1, 3, 2]];
        let s = shade(v, f, 3, &[[1.0, 0.0, 0.0, 1.0]], None);
        assert_eq!(s.faces.len(), 2 * 16);
        assert_eq!(s.parent.as_ref().unwrap()[31], 1);
        for n in &s.normals {
            assert!((dot(*n, *n) - 1.0).abs() < 1e-12);
        }
    }
}
