//! The per-band sample buffers and drawing into them: early depth rejection, the block and row
//! scans of triangles, and discs; compositing the samples into pixels is in `band/resolve.rs`.

use wide::{f32x4, u32x4};

use super::edges::{EdgeInt, EdgeRows, Plane};
use super::{max3, sample_xy, Disc, Tri, BAND, BLK, FULL, NS, SUB};

mod resolve;

#[derive(Clone, Copy, Debug, PartialEq)]
struct Frag {
    key: f32,
    color: [u8; 4],
    mask: u8,
    /// Band-local pixel index.
    pixel: u32,
}

/// The per-band sample buffers.
pub(super) struct Band {
    w: usize,
    rows: usize,
    y0: usize,
    /// Per pixel, the farthest of its samples' depths (early rejection).
    zmin: Vec<f32>,
    depth: Vec<f32>,
    /// Per sample, its straight RGBA8 colour as a native-endian `u32` (`to_ne_bytes` gives the
    /// channels back).
    color: Vec<u32>,
    heads: Vec<u32>,
    frags: Vec<Frag>,
    grouped: Vec<Frag>,
    /// Per row of the buffers (`BAND` rows), the pixel columns `[lo, hi)` that may have been
    /// written since they were last cleared; outside them every sample is bare (depth -∞).
    /// Most of a picture can be background: only these are cleared and resolved.
    span: Vec<[u32; 2]>,
}

/// An empty [`Band::span`].
const NO_SPAN: [u32; 2] = [u32::MAX, 0];

/// Per sample mask (bit `s` for sample `s`), its lanes: all ones where the bit is set.
const MASK_LANES: [[u32; NS]; 1 << NS] = {
    let mut t = [[0; NS]; 1 << NS];
    let mut m = 0;
    while m < 1 << NS {
        let mut s = 0;
        while s < NS {
            if (m >> s) & 1 != 0 {
                t[m][s] = u32::MAX;
            }
            s += 1;
        }
        m += 1;
    }
    t
};
/// Entries of `Band::zmin` past the band's pixels, so that [`BLK`] can be read from any pixel.
const ZPAD: usize = BLK - 1;

thread_local! {
    /// Each worker thread reuses one set of band buffers across bands and pictures.
    pub(super) static BAND_BUF: std::cell::RefCell<Band> = const { std::cell::RefCell::new(Band::EMPTY) };
}

impl Band {
    /// No buffers yet ([`Band::reset`] sizes them).
    const EMPTY: Band = Band {
        w: 0,
        rows: 0,
        y0: 0,
        zmin: Vec::new(),
        depth: Vec::new(),
        color: Vec::new(),
        heads: Vec::new(),
        frags: Vec::new(),
        grouped: Vec::new(),
        span: Vec::new(),
    };

    /// Resets `self` (reusing its buffers) for `rows` rows starting at `y0`.
    pub(super) fn reset(&mut self, w: usize, rows: usize, y0: usize) {
        debug_assert!(rows <= BAND);
        if self.w == w && self.span.len() == BAND {
            // The same layout: clear what the last band wrote.
            for (r, s) in self.span.iter_mut().enumerate() {
                let (lo, hi) = (s[0] as usize, s[1] as usize);
                if lo < hi {
                    let p = r * w;
                    self.depth[(p + lo) * NS..(p + hi) * NS].fill(f32::NEG_INFINITY);
                    self.zmin[p + lo..p + hi].fill(f32::NEG_INFINITY);
                }
                *s = NO_SPAN;
            }
        } else {
            // Room for a whole band, cleared.
            let n = w * BAND * NS;
            self.depth.clear();
            self.depth.resize(n, f32::NEG_INFINITY);
            self.zmin.clear();
            self.zmin.resize(w * BAND + ZPAD, f32::NEG_INFINITY);
            // Colours need no clearing: a sample's colour is read only where its depth is set.
            self.color.resize(n, 0);
            self.span.clear();
            self.span.resize(BAND, NO_SPAN);
        }
        self.w = w;
        self.rows = rows;
        self.y0 = y0;
        self.heads.clear();
        self.frags.clear();
    }

    /// Marks the pixels `[px0, px1] × [py0, py1]` (within the band) as possibly written.
    #[inline(always)]
    fn touch(&mut self, px0: usize, px1: usize, py0: usize, py1: usize) {
        for s in &mut self.span[py0 - self.y0..=py1 - self.y0] {
            s[0] = s[0].min(px0 as u32);
            s[1] = s[1].max(px1 as u32 + 1);
        }
    }

    /// Stores an opaque sample mask or a translucent fragment at pixel `p` (band-local).
    #[inline(always)]
    fn put(&mut self, p: usize, mask: u8, keys: &[f32; NS], kc: f32, color: [u8; 4], opaque: bool) {
        let base = p * NS;
        if opaque {
            // The four samples at once, branch-free (which are covered and nearer is
            // unpredictable): a sample takes the key and colour where its lane of the mask is
            // set and its key is nearer.
            let d = &mut self.depth[base..base + NS];
            let c = &mut self.color[base..base + NS];
            let (dv, kv) = (f32x4::new([d[0], d[1], d[2], d[3]]), f32x4::new(*keys));
            let take =
                bytemuck::cast::<_, f32x4>(MASK_LANES[(mask & FULL) as usize]) & kv.simd_gt(dv);
            let nd = take.select(kv, dv).to_array();
            d.copy_from_slice(&nd);
            let tb: u32x4 = bytemuck::cast(take);
            let cv = u32x4::new([c[0], c[1], c[2], c[3]]);
            let nc = (tb & u32x4::splat(u32::from_ne_bytes(color))) | (!tb & cv);
            c.copy_from_slice(&nc.to_array());
            // The farthest sample (depths are never NaN: a NaN key is never nearer).
            let near = |a: f32, b: f32| if a < b { a } else { b };
            self.zmin[p] = near(near(nd[0], nd[1]), near(nd[2], nd[3]));
        } else {
            // The covered samples where the fragment is nearer than the opaque sample.
            let d = &self.depth[base..base + NS];
            let nearer = f32x4::new(*keys).simd_gt(f32x4::new([d[0], d[1], d[2], d[3]]));
            let m = nearer.to_bitmask() as u8 & mask;
            if m != 0 {
                if self.frags.is_empty() {
                    // The band's first fragment: per pixel counts from zero (see `resolve`).
                    self.heads.clear();
                    self.heads.resize(self.w * self.rows + 1, 0);
                }
                self.heads[p + 1] += 1;
                self.frags.push(Frag {
                    key: kc,
                    color,
                    mask: m,
                    pixel: p as u32,
                });
            }
        }
    }

    /// Whether a primitive whose nearest depth key is `kmax` may be visible in the pixels
    /// `px0..=px1` × `py0..=py1` (clipped to the band): some pixel's farthest sample is not
    /// nearer. Four pixels per compare (`zmin` has [`ZPAD`] entries past the band).
    #[inline(always)]
    fn may_show(&self, px0: i32, px1: i32, py0: i32, py1: i32, kmax: f32) -> bool {
        let k = f32x4::splat(kmax);
        let (c0, c1) = (px0 as usize, px1 as usize + 1);
        // The lanes of the last four pixels of a row that lie in the box.
        let last = (1u32 << ((c1 - c0 - 1) % 4 + 1)) - 1;
        let rows = py0 as usize - self.y0..py1 as usize + 1 - self.y0;
        if c1 - c0 <= 4 {
            // One group of four per row (the common case): one slice per row.
            for r in rows {
                let z = &self.zmin[r * self.w + c0..][..4];
                if k.simd_ge(f32x4::new([z[0], z[1], z[2], z[3]])).to_bitmask() & last != 0 {
                    return true;
                }
            }
            return false;
        }
        // (a half-open range: `..=` costs a check per step in this loop)
        #[allow(clippy::range_plus_one)]
        for py in py0 as usize..py1 as usize + 1 {
            let row = (py - self.y0) * self.w;
            let mut i = c0;
            loop {
                let z: [f32; 4] = self.zmin[row + i..row + i + 4].try_into().unwrap();
                let hit = k.simd_ge(f32x4::new(z)).to_bitmask();
                i += 4;
                if i >= c1 {
                    if hit & last != 0 {
                        return true;
                    }
                    break;
                }
                if hit != 0 {
                    return true;
                }
            }
        }
        false
    }

    /// Draws triangle `t` (`OPAQUE`: into the sample buffers; else as fragments). Early
    /// rejection first, inline (most triangles of a deep scene end here): the pixels whose
    /// samples (at 1/8..7/8 of a pixel) the box can contain are all covered by nearer samples.
    /// The others are drawn by [`Band::draw`].
    #[inline(always)]
    pub(super) fn tri<const OPAQUE: bool>(&mut self, t: &Tri) {
        let [px0, px1, py0, py1] = t.bx.map(i32::from);
        let py0 = py0.max(self.y0 as i32);
        let py1 = py1.min((self.y0 + self.rows) as i32 - 1);
        if px0 > px1 || py0 > py1 {
            return;
        }
        let kmax = max3(t.k);
        let (nx, ny) = ((px1 - px0 + 1) as usize, (py1 - py0 + 1) as usize);
        if nx <= BLK && ny <= BLK {
            // Small boxes (most of a fine mesh's): which pixels may show it, all at once.
            let vis = self.visible_block(px0, py0, nx, ny, kmax);
            if vis != 0 {
                self.draw::<OPAQUE, true>(t, [px0, px1, py0, py1], kmax, vis);
            }
            return;
        }
        if nx * ny <= 64 && !self.may_show(px0, px1, py0, py1, kmax) {
            return;
        }
        self.draw::<OPAQUE, false>(t, [px0, px1, py0, py1], kmax, 0);
    }

    /// The pixels of the box of `nx` × `ny` (at most [`BLK`] each) pixels from `(px0, py0)`
    /// whose farthest sample is not nearer than `kmax`, as bits `8 j + i` for pixel `(i, j)`
    /// of the box. Eight pixels of a row per two compares, one branch per row (`zmin` has
    /// [`ZPAD`] entries past the band).
    #[inline(always)]
    fn visible_block(&self, px0: i32, py0: i32, nx: usize, ny: usize, kmax: f32) -> u64 {
        let k = f32x4::splat(kmax);
        let cols = (1u64 << nx) - 1;
        let base = (py0 as usize - self.y0) * self.w + px0 as usize;
        let mut vis = 0u64;
        for j in 0..ny {
            let z = &self.zmin[base + j * self.w..][..BLK];
            let lo = k.simd_ge(f32x4::new([z[0], z[1], z[2], z[3]])).to_bitmask();
            let hi = k.simd_ge(f32x4::new([z[4], z[5], z[6], z[7]])).to_bitmask();
            vis |= (u64::from(lo | hi << 4) & cols) << (BLK * j);
        }
        vis
    }

    /// Draws `t` over the pixels `[px0, px1] × [py0, py1]` of its box within the band; `kmax`
    /// is its nearest depth key.
    ///
    /// `BLOCK`: the box is at most [`BLK`] × [`BLK`] pixels and `vis` has its pixels that may
    /// show the triangle ([`Band::visible_block`]).
    #[inline(never)]
    fn draw<const OPAQUE: bool, const BLOCK: bool>(
        &mut self,
        t: &Tri,
        bx: [i32; 4],
        kmax: f32,
        vis: u64,
    ) {
        let opaque = OPAQUE;
        let [px0, px1, py0, py1] = bx;
        let (mut x, mut y, mut k) = (t.x.map(i64::from), t.y.map(i64::from), t.k.map(f64::from));
        let area = (x[1] - x[0]) * (y[2] - y[0]) - (y[1] - y[0]) * (x[2] - x[0]);
        if area == 0 {
            return;
        }
        if area < 0 {
            x.swap(1, 2);
            y.swap(1, 2);
            k.swap(1, 2);
        }
        let (xmin, xmax) = (*x.iter().min().unwrap(), *x.iter().max().unwrap());
        let (ymin, ymax) = (*y.iter().min().unwrap(), *y.iter().max().unwrap());
        // (the pixel box found above: `>>` is the floor division by SUB)
        let (px0, px1, py0, py1) = (
            i64::from(px0),
            i64::from(px1),
            i64::from(py0),
            i64::from(py1),
        );
        self.touch(px0 as usize, px1 as usize, py0 as usize, py1 as usize);
        // Edge functions relative to the origin O of the clipped box, E(p) = A (p.x - O.x) +
        // B (p.y - O.y) + C, positive inside; the top-left rule is folded into C.
        let (ox, oy) = (px0 * SUB, py0 * SUB);
        let mut ea = [0i64; 3];
        let mut eb = [0i64; 3];
        let mut ec = [0i64; 3];
        for e in 0..3 {
            let (i, j) = (e, (e + 1) % 3);
            let (dx, dy) = (x[j] - x[i], y[j] - y[i]);
            // (branch-free: an edge's orientation is unpredictable)
            let not_top_left = i64::from(!((dy > 0) | ((dy == 0) & (dx < 0))));
            ea[e] = -dy;
            eb[e] = dx;
            ec[e] = -dy * (ox - x[i]) + dx * (oy - y[i]) - not_top_left;
        }
        // Depth plane in pixel units relative to O (made only where a pixel is stored).
        let plane = || {
            let fx = |v: i64| v as f64 / SUB as f64;
            let (x1, y1, x2, y2) = (
                fx(x[1] - x[0]),
                fx(y[1] - y[0]),
                fx(x[2] - x[0]),
                fx(y[2] - y[0]),
            );
            let inv_det = 1.0 / (x1 * y2 - x2 * y1);
            let (k1, k2) = (k[1] - k[0], k[2] - k[0]);
            let kx = (k1 * y2 - k2 * y1) * inv_det;
            let ky = (k2 * x1 - k1 * x2) * inv_det;
            let k_o = k[0] + kx * fx(ox - x[0]) + ky * fx(oy - y[0]);
            Plane {
                k_o: k_o as f32,
                kx: kx as f32,
                ky: ky as f32,
                kmax,
            }
        };
        let span = (xmax - xmin).max(ymax - ymin);
        let (nx, ny) = ((px1 - px0 + 1) as usize, (py1 - py0 + 1) as usize);
        let row0 = (py0 as usize - self.y0) * self.w + px0 as usize;
        let color = t.color.to_ne_bytes();
        if span < 63 * SUB {
            // Small triangles (< 63 px): exact in i32, branch-free sample tests.
            let e32 = |v: [i64; 3]| v.map(|q| q as i32);
            if BLOCK {
                self.scan_block(
                    e32(ea),
                    e32(eb),
                    e32(ec),
                    plane,
                    ny,
                    row0,
                    color,
                    opaque,
                    vis,
                );
                return;
            }
            self.scan_small(
                e32(ea),
                e32(eb),
                e32(ec),
                plane(),
                nx,
                ny,
                row0,
                color,
                opaque,
            );
        } else {
            self.scan::<i64>(ea, eb, ec, plane(), nx, ny, row0, color, opaque);
        }
    }

    /// The scan of small triangles: the 4 samples × 3 edges of a pixel as three `i32x4` rows
    /// advanced by one add each per pixel, the coverage mask from their sign bits (one
    /// `movmskps` on x86); a first pass over a pixel row finds the covered pixels whose samples
    /// may be visible, a second stores them.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn scan_small(
        &mut self,
        ea: [i32; 3],
        eb: [i32; 3],
        ec: [i32; 3],
        plane: Plane,
        nx: usize,
        ny: usize,
        row0: usize,
        color: [u8; 4],
        opaque: bool,
    ) {
        let mut edges = EdgeRows::new(ea, eb, ec);
        let koff = plane.sample_offsets();
        // The row's sample masks (`nx` <= 64: the triangle spans less than 63 px).
        let mut masks = [0u8; 64];
        for j in 0..ny {
            let row = row0 + j * self.w;
            let mut e = edges.next_row();
            let mut hits = 0u64;
            for (i, mi) in masks[..nx].iter_mut().enumerate() {
                let m = edges.mask(&mut e);
                *mi = m;
                hits |= u64::from(m != 0) << i;
            }
            let krow = plane.row_key(j);
            while hits != 0 {
                let i = hits.trailing_zeros() as usize;
                hits &= hits - 1;
                // Covered, but hidden: the triangle's nearest key is nearer than none of the
                // pixel's samples.
                if plane.kmax < self.zmin[row + i] {
                    continue;
                }
                let (keys, kc) = plane.pixel_keys(&koff, krow, i);
                self.put(row + i, masks[i], &keys, kc, color, opaque);
            }
        }
    }

    /// The scan of a box of at most [`BLK`] × [`BLK`] pixels: the sample masks of its rows as
    /// in [`Band::scan_small`], then one pass over the covered pixels of `vis` (bits as
    /// [`Band::visible_block`]'s), so a small triangle costs one data-dependent loop, not one
    /// per row. The depth plane is made (`plane()`) only when some pixel is stored.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn scan_block(
        &mut self,
        ea: [i32; 3],
        eb: [i32; 3],
        ec: [i32; 3],
        plane: impl FnOnce() -> Plane,
        ny: usize,
        row0: usize,
        color: [u8; 4],
        opaque: bool,
        vis: u64,
    ) {
        let mut edges = EdgeRows::new(ea, eb, ec);
        // Row `j`'s masks at `BLK * j..`; the rest stay 0 (not covered).
        let mut masks = [0u8; BLK * BLK];
        let mut cover = 0u64;
        for j in 0..ny {
            let mut e = edges.next_row();
            let row = &mut masks[BLK * j..BLK * (j + 1)];
            // (all BLK columns: a loop of fixed length has no mispredicted exit; `vis` has
            // no bits past the box)
            for mi in row.iter_mut() {
                *mi = edges.mask(&mut e);
            }
            // The row's covered pixels as bits: a byte's high bit is set by adding 0x7f to a
            // nonzero mask (masks are below 16: no carries), and the multiply gathers the
            // eight high bits, byte i's as bit i, into the top byte.
            let g = u64::from_le_bytes((&*row).try_into().unwrap());
            let nz = (g + 0x7f7f_7f7f_7f7f_7f7f) & 0x8080_8080_8080_8080;
            cover |= ((nz >> 7).wrapping_mul(0x0102_0408_1020_4080) >> 56) << (BLK * j);
        }
        let mut hits = cover & vis;
        if hits == 0 {
            return;
        }
        let plane = plane();
        let koff = plane.sample_offsets();
        while hits != 0 {
            let b = hits.trailing_zeros() as usize;
            hits &= hits - 1;
            let (j, i) = (b / BLK, b % BLK);
            let (keys, kc) = plane.pixel_keys(&koff, plane.row_key(j), i);
            self.put(row0 + j * self.w + i, masks[b], &keys, kc, color, opaque);
        }
    }

    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn scan<T: EdgeInt>(
        &mut self,
        ea: [T; 3],
        eb: [T; 3],
        ec: [T; 3],
        plane: Plane,
        nx: usize,
        ny: usize,
        row0: usize,
        color: [u8; 4],
        opaque: bool,
    ) {
        let mut off = [[T::ZERO; NS]; 3];
        let mut omin = [T::MAX; 3];
        let mut omax = [T::MIN; 3];
        for e in 0..3 {
            for s in 0..NS {
                let (sx, sy) = sample_xy(s);
                let o = ea[e] * T::from_i64(sx) + eb[e] * T::from_i64(sy);
                off[e][s] = o;
                if o < omin[e] {
                    omin[e] = o;
                }
                if o > omax[e] {
                    omax[e] = o;
                }
            }
        }
        let koff = plane.sample_offsets();
        let sub = T::from_i64(SUB);
        let step = [ea[0] * sub, ea[1] * sub, ea[2] * sub];
        let mut rowe = ec;
        for j in 0..ny {
            let mut e = rowe;
            let row = row0 + j * self.w;
            let krow = plane.row_key(j);
            for i in 0..nx {
                let cur = e;
                e[0] = e[0] + step[0];
                e[1] = e[1] + step[1];
                e[2] = e[2] + step[2];
                if cur[0] + omax[0] < T::ZERO
                    || cur[1] + omax[1] < T::ZERO
                    || cur[2] + omax[2] < T::ZERO
                    || plane.kmax < self.zmin[row + i]
                {
                    continue;
                }
                let mask = if cur[0] + omin[0] >= T::ZERO
                    && cur[1] + omin[1] >= T::ZERO
                    && cur[2] + omin[2] >= T::ZERO
                {
                    FULL
                } else {
                    let mut m = 0u8;
                    for s in 0..NS {
                        let inside = (cur[0] + off[0][s] >= T::ZERO)
                            & (cur[1] + off[1][s] >= T::ZERO)
                            & (cur[2] + off[2][s] >= T::ZERO);
                        m |= u8::from(inside) << s;
                    }
                    if m == 0 {
                        continue;
                    }
                    m
                };
                let (keys, kc) = plane.pixel_keys(&koff, krow, i);
                self.put(row + i, mask, &keys, kc, color, opaque);
            }
            rowe[0] = rowe[0] + eb[0] * sub;
            rowe[1] = rowe[1] + eb[1] * sub;
            rowe[2] = rowe[2] + eb[2] * sub;
        }
    }

    pub(super) fn disc(&mut self, d: &Disc, opaque: bool) {
        let px0 = ((d.cx - d.r).floor() as i64).max(0);
        let px1 = ((d.cx + d.r).floor() as i64).min(self.w as i64 - 1);
        let py0 = ((d.cy - d.r).floor() as i64).max(self.y0 as i64);
        let py1 = ((d.cy + d.r).floor() as i64).min((self.y0 + self.rows) as i64 - 1);
        if px0 > px1 || py0 > py1 {
            return;
        }
        self.touch(px0 as usize, px1 as usize, py0 as usize, py1 as usize);
        let r2 = d.r * d.r;
        let keys = [d.k; NS];
        for py in py0..=py1 {
            let row = (py as usize - self.y0) * self.w;
            for pxl in px0..=px1 {
                if d.k < self.zmin[row + pxl as usize] {
                    continue;
                }
                let mut m = 0u8;
                for s in 0..NS {
                    let (sx, sy) = sample_xy(s);
                    let dx = pxl as f32 + sx as f32 / SUB as f32 - d.cx;
                    let dy = py as f32 + sy as f32 / SUB as f32 - d.cy;
                    m |= u8::from(dx * dx + dy * dy <= r2) << s;
                }
                if m != 0 {
                    self.put(row + pxl as usize, m, &keys, d.k, d.color, opaque);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::raster::pixel_box;

    /// The block scan of small boxes ([`Band::visible_block`], then [`Band::scan_block`])
    /// stores what the row scan stores: random triangles of boxes up to 9 × 9 pixels (most
    /// within [`BLK`]), opaque and translucent, at random depths, some crossing the picture's
    /// edges, drawn into one band through [`Band::tri`] and into another by the row scan alone.
    #[test]
    fn block_scan_matches_row_scan() {
        let (w, rows) = (37usize, BAND);
        let mut s = 0x9E37_79B9_7F4A_7C15u64;
        let mut rnd = move |n: u64| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s % n) as i32
        };
        let (mut a, mut b) = (Band::EMPTY, Band::EMPTY);
        a.reset(w, rows, 0);
        b.reset(w, rows, 0);
        let (mut n_block, mut n_drawn) = (0, 0);
        for i in 0..4000 {
            let (cx, cy) = (
                rnd((w as u64 + 8) * 256) - 4 * 256,
                rnd((rows as u64 + 8) * 256) - 4 * 256,
            );
            let size = 1 + rnd(9 * 256) as u64;
            let x = [0, 1, 2].map(|_| cx + rnd(size));
            let y = [0, 1, 2].map(|_| cy + rnd(size));
            // (few depths: many ties, and many flat triangles)
            let k = [0, 1, 2].map(|_| rnd(8) as f32 / 8.0);
            let opaque = i % 4 != 0;
            let alpha = if opaque { 255 } else { 128 };
            let color = u32::from_ne_bytes([rnd(256) as u8, 7, 9, alpha]);
            let mut t = Tri {
                x,
                y,
                k,
                color,
                bx: [0; 4],
            };
            let Some(bx) = pixel_box(&t, w as i32, rows as i32) else {
                continue;
            };
            t.bx = bx.map(|v| v as i16);
            let (nx, ny) = (bx[1] - bx[0] + 1, bx[3] - bx[2] + 1);
            n_block += usize::from(nx as usize <= BLK && ny as usize <= BLK);
            let kmax = max3(t.k);
            let before = b.frags.len() + b.depth.iter().filter(|d| d.is_finite()).count();
            if opaque {
                a.tri::<true>(&t);
                b.draw::<true, false>(&t, bx, kmax, 0);
            } else {
                a.tri::<false>(&t);
                b.draw::<false, false>(&t, bx, kmax, 0);
            }
            n_drawn += usize::from(
                b.frags.len() + b.depth.iter().filter(|d| d.is_finite()).count() > before,
            );
        }
        assert!(n_block > 2000 && n_drawn > 500, "{n_block} {n_drawn}");
        assert_eq!(
            a.depth.iter().map(|d| d.to_bits()).collect::<Vec<_>>(),
            b.depth.iter().map(|d| d.to_bits()).collect::<Vec<_>>()
        );
        assert_eq!(a.color, b.color);
        assert_eq!(a.zmin, b.zmin);
        assert_eq!(a.frags, b.frags);
        assert_eq!(a.heads, b.heads);
        assert_eq!(a.span, b.span);
        assert!(!a.frags.is_empty());
    }
}
