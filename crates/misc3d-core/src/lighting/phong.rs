//! misc3d's lighting functions, `phongLighting` and `perspLighting`, one triangle at a time or
//! four at once, and the 8-bit quantisation of their colours (misc3d's `rgb()`).

use rayon::prelude::*;
use wide::f64x4;

use super::{check_len, dot, pick, unit, Light, LightingKind, Material, Paint};
use crate::error::{Error, Result};
use crate::mesh::Vec3;

/// misc3d's lighting for `normals` (one unit normal per triangle): front faces (`N·V > 0`) take
/// `paint.color`, the others `paint.color2` (or `color` when `None`) with the normal flipped.
/// Returns straight RGBA in [0, 1]; alpha is `alpha[i]` times the colour's own alpha. NaN
/// results become 0 (so degenerate triangles come out black, as in misc3d).
///
/// # Errors
/// As [`Lighter::new`].
pub fn light(
    kind: LightingKind,
    normals: &[Vec3],
    view: Vec3,
    light: Light,
    paint: Paint<'_>,
) -> Result<Vec<[f64; 4]>> {
    let l = Lighter::new(kind, normals, view, light, paint)?;
    Ok((0..normals.len())
        .into_par_iter()
        .map(|i| l.at(i))
        .collect())
}

/// [`light`] one triangle at a time (the renderer lights, quantises and depth-cues each
/// triangle in one pass).
#[derive(Debug, Clone, Copy)]
pub struct Lighter<'a> {
    kind: LightingKind,
    normals: &'a [Vec3],
    color: &'a [[f64; 4]],
    color2: Option<&'a [[f64; 4]]>,
    alpha: &'a [f64],
    m: Material,
    v: Vec3,
    l: Vec3,
    h: Vec3,
    li: f64,
    /// The specular exponent when it is a whole number up to 64 (powers by multiplication).
    int_exp: Option<u32>,
}

impl<'a> Lighter<'a> {
    /// Checks the arguments of [`light`] and precomputes the light's half vector.
    ///
    /// # Errors
    /// `Error::Shape` when `color`, `color2` or `alpha` has neither 1 nor one entry per normal;
    /// `Error::Value` naming `view` for a zero or non-finite view direction.
    pub fn new(
        kind: LightingKind,
        normals: &'a [Vec3],
        view: Vec3,
        light: Light,
        paint: Paint<'a>,
    ) -> Result<Self> {
        Self::with_count(kind, normals, normals.len(), view, light, paint)
    }

    /// Like [`Lighter::new`] for `n` triangles whose normals are passed to
    /// [`Lighter::at_normal`] (`normals` may then be empty).
    ///
    /// # Errors
    /// As [`Lighter::new`].
    pub fn with_count(
        kind: LightingKind,
        normals: &'a [Vec3],
        n: usize,
        view: Vec3,
        light: Light,
        paint: Paint<'a>,
    ) -> Result<Self> {
        let Paint {
            color,
            color2,
            alpha,
            material,
        } = paint;
        check_len(color, n, "color")?;
        if let Some(c2) = color2 {
            check_len(c2, n, "color2")?;
        }
        check_len(alpha, n, "alpha")?;
        if dot(view, view) == 0.0 || view.iter().any(|x| !x.is_finite()) {
            return Err(Error::value("view", "must be a finite, non-zero direction"));
        }
        let v = unit(view);
        let l = unit(light.dir);
        let h = unit([l[0] + v[0], l[1] + v[1], l[2] + v[2]]);
        Ok(Lighter {
            kind,
            normals,
            color,
            color2,
            alpha,
            m: material,
            v,
            l,
            h,
            li: light.intensity,
            int_exp: (material.exponent.fract() == 0.0
                && (0.0..=64.0).contains(&material.exponent))
            .then_some(material.exponent as u32),
        })
    }

    /// The lit colour of triangle `i` (straight RGBA in [0, 1]).
    #[inline]
    pub fn at(&self, i: usize) -> [f64; 4] {
        self.at_normal(i, self.normals[i])
    }

    /// The lit colour of triangle `i` with unit normal `nn`.
    #[inline(always)]
    pub fn at_normal(&self, i: usize, nn: Vec3) -> [f64; 4] {
        let (m, v, l, h, li) = (self.m, self.v, self.l, self.h, self.li);
        let front = dot(nn, v) > 0.0;
        let nn = if front { nn } else { [-nn[0], -nn[1], -nn[2]] };
        let c = if front {
            pick(self.color, i)
        } else {
            self.color2
                .map_or_else(|| pick(self.color, i), |c2| pick(c2, i))
        };
        let a = pick(self.alpha, i) * c[3];
        let mut rgb = [0.0; 3];
        match self.kind {
            LightingKind::Phong => {
                let is = m.specular * spec_pow(dot(nn, h).abs(), m.exponent, self.int_exp);
                let id = m.diffuse * dot(nn, l).max(0.0);
                for k in 0..3 {
                    let x =
                        (li * ((m.ambient + id + m.sr * is) * c[k] + (1.0 - m.sr) * is)).min(1.0);
                    rgb[k] = if x.is_nan() { 0.0 } else { x };
                }
            }
            LightingKind::Persp => {
                let d = dot(nn, l);
                let int = ((1.0 + d).max(0.0) / 2.0).powf(m.exponent * 3.0 / 40.0);
                for k in 0..3 {
                    let x = int * li * c[k];
                    rgb[k] = if x.is_nan() { 0.0 } else { x.clamp(0.0, 1.0) };
                }
            }
        }
        [rgb[0], rgb[1], rgb[2], a]
    }
}

impl Lighter<'_> {
    /// Whether [`Lighter::quantized4`] applies: Phong lighting with a whole-number exponent
    /// (all of misc3d's materials).
    #[inline]
    pub fn has_quantized4(&self) -> bool {
        self.kind == LightingKind::Phong && self.int_exp.is_some()
    }

    /// Writes `quantize4(self.at_normal(i0 + j, normal(j)))` to `out[j]` for every `j`. Where
    /// [`Lighter::has_quantized4`], in blocks of 64 triangles: their normals one at a time into
    /// lanes, then their colours four at a time by [`Lighter::quantized4`] (the same bits); the
    /// rest one at a time. (Filling the lanes a block ahead keeps the vector loads from
    /// waiting on the scalar stores that wrote them.)
    #[inline(always)]
    pub fn quantized_into(&self, i0: usize, out: &mut [[u8; 4]], normal: impl Fn(usize) -> Vec3) {
        const B: usize = 64;
        let mut done = 0;
        if self.has_quantized4() {
            let mut lanes = [[[0.0f64; 4]; 3]; B / 4];
            for (jb, cb) in out.chunks_exact_mut(B).enumerate() {
                for t in 0..B {
                    let nn = normal(jb * B + t);
                    for d in 0..3 {
                        lanes[t / 4][d][t % 4] = nn[d];
                    }
                }
                for (g, c4) in cb.chunks_exact_mut(4).enumerate() {
                    let i = i0 + jb * B + 4 * g;
                    c4.copy_from_slice(&self.quantized4(i, lanes[g].map(f64x4::new)));
                }
            }
            done = out.len() / B * B;
        }
        for (j, c) in out.iter_mut().enumerate().skip(done) {
            *c = quantize4(self.at_normal(i0 + j, normal(j)));
        }
    }

    /// `quantize4(self.at_normal(i0 + j, n_j))` for the four triangles `i0..i0 + 4` at once, the
    /// normals' components in the lanes of `nn`. Only where [`Lighter::has_quantized4`]. The
    /// same operations in the same order as the one-triangle path (no fused multiply-adds;
    /// `fast_min`/`fast_max` return their second operand for a NaN, as `f64::min`/`max` return
    /// the number), so the same colours bit for bit.
    #[inline(always)]
    pub fn quantized4(&self, i0: usize, nn: [f64x4; 3]) -> [[u8; 4]; 4] {
        let (m, v, l, h) = (self.m, self.v, self.l, self.h);
        let sp = |x: f64| f64x4::splat(x);
        let dot4 = |a: [f64x4; 3], b: Vec3| a[0] * sp(b[0]) + a[1] * sp(b[1]) + a[2] * sp(b[2]);
        let front = dot4(nn, v).simd_gt(sp(0.0));
        let nn = nn.map(|x| front.select(x, -x));
        // The colours (front or back) and alphas of the four triangles, a channel per vector.
        let lane = |c: &[[f64; 4]], k: usize| -> f64x4 {
            if c.len() == 1 {
                sp(c[0][k])
            } else {
                f64x4::new(std::array::from_fn(|j| c[i0 + j][k]))
            }
        };
        let mut col = [sp(0.0); 4];
        for (k, c) in col.iter_mut().enumerate() {
            let f = lane(self.color, k);
            *c = match self.color2 {
                Some(c2) => front.select(f, lane(c2, k)),
                None => f,
            };
        }
        let alpha = if self.alpha.len() == 1 {
            sp(self.alpha[0])
        } else {
            f64x4::new(std::array::from_fn(|j| self.alpha[i0 + j]))
        };
        let a = alpha * col[3];
        let is = sp(m.specular) * pow_int(dot4(nn, h).abs(), sp(1.0), self.int_exp.unwrap_or(0));
        let id = sp(m.diffuse) * dot4(nn, l).fast_max(sp(0.0));
        let base = sp(m.ambient) + id + sp(m.sr) * is;
        let gloss = sp(1.0 - m.sr) * is;
        let li = sp(self.li);
        // `quantize` up to the conversion: NaN to 0, clamped to [0, 1], `255 x + 0.5` (in
        // [0.5, 255.5], so the conversion to u8 truncates).
        let q = |x: f64x4| -> f64x4 {
            let x = x.is_nan().select(sp(0.0), x);
            let x = x.fast_max(sp(0.0)).fast_min(sp(1.0));
            sp(255.0) * x + sp(0.5)
        };
        let ch = |k: usize| q((li * (base * col[k] + gloss)).fast_min(sp(1.0)));
        rgba_bytes([ch(0), ch(1), ch(2), q(a)])
    }
}

/// The four triangles' RGBA8 colours from their channels (`c[k]`: channel `k` of the four, each
/// in [0.5, 255.5]), each value truncated, as `as u8` does: with SSE2, eight conversions, then
/// packs and unpacks that interleave the channels.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn rgba_bytes(c: [f64x4; 4]) -> [[u8; 4]; 4] {
    use safe_arch::{
        m128d, m128i, pack_i16_to_u8_m128i, pack_i32_to_i16_m128i, truncate_m128d_to_m128i,
        unpack_high_i16_m128i, unpack_low_i16_m128i, unpack_low_i64_m128i,
    };
    // Truncated to i32: lanes 0..3 of channel k.
    let int = |x: f64x4| -> m128i {
        let [lo, hi]: [m128d; 2] = bytemuck::cast(x);
        unpack_low_i64_m128i(truncate_m128d_to_m128i(lo), truncate_m128d_to_m128i(hi))
    };
    let rg = pack_i32_to_i16_m128i(int(c[0]), int(c[1])); // r0..r3 g0..g3 (i16)
    let ba = pack_i32_to_i16_m128i(int(c[2]), int(c[3])); // b0..b3 a0..a3
    let rb = unpack_low_i16_m128i(rg, ba); // r0 b0 r1 b1 r2 b2 r3 b3
    let ga = unpack_high_i16_m128i(rg, ba); // g0 a0 g1 a1 g2 a2 g3 a3
    let p01 = unpack_low_i16_m128i(rb, ga); // r0 g0 b0 a0 r1 g1 b1 a1
    let p23 = unpack_high_i16_m128i(rb, ga); // r2 g2 b2 a2 r3 g3 b3 a3
    bytemuck::cast(pack_i16_to_u8_m128i(p01, p23))
}

/// [`rgba_bytes`] elsewhere: one value at a time.
#[cfg(not(target_arch = "x86_64"))]
#[inline(always)]
fn rgba_bytes(c: [f64x4; 4]) -> [[u8; 4]; 4] {
    let v = c.map(|x| x.to_array());
    std::array::from_fn(|j| [v[0][j] as u8, v[1][j] as u8, v[2][j] as u8, v[3][j] as u8])
}

/// `x^e`, by repeated multiplication when `e` is the whole number `int_exp` (up to 64; misc3d's
/// materials use 10, 20 and 25), else `powf`.
#[inline]
fn spec_pow(x: f64, e: f64, int_exp: Option<u32>) -> f64 {
    match int_exp {
        // Square-and-multiply inline: the same products in the same order as `powi`'s
        // runtime routine (`__powidf2`), without the call.
        Some(k) => pow_int(x, 1.0, k),
        None => x.powf(e),
    }
}

/// `x^k` by square-and-multiply, `one` the multiplicative identity: the products [`spec_pow`]
/// and [`Lighter::quantized4`] (four lanes at once) both take, in the same order.
#[inline(always)]
fn pow_int<T: Copy + std::ops::MulAssign>(x: T, one: T, mut k: u32) -> T {
    let (mut b, mut r) = (x, one);
    loop {
        if k & 1 != 0 {
            r *= b;
        }
        k >>= 1;
        if k == 0 {
            break r;
        }
        b *= b;
    }
}

/// R's `rgb()` quantisation of a value in [0, 1] to 8 bits.
#[inline]
pub fn quantize(x: f64) -> u8 {
    let x = if x.is_nan() { 0.0 } else { x.clamp(0.0, 1.0) };
    (255.0 * x + 0.5) as u8
}

/// Quantises straight RGBA floats to 8 bits per channel.
#[inline]
pub fn quantize4(c: [f64; 4]) -> [u8; 4] {
    [
        quantize(c[0]),
        quantize(c[1]),
        quantize(c[2]),
        quantize(c[3]),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phong_front_back_and_clamp() {
        let n = [[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]];
        let red = [[1.0, 0.0, 0.0, 1.0]];
        let blue = [[0.0, 0.0, 1.0, 1.0]];
        let l = Light::from_slice(&[0.0, 0.0, 1.0]).unwrap();
        let c = light(
            LightingKind::Phong,
            &n,
            [0.0, 0.0, 1.0],
            l,
            Paint {
                color: &red,
                color2: Some(&blue),
                alpha: &[1.0],
                material: Material::DEFAULT,
            },
        )
        .unwrap();
        // 0.3 + 0.7 + 0.1 on red, 0.1 on the others: #FF1A1A and #1A1AFF in misc3d.
        assert_eq!(quantize4(c[0]), [255, 26, 26, 255]);
        assert_eq!(quantize4(c[1]), [26, 26, 255, 255]);
    }

    #[test]
    fn four_at_a_time_lighting_equals_one_at_a_time() {
        use rand_core::{Rng, SeedableRng};
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(7);
        let mut u = || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        let n = 1000;
        // Normals of every kind: unit, unnormalised, zero, NaN, exactly edge-on to the view,
        // facing away; per-triangle colours, back colours and alphas over [0, 1.2].
        let normals: Vec<Vec3> = (0..n)
            .map(|i| match i % 10 {
                0 => [0.0, 0.0, 0.0],
                1 => [f64::NAN, 0.0, 1.0],
                2 => [u() - 0.5, u() - 0.5, 0.0],
                3 => [0.0, 0.0, -1.0],
                _ => unit([u() - 0.5, u() - 0.5, u() - 0.5]),
            })
            .collect();
        let cols = |u: &mut dyn FnMut() -> f64| -> Vec<[f64; 4]> {
            (0..n).map(|_| [u(), u(), u(), 1.2 * u()]).collect()
        };
        let (color, color2) = (cols(&mut u), cols(&mut u));
        let alpha: Vec<f64> = (0..n).map(|_| u()).collect();
        let one = [[0.2, 0.5, 0.9, 1.0]];
        let materials = [
            Material::DEFAULT,
            Material::DULL,
            Material::SHINY,
            Material::METAL,
            Material::new(-0.2, 1.5, 2.0, 0.0, 0.3),
            Material::new(0.1, 0.9, 0.7, 64.0, 1.0),
        ];
        let mut checked = 0;
        for (mi, &mat) in materials.iter().enumerate() {
            for (ci, (c, c2, a)) in [
                (&color[..], Some(&color2[..]), &alpha[..]),
                (&one[..], None, &[0.7][..]),
                (&color[..], None, &[1.0][..]),
            ]
            .into_iter()
            .enumerate()
            {
                let light = Light {
                    dir: [u() - 0.5, u() - 0.5, u() + 0.1],
                    intensity: 0.5 + u(),
                };
                let view = [0.0, 0.0, 1.0];
                let paint = Paint {
                    color: c,
                    color2: c2,
                    alpha: a,
                    material: mat,
                };
                let l = Lighter::new(LightingKind::Phong, &normals, view, light, paint).unwrap();
                assert!(l.has_quantized4());
                // A start that is not a multiple of 64 and a length with a tail.
                let (i0, len) = (3, n - 3 - 5);
                let mut out = vec![[0u8; 4]; len];
                l.quantized_into(i0, &mut out, |j| normals[i0 + j]);
                for (j, q) in out.iter().enumerate() {
                    let want = quantize4(l.at(i0 + j));
                    assert_eq!(*q, want, "material {mi}, colours {ci}, triangle {}", i0 + j);
                    checked += 1;
                }
            }
        }
        assert_eq!(checked, materials.len() * 3 * (n - 8));
        // Persp lighting and fractional exponents take the one-at-a-time path.
        let l = Lighter::new(
            LightingKind::Persp,
            &normals,
            [0.0, 0.0, 1.0],
            Light::from_slice(&[0.0, 0.0, 1.0]).unwrap(),
            Paint {
                color: &one,
                color2: None,
                alpha: &[1.0],
                material: Material::DEFAULT,
            },
        )
        .unwrap();
        assert!(!l.has_quantized4());
        let mut out = vec![[0u8; 4]; n];
        l.quantized_into(0, &mut out, |j| normals[j]);
        assert!(out
            .iter()
            .enumerate()
            .all(|(j, q)| *q == quantize4(l.at(j))));
    }
}
