//! A triangle's depth plane and edge functions over the samples of its box's pixels.

use wide::i32x4;

use super::{sample_xy, FULL, NS, SUB};

/// A depth plane over a box: `k_o + kx * (px - O.x) + ky * (py - O.y)` in pixel units.
#[derive(Clone, Copy)]
pub(super) struct Plane {
    pub(super) k_o: f32,
    pub(super) kx: f32,
    pub(super) ky: f32,
    /// The largest depth key of the triangle (nearest point).
    pub(super) kmax: f32,
}

impl Plane {
    /// The depth key's change from a pixel's corner to each of its samples.
    #[inline(always)]
    pub(super) fn sample_offsets(&self) -> [f32; NS] {
        std::array::from_fn(|s| {
            let (sx, sy) = sample_xy(s);
            self.kx * (sx as f32 / SUB as f32) + self.ky * (sy as f32 / SUB as f32)
        })
    }

    /// The key at the corner of the box's first pixel in row `j`.
    #[inline(always)]
    pub(super) fn row_key(&self, j: usize) -> f32 {
        self.k_o + self.ky * j as f32
    }

    /// The keys of the samples of pixel `i` of a row whose [`Plane::row_key`] is `krow`
    /// (`koff`: [`Plane::sample_offsets`]), and the key at the pixel's centre (a translucent
    /// fragment's).
    #[inline(always)]
    pub(super) fn pixel_keys(&self, koff: &[f32; NS], krow: f32, i: usize) -> ([f32; NS], f32) {
        let kp = krow + self.kx * i as f32;
        (koff.map(|k| kp + k), kp + 0.5 * (self.kx + self.ky))
    }
}

/// The three edge functions `A x + B y + C` of a small triangle (`i32`) at the samples of a
/// box's pixels, row by row: [`EdgeRows::next_row`] gives a row's first pixel, and
/// [`EdgeRows::mask`] a pixel's sample mask, stepping to the next pixel.
pub(super) struct EdgeRows {
    /// Per edge, the change from a pixel's corner to each of its samples.
    off: [i32x4; 3],
    /// Per edge, the change from a pixel to the next in its row.
    step: [i32x4; 3],
    /// Per edge, the change from a row to the next.
    down: [i32; 3],
    /// The edge functions at the corner of the next row's first pixel.
    rowe: [i32; 3],
}

impl EdgeRows {
    /// `ea`, `eb`, `ec`: the three edges' `A`, `B` and `C` (at the box's first pixel).
    #[inline(always)]
    pub(super) fn new(ea: [i32; 3], eb: [i32; 3], ec: [i32; 3]) -> Self {
        let off = std::array::from_fn(|e| {
            i32x4::new(std::array::from_fn(|s| {
                let (sx, sy) = sample_xy(s);
                ea[e] * sx as i32 + eb[e] * sy as i32
            }))
        });
        let sub = SUB as i32;
        EdgeRows {
            off,
            step: ea.map(|a| i32x4::splat(a * sub)),
            down: eb.map(|b| b * sub),
            rowe: ec,
        }
    }

    /// The edge functions at the samples of the next row's first pixel (the row after the one
    /// before, from the box's first).
    #[inline(always)]
    pub(super) fn next_row(&mut self) -> [i32x4; 3] {
        let e = std::array::from_fn(|k| self.off[k] + i32x4::splat(self.rowe[k]));
        for k in 0..3 {
            self.rowe[k] += self.down[k];
        }
        e
    }

    /// The sample mask of the pixel whose samples' edge functions are `e`, then `e` moved to
    /// the next pixel of the row.
    #[inline(always)]
    pub(super) fn mask(&self, e: &mut [i32x4; 3]) -> u8 {
        // A sample is inside when no edge function is negative: no sign bit set.
        let m = ((e[0] | e[1] | e[2]).to_bitmask() ^ u32::from(FULL)) as u8;
        for k in 0..3 {
            e[k] += self.step[k];
        }
        m
    }
}

/// The integer type of the edge functions (i32 for small triangles, i64 otherwise).
pub(super) trait EdgeInt:
    Copy + PartialOrd + std::ops::Add<Output = Self> + std::ops::Mul<Output = Self>
{
    const ZERO: Self;
    const MAX: Self;
    const MIN: Self;
    fn from_i64(v: i64) -> Self;
}

/// `EdgeInt` for the primitive integer types (`from_i64` truncates, for `i32`: its callers
/// bound the values).
macro_rules! edge_int {
    ($($t:ty),*) => {$(
        impl EdgeInt for $t {
            const ZERO: Self = 0;
            const MAX: Self = <$t>::MAX;
            const MIN: Self = <$t>::MIN;
            #[inline(always)]
            #[allow(clippy::cast_lossless, clippy::unnecessary_cast)]
            fn from_i64(v: i64) -> Self {
                v as $t
            }
        }
    )*};
}
edge_int!(i32, i64);
