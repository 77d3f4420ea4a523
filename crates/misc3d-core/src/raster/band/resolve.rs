//! Compositing a band's samples into straight RGBA8 pixels: opaque samples averaged, translucent
//! fragments sorted by depth and composited back to front per sample, over the background or
//! an underlay.

use wide::{f32x4, u32x4};

use super::{Band, MASK_LANES};
use crate::raster::{FULL, NS};

impl Band {
    /// The columns `[lo, hi)` of band row `r` that may hold samples or fragments.
    #[inline(always)]
    fn columns(&self, r: usize) -> (usize, usize) {
        let [lo, hi] = self.span[r];
        let lo = (lo as usize).min(self.w);
        (lo, (hi as usize).clamp(lo, self.w))
    }

    /// Composites the samples into straight RGBA8 pixels (`out`: zeroed on entry).
    pub(in crate::raster) fn resolve(&mut self, out: &mut [u8], bg: [u8; 4], under: Option<&[u8]>) {
        // Fragments grouped by pixel, in drawing order (a counting sort): `heads[p]..heads[p+1]`.
        let npx = self.w * self.rows;
        let mut grouped = std::mem::take(&mut self.grouped);
        grouped.clear();
        if !self.frags.is_empty() {
            // (`heads[p + 1]` counted pixel p's fragments as they were made)
            for p in 0..npx {
                self.heads[p + 1] += self.heads[p];
            }
            grouped.resize(self.frags.len(), self.frags[0]);
            let mut fill: Vec<u32> = self.heads[..npx].to_vec();
            for f in &self.frags {
                let slot = &mut fill[f.pixel as usize];
                grouped[*slot as usize] = *f;
                *slot += 1;
            }
        }
        let mut order: Vec<u64> = Vec::new();
        if self.frags.is_empty() && under.is_none() {
            // Opaque samples only, over the background: row by row, the background outside
            // the columns written.
            let inf = f32x4::splat(f32::NEG_INFINITY);
            let w = self.w;
            for (r, row) in out[..npx * 4].chunks_exact_mut(w * 4).enumerate() {
                let (lo, hi) = self.columns(r);
                fill_outside(row, None, lo, hi, bg);
                self.resolve_opaque_run(r * w + lo, &mut row[lo * 4..hi * 4], bg, inf);
            }
            self.grouped = grouped;
            return;
        }
        let w = self.w;
        for r in 0..self.rows {
            let (lo, hi) = self.columns(r);
            let row = r * w;
            let bytes = row * 4..(row + w) * 4;
            fill_outside(
                &mut out[bytes.clone()],
                under.map(|u| &u[bytes]),
                lo,
                hi,
                bg,
            );
            for p in row + lo..row + hi {
                let base_bg = match under {
                    Some(u) => [u[p * 4], u[p * 4 + 1], u[p * 4 + 2], u[p * 4 + 3]],
                    None => bg,
                };
                if self.frags.is_empty() || self.heads[p] == self.heads[p + 1] {
                    self.resolve_opaque(p, &mut out[p * 4..p * 4 + 4], base_bg);
                    continue;
                }
                let samples = &self.depth[p * NS..(p + 1) * NS];
                let colors = &self.color[p * NS..(p + 1) * NS];
                let colors: [[u8; 4]; NS] = std::array::from_fn(|s| colors[s].to_ne_bytes());
                let bgp = premul(base_bg);
                let mut acc = f32x4::splat(0.0);
                let frs = &grouped[self.heads[p] as usize..self.heads[p + 1] as usize];
                // Far to near, ties in drawing order: the fragments' depth keys in total order
                // (`f32::total_cmp`'s) above their positions, sorted as integers.
                order.clear();
                let mut all_full = true;
                for (x, f) in frs.iter().enumerate() {
                    all_full &= f.mask == FULL;
                    let b = f.key.to_bits() as i32;
                    let key = (b ^ (((b >> 31) as u32) >> 1) as i32) as u32 ^ 0x8000_0000;
                    order.push(u64::from(key) << 32 | x as u64);
                }
                if order.len() > 1 {
                    order.sort_unstable();
                }
                // Each fragment's premultiplied colour, what it keeps of the colour behind (one
                // minus its alpha) and its sample mask.
                let list = order.iter().map(|&o| {
                    let f = &frs[o as u32 as usize];
                    let fc = premul(f.color);
                    (fc, f32x4::splat(1.0 - fc.to_array()[3]), f.mask)
                });
                let base = |s: usize| {
                    if samples[s] == f32::NEG_INFINITY {
                        bgp
                    } else {
                        premul(colors[s])
                    }
                };
                let uniform = all_full
                    && (1..NS).all(|s| samples[s].is_finite() == samples[0].is_finite())
                    && (samples[0] == f32::NEG_INFINITY || colors.iter().all(|c| *c == colors[0]));
                if uniform {
                    // Every fragment covers every sample over one base colour: composite once.
                    let mut c = base(0);
                    for (fc, t, _) in list {
                        c = fc + c * t;
                    }
                    acc = c * f32x4::splat(NS as f32);
                } else {
                    // All samples at once, a sample's four channels in the lanes of a vector,
                    // branch-free: a sample the fragment misses keeps its colour.
                    let mut cs = [base(0), base(1), base(2), base(3)];
                    for (fc, t, m) in list {
                        for (c, &on) in cs.iter_mut().zip(&MASK_LANES[m as usize]) {
                            let sel: f32x4 = bytemuck::cast(u32x4::splat(on));
                            *c = sel.select(fc + *c * t, *c);
                        }
                    }
                    for c in cs {
                        acc += c;
                    }
                }
                store_premul(&mut out[p * 4..p * 4 + 4], acc.to_array());
            }
        }
        self.grouped = grouped;
    }

    /// [`Band::resolve_opaque`] of the pixels `p0..p0 + out.len() / 4` (within a row): four
    /// pixels at a time where all their samples are covered (most of a surface), else one at a
    /// time.
    #[inline(always)]
    fn resolve_opaque_run(&self, p0: usize, out: &mut [u8], bg: [u8; 4], inf: f32x4) {
        let n = out.len() / 4;
        let (quads, tail) = out.split_at_mut(n / 4 * 16);
        for (q, px4) in quads.chunks_exact_mut(16).enumerate() {
            let p = p0 + 4 * q;
            let z = &self.zmin[p..p + 4];
            let bare = f32x4::new([z[0], z[1], z[2], z[3]]).simd_eq(inf);
            if bare.all()
                && self.depth[p * NS..(p + 4) * NS]
                    .iter()
                    .all(|d| *d == f32::NEG_INFINITY)
            {
                // No sample covered: the background.
                fill_background(px4, bg);
            } else if bare.any() {
                for (i, px) in px4.chunks_exact_mut(4).enumerate() {
                    self.resolve_opaque(p + i, px, bg);
                }
            } else {
                let c = &self.color[p * NS..(p + 4) * NS];
                px4.copy_from_slice(bytemuck::cast_slice(&mean4x4(c).to_array()));
            }
        }
        let p = p0 + n / 4 * 4;
        for (i, px) in tail.chunks_exact_mut(4).enumerate() {
            self.resolve_opaque(p + i, px, bg);
        }
    }

    /// A pixel without fragments over the background `bg`: the common cases (all four samples
    /// covered, none covered) first.
    #[inline(always)]
    fn resolve_opaque(&self, p: usize, px: &mut [u8], bg: [u8; 4]) {
        let c = &self.color[p * NS..(p + 1) * NS];
        if self.zmin[p] != f32::NEG_INFINITY {
            // Four opaque samples hide the background: their integer mean, branch-free (one
            // colour gives itself).
            px.copy_from_slice(&mean4(c).to_ne_bytes());
            return;
        } else if self.depth[p * NS..(p + 1) * NS] == [f32::NEG_INFINITY; NS] {
            px.copy_from_slice(&bg);
            return;
        }
        self.resolve_mixed(p, px, bg);
    }

    /// [`Band::resolve_opaque`]'s other pixels: some samples uncovered, some covered.
    #[inline(never)]
    fn resolve_mixed(&self, p: usize, px: &mut [u8], bg: [u8; 4]) {
        let samples = &self.depth[p * NS..(p + 1) * NS];
        let colors = &self.color[p * NS..(p + 1) * NS];
        let colors: [[u8; 4]; NS] = std::array::from_fn(|s| colors[s].to_ne_bytes());
        let covered = samples.iter().filter(|d| **d != f32::NEG_INFINITY).count();
        debug_assert!(
            covered < NS,
            "fully covered pixels resolve in resolve_opaque"
        );
        if bg[3] == 0 {
            // Opaque samples over a transparent background: integer average.
            let mut sum = [0u32; 3];
            for s in 0..NS {
                if samples[s] != f32::NEG_INFINITY {
                    for d in 0..3 {
                        sum[d] += u32::from(colors[s][d]);
                    }
                }
            }
            let n = covered as u32;
            for d in 0..3 {
                px[d] = ((sum[d] + n / 2) / n) as u8;
            }
            px[3] = ((255 * n + NS as u32 / 2) / NS as u32) as u8;
            return;
        }
        let bgp = premul(bg);
        let mut acc = f32x4::splat(0.0);
        for s in 0..NS {
            acc += if samples[s] == f32::NEG_INFINITY {
                bgp
            } else {
                premul(colors[s])
            };
        }
        store_premul(px, acc.to_array());
    }
}

/// Fills the zeroed RGBA8 row `row` outside its columns `lo..hi` with the underlay's row
/// `under`, else with `bg`.
#[inline]
fn fill_outside(row: &mut [u8], under: Option<&[u8]>, lo: usize, hi: usize, bg: [u8; 4]) {
    for bytes in [0..lo * 4, hi * 4..row.len()] {
        match under {
            Some(u) => row[bytes.clone()].copy_from_slice(&u[bytes]),
            None => fill_background(&mut row[bytes], bg),
        }
    }
}

/// Fills the zeroed RGBA8 pixels `px` with `bg` (nothing to do for transparent black, the
/// default background).
#[inline]
fn fill_background(px: &mut [u8], bg: [u8; 4]) {
    if bg != [0; 4] {
        px.chunks_exact_mut(4).for_each(|c| c.copy_from_slice(&bg));
    }
}

/// The rounded mean `(sum + 2) / 4` in each channel of four RGBA8 colours `s` (native-endian
/// `u32`s, or the lanes of `u32x4`s: four pixels at once): two channels at a time in the 16-bit
/// halves of each 32-bit value (a sum is at most 1022). `even` and `round` are
/// `0x00FF_00FF` and `0x0002_0002` (splatted for vectors).
#[inline(always)]
fn mean_of<T>(s: [T; 4], even: T, round: T) -> T
where
    T: Copy
        + std::ops::Add<Output = T>
        + std::ops::BitAnd<Output = T>
        + std::ops::BitOr<Output = T>
        + std::ops::Shl<u32, Output = T>
        + std::ops::Shr<u32, Output = T>,
{
    let lo = |x: T| x & even;
    let hi = |x: T| (x >> 8) & even;
    let e = lo(s[0]) + lo(s[1]) + lo(s[2]) + lo(s[3]) + round;
    let o = hi(s[0]) + hi(s[1]) + hi(s[2]) + hi(s[3]) + round;
    ((e >> 2) & even) | (((o >> 2) & even) << 8)
}

/// [`mean_of`] the four samples' colours of a pixel (`c`: four native-endian `u32`s).
#[inline(always)]
fn mean4(c: &[u32]) -> u32 {
    mean_of([c[0], c[1], c[2], c[3]], 0x00FF_00FF, 0x0002_0002)
}

/// [`mean4`] of four pixels at once (`c`: 16 colours, four per pixel): lane `i` is pixel `i`'s.
#[inline(always)]
fn mean4x4(c: &[u32]) -> u32x4 {
    let px = |i: usize| u32x4::new([c[4 * i], c[4 * i + 1], c[4 * i + 2], c[4 * i + 3]]);
    // After the transpose, vector `s` holds sample `s` of the four pixels.
    let s = u32x4::transpose([px(0), px(1), px(2), px(3)]);
    mean_of(s, u32x4::splat(0x00FF_00FF), u32x4::splat(0x0002_0002))
}

/// Straight RGBA8 as premultiplied floats in [0, 1].
#[inline]
fn premul(c: [u8; 4]) -> f32x4 {
    let inv = 1.0 / 255.0;
    let a = f32::from(c[3]) * inv;
    // The colour lanes are `(c * inv) * a`, the alpha lane `a * 1`.
    f32x4::new(c.map(f32::from)) * f32x4::splat(inv) * f32x4::new([a, a, a, 1.0])
}

/// Writes the mean of `NS` premultiplied sample colours (their sum `acc`) as straight RGBA8.
#[inline]
fn store_premul(px: &mut [u8], acc: [f32; 4]) {
    let a = acc[3] / NS as f32;
    if a <= 0.0 {
        px.copy_from_slice(&[0, 0, 0, 0]);
    } else {
        for d in 0..3 {
            px[d] = ((acc[d] / NS as f32 / a).clamp(0.0, 1.0) * 255.0 + 0.5) as u8;
        }
        px[3] = (a.clamp(0.0, 1.0) * 255.0 + 0.5) as u8;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_of_four_colours_is_the_rounded_mean_per_channel() {
        // Every channel value against every other in two samples, the rest fixed, plus the
        // extremes.
        let mut cases = vec![
            [[255u8; 4]; 4],
            [[0; 4]; 4],
            [[1, 2, 3, 255], [2, 3, 4, 255], [255; 4], [0; 4]],
        ];
        for a in (0..=255u8).step_by(3) {
            for b in (0..=255u8).step_by(5) {
                cases.push([
                    [a, b, a, 255],
                    [b, a, 255, 255],
                    [7, 250, b, 255],
                    [a, 0, b, 255],
                ]);
            }
        }
        for c in &cases {
            let words: Vec<u32> = c.iter().map(|x| u32::from_ne_bytes(*x)).collect();
            let want: [u8; 4] = std::array::from_fn(|d| {
                ((c.iter().map(|x| u32::from(x[d])).sum::<u32>() + 2) / 4) as u8
            });
            assert_eq!(mean4(&words).to_ne_bytes(), want, "{c:?}");
        }
        // Four pixels at once: each lane is its pixel's mean.
        for w in cases.windows(4).step_by(7) {
            let words: Vec<u32> = w.iter().flatten().map(|x| u32::from_ne_bytes(*x)).collect();
            let lanes = mean4x4(&words).to_array();
            for (i, px) in words.chunks_exact(4).enumerate() {
                assert_eq!(lanes[i], mean4(px), "{w:?}, pixel {i}");
            }
        }
    }
}
