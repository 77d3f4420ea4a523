//! misc3d's `sceneRanges` over the referenced vertices, and the view `drawScene` builds.

use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use super::{face_index_error, MeshInput, PointsInput, Verts, ViewSpec};
use crate::error::{Error, Result};
use crate::mesh::Vec3;
use crate::view::{self, Ranges, View};

/// misc3d's `sceneRanges`: the data range of every axis over the referenced vertices and the
/// points, replaced by `xlim`/`ylim`/`zlim` where given.
///
/// # Errors
/// `Error::Value` naming `faces` for a face index past its mesh's vertices.
pub fn scene_ranges(
    meshes: &[MeshInput<'_>],
    points: &[PointsInput<'_>],
    lims: [Option<[f64; 2]>; 3],
) -> Result<Ranges> {
    /// Faces per parallel item of the pass over the faces.
    const CHUNK: usize = 1 << 14;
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
                let found = (0..6).fold(0u32, |f, k| f | u32::from(seen[k]) << k);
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
            // comparisons).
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

/// The view misc3d's `drawScene` builds for `ranges`.
///
/// # Errors
/// `Error::Value` for a non-finite `r_mat` entry; as [`view::view_transform`] and
/// [`View::new`].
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::red_mesh;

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
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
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
                        _ => f64::from(rnd() % 1000) / 250.0 - 2.0,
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
}
