//! The software rasteriser of the standard engine.
//!
//! A [`Picture`] holds what misc3d would paint: lit, depth-cued triangles in plot coordinates,
//! wire lines and point splats. [`rasterize`] draws it with
//!
//! * 4 coverage samples per pixel (D3D's standard 4× rotated grid) for anti-aliased silhouettes, wire
//!   lines and splats;
//! * exact fixed-point edge functions (1/256 pixel) with a top-left rule, so adjacent triangles
//!   share every sample exactly once: no seams, cracks or darker borders;
//! * a per-sample depth buffer for opaque primitives (correct occlusion where surfaces
//!   intersect) and a per-pixel fragment list for translucent ones, sorted by depth and
//!   composited back to front per sample (correct transparency);
//! * horizontal bands rendered in parallel with rayon; no per-pixel allocations.

// Per-sample and per-channel loops index several arrays at once.
#![allow(clippy::needless_range_loop)]

use crate::error::{Error, Result};
use crate::mesh::Vec3;
use crate::view::Framing;
use rayon::prelude::*;

use band::BAND_BUF;
use bins::Bins;
use sources::{fixed, line_quad, PxVert, Source, Sources, INVALID, LIMIT};

mod band;
mod bins;
mod edges;
mod png;
pub mod scene;
mod sources;
pub mod svg;

pub use png::{decode_png, encode_png};
use std::collections::HashSet;

/// Triangles of one scene object, ready to paint.
#[derive(Debug, Clone, Default)]
pub struct TriLayer {
    /// Vertices: plot x, plot y (after perspective) and the depth key (larger is nearer).
    pub verts: Vec<Vec3>,
    /// Faces into `verts`.
    pub faces: Vec<[u32; 3]>,
    /// misc3d's `z`: the mean view z of each face (painter's order for SVG); empty when it is
    /// the mean of the vertices' depth keys (orthographic views: the key is the view z), see
    /// [`TriLayer::zmeans`].
    pub zmean: Vec<f64>,
    /// Fill colour per face (straight RGBA8), or `None` for a wire frame.
    pub fill: Option<Vec<[u8; 4]>>,
    /// Wire colour (1 or one per face), or `None` for no lines.
    pub mesh: Option<Vec<[u8; 4]>>,
}

impl TriLayer {
    /// misc3d's `z` of each face: `zmean`, or the mean of its vertices' depth keys when
    /// `zmean` is empty.
    pub fn zmeans(&self) -> std::borrow::Cow<'_, [f64]> {
        if self.zmean.is_empty() && !self.faces.is_empty() {
            let v = &self.verts;
            std::borrow::Cow::Owned(
                self.faces
                    .par_iter()
                    .map(|f| {
                        (v[f[0] as usize][2] + v[f[1] as usize][2] + v[f[2] as usize][2]) / 3.0
                    })
                    .collect(),
            )
        } else {
            std::borrow::Cow::Borrowed(&self.zmean)
        }
    }
}

/// Point splats of one scene object.
#[derive(Debug, Clone, Default)]
pub struct PointLayer {
    /// Plot x, plot y and depth key per point.
    pub pos: Vec<Vec3>,
    /// misc3d-style view z (painter's order for SVG).
    pub z: Vec<f64>,
    /// Radius in plot units (1 or one per point); ignored when `round` is false.
    pub radius: Vec<f64>,
    /// Straight RGBA8 colour (1 or one per point).
    pub colors: Vec<[u8; 4]>,
    /// Round sprites of `radius` (true) or small fixed-size dots (false).
    pub round: bool,
}

/// Everything a picture contains.
#[derive(Debug, Clone, Default)]
pub struct Picture {
    /// Triangle layers in scene order.
    pub tris: Vec<TriLayer>,
    /// Point layers in scene order.
    pub points: Vec<PointLayer>,
}

impl Picture {
    /// Appends the layers of `other` (drawing over this picture).
    pub fn extend(&mut self, other: Picture) {
        self.tris.extend(other.tris);
        self.points.extend(other.points);
    }

    /// Number of triangles.
    pub fn n_triangles(&self) -> usize {
        self.tris.iter().map(|t| t.faces.len()).sum()
    }
}

/// Options of [`rasterize`].
#[derive(Debug, Clone, Copy)]
pub struct RasterOptions {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Where plot coordinates land.
    pub framing: Framing,
    /// Background (straight RGBA8); `[0, 0, 0, 0]` is transparent.
    pub background: [u8; 4],
    /// Wire line width in pixels.
    pub line_width: f64,
}

/// The largest picture side accepted.
pub const MAX_SIDE: u32 = 16384;

const NS: usize = 4;
const SUB: i64 = 256;
/// D3D's standard 4× rotated-grid sample positions in 1/16 pixel from the centre.
const PATTERN: [(i64, i64); NS] = [(-2, -6), (6, -2), (-6, 2), (2, 6)];
/// Rows per band (a worker's unit). 32 rows: fewer triangles straddle two bands than with 16
/// or 24, and the 25 bands of an 800-pixel picture still balance two workers, which 48 rows
/// do not.
const BAND: usize = 32;
/// A box `[lo, hi]` (1/256 px) contains samples of pixel columns `(lo + LO) / SUB ..= (hi - HI) /
/// SUB` only: the samples lie at 32..=224 (1/256 px) within a pixel.
const LO: i64 = SUB - 1 - 224;
const HI: i64 = 32;
const FULL: u8 = (1 << NS) - 1;
/// Boxes of at most `BLK` × `BLK` pixels are drawn by [`Band::scan_block`].
const BLK: usize = 8;

#[inline]
fn sample_xy(s: usize) -> (i64, i64) {
    (SUB / 2 + PATTERN[s].0 * 16, SUB / 2 + PATTERN[s].1 * 16)
}

/// A triangle ready for the bands: fixed-point pixel coordinates (1/256 px), depth keys and a
/// straight RGBA8 colour.
#[derive(Clone, Copy)]
struct Tri {
    x: [i32; 3],
    y: [i32; 3],
    k: [f32; 3],
    /// Straight RGBA8 as a native-endian `u32` (see [`Tri::alpha`]).
    color: u32,
    /// The pixels whose samples the triangle's box can contain, `[x0, x1, y0, y1]`, clipped to
    /// the picture (set when binned).
    bx: [i16; 4],
}

impl Tri {
    /// The colour's alpha.
    #[inline(always)]
    fn alpha(&self) -> u8 {
        self.color.to_ne_bytes()[3]
    }
}

#[derive(Clone, Copy)]
struct Disc {
    cx: f32,
    cy: f32,
    r: f32,
    k: f32,
    color: [u8; 4],
}

/// Depth buckets of the opaque triangles (their [`Bins`] slots, nearest first), so that near
/// triangles are drawn first and hide the far ones early. 16 buckets are as good as 256 for
/// meshes in marching-cubes order, and a little worse than 32 only for shuffled faces.
const NBUCKET: usize = 16;
/// The [`Bins`] slot of translucent triangles.
const TRANSLUCENT: u8 = NBUCKET as u8;

/// Draws `pic` into a `height × width` straight RGBA8 buffer (row-major). `underlay`, if given,
/// is an RGBA8 picture of the same size painted first (instead of the background).
///
/// # Errors
/// `Error::Value` naming `width` for a side outside `1..=MAX_SIDE`; `Error::Shape` naming
/// `image` for an underlay of another size.
pub fn rasterize(pic: &Picture, opts: &RasterOptions, underlay: Option<&[u8]>) -> Result<Vec<u8>> {
    let (w, h) = (opts.width as usize, opts.height as usize);
    if opts.width == 0 || opts.height == 0 || opts.width > MAX_SIDE || opts.height > MAX_SIDE {
        return Err(Error::value(
            "width",
            format!(
                "width and height must lie in [1, {MAX_SIDE}], got {} x {}",
                opts.width, opts.height
            ),
        ));
    }
    if let Some(u) = underlay {
        if u.len() != w * h * 4 {
            return Err(Error::shape(
                "image",
                "the underlay must have the picture's size",
            ));
        }
    }
    let fr = opts.framing;
    let t0 = std::time::Instant::now();
    // Depth range for the line bias.
    let (klo, khi) = pic
        .tris
        .iter()
        .map(|l| {
            l.verts
                .par_iter()
                .filter(|v| v[2].is_finite())
                .fold(
                    || (f64::INFINITY, f64::NEG_INFINITY),
                    |(lo, hi), v| (lo.min(v[2]), hi.max(v[2])),
                )
                .reduce(
                    || (f64::INFINITY, f64::NEG_INFINITY),
                    |a, b| (a.0.min(b.0), a.1.max(b.1)),
                )
        })
        .fold((f64::INFINITY, f64::NEG_INFINITY), |a, b| {
            (a.0.min(b.0), a.1.max(b.1))
        });
    let bias = if khi > klo { 2e-3 * (khi - klo) } else { 1e-6 };

    // The triangles: each mesh layer's faces over its projected vertices (fixed point, looked
    // up when binned and drawn, so no per-triangle copies are made), then its wire lines.
    let mut srcs = Sources::default();
    for l in &pic.tris {
        if let Some(fill) = &l.fill {
            let pv: Vec<PxVert> = l
                .verts
                .par_iter()
                .map(|v| {
                    let p = fr.px(v[0], v[1]);
                    match (fixed(p[0]), fixed(p[1])) {
                        (Some(x), Some(y)) if v[2].is_finite() => {
                            [x, y, (v[2] as f32).to_bits() as i32]
                        }
                        _ => [INVALID, 0, 0],
                    }
                })
                .collect();
            srcs.push(Source::Faces {
                pv,
                faces: &l.faces,
                fill,
            });
        }
        if let Some(mesh) = &l.mesh {
            let mut tris = Vec::new();
            let mut seen: HashSet<(u32, u32)> = HashSet::new();
            for (i, f) in l.faces.iter().enumerate() {
                let c = if mesh.len() == 1 { mesh[0] } else { mesh[i] };
                if c[3] == 0 {
                    continue;
                }
                for (a, b) in [(f[0], f[1]), (f[1], f[2]), (f[2], f[0])] {
                    if !seen.insert((a.min(b), a.max(b))) {
                        continue;
                    }
                    let (pa, pb) = (l.verts[a as usize], l.verts[b as usize]);
                    line_quad(pa, pb, &fr, opts.line_width, bias, c, &mut tris);
                }
            }
            srcs.push(Source::Tris(tris));
        }
    }
    let mut discs: Vec<Disc> = Vec::new();
    let min_r = 0.5 * opts.line_width.max(1.0);
    for l in &pic.points {
        for (i, p) in l.pos.iter().enumerate() {
            let c = if l.colors.len() == 1 {
                l.colors[0]
            } else {
                l.colors[i]
            };
            if c[3] == 0 || !p.iter().all(|x| x.is_finite()) {
                continue;
            }
            let q = fr.px(p[0], p[1]);
            if q[0].abs() > LIMIT || q[1].abs() > LIMIT {
                continue;
            }
            let r = if l.round {
                let r = if l.radius.len() == 1 {
                    l.radius[0]
                } else {
                    l.radius[i]
                };
                // Clamped to the picture's size (a larger splat covers it anyway).
                (r * fr.s).max(min_r).min(2.0 * (w.max(h) as f64))
            } else {
                1.5 * opts.line_width.max(1.0)
            };
            discs.push(Disc {
                cx: q[0] as f32,
                cy: q[1] as f32,
                r: r as f32,
                k: p[2] as f32,
                color: c,
            });
        }
    }

    let t1 = t0.elapsed();
    // Binning into bands of BAND rows.
    let nb = h.div_ceil(BAND);
    let (wi, hi32) = (w as i32, h as i32);
    let band_of = |y: i32| y as usize / BAND;
    let tri_rows = move |t: &Tri| -> Option<((usize, usize), [i16; 4])> {
        let [x0, x1, y0, y1] = pixel_box(t, wi, hi32)?;
        // (`MAX_SIDE` < 2^15)
        Some((
            (band_of(y0), band_of(y1)),
            [x0 as i16, x1 as i16, y0 as i16, y1 as i16],
        ))
    };
    let disc_rows = |d: &Disc| -> Option<(usize, usize)> {
        let y0 = (d.cy - d.r).floor() as i64;
        let y1 = (d.cy + d.r).floor() as i64;
        let x0 = (d.cx - d.r).floor() as i64;
        let x1 = (d.cx + d.r).floor() as i64;
        if y1 < 0 || y0 >= h as i64 || x1 < 0 || x0 >= w as i64 {
            return None;
        }
        Some((
            (y0.max(0) as usize) / BAND,
            ((y1.max(0) as usize) / BAND).min(nb - 1),
        ))
    };
    let (khi32, kscale) = if khi > klo {
        let span = (khi - klo) + 2.0 * bias;
        ((khi + bias) as f32, (NBUCKET as f64 / span) as f32)
    } else {
        (0.0, 0.0)
    };
    // An opaque triangle's slot is its depth bucket (nearest first), a translucent one's
    // `TRANSLUCENT`.
    let tri_bins = Bins::new(nb, NBUCKET + 1, srcs.len(), |g0, g1, st| {
        srcs.each(g0, g1, |mut t| {
            if let Some((rows, bx)) = tri_rows(&t) {
                t.bx = bx;
                let slot = if t.alpha() == 255 {
                    // (clamped before the conversion: the same buckets as converting, then
                    // clamping)
                    ((khi32 - max3(t.k)) * kscale).clamp(0.0, (NBUCKET - 1) as f32) as u8
                } else {
                    TRANSLUCENT
                };
                st.push(t, slot, rows);
            }
        });
    });
    let disc_bins = Bins::new(nb, 2, discs.len(), |g0, g1, st| {
        for d in &discs[g0 as usize..g1 as usize] {
            if let Some(rows) = disc_rows(d) {
                st.push(*d, u8::from(d.color[3] != 255), rows);
            }
        }
    });

    let t2 = t0.elapsed();
    // Zeroed: `Band::resolve` leaves a transparent black background as it is.
    let mut out = vec![0u8; w * h * 4];
    let bg = opts.background;
    crate::cancel::begin(h.div_ceil(BAND));
    out.par_chunks_mut(BAND * w * 4)
        .enumerate()
        .for_each(|(b, chunk)| {
            if crate::cancel::requested() {
                return; // a stop asked for: the picture is discarded
            }
            let rows = chunk.len() / (w * 4);
            let y0 = b * BAND;
            BAND_BUF.with_borrow_mut(|band| {
                band.reset(w, rows, y0);
                // Opaque triangles roughly front to back (binned by their nearest depth), so
                // hidden ones are rejected before their setup.
                for q in 0..NBUCKET as u8 {
                    for ts in tri_bins.slot(b, q) {
                        for t in ts {
                            band.tri::<true>(t);
                        }
                    }
                }
                for d in disc_bins.slot(b, 0).flatten() {
                    band.disc(d, true);
                }
                for t in tri_bins.slot(b, TRANSLUCENT).flatten() {
                    band.tri::<false>(t);
                }
                for d in disc_bins.slot(b, 1).flatten() {
                    band.disc(d, false);
                }
                let under = underlay.map(|u| &u[y0 * w * 4..(y0 + rows) * w * 4]);
                band.resolve(chunk, bg, under);
                crate::cancel::advance(1);
            });
        });
    if std::env::var("MISC3D_PROFILE").is_ok() {
        eprintln!(
            "setup {:?} bin {:?} bands {:?}",
            t1,
            t2.saturating_sub(t1),
            t0.elapsed().saturating_sub(t2)
        );
    }
    Ok(out)
}

/// The pixels `[x0, x1, y0, y1]` of a `w` × `h` picture with samples that triangle `t`'s box can
/// contain, or `None` when there are none.
#[inline(always)]
fn pixel_box(t: &Tri, w: i32, h: i32) -> Option<[i32; 4]> {
    // (|coordinates| < 2^28: i32, and `>>` is floor division.)
    let (lo, hi, sh) = (LO as i32, HI as i32, SUB.trailing_zeros());
    let y0 = (t.y[0].min(t.y[1]).min(t.y[2]) + lo) >> sh;
    let y1 = (t.y[0].max(t.y[1]).max(t.y[2]) - hi) >> sh;
    let x0 = (t.x[0].min(t.x[1]).min(t.x[2]) + lo) >> sh;
    let x1 = (t.x[0].max(t.x[1]).max(t.x[2]) - hi) >> sh;
    if y1 < y0.max(0) || y0 >= h || x1 < x0.max(0) || x0 >= w {
        return None;
    }
    Some([x0.max(0), x1.min(w - 1), y0.max(0), y1.min(h - 1)])
}

/// The largest of three depth keys (never NaN: keys of drawn vertices are finite).
#[inline(always)]
fn max3(k: [f32; 3]) -> f32 {
    let m = if k[1] > k[0] { k[1] } else { k[0] };
    if k[2] > m {
        k[2]
    } else {
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::view::{Frame, Framing};

    fn opts(w: u32) -> RasterOptions {
        RasterOptions {
            width: w,
            height: w,
            framing: Framing::new([-1.0, 1.0], w, w, Frame::Grid),
            background: [0, 0, 0, 0],
            line_width: 1.0,
        }
    }

    fn square(z: f64, c: [u8; 4]) -> TriLayer {
        TriLayer {
            verts: vec![
                [-0.5, -0.5, z],
                [0.5, -0.5, z],
                [0.5, 0.5, z],
                [-0.5, 0.5, z],
            ],
            faces: vec![[0, 1, 2], [0, 2, 3]],
            zmean: vec![z, z],
            fill: Some(vec![c, c]),
            mesh: None,
        }
    }

    #[test]
    fn no_seam_on_shared_edge() {
        let pic = Picture {
            tris: vec![square(0.0, [255, 0, 0, 255])],
            points: vec![],
        };
        let img = rasterize(&pic, &opts(64), None).unwrap();
        // Every pixel strictly inside the square is fully covered, diagonal included.
        for y in 20..44 {
            for x in 20..44 {
                let p = &img[(y * 64 + x) * 4..(y * 64 + x) * 4 + 4];
                assert_eq!(p, &[255, 0, 0, 255], "pixel {x},{y}");
            }
        }
        assert_eq!(img[3], 0);
    }

    /// The band buffers a worker reuses are clean where the next band or picture reads them:
    /// a small picture drawn after a full one (opaque, translucent and splats, on one worker
    /// whose buffers serve both bands and both pictures) equals the same picture on fresh
    /// buffers.
    #[test]
    fn reused_band_buffers_start_clean() {
        let mut full = square(0.0, [255, 0, 0, 255]);
        for v in &mut full.verts {
            v[0] *= 4.0;
            v[1] *= 4.0;
        }
        let splats = PointLayer {
            pos: vec![[-0.8, -0.8, 0.5], [0.8, 0.7, 0.5]],
            z: vec![0.5, 0.5],
            radius: vec![0.3],
            colors: vec![[0, 255, 0, 255]],
            round: true,
        };
        let big = Picture {
            tris: vec![full, square(0.5, [0, 0, 255, 128])],
            points: vec![splats],
        };
        let mut small = square(0.2, [10, 20, 30, 255]);
        for v in &mut small.verts {
            v[0] = v[0] * 0.3 + 0.1;
            v[1] *= 0.9;
        }
        let small = Picture {
            tris: vec![small, square(0.6, [200, 200, 0, 100])],
            points: vec![],
        };
        let pool = || {
            rayon::ThreadPoolBuilder::new()
                .num_threads(1)
                .build()
                .unwrap()
        };
        let fresh = pool().install(|| rasterize(&small, &opts(64), None).unwrap());
        let reused = pool().install(|| {
            let b = rasterize(&big, &opts(64), None).unwrap();
            assert!(
                b.chunks_exact(4).all(|p| p[3] != 0),
                "the first picture covers all"
            );
            rasterize(&small, &opts(64), None).unwrap()
        });
        assert!(
            fresh.chunks_exact(4).any(|p| p[3] == 0),
            "the second has background"
        );
        assert!(fresh == reused, "a reused buffer changed the picture");
    }

    #[test]
    fn translucent_over_opaque_any_order() {
        let front = square(0.5, [0, 0, 255, 128]);
        let back = square(0.0, [255, 0, 0, 255]);
        let a = Picture {
            tris: vec![front.clone(), back.clone()],
            points: vec![],
        };
        let b = Picture {
            tris: vec![back, front],
            points: vec![],
        };
        let ia = rasterize(&a, &opts(32), None).unwrap();
        let ib = rasterize(&b, &opts(32), None).unwrap();
        assert_eq!(ia, ib);
        let p = &ia[(16 * 32 + 16) * 4..(16 * 32 + 16) * 4 + 4];
        assert!(
            (i32::from(p[0]) - 127).abs() <= 1 && (i32::from(p[2]) - 128).abs() <= 1,
            "{p:?}"
        );
    }
}
