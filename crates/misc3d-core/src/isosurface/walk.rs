//! The walk of a volume: its slabs cut into chunks ([`chunk_starts`]), the chunks taken by
//! the workers in order, and one chunk's slabs walked plane by plane: signs and marks, the
//! vertices of the marked edges (created in rank order), then the cells.

use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering::Relaxed};

use super::field::{RawPoint, PERMUTED, REVERSED, SAME};
use super::gather::{ChunkOut, Contoured, Sink, FOREIGN};
use super::marks::{clip, vid_planes, EdgeIds, Scratch, SlabIds, EDGE_FAM};
use super::{table, Ctx, Sample};
use crate::memory::advise_huge_pages;

impl<T: Sample> Ctx<'_, T> {
    /// Creates the vertices of the marked edges of one family (`axis`, from plane `k`), in
    /// rank order.
    /// (Generic in the axis, so that each family's copy has its offsets and branches folded.)
    fn emit<const AXIS: usize>(
        &self,
        ids: &EdgeIds,
        vid: &mut [u32],
        out: &mut ChunkOut,
        k: usize,
    ) {
        match self.inv_perm {
            [2, 1, 0] => self.emit_in::<AXIS, REVERSED>(ids, vid, out, k),
            [0, 1, 2] => self.emit_in::<AXIS, SAME>(ids, vid, out, k),
            _ => self.emit_in::<AXIS, PERMUTED>(ids, vid, out, k),
        }
    }

    /// [`Ctx::emit`] for one output axis order (`ORDER`: [`REVERSED`], C order; [`SAME`],
    /// Fortran order; else [`PERMUTED`]), so that the common orders' points are written
    /// with constant indices, from registers.
    fn emit_in<const AXIS: usize, const ORDER: u8>(
        &self,
        ids: &EdgeIds,
        vid: &mut [u32],
        out: &mut ChunkOut,
        k: usize,
    ) {
        let axis = AXIS;
        let ni = self.n[0];
        let wpr = ni.div_ceil(64);
        // The far end's offset in x, and the last x (exclusive) whose edge's ends both have
        // central differences in x.
        let di = usize::from(axis == 0);
        let i_end = ni - 1 - di;
        // Per word, the points first, then their normals: the square roots and divisions of
        // one word's points overlap instead of waiting on each other.
        let mut raw = [RawPoint::default(); 64];
        for (j, words) in ids.bits.chunks_exact(wpr).enumerate() {
            if words.iter().all(|&w| w == 0) {
                continue;
            }
            let row = self.edge_row(axis, j, k);
            for (wx, &word) in words.iter().enumerate() {
                let i0 = wx * 64;
                let mut w = word;
                let mut n = 0;
                let first = out.verts.len();
                while w != 0 {
                    let t = w.trailing_zeros() as usize;
                    w &= w - 1;
                    let i = i0 + t;
                    let p = [i, j, k];
                    // (the vertex's id: the points go out in this order)
                    vid[j * ni + i] = (first + n) as u32;
                    raw[n] = match (&row, self.fast) {
                        (Some(fr), Some((d, st))) if i >= 1 && i < i_end => {
                            let (b0, b1) = (fr.row0 + i, fr.row0 + i + fr.far);
                            let (g0, r0) = self.flat_end(d, st, b0, fr.inv[0], i);
                            let (g1, r1) = self.flat_end(d, st, b1, fr.inv[1], i + di);
                            // One test for both ends' six differences: the sum is finite
                            // when they all are. (Where finite ones overflow it, the general
                            // path makes the same point from the same differences.)
                            let sum = g0[0] + g0[1] + g0[2] + (g1[0] + g1[1] + g1[2]);
                            if sum.is_finite() {
                                self.edge_point_raw(axis, p, [g0, g1], [r0, r1])
                            } else {
                                self.edge_point_at(axis, p)
                            }
                        }
                        _ => self.edge_point_at(axis, p),
                    };
                    n += 1;
                }
                for rp in &raw[..n] {
                    out.verts.push(self.out_in::<ORDER>(rp.pos));
                    out.norms.push(self.out_in::<ORDER>(rp.normal(axis)));
                }
            }
        }
    }

    /// Creates the vertices of plane `kk`'s marked x then y edges; returns the first's id.
    fn emit_plane(&self, sc: &mut Scratch, out: &mut ChunkOut, kk: usize) -> u32 {
        let base = out.verts.len() as u32;
        let pl = &sc.planes[kk & 1];
        let [vx, vy] = vid_planes(&mut sc.vid, self.n, kk);
        self.emit::<0>(&pl.x, vx, out, kk);
        self.emit::<1>(&pl.y, vy, out, kk);
        if self.block.is_some() {
            self.key_edges(&pl.x, 0, kk, out);
            self.key_edges(&pl.y, 1, kk, out);
        }
        base
    }

    /// Gives the marked x then y edges of plane `kk`, which the next chunk creates, their
    /// ids here: [`FOREIGN`] and their rank among that chunk's first vertices.
    fn foreign_plane(&self, sc: &mut Scratch, kk: usize) {
        let ni = self.n[0];
        let wpr = ni.div_ceil(64);
        let pl = &sc.planes[kk & 1];
        let mut rank = FOREIGN;
        for (ids, vid) in [&pl.x, &pl.y]
            .into_iter()
            .zip(vid_planes(&mut sc.vid, self.n, kk))
        {
            for (r, words) in ids.bits.chunks_exact(wpr).enumerate() {
                for (wx, &word) in words.iter().enumerate() {
                    let mut w = word;
                    while w != 0 {
                        vid[r * ni + wx * 64 + w.trailing_zeros() as usize] = rank;
                        rank += 1;
                        w &= w - 1;
                    }
                }
            }
        }
    }

    pub(super) fn run(&self) -> Contoured {
        let [ni, nj, nk] = self.n;
        let nslab = nk - 1;
        // Chunks of slabs fixed by the volume alone (vertex order follows the chunks, so the
        // mesh does not depend on the thread count).
        let starts = chunk_starts(nslab);
        let nchunks = starts.len() - 1;
        let next = AtomicUsize::new(0);
        // The most faces per slab of the chunks so far.
        let seen = AtomicUsize::new(0);
        let sink = std::sync::Mutex::new(Sink::new(&starts));
        let workers = rayon::current_num_threads().clamp(1, nchunks);
        crate::cancel::begin(nchunks);
        // Each worker takes the next chunk in order (not rayon's halving of the range, which
        // would leave the second half waiting for the first).
        (0..workers).into_par_iter().for_each(|_| {
            let mut sc = Scratch::pooled(ni, nj);
            loop {
                // a stop asked for (Ctrl-C): leave the remaining chunks
                if crate::cancel::requested() {
                    break;
                }
                let c = next.fetch_add(1, Relaxed);
                if c >= nchunks {
                    break;
                }
                let lock = || {
                    sink.lock()
                        .unwrap_or_else(std::sync::PoisonError::into_inner)
                };
                let buf = lock().buffer();
                // A worker's first chunk reserves from what the others' made per slab.
                sc.faces_per_slab = sc.faces_per_slab.max(seen.load(Relaxed));
                let out = self.chunk(&mut sc, buf, starts[c], starts[c + 1]);
                if crate::cancel::requested() {
                    break; // an incomplete chunk is not passed on
                }
                seen.fetch_max(sc.faces_per_slab, Relaxed);
                lock().put(c, out);
                crate::cancel::advance(1);
            }
            sc.recycle();
        });
        let sink = sink
            .into_inner()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        if crate::cancel::requested() {
            // incomplete: the caller that asked for the stop discards it
            return Contoured::default();
        }
        debug_assert_eq!(sink.next, nchunks, "every chunk passed on");
        sink.finish()
    }

    /// Contours slabs `k0..k1` into `out` (an empty buffer).
    pub(super) fn chunk(
        &self,
        sc: &mut Scratch,
        mut out: ChunkOut,
        k0: usize,
        k1: usize,
    ) -> ChunkOut {
        let [ni, nj, nk] = self.n;
        // Reserve from what this worker's previous chunk produced per slab (avoids regrowth).
        let est_f = sc.faces_per_slab * (k1 - k0) * 9 / 8;
        let fresh = out.faces.capacity() == 0;
        out.faces.reserve(est_f);
        out.verts.reserve(est_f / 2 + 16);
        out.norms.reserve(est_f / 2 + 16);
        if fresh {
            // a new buffer of a large mesh (pooled ones were advised when they were new)
            advise_huge_pages(&out.faces);
            advise_huge_pages(&out.verts);
            advise_huge_pages(&out.norms);
        }
        // Planes k0 - 1 (for the validity of plane k0's edges), k0 and k0 + 1.
        for kk in k0.saturating_sub(1)..(k0 + 2).min(nk) {
            let sl = kk % 3;
            sc.valid[sl] = self.sign_plane(kk, sc, sl);
        }
        self.mark_plane(sc, k0);
        sc.planes[k0 & 1].base = self.emit_plane(sc, &mut out, k0);
        let tb = table::tables();
        let wpr = ni.div_ceil(64);
        // A block's cells in a row: those of its window.
        let cols = self.block.as_ref().map(|_| {
            let mut c = EdgeIds::default();
            c.bits = vec![u64::MAX; wpr];
            clip(&mut c, wpr, 0..1, self.win[0][0]..self.win[0][1]);
            c.bits
        });
        for k in k0..k1 {
            // a stop asked for (once per slab of ni * nj cells): the chunk is discarded
            if crate::cancel::requested() {
                break;
            }
            if k + 2 < nk {
                let sl = (k + 2) % 3;
                sc.valid[sl] = self.sign_plane(k + 2, sc, sl);
            }
            self.mark_z(sc, k);
            sc.z_base = out.verts.len() as u32;
            let plane = ni * nj;
            self.emit::<2>(&sc.z, &mut sc.vid[4 * plane..5 * plane], &mut out, k);
            if self.block.is_some() {
                self.key_edges(&sc.z, 2, k, &mut out);
            }
            // The top plane: this chunk's, or the next chunk's first plane.
            self.mark_plane(sc, k + 1);
            sc.planes[(k + 1) & 1].base = if k + 1 < k1 || k1 == self.win[2][1] {
                self.emit_plane(sc, &mut out, k + 1)
            } else {
                self.foreign_plane(sc, k + 1);
                FOREIGN
            };
            let (lo, hi) = (k % 3, (k + 1) % 3);
            // The row buffers leave the scratch for the slab, which the cells then only read.
            let (mut qrow, mut act) = (std::mem::take(&mut sc.qrow), std::mem::take(&mut sc.act));
            let vid = std::mem::take(&mut sc.vid);
            // Per cell edge, its id's offset in `vid` from the cell's point.
            let voff = EDGE_FAM.map(|(f, di, dj)| {
                let slot = match f {
                    4 => 4,
                    f => 2 * ((k + usize::from(f >= 2)) & 1) + usize::from(f & 1),
                };
                slot * plane + dj as usize * ni + di as usize
            });
            let all_valid = sc.valid[lo] && sc.valid[hi];
            if !all_valid {
                self.ensure_coded(sc, k);
                self.ensure_coded(sc, k + 1);
            }
            let ids = SlabIds::new(sc, k, wpr);
            let word = |f: usize, jj: usize, wx: usize| ids.fam[f].bits[jj * wpr + wx];
            act.resize(wpr, 0);
            for j in self.win[1][0]..self.win[1][1] {
                let u = [
                    sc.uni[lo][j],
                    sc.uni[lo][j + 1],
                    sc.uni[hi][j],
                    sc.uni[hi][j + 1],
                ];
                if u.contains(&0) || (u[0] < 4 && u.iter().all(|&x| x == u[0])) {
                    continue;
                }
                // The row's cells with a marked edge, 64 at a time: exactly its valid cells
                // that are neither all below nor all above (such a cell has an edge across,
                // marked since its ends are valid and a valid cell, this one, uses it), plus,
                // where a plane has invalid points, cells with an invalid corner.
                // Cell i has the x edges at i and the y and z edges at i and i + 1.
                let yz = |wx: usize| {
                    word(1, j, wx) | word(3, j, wx) | word(4, j, wx) | word(4, j + 1, wx)
                };
                let mut count = 0;
                // The corners' above-the-level bits, in the order of the corners' numbers.
                let bits = |sl: usize, jj: usize| &sc.above[sl][jj * wpr..(jj + 1) * wpr];
                let rows = [bits(lo, j), bits(lo, j + 1), bits(hi, j), bits(hi, j + 1)];
                if all_valid {
                    // Cells whose eight corners are not all above and not all below (a bit
                    // per cell: its points i, i + 1).
                    let (mut and, mut or) = (0u64, 0u64);
                    for wx in (0..wpr).rev() {
                        let (and_on, or_on) = (and, or);
                        and = rows.iter().fold(u64::MAX, |m, r| m & r[wx]);
                        or = rows.iter().fold(0, |m, r| m | r[wx]);
                        // (the next point's bits, at the cell's place)
                        let and2 = and & ((and >> 1) | (and_on << 63));
                        let or2 = or | (or >> 1) | (or_on << 63);
                        act[wx] = or2 & !and2;
                        count += act[wx].count_ones() as usize;
                    }
                } else {
                    let mut next = yz(0);
                    for (wx, cells) in act.iter_mut().enumerate() {
                        let here = next;
                        next = if wx + 1 < wpr { yz(wx + 1) } else { 0 };
                        let x = word(0, j, wx)
                            | word(0, j + 1, wx)
                            | word(2, j, wx)
                            | word(2, j + 1, wx);
                        *cells = x | here | (here >> 1) | (next << 63);
                        count += cells.count_ones() as usize;
                    }
                }
                // (no cell at the last point)
                act[(ni - 1) / 64] &= !(1u64 << ((ni - 1) % 64));
                if let Some(cols) = &cols {
                    act.iter_mut().zip(cols).for_each(|(a, c)| *a &= c);
                }
                let signs = &sc.signs;
                let row = |sl: usize, jj: usize| &signs[sl][jj * ni..(jj + 1) * ni];
                let (a, b, c, d) = (row(lo, j), row(lo, j + 1), row(hi, j), row(hi, j + 1));
                // A cell's eight corner codes (two bits each, sign and validity) in the order
                // of its corners' numbers: from the four rows' codes per point, made for the
                // whole row by vector where cells are many, else read per cell.
                let code = |a: u8, b: u8, c: u8, d: u8| a | (b << 2) | (c << 4) | (d << 6);
                let dense = !all_valid && count * 16 > ni;
                if dense {
                    for ((((q, &a), &b), &c), &d) in qrow.iter_mut().zip(a).zip(b).zip(c).zip(d) {
                        *q = code(a, b, c, d);
                    }
                }
                for (wx, &w) in act.iter().enumerate() {
                    let mut w = w;
                    while w != 0 {
                        let i = wx * 64 + w.trailing_zeros() as usize;
                        w &= w - 1;
                        let case = if all_valid {
                            // Points i and i + 1 of each row (the pair may straddle words).
                            let (w, b) = (i / 64, i % 64);
                            let pair = |r: &[u64]| {
                                let next = if b == 63 { r[w + 1] << 1 } else { 0 };
                                (((r[w] >> b) | next) & 3) as u8
                            };
                            rows.iter()
                                .enumerate()
                                .fold(0, |c, (q, r)| c | pair(r) << (2 * q))
                        } else {
                            let (q0, q1) = if dense {
                                (qrow[i], qrow[i + 1])
                            } else {
                                let q = |i: usize| code(a[i], b[i], c[i], d[i]);
                                (q(i), q(i + 1))
                            };
                            if q0 & q1 & 0xAA != 0xAA {
                                continue;
                            }
                            (q0 & 0x55) | ((q1 & 0x55) << 1)
                        };
                        let at = j * ni + i;
                        let id = |e: usize| {
                            let id = vid[at + voff[e]];
                            debug_assert_eq!(id, ids.id(e, i, j), "edge {e} at ({i}, {j})");
                            id
                        };
                        self.cell(tb, id, &mut out, [i, j, k], case);
                    }
                }
            }
            (sc.qrow, sc.act, sc.vid) = (qrow, act, vid);
        }
        sc.faces_per_slab = out.faces.len() / (k1 - k0).max(1);
        out
    }
}

/// The first slabs of the chunks of `nslab` slabs, and `nslab` at the end: 24 chunks (or
/// one per slab) whose sizes fall linearly from about a twelfth of the slabs to one slab, so
/// that the workers' last chunks are short and they finish together (with equal chunks, a
/// worker can sit idle at the end while another finishes a large one).
fn chunk_starts(nslab: usize) -> Vec<usize> {
    const N: usize = 24;
    let n = N.min(nslab.max(1));
    // Sizes in proportion to 2 (n - t) - 1 (they sum to n²), rounded down, the slabs left
    // over one each to the first (largest) chunks: non-increasing; empty ones dropped.
    let mut sizes: Vec<usize> = (0..n)
        .map(|t| nslab * (2 * (n - t) - 1) / (n * n))
        .collect();
    let left = nslab - sizes.iter().sum::<usize>();
    sizes.iter_mut().take(left).for_each(|s| *s += 1);
    let mut starts = vec![0];
    for s in sizes.into_iter().filter(|&s| s > 0) {
        starts.push(starts[starts.len() - 1] + s);
    }
    starts
}

#[cfg(test)]
mod tests {
    use super::chunk_starts;

    #[test]
    fn chunks_cover_the_slabs_and_shrink_to_one() {
        for nslab in [1, 2, 5, 23, 24, 25, 127, 255, 511, 1023] {
            let st = chunk_starts(nslab);
            assert_eq!((st[0], *st.last().unwrap()), (0, nslab), "{nslab}");
            let sizes: Vec<usize> = st.windows(2).map(|w| w[1] - w[0]).collect();
            assert!(sizes.iter().all(|&s| s >= 1), "{nslab}: {sizes:?}");
            assert!(sizes.windows(2).all(|w| w[0] >= w[1]), "{nslab}: {sizes:?}");
            let n = sizes.len();
            assert!(
                n <= nslab.min(24) && 2 * n >= nslab.min(24),
                "{nslab}: {sizes:?}"
            );
            if nslab >= 255 {
                // the last chunk is a slab or two, the first about a twelfth of them
                assert!(
                    *sizes.last().unwrap() <= 2 * nslab / 255,
                    "{nslab}: {sizes:?}"
                );
                assert!(sizes[0] <= nslab / 11, "{nslab}: {sizes:?}");
            }
        }
    }
}
