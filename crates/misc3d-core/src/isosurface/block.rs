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
//! Cells are walked one by one (not by Flying Edges: a block is one task's share, and the
//! in-memory path's speed is left as it is); each cut edge's vertex is made once, by
//! [`Ctx::edge_point`], and each cell's triangles by [`Ctx::cell`], the in-memory path's own
//! functions.

use ndarray::ArrayView3;

use super::{central_reciprocals, check_grid, edge_origin, sign_code, table, ChunkOut, Ctx};
use super::{Sample, NONE};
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

/// The cells `cells[a][0]..cells[a][1]` (per volume axis, in `vol`'s point indices) of the
/// sub-volume `vol` whose first point is the point `origin` of a volume of `dims` points; see
/// the module's notes for the halo `vol` must carry. `grids` and `mask` are those of `vol`'s
/// points.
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
    for (a, name) in ["x", "y", "z"].into_iter().enumerate() {
        check_grid(grids[a], sh[a], name)?;
    }
    if let Some(m) = &mask {
        if m.shape() != sh {
            return Err(Error::shape(
                "mask",
                format!("expected shape {sh:?} (the block's), got {:?}", m.shape()),
            ));
        }
    }
    if level.is_nan() {
        return Err(Error::value("level", "must be a number, got NaN"));
    }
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
    // The internal axes and context exactly as `contour_parts` makes them.
    let st = vol.strides();
    let mut perm = [0usize, 1, 2];
    perm.sort_by_key(|&a| (st[a].unsigned_abs(), a));
    let odd = (perm[0] > perm[1]) as u8 + (perm[0] > perm[2]) as u8 + (perm[1] > perm[2]) as u8;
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
    let ctx = Ctx {
        v,
        fast,
        mask: mask.map(|m| m.permuted_axes(perm)),
        g: perm.map(|a| grids[a]),
        inv2: perm.map(|a| central_reciprocals(grids[a])),
        inv_perm: [0, 1, 2].map(|b| perm.iter().position(|&a| a == b).unwrap_or(b)),
        n: perm.map(|a| sh[a]),
        level,
        flip: !odd.is_multiple_of(2),
        coff: fast.map_or([0; 8], |(_, st)| {
            std::array::from_fn(|c| (c & 1) * st[0] + (c >> 1 & 1) * st[1] + (c >> 2 & 1) * st[2])
        }),
    };
    let walk = Walk {
        cells: perm.map(|a| cells[a]),
        origin: perm.map(|a| origin[a]),
        perm,
        dims,
    };
    Ok(ctx.block(&walk))
}

/// A block's cell range, origin and axis order (internal axis `a` is volume axis `perm[a]`).
struct Walk {
    /// Per internal axis, the cells to contour.
    cells: [[usize; 2]; 3],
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
    /// The sign codes (bit 0 above, bit 1 valid) of plane `k`'s points `i0..=i1`, `j0..=j1`,
    /// made as the in-memory path makes them (by [`Sample::codes`] on contiguous rows: `f32`
    /// compares in `f32`).
    fn block_codes(
        &self,
        k: usize,
        [i0, i1]: [usize; 2],
        [j0, _]: [usize; 2],
        out: &mut [u8],
        bits: &mut Vec<u64>,
    ) {
        let wi = i1 - i0 + 1;
        bits.resize(wi.div_ceil(64), 0);
        for (jj, row) in out.chunks_exact_mut(wi).enumerate() {
            let j = j0 + jj;
            match self.fast {
                Some((d, st)) if st[0] == 1 => {
                    let at = i0 + j * st[1] + k * st[2];
                    T::codes(&d[at..at + wi], self.level, row, bits);
                }
                _ => {
                    for (ii, o) in row.iter_mut().enumerate() {
                        *o = sign_code(self.v[[i0 + ii, j, k]], self.level);
                    }
                }
            }
            if let Some(m) = &self.mask {
                for (ii, o) in row.iter_mut().enumerate() {
                    if !m[[i0 + ii, j, k]] {
                        *o = 0;
                    }
                }
            }
        }
    }

    fn block(&self, w: &Walk) -> BlockMesh {
        let [ci, cj, ck] = w.cells;
        let (wi, wj) = (ci[1] - ci[0] + 1, cj[1] - cj[0] + 1);
        let plane = wi * wj;
        let tb = table::tables();
        let mut out = ChunkOut::default();
        let mut keys: Vec<u64> = Vec::new();
        let mut flags: Vec<u8> = Vec::new();
        let pvalid = self.valid_points();
        // Sign codes of the slab's two planes, and the vertex ids of the x and y edges of each
        // plane (slot = plane parity) and of the slab's z edges, by point.
        let mut codes = [vec![0u8; plane], vec![0u8; plane]];
        let mut xy = [vec![NONE; 2 * plane], vec![NONE; 2 * plane]];
        let mut zid = vec![NONE; plane];
        let mut qrow = vec![0u8; wi];
        let mut bits = Vec::new();
        self.block_codes(ck[0], ci, cj, &mut codes[ck[0] & 1], &mut bits);
        // Per cell edge: its axis, its origin's offsets from the cell's, and its corners.
        let edges: [(usize, [usize; 3], usize, usize); 12] = std::array::from_fn(|e| {
            let (axis, q) = edge_origin(e, [0, 0, 0]);
            let c0 = q[0] | q[1] << 1 | q[2] << 2;
            (axis, q, c0, c0 | 1 << axis)
        });
        for k in ck[0]..ck[1] {
            let (lo, hi) = (k & 1, (k + 1) & 1);
            self.block_codes(k + 1, ci, cj, &mut codes[hi], &mut bits);
            xy[hi].fill(NONE);
            zid.fill(NONE);
            for jj in 0..wj - 1 {
                let rows = [
                    &codes[lo][jj * wi..(jj + 1) * wi],
                    &codes[lo][(jj + 1) * wi..(jj + 2) * wi],
                    &codes[hi][jj * wi..(jj + 1) * wi],
                    &codes[hi][(jj + 1) * wi..(jj + 2) * wi],
                ];
                // Per point, the four rows' codes (two bits each, in the order of the corners'
                // numbers), as the in-memory path packs them; a row of cells all valid and on
                // one side is skipped whole.
                for (i, q) in qrow.iter_mut().enumerate() {
                    *q = rows[0][i] | rows[1][i] << 2 | rows[2][i] << 4 | rows[3][i] << 6;
                }
                let first = qrow[0];
                if (first == 0xAA || first == 0xFF) && qrow.iter().all(|&q| q == first) {
                    continue;
                }
                for ii in 0..wi - 1 {
                    let (q0, q1) = (qrow[ii], qrow[ii + 1]);
                    if q0 & q1 & 0xAA != 0xAA || (q0 == q1 && (q0 == 0xAA || q0 == 0xFF)) {
                        continue;
                    }
                    let case = (q0 & 0x55) | ((q1 & 0x55) << 1);
                    if case == 0 || case == 0xFF {
                        continue;
                    }
                    let p = [ci[0] + ii, cj[0] + jj, k];
                    let mut local = [NONE; 16];
                    for (e, &(axis, o, c0, c1)) in edges.iter().enumerate() {
                        if (case >> c0 ^ case >> c1) & 1 == 0 {
                            continue;
                        }
                        let at = (jj + o[1]) * wi + ii + o[0];
                        let slot = match axis {
                            2 => &mut zid[at],
                            a => &mut xy[(k + o[2]) & 1][a * plane + at],
                        };
                        if *slot == NONE {
                            let e0 = [p[0] + o[0], p[1] + o[1], p[2] + o[2]];
                            let (pos, nrm) = self.edge_point(axis, e0);
                            *slot = out.verts.len() as u32;
                            out.verts.push(self.out(pos));
                            out.norms.push(self.out(nrm));
                            keys.push(3 * w.linear(e0) + w.perm[axis] as u64);
                            flags.push(self.ownership(w, pvalid.as_deref(), axis, e0));
                        }
                        local[e] = *slot;
                    }
                    let id = |e: usize| {
                        debug_assert_ne!(local[e], NONE, "edge {e} of case {case} not cut");
                        local[e]
                    };
                    self.cell(tb, id, &mut out, p, case);
                    // MC33's extra vertices, which the cell made after its edges' ones.
                    let cell_key = INTERIOR_KEY | (32 * w.linear(p));
                    for x in 0..(out.verts.len() - keys.len()) as u64 {
                        keys.push(cell_key + x);
                        flags.push(OWNED);
                    }
                }
            }
        }
        BlockMesh {
            vertices: out.verts,
            normals: out.norms,
            faces: out.faces,
            keys,
            flags,
        }
    }

    /// Per point of the block (internal order, `i` fastest): whether it is valid (as the sign
    /// codes say: not NaN, not masked out); `None` when all are.
    fn valid_points(&self) -> Option<Vec<bool>> {
        let [ni, nj, nk] = self.n;
        let mut codes = vec![0u8; ni * nj];
        let mut bits = Vec::new();
        let mut out: Option<Vec<bool>> = None;
        for k in 0..nk {
            self.block_codes(k, [0, ni - 1], [0, nj - 1], &mut codes, &mut bits);
            if out.is_none() && codes.iter().all(|&c| c & 2 != 0) {
                continue;
            }
            let v = out.get_or_insert_with(|| vec![true; ni * nj * nk]);
            for (o, &c) in v[k * ni * nj..(k + 1) * ni * nj].iter_mut().zip(&codes) {
                *o = c & 2 != 0;
            }
        }
        out
    }

    /// The [`OWNED`] and [`SHARED`] bits of the vertex on the edge from the block's point `e0`
    /// along internal `axis`.
    fn ownership(&self, w: &Walk, valid: Option<&[bool]>, axis: usize, e0: [usize; 3]) -> u8 {
        let [ni, nj, _] = self.n;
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
            if let Some(valid) = valid {
                let ok = (0..8).all(|q| {
                    let (i, j, k) = (c[0] + (q & 1), c[1] + (q >> 1 & 1), c[2] + (q >> 2 & 1));
                    valid[(k * nj + j) * ni + i]
                });
                if !ok {
                    continue;
                }
            }
            let inside = (0..3).all(|a| (w.cells[a][0]..w.cells[a][1]).contains(&c[a]));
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
    use crate::isosurface::contour;
    use ndarray::{s, Array3};
    use rand_core::{Rng, SeedableRng};
    use std::collections::HashMap;

    /// The blocks' starts along an axis of `n` points for block sizes `size` (in points).
    fn starts(n: usize, size: usize) -> Vec<usize> {
        (0..n).step_by(size).collect()
    }

    /// The whole volume's mesh, merged from blocks of `size` points per axis, each cut from the
    /// volume with its halo; vertices merged by key (their bits checked equal).
    fn by_blocks(vol: &Array3<f64>, level: f64, g: [&[f64]; 3], size: [usize; 3]) -> BlockMesh {
        let dims = [vol.shape()[0], vol.shape()[1], vol.shape()[2]];
        let mut merged = BlockMesh::default();
        let mut at: HashMap<u64, u32> = HashMap::new();
        // per key: the blocks that own it, and those that make it with or without SHARED
        let mut owners: HashMap<u64, (u32, u32, u32)> = HashMap::new();
        let st = [0, 1, 2].map(|a| starts(dims[a], size[a]));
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
                    let sub = vol.slice(s![p0[0]..p1[0], p0[1]..p1[1], p0[2]..p1[2]]);
                    let grids = [0, 1, 2].map(|a| &g[a][p0[a]..p1[a]]);
                    let cells = [0, 1, 2].map(|a| [b[a] - p0[a], c1[a] - p0[a]]);
                    let m = contour_block(sub, level, grids, None, cells, p0, dims).unwrap();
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
            }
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
        let noise = Array3::from_shape_fn(dims, |_| (rng.next_u32() % 5) as f64);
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
        for (vol, level) in [(&noise, 2.0), (&noise, 2.5), (&smooth, 0.3)] {
            let whole = contour(vol.view(), level, g, None).unwrap();
            assert!(!whole.faces.is_empty());
            let want = canon(&whole.vertices, &whole.normals, &whole.faces);
            for size in [[1, 1, 1], [2, 3, 7], [5, 4, 2], [64, 64, 64], [7, 2, 1]] {
                let m = by_blocks(vol, level, g, size);
                let got = canon(&m.vertices, &m.normals, &m.faces);
                assert_eq!(got.0, want.0, "vertices, blocks {size:?}, level {level}");
                assert_eq!(got.1, want.1, "faces, blocks {size:?}, level {level}");
            }
        }
    }

    #[test]
    fn a_block_without_its_halo_is_refused() {
        let vol = Array3::<f64>::zeros([6, 6, 6]);
        let g: Vec<f64> = (0..6).map(|i| i as f64).collect();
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
