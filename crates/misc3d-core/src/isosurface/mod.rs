//! Isosurfaces of 3D arrays: marching cubes 33 on the trilinear interpolant.
//!
//! [`contour`] reads the volume in its own element type and memory order (any strides, no
//! copy), walks it slab by slab along its slowest axis (slabs in parallel), and writes an
//! indexed mesh: one vertex per cut grid edge, shared by every triangle that uses it, with a
//! normal from the field's gradient (central differences at the edge's ends, interpolated),
//! oriented toward decreasing values; triangles are wound so that `(b - a) × (c - b)` points
//! the same way (misc3d's convention).
//!
//! Topology is that of the trilinear interpolant (MC33): ambiguous faces follow the asymptotic
//! decider, computed from the face's four values alone (so both cells agree), and the interior
//! test ([`interior`]) decides the tunnels. The triangulations are generated ([`table`]).
//!
//! Ties: a grid value equal to the level counts as below it (`value > level` is inside); a
//! face saddle equal to the level joins the corners below it, and so does an interior saddle.
//! Cells with a NaN corner, or a masked-out one, are skipped.
//!
//! The files, in the order a call runs through them: this one checks the inputs and sets up
//! the volume's context (`Ctx`); `walk.rs` cuts the slabs into chunks and walks them, with
//! the sign planes and edge marks of `marks.rs`, the edge points of `field.rs` and the cells
//! of `cell.rs`; `gather.rs` gathers the chunks' outputs into one mesh. `sample.rs` holds the
//! volume element types, [`block`] one block of a chunked volume; what is kept between calls
//! is the memory module's (`src/memory/`).
//!
//! Vertex ids follow Flying Edges: per plane (x and y edges) and per slab (z edges), the edges
//! that carry a vertex are marked in bitmaps (`EdgeIds`); their owner creates the vertices
//! in rank order and writes each one's id at its edge's place in a plane of ids, where the
//! cells read it (one load per edge: no ranks to count per cell). Each chunk of slabs writes its
//! own small output (pooled between calls), appended to the mesh in order as soon as the
//! chunks before it are; references into the next chunk's first plane are ranks there.

pub mod block;
mod cell;
mod field;
mod gather;
mod interior;
mod marks;
mod sample;
pub(crate) mod table;
mod walk;

use ndarray::ArrayView3;
use rayon::prelude::*;

use crate::error::{Error, Result};
pub use crate::grid::check_grid;
pub use crate::memory::{reuse, set_hold_limit};
pub use gather::{ChunkOut, Contoured};
pub(crate) use marks::Scratch;
pub use sample::Sample;

/// An indexed isosurface mesh.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct IsoMesh {
    /// Vertex coordinates, mapped through the grids.
    pub vertices: Vec<[f32; 3]>,
    /// Unit normals (toward decreasing values), one per vertex.
    pub normals: Vec<[f32; 3]>,
    /// Triangles (0-based indices).
    pub faces: Vec<[u32; 3]>,
}

/// The isosurface `f = level` of the volume `vol` (axis 0 ↔ `grids[0]`, etc.).
///
/// `mask`, when given, must have the volume's shape: only cells whose eight corners are `true`
/// are contoured. A level outside the data's range gives an empty mesh. The mesh is the same
/// whatever the number of threads.
///
/// # Errors
///
/// A grid that is not of its axis's length, finite and increasing (`x`, `y`, `z`), a mask
/// of another shape (`mask`), or a level that is NaN or infinite (`level`).
pub fn contour<T: Sample>(
    vol: ArrayView3<'_, T>,
    level: f64,
    grids: [&[f64]; 3],
    mask: Option<ArrayView3<'_, bool>>,
) -> Result<IsoMesh> {
    contour_parts(vol, level, grids, mask).map(Contoured::into_mesh)
}

/// [`contour`], stopping before a small mesh is gathered into one set of arrays: the caller
/// may allocate them (`Contoured::counts`) where it likes (numpy's allocator, which asks for
/// huge pages) and fill them. A large mesh is gathered into its own arrays as it is made.
///
/// # Errors
///
/// Those of [`contour`].
pub fn contour_parts<T: Sample>(
    vol: ArrayView3<'_, T>,
    level: f64,
    grids: [&[f64]; 3],
    mask: Option<ArrayView3<'_, bool>>,
) -> Result<Contoured> {
    let dims = vol.shape();
    let dims = [dims[0], dims[1], dims[2]];
    check_inputs(dims, level, grids, mask.as_ref(), "the volume's")?;
    if dims.iter().any(|&n| n < 2) {
        return Ok(Contoured::default());
    }
    Ok(Ctx::new(vol, level, grids, mask).0.run())
}

/// Checks a volume's (or a block's: `whose`) grids, mask shape and level.
fn check_inputs(
    dims: [usize; 3],
    level: f64,
    grids: [&[f64]; 3],
    mask: Option<&ArrayView3<'_, bool>>,
    whose: &str,
) -> Result<()> {
    for (a, name) in ["x", "y", "z"].into_iter().enumerate() {
        check_grid(grids[a], dims[a], name)?;
    }
    if let Some(m) = mask {
        if m.shape() != dims {
            return Err(Error::shape(
                "mask",
                format!("expected shape {:?} ({whose}), got {:?}", dims, m.shape()),
            ));
        }
    }
    if level.is_nan() {
        return Err(Error::value("level", "must be a number, got NaN"));
    }
    if level.is_infinite() {
        // (with numpy's comparisons nothing is above +inf and -inf is below itself: no
        // surface a level can cut, and `v - level` would be NaN at the infinite values)
        return Err(Error::value(
            "level",
            format!("must be finite, got {level}"),
        ));
    }
    Ok(())
}

/// The number of vertices of the isosurfaces of `vol` at all the `levels` together: one per
/// grid edge that a level cuts (one end above it, the other not, neither NaN), summed over the
/// levels. That is [`contour`]'s vertex count without a mask (an upper bound with one), found
/// without making any mesh: one binary search per grid point, the volume read once (in
/// parallel over its first axis). NaN levels are ignored.
pub fn count_vertices<T: Sample>(vol: ArrayView3<'_, T>, levels: &[f64]) -> u64 {
    let mut lv: Vec<f64> = levels.iter().copied().filter(|l| !l.is_nan()).collect();
    lv.sort_by(f64::total_cmp);
    let sh = vol.shape();
    let (nx, ny, nz) = (sh[0], sh[1], sh[2]);
    if lv.is_empty() || nx == 0 || ny == 0 || nz == 0 {
        return 0;
    }
    // Levels strictly below `v` (those that `v` is above); None for NaN.
    let below = |v: T| {
        let v = v.to_f64();
        (!v.is_nan()).then(|| lv.partition_point(|&l| l < v) as i64)
    };
    let plane = |i: usize| -> Vec<Option<i64>> {
        let mut out = Vec::with_capacity(ny * nz);
        for j in 0..ny {
            for k in 0..nz {
                out.push(below(vol[[i, j, k]]));
            }
        }
        out
    };
    let cut = |a: Option<i64>, b: Option<i64>| match (a, b) {
        (Some(a), Some(b)) => (a - b).unsigned_abs(),
        _ => 0,
    };
    (0..nx)
        .into_par_iter()
        .map(|i| {
            // a stop asked for (Ctrl-C): the count is discarded by the caller
            if crate::cancel::requested() {
                return 0;
            }
            let p = plane(i);
            let mut n = 0u64;
            for j in 0..ny {
                for k in 0..nz {
                    let c = p[j * nz + k];
                    if k + 1 < nz {
                        n += cut(c, p[j * nz + k + 1]);
                    }
                    if j + 1 < ny {
                        n += cut(c, p[(j + 1) * nz + k]);
                    }
                }
            }
            if i + 1 < nx {
                let q = plane(i + 1);
                n += p.iter().zip(&q).map(|(&a, &b)| cut(a, b)).sum::<u64>();
            }
            n
        })
        .sum()
}

struct Ctx<'a, T> {
    v: ArrayView3<'a, T>,
    /// The volume's memory and (non-negative) strides, when it is one contiguous block.
    fast: Option<(&'a [T], [usize; 3])>,
    mask: Option<ArrayView3<'a, bool>>,
    g: [&'a [f64]; 3],
    /// `1 / (g[i + 1] - g[i - 1])` per internal axis (0 at the ends): central differences.
    inv2: [Vec<f64>; 3],
    /// Output axis -> internal axis (internal axis `a` is the volume's axis `perm[a]`).
    inv_perm: [usize; 3],
    n: [usize; 3],
    level: f64,
    flip: bool,
    /// With `fast`: the offsets of a cell's eight corners from its origin (corner `c` at
    /// `+ (c & 1, c >> 1 & 1, c >> 2 & 1)`).
    coff: [usize; 8],
    /// Per internal axis, the points `win[a][0]..=win[a][1]` whose cells are contoured: all of
    /// them (`[0, n - 1]`), or a block's cells inside a volume that carries its halo (the
    /// points around them are read for gradients only; see [`block`]).
    win: [[usize; 2]; 3],
    /// A block's place in its volume: its vertices then get global keys (see [`block`]).
    block: Option<block::Walk>,
}

impl<'a, T: Sample> Ctx<'a, T> {
    /// The context of a checked volume of at least two points per axis, all of its cells;
    /// internal axes (i, j, k) are fastest to slowest in memory: internal axis `a` is the
    /// volume's axis `perm[a]` (returned with it).
    fn new(
        vol: ArrayView3<'a, T>,
        level: f64,
        grids: [&'a [f64]; 3],
        mask: Option<ArrayView3<'a, bool>>,
    ) -> (Self, [usize; 3]) {
        let sh = vol.shape();
        let dims = [sh[0], sh[1], sh[2]];
        let st = vol.strides();
        let mut perm = [0usize, 1, 2];
        perm.sort_by_key(|&a| (st[a].unsigned_abs(), a));
        let odd =
            u8::from(perm[0] > perm[1]) + u8::from(perm[0] > perm[2]) + u8::from(perm[1] > perm[2]);
        let v = vol.permuted_axes(perm);
        let fast = if v.strides().iter().all(|&s| s >= 0) {
            let st = [
                v.strides()[0] as usize,
                v.strides()[1] as usize,
                v.strides()[2] as usize,
            ];
            v.to_slice_memory_order().map(|d| (d, st))
        } else {
            None
        };
        let n = perm.map(|a| dims[a]);
        let ctx = Ctx {
            v,
            fast,
            mask: mask.map(|m| m.permuted_axes(perm)),
            g: perm.map(|a| grids[a]),
            inv2: perm.map(|a| central_reciprocals(grids[a])),
            inv_perm: [0, 1, 2].map(|b| perm.iter().position(|&a| a == b).unwrap_or(b)),
            n,
            level,
            flip: !odd.is_multiple_of(2),
            coff: fast.map_or([0; 8], |(_, st)| {
                std::array::from_fn(|c| {
                    (c & 1) * st[0] + (c >> 1 & 1) * st[1] + (c >> 2 & 1) * st[2]
                })
            }),
            win: n.map(|m| [0, m - 1]),
            block: None,
        };
        (ctx, perm)
    }
}

/// `1 / (g[i + 1] - g[i - 1])` for the inner points of a grid, 0 at its two ends.
fn central_reciprocals(g: &[f64]) -> Vec<f64> {
    let n = g.len();
    (0..n)
        .map(|i| {
            if i > 0 && i + 1 < n {
                1.0 / (g[i + 1] - g[i - 1])
            } else {
                0.0
            }
        })
        .collect()
}
