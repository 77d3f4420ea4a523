//! The volume's element types ([`Sample`]) and their sign codes: per value, whether it is
//! above the level and whether it is valid (not NaN), made a row at a time (sixteen lanes at
//! a time for `f32`) as bytes and as bits.

use wide::{f32x4, i16x8, i32x4, i8x16, u8x16};

/// A volume element that converts to `f64` for comparison with the level.
pub trait Sample: Copy + Send + Sync {
    /// The value as `f64`.
    fn to_f64(self) -> f64;

    /// The sign codes of a row: bit 0 set where the value is above `level`, bit 1 where it
    /// is not NaN; and its bits 0 in `bits`, 64 per word (see [`pack_above`]). Returns the
    /// AND and the OR of the codes.
    #[inline]
    fn codes(row: &[Self], level: f64, out: &mut [u8], bits: &mut [u64]) -> [u8; 2] {
        for (o, &v) in out.iter_mut().zip(row) {
            *o = sign_code(v, level);
        }
        pack_above(out, bits);
        and_or(out)
    }

    /// The above-the-level bits of a row alone (as [`Sample::codes`] makes them); returns
    /// whether no value is NaN.
    #[inline]
    fn above(row: &[Self], level: f64, bits: &mut [u64]) -> bool {
        bits.fill(0);
        let mut valid = true;
        for (i, &v) in row.iter().enumerate() {
            let c = sign_code(v, level);
            bits[i / 64] |= u64::from(c & 1) << (i % 64);
            valid &= c & 2 != 0;
        }
        valid
    }
}

/// The level as the `f32` threshold of `f32` values: `v > level` exactly when `v` is above
/// the largest `f32` not above `level`.
fn f32_threshold(level: f64) -> f32 {
    let a = level as f32;
    if f64::from(a) > level {
        a.next_down()
    } else {
        a
    }
}

/// The AND and the OR of sign codes (branch-free: they vectorise).
pub(super) fn and_or(codes: &[u8]) -> [u8; 2] {
    [
        codes.iter().fold(0xFF, |m, &x| m & x),
        codes.iter().fold(0, |m, &x| m | x),
    ]
}

/// The sign code of one value (see [`Sample::codes`]).
#[inline(always)]
pub(super) fn sign_code<T: Sample>(v: T, level: f64) -> u8 {
    let r = v.to_f64() - level;
    u8::from(r > 0.0) | (u8::from(!r.is_nan()) << 1)
}

macro_rules! sample {
    ($($t:ty),*) => {$(
        impl Sample for $t {
            #[inline(always)]
            fn to_f64(self) -> f64 {
                f64::from(self)
            }
        }
    )*};
}
sample!(f64, i8, i16, i32, u8, u16, u32);

// (64-bit integers past 2^53 round to the nearest `f64`, as numpy's comparisons do)
impl Sample for i64 {
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self as f64
    }
}

impl Sample for u64 {
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self as f64
    }
}

impl Sample for f32 {
    #[inline(always)]
    fn to_f64(self) -> f64 {
        f64::from(self)
    }

    /// Compares in `f32` (twice the lanes, no conversions): `v > level` exactly when `v` is
    /// above the largest `f32` not above `level`.
    #[inline]
    fn codes(row: &[f32], level: f64, out: &mut [u8], bits: &mut [u64]) -> [u8; 2] {
        let a = f32_threshold(level);
        // Sixteen at a time: the codes `2 * (not NaN) + (above)` formed in 32-bit lanes from
        // the comparison masks, then narrowed to bytes with two packs.
        let n = out.len().min(row.len());
        let whole = n - n % 16;
        let (av, two) = (f32x4::splat(a), i32x4::splat(2));
        let code = |v: &[f32]| -> i32x4 {
            let x = f32x4::from(<[f32; 4]>::try_from(v).expect("4 values"));
            let above: i32x4 = wide::bytemuck::cast(x.simd_gt(av));
            let valid: i32x4 = wide::bytemuck::cast(x.simd_eq(x));
            (valid & two) - above
        };
        let (mut and, mut or) = (u8x16::splat(0xFF), u8x16::splat(0));
        bits.fill(0);
        for (t, (o, v)) in out[..whole]
            .chunks_exact_mut(16)
            .zip(row[..whole].chunks_exact(16))
            .enumerate()
        {
            let c: [i32x4; 4] = std::array::from_fn(|q| code(&v[4 * q..4 * q + 4]));
            let lo = i16x8::from_i32x8_saturate(wide::bytemuck::cast([c[0], c[1]]));
            let hi = i16x8::from_i32x8_saturate(wide::bytemuck::cast([c[2], c[3]]));
            let x = u8x16::narrow_i16x8(lo, hi);
            o.copy_from_slice(&x.to_array());
            (and, or) = (and & x, or | x);
            bits[t / 4] |= bit0s(x) << (16 * (t % 4));
        }
        for (i, (o, &v)) in out[whole..n].iter_mut().zip(&row[whole..n]).enumerate() {
            *o = u8::from(v > a) | (u8::from(!v.is_nan()) << 1);
            bits[(whole + i) / 64] |= u64::from(*o & 1) << ((whole + i) % 64);
        }
        let [ta, to] = and_or(&out[whole..n]);
        [
            and.to_array().iter().fold(ta, |m, &x| m & x),
            or.to_array().iter().fold(to, |m, &x| m | x),
        ]
    }

    /// [`Sample::above`] sixteen at a time: four compares narrowed to one byte mask; the NaN
    /// test is a running sum of the values (NaN when one is, or when infinities of both
    /// signs meet: then the row is checked value by value).
    #[inline]
    fn above(row: &[f32], level: f64, bits: &mut [u64]) -> bool {
        let a = f32_threshold(level);
        let av = f32x4::splat(a);
        let mut sum = f32x4::splat(0.0);
        bits.fill(0);
        let whole = row.len() - row.len() % 16;
        for (t, v) in row[..whole].chunks_exact(16).enumerate() {
            let x: [f32x4; 4] = std::array::from_fn(|q| {
                f32x4::from(<[f32; 4]>::try_from(&v[4 * q..4 * q + 4]).expect("4 values"))
            });
            let m: [i32x4; 4] = std::array::from_fn(|q| wide::bytemuck::cast(x[q].simd_gt(av)));
            let lo = i16x8::from_i32x8_saturate(wide::bytemuck::cast([m[0], m[1]]));
            let hi = i16x8::from_i32x8_saturate(wide::bytemuck::cast([m[2], m[3]]));
            let b: u8x16 =
                wide::bytemuck::cast(i8x16::from_i16x16_saturate(wide::bytemuck::cast([lo, hi])));
            bits[t / 4] |= u64::from(b.to_bitmask()) << (16 * (t % 4));
            sum += (x[0] + x[1]) + (x[2] + x[3]);
        }
        let mut valid = !sum.is_nan().any() || row[..whole].iter().all(|v| !v.is_nan());
        for (i, &v) in row.iter().enumerate().skip(whole) {
            bits[i / 64] |= u64::from(v > a) << (i % 64);
            valid &= !v.is_nan();
        }
        valid
    }
}

impl Sample for bool {
    #[inline(always)]
    fn to_f64(self) -> f64 {
        f64::from(u8::from(self))
    }
}

/// Bit 0 of each of sixteen sign codes, as the low 16 bits.
#[inline(always)]
fn bit0s(codes: u8x16) -> u64 {
    let one = u8x16::splat(1);
    u64::from((codes & one).simd_eq(one).to_bitmask())
}

/// Sets `bits` (a row's words) to the above-the-level bits of a row of sign codes (bit 0 of
/// each), clearing the bits past its end.
pub(super) fn pack_above(codes: &[u8], bits: &mut [u64]) {
    for (word, c64) in bits.iter_mut().zip(codes.chunks(64)) {
        let mut w = 0u64;
        let whole = c64.chunks_exact(16);
        let rest = whole.remainder();
        for (t, c) in whole.enumerate() {
            w |= bit0s(u8x16::from(<[u8; 16]>::try_from(c).expect("16 codes"))) << (16 * t);
        }
        let base = c64.len() - rest.len();
        for (t, &c) in rest.iter().enumerate() {
            w |= u64::from(c & 1) << (base + t);
        }
        *word = w;
    }
}

#[cfg(test)]
mod tests {
    use super::Sample;

    /// The generic codes (the value widened to f64 and compared with the level).
    fn wide(row: &[f32], level: f64) -> Vec<u8> {
        row.iter()
            .map(|&v| {
                let r = f64::from(v) - level;
                u8::from(r > 0.0) | (u8::from(!r.is_nan()) << 1)
            })
            .collect()
    }

    #[test]
    fn f32_codes_match_the_f64_comparison() {
        let mut row: Vec<f32> = vec![f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 0.0, -0.0];
        let levels = [
            0.1,
            -0.1,
            1.0 / 3.0,
            0.0,
            1e39,
            -1e39,
            1e-46,
            0.5,
            f64::from(0.1f32),
        ];
        for &l in &levels {
            let a = l as f32;
            for k in -3i32..=3 {
                let mut v = a;
                for _ in 0..k.unsigned_abs() {
                    v = if k > 0 { v.next_up() } else { v.next_down() };
                }
                row.push(v);
            }
        }
        // Every value in every lane of the 16-wide path and in its scalar tail.
        for shift in 0..16 {
            row.rotate_left(1);
            for &l in &levels {
                let mut out = vec![0u8; row.len()];
                let mut bits = vec![u64::MAX; row.len().div_ceil(64)];
                f32::codes(&row, l, &mut out, &mut bits);
                let want = wide(&row, l);
                assert_eq!(out, want, "level {l}, shift {shift}");
                // bit i: code i's bit 0; past the row's end, clear
                let from_codes: Vec<u64> = (0..bits.len())
                    .map(|w| {
                        want.iter()
                            .enumerate()
                            .skip(64 * w)
                            .take(64)
                            .fold(0, |b, (i, &c)| b | u64::from(c & 1) << (i % 64))
                    })
                    .collect();
                assert_eq!(bits, from_codes, "level {l}, shift {shift}");
                // The bits alone, and whether the row has no NaN: with the NaN, and without
                // it (the infinities of both signs still meet in the running sum).
                let mut alone = vec![u64::MAX; bits.len()];
                assert!(
                    !f32::above(&row, l, &mut alone),
                    "level {l}, shift {shift}: NaN"
                );
                assert_eq!(alone, bits, "level {l}, shift {shift}");
                let no_nan: Vec<f32> = row
                    .iter()
                    .map(|&v| if v.is_nan() { 0.0 } else { v })
                    .collect();
                assert!(
                    f32::above(&no_nan, l, &mut alone),
                    "level {l}, shift {shift}: no NaN"
                );
            }
        }
    }
}
