//! Sign planes and edge marks: per plane, the sign codes (and bits) of its points; per edge
//! family, the bitmap of the edges that carry a vertex ([`EdgeIds`]) and the ids their
//! vertices get ([`PlaneIds`], [`SlabIds`]); the per-worker [`Scratch`] that holds them.

use ndarray::s;
use wide::u8x16;

use super::cell::edge_origin;
use super::sample::{and_or, pack_above, sign_code};
use super::{Ctx, Sample};
use crate::memory::{Pooled, SCRATCH_POOL};

/// The edges of one family (the x or y edges of a plane, or the z edges of a slab) that carry
/// a vertex: a bitmap, row by row. The owner creates their vertices in row-major order, so an
/// edge's id is `base + rank` (its rank among the marked edges), and records each id by
/// position in [`Scratch::vid`] for the cells. Debug builds also keep the running counts, to
/// check the cells' ids against the ranks.
#[derive(Default)]
pub(super) struct EdgeIds {
    pub(super) bits: Vec<u64>,
    /// Marked edges before each word (debug builds).
    before: Vec<u32>,
    /// Marked edges in all (debug builds).
    count: u32,
}

impl EdgeIds {
    #[inline(always)]
    fn rank(&self, w: usize, b: usize) -> u32 {
        self.before[w] + (self.bits[w] & ((1u64 << b) - 1)).count_ones()
    }
    /// Sets the running counts from the bits (debug builds: release builds need no ranks).
    fn finish(&mut self) {
        if !cfg!(debug_assertions) {
            return;
        }
        self.before.clear();
        let mut n = 0u32;
        for &w in &self.bits {
            self.before.push(n);
            // (Most words are empty; `count_ones` is a dozen instructions without POPCNT.)
            if w != 0 {
                n += w.count_ones();
            }
        }
        self.count = n;
    }
}

/// The ids of a plane's x and y edge vertices.
#[derive(Default)]
pub(super) struct PlaneIds {
    pub(super) x: EdgeIds,
    pub(super) y: EdgeIds,
    /// The chunk-local id of the first x vertex (y vertices follow the x ones), or `FOREIGN`
    /// when the plane belongs to the next chunk (ids are then `FOREIGN | rank`).
    pub(super) base: u32,
}

/// The marked edges of a slab, in five families: the x and y edges of its lower plane, those
/// of its upper plane, and its z edges. A marked edge's id is `start[f]` plus its rank in its
/// family (`start` is `FOREIGN | …` for a plane of the next chunk; debug builds, which check
/// [`Scratch::vid`] with it).
pub(super) struct SlabIds<'a> {
    pub(super) fam: [&'a EdgeIds; 5],
    start: [u32; 5],
    /// Words per row of an [`EdgeIds`].
    wpr: usize,
}

/// Per cell edge: its family in [`SlabIds`] and the offsets of its origin from the cell's in
/// x and y, from [`edge_origin`].
pub(super) const EDGE_FAM: [(u8, u8, u8); 12] = {
    let mut t = [(0, 0, 0); 12];
    let mut e = 0;
    while e < 12 {
        let (axis, q) = edge_origin(e, [0, 0, 0]);
        // x and y edges of the lower (q[2] == 0) or upper plane, or the slab's z edges.
        let f = if axis == 2 { 4 } else { axis + 2 * q[2] };
        t[e] = (f as u8, q[0] as u8, q[1] as u8);
        e += 1;
    }
    t
};

impl<'a> SlabIds<'a> {
    pub(super) fn new(sc: &'a Scratch, k: usize, wpr: usize) -> Self {
        let (lo, hi) = (&sc.planes[k & 1], &sc.planes[(k + 1) & 1]);
        // FOREIGN + r == FOREIGN | r: ranks stay below 2^31.
        let y0 = |pl: &PlaneIds| pl.base + pl.x.count;
        SlabIds {
            fam: [&lo.x, &lo.y, &hi.x, &hi.y, &sc.z],
            start: [lo.base, y0(lo), hi.base, y0(hi), sc.z_base],
            wpr,
        }
    }

    /// The id of cell edge `e` of the cell at `(i, j)`, from the ranks (debug builds).
    #[inline(always)]
    pub(super) fn id(&self, e: usize, i: usize, j: usize) -> u32 {
        let (f, di, dj) = EDGE_FAM[e];
        let (x, y) = (i + di as usize, j + dj as usize);
        let (w, b) = (y * self.wpr + x / 64, x % 64);
        let fam = self.fam[f as usize];
        debug_assert!(fam.bits[w] >> b & 1 == 1, "unmarked edge {e} at ({i}, {j})");
        self.start[f as usize] + fam.rank(w, b)
    }
}

/// The x and y edges' id planes of plane `kk` in [`Scratch::vid`].
pub(super) fn vid_planes(vid: &mut [u32], n: [usize; 3], kk: usize) -> [&mut [u32]; 2] {
    let plane = n[0] * n[1];
    let at = 2 * (kk & 1) * plane;
    let (x, y) = vid[at..at + 2 * plane].split_at_mut(plane);
    [x, y]
}

/// Per-worker scratch, reused across chunks.
pub(crate) struct Scratch {
    /// Sign codes of three planes (slot = plane % 3: the slab's two and the next one, read
    /// ahead so that the gradients' reads of plane k + 2 find it in cache).
    pub(super) signs: [Vec<u8>; 3],
    /// Whether the plane in that slot has its codes in `signs` (planes valid throughout get
    /// only their bits in `above`, until a plane beside them needs codes).
    coded: [bool; 3],
    /// The same planes' above-the-level bits, `ni.div_ceil(64)` words per row (bits past the
    /// row's end clear): where a plane is valid throughout, its edges are marked from these,
    /// 64 at a time.
    pub(super) above: [Vec<u64>; 3],
    pub(super) uni: [Vec<u8>; 3],
    /// Whether every point of the plane in that slot is valid (no NaN, not masked).
    pub(super) valid: [bool; 3],
    /// Vertex ids of the x/y edges of the slab's two planes (slot = plane parity).
    pub(super) planes: [PlaneIds; 2],
    /// Vertex ids of the slab's z edges.
    pub(super) z: EdgeIds,
    pub(super) z_base: u32,
    /// The cells of a row that have a marked edge (a bit per cell).
    pub(super) act: Vec<u64>,
    /// The 8-bit corner codes of a row of points of the four rows around a row of cells
    /// (two bits per row: sign and validity).
    pub(super) qrow: Vec<u8>,
    /// The vertex ids of marked edges by position (entries of other edges are stale), five
    /// planes of `ni * nj`: the x then y edges of the planes of each parity, then the slab's
    /// z edges (see [`vid_planes`]).
    pub(super) vid: Vec<u32>,
    pub(super) faces_per_slab: usize,
    /// The plane size it was made for.
    dims: (usize, usize),
}

impl Scratch {
    /// A scratch for planes of `ni` by `nj` points: a kept one, else a new one.
    pub(super) fn pooled(ni: usize, nj: usize) -> Self {
        match SCRATCH_POOL.take(|sc| sc.dims == (ni, nj)) {
            Some(mut sc) => {
                sc.faces_per_slab = 0;
                sc
            }
            None => Scratch::new(ni, nj),
        }
    }

    /// Keeps it for a later call, dropping the oldest kept ones past the budget.
    pub(super) fn recycle(self) {
        SCRATCH_POOL.keep_newest(self);
    }

    fn new(ni: usize, nj: usize) -> Self {
        let p = ni * nj;
        Scratch {
            signs: [vec![0; p], vec![0; p], vec![0; p]],
            coded: [false; 3],
            above: std::array::from_fn(|_| vec![0; ni.div_ceil(64) * nj]),
            uni: [vec![0; nj], vec![0; nj], vec![0; nj]],
            valid: [true; 3],
            planes: [PlaneIds::default(), PlaneIds::default()],
            z: EdgeIds::default(),
            z_base: 0,
            act: vec![],
            qrow: vec![0; ni],
            vid: vec![0; 5 * p],
            faces_per_slab: 0,
            dims: (ni, nj),
        }
    }
}

impl Pooled for Scratch {
    /// The bytes of its buffers.
    fn bytes(&self) -> usize {
        let ids = |e: &EdgeIds| e.bits.capacity() * 8 + e.before.capacity() * 4;
        let planes: usize = self.planes.iter().map(|p| ids(&p.x) + ids(&p.y)).sum();
        let rows = |v: &[Vec<u8>; 3]| v.iter().map(Vec::capacity).sum::<usize>();
        rows(&self.signs)
            + rows(&self.uni)
            + self.above.iter().map(|a| a.capacity() * 8).sum::<usize>()
            + planes
            + ids(&self.z)
            + self.act.capacity() * 8
            + self.qrow.capacity()
            + self.vid.capacity() * 4
    }
}

/// Whether the cell at `(i, j)` of the slab between sign planes `lo` and `hi` (rows of `ni`
/// codes) has eight valid corners.
#[inline]
fn cell_valid(lo: &[u8], hi: &[u8], ni: usize, i: usize, j: usize) -> bool {
    let at = |s: &[u8], ii: usize, jj: usize| s[jj * ni + ii] & 2 != 0;
    [lo, hi]
        .iter()
        .all(|s| at(s, i, j) && at(s, i + 1, j) && at(s, i, j + 1) && at(s, i + 1, j + 1))
}

/// The bits of the last word of a row of `len` bits (64 per word) that the row uses.
fn last_word_mask(len: usize) -> u64 {
    u64::MAX >> (63 - (len - 1) % 64)
}

/// The codes of a row of valid points (`2 |` its bit) from its above-the-level bits.
fn codes_from_bits(codes: &mut [u8], bits: &[u64]) {
    for (i, c) in codes.iter_mut().enumerate() {
        *c = 2 | (bits[i / 64] >> (i % 64) & 1) as u8;
    }
}

/// Marks, row by row, the edges between points of opposite sign of a plane valid throughout,
/// from above-the-level bits: the edges from the points of row `j` of `a` to those of row `j`
/// of `b` (y edges: `b` is `a` a row on; z edges: the next plane), or with `shift` to the
/// next point of the same row (x edges). `cols` edges per row.
fn mark_bits(
    ids: &mut EdgeIds,
    a: &[u64],
    b: &[u64],
    wpr: usize,
    rows: usize,
    cols: usize,
    shift: bool,
) {
    // (every word of the rows is written below)
    ids.bits.resize(wpr * rows.max(1), 0);
    if rows == 0 {
        ids.bits.fill(0);
    }
    // the row's last word of edges (the bits past the points' end are clear)
    let (last, tail) = ((cols - 1) / 64, last_word_mask(cols));
    for ((out, ra), rb) in ids
        .bits
        .chunks_exact_mut(wpr)
        .zip(a.chunks_exact(wpr))
        .zip(b.chunks_exact(wpr))
        .take(rows)
    {
        if shift {
            let mut next = 0;
            for (o, &x) in out.iter_mut().zip(ra).rev() {
                *o = x ^ ((x >> 1) | (next << 63));
                next = x;
            }
        } else {
            for ((o, &x), &y) in out.iter_mut().zip(ra).zip(rb) {
                *o = x ^ y;
            }
        }
        out[last] &= tail;
        out[last + 1..].iter_mut().for_each(|o| *o = 0);
    }
    ids.finish();
}

/// Unmarks the edges of `ids` (`wpr` words per row) outside `rows` and, in those, outside
/// `cols` (a block's window), and sets the running counts again.
pub(super) fn clip(
    ids: &mut EdgeIds,
    wpr: usize,
    rows: std::ops::Range<usize>,
    cols: std::ops::Range<usize>,
) {
    // the columns' bits in word `wx`
    let word = |wx: usize| {
        let (lo, hi) = (64 * wx, 64 * wx + 64);
        let (a, b) = (cols.start.clamp(lo, hi) - lo, cols.end.clamp(lo, hi) - lo);
        if a >= b {
            0
        } else {
            (u64::MAX >> (64 - (b - a))) << a
        }
    };
    let masks: Vec<u64> = (0..wpr).map(word).collect();
    for (r, row) in ids.bits.chunks_exact_mut(wpr).enumerate() {
        if rows.contains(&r) {
            row.iter_mut().zip(&masks).for_each(|(w, m)| *w &= m);
        } else {
            row.fill(0);
        }
    }
    ids.finish();
}

/// Marks, row by row, the edges from point `(i, j)` of plane `a` to the point `off` codes
/// further in plane `b` (x edges: `a == b`, `off == 1`; y edges: `off == ni`; z edges: the
/// next plane, `off == 0`) whose ends are valid and on opposite sides of the level, where a
/// plane near has invalid points (planes valid throughout: [`mark_bits`]). Rows with
/// `uniform(j)` have none. `used(i, j)` says whether a valid cell touches the edge: edges that
/// no cell contours carry no vertex.
#[allow(clippy::too_many_arguments)]
fn mark_edges(
    ids: &mut EdgeIds,
    a: &[u8],
    b: &[u8],
    ni: usize,
    rows: usize,
    cols: usize,
    off: usize,
    uniform: impl Fn(usize) -> bool,
    used: impl Fn(usize, usize) -> bool,
) {
    // Per byte of 16 edges' end codes: bit 0 differs and bit 1 (valid) set in both.
    let (one, two, three) = (u8x16::splat(1), u8x16::splat(2), u8x16::splat(3));
    let crossing = |x: u8x16, y: u8x16| {
        u64::from(
            (((x ^ y) & one) | (x & y & two))
                .simd_eq(three)
                .to_bitmask(),
        )
    };
    let wpr = ni.div_ceil(64);
    ids.bits.clear();
    ids.bits.resize(wpr * rows.max(1), 0);
    for j in 0..rows {
        if uniform(j) {
            continue;
        }
        let (ra, rb) = (
            &a[j * ni..j * ni + cols],
            &b[j * ni + off..j * ni + off + cols],
        );
        let words = &mut ids.bits[j * wpr..(j + 1) * wpr];
        for (word, (ca, cb)) in words.iter_mut().zip(ra.chunks(64).zip(rb.chunks(64))) {
            let mut w = 0u64;
            let (xa, ya) = (ca.chunks_exact(16), cb.chunks_exact(16));
            let (rest_a, rest_b) = (xa.remainder(), ya.remainder());
            for (t, (x16, y16)) in xa.zip(ya).enumerate() {
                let x = u8x16::from(<[u8; 16]>::try_from(x16).expect("16 bytes"));
                let y = u8x16::from(<[u8; 16]>::try_from(y16).expect("16 bytes"));
                w |= crossing(x, y) << (16 * t);
            }
            if !rest_a.is_empty() {
                // The last (< 16) edges of the row, zero-padded (zeros mark no edge).
                let pad = |r: &[u8]| {
                    let mut p = [0u8; 16];
                    p[..r.len()].copy_from_slice(r);
                    u8x16::from(p)
                };
                w |= crossing(pad(rest_a), pad(rest_b)) << (ca.len() - rest_a.len());
            }
            *word = w;
        }
        for (wi, word) in words.iter_mut().enumerate() {
            let mut rest = *word;
            while rest != 0 {
                let t = rest.trailing_zeros() as usize;
                rest &= rest - 1;
                if !used(wi * 64 + t, j) {
                    *word &= !(1u64 << t);
                }
            }
        }
    }
    ids.finish();
}

impl<T: Sample> Ctx<'_, T> {
    /// The sign codes of plane `k` (bit 0: above the level, bit 1: valid) and per row its
    /// uniform code (4: mixed); returns whether every point is valid.
    pub(super) fn sign_plane(&self, k: usize, sc: &mut Scratch, sl: usize) -> bool {
        let (ni, nj) = (self.n[0], self.n[1]);
        let start = self.sign_bits(k, sc, sl);
        sc.coded[sl] = start < nj;
        if start == nj {
            return true;
        }
        let wpr = ni.div_ceil(64);
        let (out, uni, above) = (&mut sc.signs[sl], &mut sc.uni[sl], &mut sc.above[sl]);
        // The rows the bits pass made (valid throughout) get their codes from their bits; the
        // codes pass goes on from the first row it could not make, without reading those again.
        for (codes, bits) in out
            .chunks_exact_mut(ni)
            .zip(above.chunks_exact(wpr))
            .take(start)
        {
            codes_from_bits(codes, bits);
        }
        let lev = self.level;
        let mut valid = true;
        for j in start..nj {
            let o = &mut out[j * ni..(j + 1) * ni];
            let bits = &mut above[j * wpr..(j + 1) * wpr];
            let mut folds = match self.fast {
                // a contiguous row of one block: no per-row view
                Some((d, st)) if st[0] == 1 => {
                    let at = j * st[1] + k * st[2];
                    T::codes(&d[at..at + ni], lev, o, bits)
                }
                _ => {
                    let row = self.v.slice(s![.., j, k]);
                    if let Some(sl) = row.as_slice() {
                        T::codes(sl, lev, o, bits)
                    } else {
                        o.iter_mut()
                            .zip(row.iter())
                            .for_each(|(o, &v)| *o = sign_code(v, lev));
                        pack_above(o, bits);
                        and_or(o)
                    }
                }
            };
            if let Some(m) = &self.mask {
                for (o, &b) in o.iter_mut().zip(m.slice(s![.., j, k]).iter()) {
                    if !b {
                        *o = 0;
                    }
                }
                folds = and_or(o);
            }
            // All codes equal iff AND == OR.
            let [and, or] = folds;
            uni[j] = if and == or { and } else { 4 };
            valid &= and & 2 != 0;
        }
        valid
    }

    /// The above-the-level bits of plane `k` alone and its rows' uniform codes, row by row,
    /// for an unmasked volume with contiguous rows; returns the first row it could not make
    /// (one with a NaN, or not contiguous; `nj`: it made them all, and the plane is valid
    /// throughout), from which [`Ctx::sign_plane`] makes the codes.
    fn sign_bits(&self, k: usize, sc: &mut Scratch, sl: usize) -> usize {
        let (ni, nj) = (self.n[0], self.n[1]);
        let wpr = ni.div_ceil(64);
        if self.mask.is_some() {
            return 0;
        }
        // the bits of a row's last word that are points
        let tail = last_word_mask(ni);
        let (uni, above) = (&mut sc.uni[sl], &mut sc.above[sl]);
        for j in 0..nj {
            let bits = &mut above[j * wpr..(j + 1) * wpr];
            let valid = match self.fast {
                Some((d, st)) if st[0] == 1 => {
                    let at = j * st[1] + k * st[2];
                    T::above(&d[at..at + ni], self.level, bits)
                }
                _ => match self.v.slice(s![.., j, k]).as_slice() {
                    Some(row) => T::above(row, self.level, bits),
                    None => return j,
                },
            };
            if !valid {
                return j;
            }
            // (the codes' AND equals their OR: 2 all below, 3 all above)
            let (last, rest) = bits.split_last().expect("a word per row");
            uni[j] = if *last == 0 && rest.iter().all(|&w| w == 0) {
                2
            } else if *last == tail && rest.iter().all(|&w| w == u64::MAX) {
                3
            } else {
                4
            };
        }
        nj
    }

    /// Makes the byte codes of a plane that [`Ctx::sign_bits`] made as bits (all valid).
    pub(super) fn ensure_coded(&self, sc: &mut Scratch, kk: usize) {
        let sl = kk % 3;
        if sc.coded[sl] {
            return;
        }
        let (ni, wpr) = (self.n[0], self.n[0].div_ceil(64));
        for (codes, bits) in sc.signs[sl]
            .chunks_exact_mut(ni)
            .zip(sc.above[sl].chunks_exact(wpr))
        {
            codes_from_bits(codes, bits);
        }
        sc.coded[sl] = true;
    }

    /// Marks the x and y edges of plane `kk` that carry a vertex (its sign codes and those of
    /// the planes around it are in `sc.signs`).
    pub(super) fn mark_plane(&self, sc: &mut Scratch, kk: usize) {
        let [ni, nj, _] = self.n;
        let [wi, wj, wk] = self.win;
        // (the planes of the slabs contoured beside this one)
        let near = kk.saturating_sub(1).max(wk[0])..(kk + 2).min(wk[1] + 1);
        if near.clone().all(|q| sc.valid[q % 3]) {
            let (pl, bits) = (&mut sc.planes[kk & 1], &sc.above[kk % 3]);
            let wpr = ni.div_ceil(64);
            mark_bits(&mut pl.x, bits, bits, wpr, nj, ni - 1, true);
            mark_bits(&mut pl.y, bits, &bits[wpr..], wpr, nj - 1, ni, false);
            self.clip_plane(pl);
            return;
        }
        near.clone().for_each(|q| self.ensure_coded(sc, q));
        let signs = &sc.signs;
        let plane = &signs[kk % 3];
        // Cells (i, j, k') of the slabs beside the plane.
        let slabs = kk.saturating_sub(1).max(wk[0])..kk.min(wk[1] - 1) + 1;
        let cell = |i: usize, j: usize| {
            slabs
                .clone()
                .any(|k| cell_valid(&signs[k % 3], &signs[(k + 1) % 3], ni, i, j))
        };
        let uni = &sc.uni[kk % 3];
        let pl = &mut sc.planes[kk & 1];
        let x_used = |i: usize, j: usize| {
            (j.saturating_sub(1).max(wj[0])..=j.min(wj[1] - 1)).any(|jj| cell(i, jj))
        };
        let x_uni = |j: usize| uni[j] != 4;
        mark_edges(&mut pl.x, plane, plane, ni, nj, ni - 1, 1, x_uni, x_used);
        let y_used = |i: usize, j: usize| {
            (i.saturating_sub(1).max(wi[0])..=i.min(wi[1] - 1)).any(|ii| cell(ii, j))
        };
        let y_uni = |j: usize| uni[j] != 4 && uni[j] == uni[j + 1];
        mark_edges(&mut pl.y, plane, plane, ni, nj - 1, ni, ni, y_uni, y_used);
        self.clip_plane(pl);
    }

    /// In a block, unmarks a plane's x and y edges outside its window of cells (the halo's).
    #[inline]
    fn clip_plane(&self, pl: &mut PlaneIds) {
        if self.block.is_some() {
            let [wi, wj, _] = self.win;
            let wpr = self.n[0].div_ceil(64);
            clip(&mut pl.x, wpr, wj[0]..wj[1] + 1, wi[0]..wi[1]);
            clip(&mut pl.y, wpr, wj[0]..wj[1], wi[0]..wi[1] + 1);
        }
    }

    /// Marks the z edges of slab `k` that carry a vertex.
    pub(super) fn mark_z(&self, sc: &mut Scratch, k: usize) {
        let [ni, nj, _] = self.n;
        let all_valid = sc.valid[k % 3] && sc.valid[(k + 1) % 3];
        let [wi, wj, _] = self.win;
        let clip_z = |z: &mut EdgeIds| {
            if self.block.is_some() {
                clip(z, ni.div_ceil(64), wj[0]..wj[1] + 1, wi[0]..wi[1] + 1);
            }
        };
        if all_valid {
            let (a, b) = (&sc.above[k % 3], &sc.above[(k + 1) % 3]);
            mark_bits(&mut sc.z, a, b, ni.div_ceil(64), nj, ni, false);
            clip_z(&mut sc.z);
            return;
        }
        self.ensure_coded(sc, k);
        self.ensure_coded(sc, k + 1);
        let (lo, hi) = (&sc.signs[k % 3], &sc.signs[(k + 1) % 3]);
        let used = |i: usize, j: usize| {
            (j.saturating_sub(1).max(wj[0])..=j.min(wj[1] - 1)).any(|jj| {
                (i.saturating_sub(1).max(wi[0])..=i.min(wi[1] - 1))
                    .any(|ii| cell_valid(lo, hi, ni, ii, jj))
            })
        };
        let (ulo, uhi) = (&sc.uni[k % 3], &sc.uni[(k + 1) % 3]);
        let uniform = |j: usize| ulo[j] != 4 && ulo[j] == uhi[j];
        mark_edges(&mut sc.z, lo, hi, ni, nj, ni, 0, uniform, used);
        clip_z(&mut sc.z);
    }
}

#[cfg(test)]
mod tests {
    use super::{mark_bits, mark_edges, EdgeIds};
    use crate::isosurface::sample::pack_above;
    use rand_core::{Rng, SeedableRng};

    #[test]
    fn edges_marked_from_bits_equal_those_marked_from_codes() {
        // Valid planes of random signs (a few rows uniform), rows that end inside a word or
        // on a word's end: the x, y and z edges marked 64 at a time from the packed bits are
        // those marked from the codes 16 at a time.
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(3);
        let sizes: [(usize, usize); 7] = [
            (2, 2),
            (5, 3),
            (64, 4),
            (65, 7),
            (70, 5),
            (128, 3),
            (200, 6),
        ];
        for (ni, nj) in sizes {
            let wpr = ni.div_ceil(64);
            let plane = |rng: &mut rand_pcg::Pcg64Mcg| -> Vec<u8> {
                (0..ni * nj)
                    .map(|p| {
                        let uniform = (p / ni) % 3 == 1;
                        2 | if uniform {
                            1
                        } else {
                            (rng.next_u32() & 1) as u8
                        }
                    })
                    .collect()
            };
            let (a, b) = (plane(&mut rng), plane(&mut rng));
            let pack = |c: &[u8]| {
                let mut bits = vec![0; wpr * nj];
                for (row, out) in c.chunks(ni).zip(bits.chunks_mut(wpr)) {
                    pack_above(row, out);
                }
                bits
            };
            let (pa, pb) = (pack(&a), pack(&b));
            let marked = |f: &dyn Fn(&mut EdgeIds)| {
                let mut ids = EdgeIds::default();
                f(&mut ids);
                ids.bits
            };
            let no = |_: usize| false;
            let all = |_: usize, _: usize| true;
            let cases: [(&str, Vec<u64>, Vec<u64>); 3] = [
                (
                    "x",
                    marked(&|ids| mark_bits(ids, &pa, &pa, wpr, nj, ni - 1, true)),
                    marked(&|ids| mark_edges(ids, &a, &a, ni, nj, ni - 1, 1, no, all)),
                ),
                (
                    "y",
                    marked(&|ids| mark_bits(ids, &pa, &pa[wpr..], wpr, nj - 1, ni, false)),
                    marked(&|ids| mark_edges(ids, &a, &a, ni, nj - 1, ni, ni, no, all)),
                ),
                (
                    "z",
                    marked(&|ids| mark_bits(ids, &pa, &pb, wpr, nj, ni, false)),
                    marked(&|ids| mark_edges(ids, &a, &b, ni, nj, ni, 0, no, all)),
                ),
            ];
            for (what, from_bits, from_codes) in cases {
                let some = from_codes.iter().any(|&w| w != 0);
                assert!(some || ni < 64, "{what} {ni}x{nj}: no edges");
                assert_eq!(from_bits, from_codes, "{what} edges, {ni}x{nj}");
            }
        }
    }
}
