//! One block of a chunked volume: the cells of a given range of a sub-volume that carries its
//! halo, contoured with exactly the arithmetic of [`super::contour`], and each vertex's global
//! key, so that the blocks of a volume (Dask tasks, say) give the in-memory mesh once their
//! shared vertices are merged by key.
//!
//! The sub-volume must hold, per axis, one grid point below the range's first cell (unless the
//! range starts at the volume's first point) and one above its last cell's far corner (unless
//! that corner is the volume's last point): the central differences at the cells' corners then
//! read the same values as in the whole volume, and see the volume's walls where it has them.
//! Its grids are the volume's grid values at its points (the same `f64`s), so interpolation,
//! differences and their reciprocals are computed from the same numbers: vertex positions and
//! normals are bit for bit those of [`super::contour`] of the whole volume in the same memory
//! order.
//!
//! The block's cells are walked by the in-memory path's own code ([`Ctx::chunk`], Flying-Edges
//! marking and batched vertex creation) on the sub-volume, restricted to the block's window of
//! cells: edges outside it are unmarked, its cells alone are contoured, and every vertex gets
//! its key as it is made. Ownership needs a look at the neighbouring cells only for vertices on
//! the window's faces; the others are the block's own.

use ndarray::ArrayView3;

use super::gather::ChunkOut;
use super::marks::{EdgeIds, Scratch};
use super::sample::sign_code;
use super::{check_inputs, Ctx, Sample};
use crate::error::{Error, Result};

/// Bit set in the key of a vertex inside a cell (MC33's extra vertices), which no other block
/// makes: the rest is the cell origin's linear index times 32 plus the vertex's number.
pub const INTERIOR_KEY: u64 = 1 << 63;

/// Bit 0 of a vertex's [`BlockMesh::flags`]: this block owns the vertex.
pub const OWNED: u8 = 1;
/// Bit 1 of a vertex's [`BlockMesh::flags`]: another block cuts the vertex's edge too (it has a
/// valid cell of the edge).
pub const SHARED: u8 = 2;

/// A block's share of the mesh: vertices, normals and faces as in [`super::IsoMesh`] (faces
/// index this block's vertices), and each vertex's global key: `3 * p + axis` for the vertex on
/// the edge from the grid point of linear (C order) index `p` along the volume's `axis`, or
/// [`INTERIOR_KEY`]` | 32 * c + x` for the `x`th extra vertex of the cell whose origin has
/// linear index `c`.
///
/// A vertex on an edge is made by every block that has a valid cell of the edge (its up to four
/// cells: no NaN or masked-out corner); it is *owned* by the block of the first valid one of
/// them, in the order of their offsets `(-1, -1), (-1, 0), (0, -1), (0, 0)` along the volume's
/// two other axes (in increasing axis order). Every block that makes the vertex can tell which
/// (its halo holds the other cells' corners), so exactly one block owns each vertex; interior
/// vertices belong to their cell's block.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BlockMesh {
    /// Vertex coordinates.
    pub vertices: Vec<[f32; 3]>,
    /// Unit normals.
    pub normals: Vec<[f32; 3]>,
    /// Triangles (indices into `vertices`).
    pub faces: Vec<[u32; 3]>,
    /// Global keys, one per vertex, all different.
    pub keys: Vec<u64>,
    /// Per vertex: [`OWNED`] and [`SHARED`] bits.
    pub flags: Vec<u8>,
}

/// A block's share of the gathered mesh: the vertices it owns (in its own order), its faces
/// (an id below `vertices.len()` is one of those; `vertices.len() + r` is `foreign[r]`, a
/// vertex another block owns), the sorted keys of those foreign vertices, and its seam table:
/// the sorted keys of the owned vertices that other blocks make too, with their ids here.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BlockShare {
    /// The owned vertices.
    pub vertices: Vec<[f32; 3]>,
    /// Their normals.
    pub normals: Vec<[f32; 3]>,
    /// Triangles, in the ids above.
    pub faces: Vec<[u32; 3]>,
    /// Keys of the vertices other blocks own, increasing.
    pub foreign: Vec<u64>,
    /// Keys of the owned vertices that other blocks make, increasing.
    pub seam_keys: Vec<u64>,
    /// Their ids among the owned vertices.
    pub seam_ranks: Vec<u32>,
}

impl BlockMesh {
    /// The block's share: its own vertices kept, the others referred to by key.
    pub fn share(self) -> BlockShare {
        let n = self.keys.len();
        let mut ids = vec![0u32; n];
        let (mut far, mut seam) = (Vec::new(), Vec::new());
        let mut own = 0u32;
        for (v, (&key, &fl)) in self.keys.iter().zip(&self.flags).enumerate() {
            if fl & OWNED != 0 {
                ids[v] = own;
                if fl & SHARED != 0 {
                    seam.push((key, own));
                }
                own += 1;
            } else {
                far.push((key, v as u32));
            }
        }
        far.sort_unstable();
        seam.sort_unstable();
        for (r, &(_, v)) in far.iter().enumerate() {
            ids[v as usize] = own + r as u32;
        }
        let keep = |a: Vec<[f32; 3]>| -> Vec<[f32; 3]> {
            if far.is_empty() {
                return a;
            }
            a.into_iter()
                .zip(&self.flags)
                .filter(|(_, &fl)| fl & OWNED != 0)
                .map(|(x, _)| x)
                .collect()
        };
        let faces = if far.is_empty() {
            self.faces
        } else {
            self.faces
                .iter()
                .map(|f| f.map(|x| ids[x as usize]))
                .collect()
        };
        BlockShare {
            vertices: keep(self.vertices),
            normals: keep(self.normals),
            faces,
            foreign: far.into_iter().map(|(k, _)| k).collect(),
            seam_ranks: seam.iter().map(|&(_, r)| r).collect(),
            seam_keys: seam.into_iter().map(|(k, _)| k).collect(),
        }
    }
}

/// The cells `cells[a][0]..cells[a][1]` (per volume axis, in `vol`'s point indices) of the
/// sub-volume `vol` whose first point is the point `origin` of a volume of `dims` points; see
/// the module's notes for the halo `vol` must carry. `grids` and `mask` are those of `vol`'s
/// points.
///
/// # Errors
///
/// Those of [`super::contour`] for the block (its grids, mask and level), a block that does
/// not fit in the volume (`origin`), and cells outside the block or without their halo, or
/// an interruption (`cells`, `f`).
#[allow(clippy::too_many_arguments)]
pub fn contour_block<T: Sample>(
    vol: ArrayView3<'_, T>,
    level: f64,
    grids: [&[f64]; 3],
    mask: Option<ArrayView3<'_, bool>>,
    cells: [[usize; 2]; 3],
    origin: [usize; 3],
    dims: [usize; 3],
) -> Result<BlockMesh> {
    let sh = vol.shape();
    let sh = [sh[0], sh[1], sh[2]];
    check_inputs(sh, level, grids, mask.as_ref(), "the block's")?;
    for a in 0..3 {
        let [c0, c1] = cells[a];
        if origin[a] + sh[a] > dims[a] {
            return Err(Error::value(
                "origin",
                format!(
                    "axis {a}: the block's points {}..{} pass the volume's {}",
                    origin[a],
                    origin[a] + sh[a],
                    dims[a]
                ),
            ));
        }
        if c0 > c1 || c1 >= sh[a].max(1) {
            return Err(Error::value(
                "cells",
                format!(
                    "axis {a}: cells {c0}..{c1} are not inside the block's {} points",
                    sh[a]
                ),
            ));
        }
        // the halo: a point below the first corner and one above the last, where the volume
        // has them
        if origin[a] + c0 > 0 && c0 == 0 {
            return Err(Error::value(
                "cells",
                format!("axis {a}: no halo point below the first cell"),
            ));
        }
        if origin[a] + c1 + 1 < dims[a] && c1 + 1 >= sh[a] {
            return Err(Error::value(
                "cells",
                format!("axis {a}: no halo point above the last cell's far corner"),
            ));
        }
    }
    if cells.iter().any(|[c0, c1]| c0 == c1) {
        return Ok(BlockMesh::default());
    }
    // The in-memory path's context (the same axes, differences and reciprocals), walking
    // the block's window alone.
    let (mut ctx, perm) = Ctx::new(vol, level, grids, mask);
    ctx.win = perm.map(|a| cells[a]);
    ctx.block = Some(Walk {
        origin: perm.map(|a| origin[a]),
        perm,
        dims,
    });
    let [ni, nj, _] = ctx.n;
    let mut sc = Scratch::pooled(ni, nj);
    let [k0, k1] = ctx.win[2];
    let out = ctx.chunk(&mut sc, ChunkOut::default(), k0, k1);
    sc.recycle();
    if crate::cancel::requested() {
        // (a stop asked for while the block ran: its walk may have stopped early)
        return Err(Error::value("f", "contouring was interrupted"));
    }
    debug_assert_eq!(out.keys.len(), out.verts.len(), "a key per vertex");
    Ok(BlockMesh {
        vertices: out.verts,
        normals: out.norms,
        faces: out.faces,
        keys: out.keys,
        flags: out.flags,
    })
}

/// A block's place in its volume (internal axis `a` is volume axis `perm[a]`).
pub(super) struct Walk {
    /// Per internal axis, the block's first point in the volume.
    origin: [usize; 3],
    perm: [usize; 3],
    /// The volume's points per volume axis.
    dims: [usize; 3],
}

impl Walk {
    /// The volume's C-order linear index of the block's internal point `q`.
    fn linear(&self, q: [usize; 3]) -> u64 {
        let mut p = [0u64; 3];
        for a in 0..3 {
            p[self.perm[a]] = (self.origin[a] + q[a]) as u64;
        }
        let d = self.dims.map(|n| n as u64);
        (p[0] * d[1] + p[1]) * d[2] + p[2]
    }
}

impl<T: Sample> Ctx<'_, T> {
    /// The keys and flags of the vertices just made for the marked edges `ids` along
    /// internal `axis` from plane `k` (in the order [`Ctx::emit`] made them).
    pub(super) fn key_edges(&self, ids: &EdgeIds, axis: usize, k: usize, out: &mut ChunkOut) {
        let Some(w) = &self.block else { return };
        let ni = self.n[0];
        let wpr = ni.div_ceil(64);
        let vol_axis = w.perm[axis] as u64;
        // the two other axes; a vertex strictly inside the window along both is this
        // block's alone
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        let inner = |e0: [usize; 3], a: usize| self.win[a][0] < e0[a] && e0[a] < self.win[a][1];
        for (j, words) in ids.bits.chunks_exact(wpr).enumerate() {
            if words.iter().all(|&x| x == 0) {
                continue;
            }
            for (wx, &word) in words.iter().enumerate() {
                let mut bits = word;
                while bits != 0 {
                    let i = wx * 64 + bits.trailing_zeros() as usize;
                    bits &= bits - 1;
                    let e0 = [i, j, k];
                    out.keys.push(3 * w.linear(e0) + vol_axis);
                    out.flags.push(if inner(e0, u) && inner(e0, v) {
                        OWNED
                    } else {
                        self.ownership(w, axis, e0)
                    });
                }
            }
        }
    }

    /// The key and flags of the `x`th extra vertex of the cell at `p`, just made.
    pub(super) fn key_extra(&self, p: [usize; 3], x: usize, out: &mut ChunkOut) {
        if let Some(w) = &self.block {
            out.keys
                .push((INTERIOR_KEY | (32 * w.linear(p))) + x as u64);
            out.flags.push(OWNED);
        }
    }

    /// Whether the point `q` is valid (as the sign codes say: not NaN, not masked out).
    fn point_valid(&self, q: [usize; 3]) -> bool {
        sign_code(self.v[q], self.level) & 2 != 0 && self.mask.as_ref().is_none_or(|m| m[q])
    }

    /// The [`OWNED`] and [`SHARED`] bits of the vertex on the edge from the block's point `e0`
    /// along internal `axis`.
    fn ownership(&self, w: &Walk, axis: usize, e0: [usize; 3]) -> u8 {
        // the two other axes, in the volume's axis order
        let (mut u, mut v) = ((axis + 1) % 3, (axis + 2) % 3);
        if w.perm[u] > w.perm[v] {
            (u, v) = (v, u);
        }
        // whether the first valid cell is this block's
        let mut owner: Option<bool> = None;
        let mut shared = false;
        for (du, dv) in [(1, 1), (1, 0), (0, 1), (0, 0)] {
            if e0[u] < du || e0[v] < dv {
                continue;
            }
            let mut c = e0;
            c[u] -= du;
            c[v] -= dv;
            // a cell of the volume: its far corner inside it
            if (0..3).any(|a| w.origin[a] + c[a] + 1 >= w.dims[w.perm[a]]) {
                continue;
            }
            let ok = (0..8).all(|q| {
                self.point_valid([c[0] + (q & 1), c[1] + (q >> 1 & 1), c[2] + (q >> 2 & 1)])
            });
            if !ok {
                continue;
            }
            let inside = (0..3).all(|a| (self.win[a][0]..self.win[a][1]).contains(&c[a]));
            owner.get_or_insert(inside);
            shared |= !inside;
        }
        // (the cell that made the vertex is valid: there is a first one)
        let own = owner.unwrap_or(true);
        (if own { OWNED } else { 0 }) | (if shared { SHARED } else { 0 })
    }
}

#[cfg(test)]
mod tests {
    use super::{contour_block, BlockMesh, INTERIOR_KEY, OWNED, SHARED};
    use crate::isosurface::{contour, Sample};
    use ndarray::{s, Array3, ArrayView3, ShapeBuilder};
    use rand_core::{Rng, SeedableRng};
    use std::collections::HashMap;

    /// The blocks' starts along an axis of `n` points for block sizes `size` (in points).
    fn starts(n: usize, size: usize) -> Vec<usize> {
        (0..n).step_by(size).collect()
    }

    /// The blocks of `size` points per axis of `vol`, each cut from the volume with its halo.
    fn blocks<T: Sample>(
        vol: ArrayView3<'_, T>,
        level: f64,
        g: [&[f64]; 3],
        mask: Option<ArrayView3<'_, bool>>,
        size: [usize; 3],
    ) -> Vec<BlockMesh> {
        let dims = [vol.shape()[0], vol.shape()[1], vol.shape()[2]];
        let st = [0, 1, 2].map(|a| starts(dims[a], size[a]));
        let mut out = vec![];
        for &x0 in &st[0] {
            for &y0 in &st[1] {
                for &z0 in &st[2] {
                    let b = [x0, y0, z0];
                    // cells b..b + size (the last point has none), points one below to two
                    // above
                    let c1 = [0, 1, 2].map(|a| (b[a] + size[a]).min(dims[a] - 1));
                    if (0..3).any(|a| c1[a] <= b[a]) {
                        continue;
                    }
                    let p0 = b.map(|v| v.saturating_sub(1));
                    let p1 = [0, 1, 2].map(|a| (c1[a] + 2).min(dims[a]));
                    let cut = s![p0[0]..p1[0], p0[1]..p1[1], p0[2]..p1[2]];
                    let grids = [0, 1, 2].map(|a| &g[a][p0[a]..p1[a]]);
                    let cells = [0, 1, 2].map(|a| [b[a] - p0[a], c1[a] - p0[a]]);
                    let msub = mask.map(|m| m.slice_move(cut));
                    let sub = vol.slice(cut);
                    out.push(contour_block(sub, level, grids, msub, cells, p0, dims).unwrap());
                }
            }
        }
        out
    }

    /// The whole volume's mesh, merged from [`blocks`]; vertices merged by key (their bits
    /// checked equal), and each key checked owned once and flagged shared where several
    /// blocks make it.
    fn by_blocks<T: Sample>(
        vol: ArrayView3<'_, T>,
        level: f64,
        g: [&[f64]; 3],
        mask: Option<ArrayView3<'_, bool>>,
        size: [usize; 3],
    ) -> BlockMesh {
        let mut merged = BlockMesh::default();
        let mut at: HashMap<u64, u32> = HashMap::new();
        // per key: the blocks that own it, and those that make it with or without SHARED
        let mut owners: HashMap<u64, (u32, u32, u32)> = HashMap::new();
        for m in blocks(vol, level, g, mask, size) {
            for (&key, &fl) in m.keys.iter().zip(&m.flags) {
                let e = owners.entry(key).or_default();
                e.0 += u32::from(fl & OWNED != 0);
                e.1 += u32::from(fl & SHARED != 0);
                e.2 += 1;
            }
            let ids: Vec<u32> = (0..m.keys.len())
                .map(|v| {
                    let key = m.keys[v];
                    if let Some(&id) = at.get(&key) {
                        let id = id as usize;
                        assert_eq!(merged.vertices[id], m.vertices[v], "key {key}");
                        assert_eq!(merged.normals[id], m.normals[v], "key {key}");
                        assert_eq!(key & INTERIOR_KEY, 0, "an interior vertex twice");
                        return id as u32;
                    }
                    let id = merged.vertices.len() as u32;
                    at.insert(key, id);
                    merged.vertices.push(m.vertices[v]);
                    merged.normals.push(m.normals[v]);
                    merged.keys.push(key);
                    id
                })
                .collect();
            merged
                .faces
                .extend(m.faces.iter().map(|f| f.map(|v| ids[v as usize])));
        }
        for (key, (own, shared, makers)) in owners {
            assert_eq!(own, 1, "key {key}: {own} owners");
            // made by several blocks: each says it is shared
            assert_eq!(shared, if makers > 1 { makers } else { 0 }, "key {key}");
        }
        merged
    }

    type Canon = (Vec<[u32; 6]>, Vec<[[u32; 3]; 3]>);

    /// Sorted vertex rows (position and normal bits) and faces as sorted triples of positions.
    fn canon(v: &[[f32; 3]], n: &[[f32; 3]], f: &[[u32; 3]]) -> Canon {
        let bits = |p: [f32; 3]| p.map(f32::to_bits);
        let mut rows: Vec<[u32; 6]> = v
            .iter()
            .zip(n)
            .map(|(p, q)| {
                let (a, b) = (bits(*p), bits(*q));
                [a[0], a[1], a[2], b[0], b[1], b[2]]
            })
            .collect();
        rows.sort_unstable();
        let mut tris: Vec<[[u32; 3]; 3]> = f
            .iter()
            .map(|t| {
                let mut c = t.map(|i| bits(v[i as usize]));
                c.sort_unstable();
                c
            })
            .collect();
        tris.sort_unstable();
        (rows, tris)
    }

    #[test]
    fn blocks_merged_by_key_give_the_whole_volumes_mesh() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(7);
        let dims = [13, 11, 9];
        // white noise with ties, a smooth field with a NaN slab, uneven grids
        let noise = Array3::from_shape_fn(dims, |_| f64::from(rng.next_u32() % 5));
        let smooth = Array3::from_shape_fn(dims, |(i, j, k)| {
            if j == 5 {
                f64::NAN
            } else {
                ((i as f64) * 0.7).sin() + ((j as f64) * 0.5).cos() * (k as f64 * 0.3)
            }
        });
        let gx: Vec<f64> = (0..dims[0])
            .map(|i| (i * i) as f64 * 0.1 + i as f64)
            .collect();
        let gy: Vec<f64> = (0..dims[1]).map(|i| i as f64).collect();
        let gz: Vec<f64> = (0..dims[2]).map(|i| i as f64 * 0.25 - 1.0).collect();
        let g = [&gx[..], &gy[..], &gz[..]];
        let sizes = [[1, 1, 1], [2, 3, 7], [5, 4, 2], [64, 64, 64], [7, 2, 1]];
        for (vol, level) in [(&noise, 2.0), (&noise, 2.5), (&smooth, 0.3)] {
            check_blocks(vol.view(), level, g, None, &sizes);
        }
    }

    /// `vol`'s mesh by blocks of each of `sizes` equals its in-memory mesh (canonically).
    fn check_blocks<T: Sample>(
        vol: ArrayView3<'_, T>,
        level: f64,
        g: [&[f64]; 3],
        mask: Option<ArrayView3<'_, bool>>,
        sizes: &[[usize; 3]],
    ) {
        let whole = contour(vol, level, g, mask).unwrap();
        assert!(!whole.faces.is_empty());
        let want = canon(&whole.vertices, &whole.normals, &whole.faces);
        for &size in sizes {
            let m = by_blocks(vol, level, g, mask, size);
            let got = canon(&m.vertices, &m.normals, &m.faces);
            assert_eq!(got.0, want.0, "vertices, blocks {size:?}, level {level}");
            assert_eq!(got.1, want.1, "faces, blocks {size:?}, level {level}");
            let m = by_shares(vol, level, g, mask, size);
            let got = canon(&m.vertices, &m.normals, &m.faces);
            assert_eq!(
                got.0, want.0,
                "shares' vertices, blocks {size:?}, level {level}"
            );
            assert_eq!(
                got.1, want.1,
                "shares' faces, blocks {size:?}, level {level}"
            );
        }
    }

    /// The blocks' shares of `vol` (as [`by_blocks`] cuts them) gathered as the Dask path
    /// gathers them: owned vertices concatenated, foreign ones found in the seam tables.
    fn by_shares<T: Sample>(
        vol: ArrayView3<'_, T>,
        level: f64,
        g: [&[f64]; 3],
        mask: Option<ArrayView3<'_, bool>>,
        size: [usize; 3],
    ) -> BlockMesh {
        let shares: Vec<_> = blocks(vol, level, g, mask, size)
            .into_iter()
            .map(BlockMesh::share)
            .collect();
        let mut seam: HashMap<u64, u32> = HashMap::new();
        let mut merged = BlockMesh::default();
        let mut offs = vec![];
        for sh in &shares {
            let off = merged.vertices.len() as u32;
            offs.push(off);
            for (&k, &r) in sh.seam_keys.iter().zip(&sh.seam_ranks) {
                assert!(seam.insert(k, off + r).is_none(), "key {k} owned twice");
            }
            merged.vertices.extend(&sh.vertices);
            merged.normals.extend(&sh.normals);
            assert!(sh.foreign.windows(2).all(|w| w[0] < w[1]));
            assert!(sh.seam_keys.windows(2).all(|w| w[0] < w[1]));
        }
        for (sh, off) in shares.iter().zip(offs) {
            let nown = sh.vertices.len() as u32;
            let id = |x: u32| {
                if x < nown {
                    off + x
                } else {
                    seam[&sh.foreign[(x - nown) as usize]]
                }
            };
            merged.faces.extend(sh.faces.iter().map(|f| f.map(id)));
        }
        merged
    }

    #[test]
    fn wide_blocks_masks_and_memory_orders_give_the_whole_volumes_mesh() {
        // rows wider than a word of edge bits (windows that start and end inside and at the
        // ends of words), f32 values, a mask, NaN points only where a block's halo reads
        // them, and a Fortran-order volume (other internal axes)
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(11);
        let dims = [140, 12, 10];
        let g: Vec<Vec<f64>> = dims
            .iter()
            .map(|&n| (0..n).map(|i| i as f64 * 0.5).collect())
            .collect();
        let g = [&g[0][..], &g[1][..], &g[2][..]];
        let smooth = Array3::from_shape_fn(dims, |(i, j, k)| {
            ((i as f32) * 0.21).sin() + ((j as f32) * 0.6).cos() * ((k as f32) * 0.4).sin()
        });
        let sizes = [
            [64, 5, 4],
            [63, 12, 10],
            [65, 3, 3],
            [1, 4, 9],
            [140, 12, 10],
            [70, 6, 2],
        ];
        check_blocks(smooth.view(), 0.2, g, None, &sizes);
        let noise = Array3::from_shape_fn(dims, |_| (rng.next_u32() % 7) as f32 - 3.0);
        check_blocks(noise.view(), 0.0, g, None, &sizes);
        // NaN on the planes next to the blocks' seams (read by the halo only, or cut off)
        let mut holes = smooth.clone();
        for ((i, j, k), v) in holes.indexed_iter_mut() {
            if i == 64 || (j == 4 && k % 3 == 0) || (i == 63 && j == 7) {
                *v = f32::NAN;
            }
        }
        check_blocks(holes.view(), 0.2, g, None, &sizes);
        let mask = Array3::from_shape_fn(dims, |(i, j, k)| (i * 7 + j * 3 + k) % 11 != 0);
        check_blocks(smooth.view(), 0.2, g, Some(mask.view()), &sizes);
        let mut fortran = Array3::<f64>::zeros(dims.f());
        fortran.zip_mut_with(&noise, |a, &b| *a = f64::from(b));
        check_blocks(fortran.view(), 0.5, g, None, &sizes);
    }

    #[test]
    fn a_block_without_its_halo_is_refused() {
        let vol = Array3::<f64>::zeros([6, 6, 6]);
        let g: Vec<f64> = (0..6).map(f64::from).collect();
        let sub = vol.slice(s![0..4, .., ..]);
        let gs = [&g[..4], &g[..], &g[..]];
        // cells 0..3 along x end at point 3, whose central difference needs point 4
        let e = contour_block(sub, 0.5, gs, None, [[0, 3], [0, 5], [0, 5]], [0; 3], [6; 3]);
        assert!(e.unwrap_err().to_string().contains("halo point above"));
        let sub = vol.slice(s![2..6, .., ..]);
        let gs = [&g[2..], &g[..], &g[..]];
        let e = contour_block(
            sub,
            0.5,
            gs,
            None,
            [[0, 3], [0, 5], [0, 5]],
            [2, 0, 0],
            [6; 3],
        );
        assert!(e.unwrap_err().to_string().contains("halo point below"));
    }
}
