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
use wide::{f32x4, i32x4, u32x4};

pub mod scene;
pub mod svg;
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
/// Rows per band (a worker's unit). 32 rows: fewer triangles straddle two bands than with 24,
/// and 25 bands of an 800-pixel picture still balance two workers (251k gyroid, minimum of
/// interleaved runs: one thread raster 28.8 -> 27.6 ms, two threads 15.0 -> 14.4 ms; 48 rows:
/// one thread 27.1 ms, but two threads' median worse, 15.5 ms; 16 rows: 29.9 ms).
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

#[derive(Clone, Copy, Debug, PartialEq)]
struct Frag {
    key: f32,
    color: [u8; 4],
    mask: u8,
    /// Band-local pixel index.
    pixel: u32,
}

const LIMIT: f64 = 1_048_576.0; // 2^20 px: beyond that a vertex is dropped (overflow guard)

#[inline]
fn fixed(p: f64) -> Option<i32> {
    if p.is_finite() && p.abs() < LIMIT {
        // `round()` (half away from zero) without the libm call: `q - trunc(q)` is exact here.
        let q = p * SUB as f64;
        let t = q as i32;
        let frac = q - t as f64;
        Some(t + (frac >= 0.5) as i32 - (frac <= -0.5) as i32)
    } else {
        None
    }
}

/// Draws `pic` into a `height × width` straight RGBA8 buffer (row-major). `underlay`, if given,
/// is an RGBA8 picture of the same size painted first (instead of the background).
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
        })
    });
    let disc_bins = Bins::new(nb, 2, discs.len(), |g0, g1, st| {
        for d in &discs[g0 as usize..g1 as usize] {
            if let Some(rows) = disc_rows(d) {
                st.push(*d, (d.color[3] != 255) as u8, rows);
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
            t2 - t1,
            t0.elapsed() - t2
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

/// Primitives (numbered `0..n`) binned by band and slot, in chunks: for each chunk, a copy of
/// each primitive per band it meets, grouped by band, then by slot (a stable counting sort),
/// so a band reads a slot's primitives from memory in order, chunk by chunk, in drawing order.
/// The triangles' slots are depth buckets and [`TRANSLUCENT`], the discs' opaque and
/// translucent. (Sorted here, while a chunk's primitives are in the cache: a counting sort of
/// each band's copies moved every triangle once more; without it the raster phase of the 251k
/// gyroid takes 19.6 ms instead of 20.9 on one thread, medians of interleaved runs.)
struct Bins<T> {
    nslot: usize,
    chunks: Vec<Chunk<T>>,
}

/// One chunk's copies: band `b`, slot `q` is `items[start[b * nslot + q]..start[b * nslot + q
/// + 1]]`.
struct Chunk<T> {
    items: Vec<T>,
    start: Vec<u32>,
}

/// A chunk's primitives while binning, each with its lists (see [`Staged::push`]).
struct Staged<T> {
    nslot: usize,
    items: Vec<T>,
    lists: Vec<[u32; 2]>,
}

impl<T> Staged<T> {
    /// Stages `t` for slot `slot` of bands `b0..=b1`.
    #[inline(always)]
    fn push(&mut self, t: T, slot: u8, (b0, b1): (usize, usize)) {
        self.items.push(t);
        let l0 = b0 * self.nslot + slot as usize;
        self.lists
            .push([l0 as u32, (l0 + (b1 - b0 + 1) * self.nslot) as u32]);
    }
}

impl<T: Copy + Send + Sync> Bins<T> {
    /// `fill(g0, g1, staged)` pushes primitives `g0..g1` that are drawn, in order, with their
    /// slots (below `nslot`) and bands (below `nb`).
    fn new(
        nb: usize,
        nslot: usize,
        n: usize,
        fill: impl Fn(u32, u32, &mut Staged<T>) + Sync,
    ) -> Self {
        // (fewer than 2^16 per chunk: `u16` places below)
        const CHUNK: usize = 1 << 13;
        let chunks = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let (g0, g1) = (c * CHUNK, n.min((c + 1) * CHUNK));
                let mut st = Staged {
                    nslot,
                    items: Vec::with_capacity(g1 - g0),
                    lists: Vec::with_capacity(g1 - g0),
                };
                fill(g0 as u32, g1 as u32, &mut st);
                // Each primitive's lists `l0, l0 + nslot, ..` below `l1` (plain loops: an
                // iterator here ran 2% more instructions per picture).
                let mut start = vec![0u32; nb * nslot + 1];
                for &[l0, l1] in &st.lists {
                    let mut l = l0 as usize;
                    while l < l1 as usize {
                        start[l + 1] += 1;
                        l += nslot;
                    }
                }
                for i in 0..nb * nslot {
                    start[i + 1] += start[i];
                }
                // Which primitive goes to each place, then the copies in the places' order
                // (as fast as writing each copy to its place, and no unsafe code for an
                // uninitialised buffer).
                let mut next = start.clone();
                let mut src = vec![0u16; start[nb * nslot] as usize];
                for (i, &[l0, l1]) in st.lists.iter().enumerate() {
                    let mut l = l0 as usize;
                    while l < l1 as usize {
                        src[next[l] as usize] = i as u16;
                        next[l] += 1;
                        l += nslot;
                    }
                }
                let items = src.iter().map(|&i| st.items[i as usize]).collect();
                Chunk { items, start }
            })
            .collect();
        Bins { nslot, chunks }
    }

    /// Band `b`'s primitives of slot `q`, chunk by chunk.
    #[inline(always)]
    fn slot(&self, b: usize, q: u8) -> impl Iterator<Item = &[T]> + '_ {
        let l = b * self.nslot + q as usize;
        self.chunks
            .iter()
            .map(move |c| &c.items[c.start[l] as usize..c.start[l + 1] as usize])
    }
}

/// A projected vertex: fixed-point x, y and the depth key's `f32` bits; x is [`INVALID`] for a
/// vertex that is not drawn (not finite, too far out, behind the viewer).
type PxVert = [i32; 3];
const INVALID: i32 = i32::MIN;

/// Where a picture's triangles come from.
enum Source<'a> {
    /// A mesh layer's faces over its projected vertices, with one fill colour per face.
    Faces {
        pv: Vec<PxVert>,
        faces: &'a [[u32; 3]],
        fill: &'a [[u8; 4]],
    },
    /// Ready triangles (wire lines).
    Tris(Vec<Tri>),
}

/// The sources in drawing order; triangle `g` of the picture is found by its number.
#[derive(Default)]
struct Sources<'a> {
    src: Vec<Source<'a>>,
    /// `start[i]`: the number of the first triangle of source `i`; one more entry at the end.
    start: Vec<u32>,
}

impl<'a> Sources<'a> {
    fn push(&mut self, s: Source<'a>) {
        if self.start.is_empty() {
            self.start.push(0);
        }
        let n = match &s {
            Source::Faces { faces, .. } => faces.len(),
            Source::Tris(t) => t.len(),
        };
        let last = *self.start.last().unwrap();
        self.start.push(last + n as u32);
        self.src.push(s);
    }

    fn len(&self) -> usize {
        self.start.last().map_or(0, |&n| n as usize)
    }

    /// Calls `f` on each drawn triangle of `g0..g1`, in order (one loop per source).
    #[inline(always)]
    fn each(&self, g0: u32, g1: u32, mut f: impl FnMut(Tri)) {
        for (i, src) in self.src.iter().enumerate() {
            let (s0, s1) = (self.start[i], self.start[i + 1]);
            let (a, b) = (g0.max(s0), g1.min(s1));
            if a >= b {
                continue;
            }
            let (la, lb) = ((a - s0) as usize, (b - s0) as usize);
            match src {
                Source::Faces { pv, faces, fill } => {
                    for (face, c) in faces[la..lb].iter().zip(&fill[la..lb]) {
                        if let Some(t) = face_tri(pv, *face, *c) {
                            f(t);
                        }
                    }
                }
                Source::Tris(t) => t[la..lb].iter().for_each(|t| f(*t)),
            }
        }
    }
}

/// The triangle of face `f` with fill colour `c` over the projected vertices `pv`, or `None`
/// when it is not drawn (transparent, or a vertex not drawn).
#[inline(always)]
fn face_tri(pv: &[PxVert], f: [u32; 3], c: [u8; 4]) -> Option<Tri> {
    if c[3] == 0 {
        return None;
    }
    let (a, b, d) = (pv[f[0] as usize], pv[f[1] as usize], pv[f[2] as usize]);
    if a[0] == INVALID || b[0] == INVALID || d[0] == INVALID {
        return None;
    }
    let k = |v: PxVert| f32::from_bits(v[2] as u32);
    Some(Tri {
        x: [a[0], b[0], d[0]],
        y: [a[1], b[1], d[1]],
        k: [k(a), k(b), k(d)],
        color: u32::from_ne_bytes(c),
        bx: [0; 4],
    })
}

#[allow(clippy::too_many_arguments)]
fn line_quad(
    pa: Vec3,
    pb: Vec3,
    fr: &Framing,
    width: f64,
    bias: f64,
    c: [u8; 4],
    tris: &mut Vec<Tri>,
) {
    let a = fr.px(pa[0], pa[1]);
    let b = fr.px(pb[0], pb[1]);
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len = (dx * dx + dy * dy).sqrt();
    if !(len.is_finite() && pa[2].is_finite() && pb[2].is_finite()) || len == 0.0 {
        return;
    }
    let hw = width / 2.0;
    let (ux, uy) = (dx / len, dy / len);
    let (nx, ny) = (-uy * hw, ux * hw);
    // Square caps: extend by half the width, extrapolating the depth.
    let ext = hw / len;
    let ka = pa[2] + bias - ext * (pb[2] - pa[2]);
    let kb = pb[2] + bias + ext * (pb[2] - pa[2]);
    let a2 = [a[0] - ux * hw, a[1] - uy * hw];
    let b2 = [b[0] + ux * hw, b[1] + uy * hw];
    let corners = [
        ([a2[0] + nx, a2[1] + ny], ka),
        ([a2[0] - nx, a2[1] - ny], ka),
        ([b2[0] - nx, b2[1] - ny], kb),
        ([b2[0] + nx, b2[1] + ny], kb),
    ];
    let mut q = [([0i32; 2], 0f32); 4];
    for (i, (p, k)) in corners.iter().enumerate() {
        match (fixed(p[0]), fixed(p[1])) {
            (Some(x), Some(y)) => q[i] = ([x, y], *k as f32),
            _ => return,
        }
    }
    for [i, j, k] in [[0, 1, 2], [0, 2, 3]] {
        tris.push(Tri {
            x: [q[i].0[0], q[j].0[0], q[k].0[0]],
            y: [q[i].0[1], q[j].0[1], q[k].0[1]],
            k: [q[i].1, q[j].1, q[k].1],
            color: u32::from_ne_bytes(c),
            bx: [0; 4],
        });
    }
}

/// A depth plane over a box: `k_o + kx * (px - O.x) + ky * (py - O.y)` in pixel units.
#[derive(Clone, Copy)]
struct Plane {
    k_o: f32,
    kx: f32,
    ky: f32,
    /// The largest depth key of the triangle (nearest point).
    kmax: f32,
}

impl Plane {
    /// The depth key's change from a pixel's corner to each of its samples.
    #[inline(always)]
    fn sample_offsets(&self) -> [f32; NS] {
        std::array::from_fn(|s| {
            let (sx, sy) = sample_xy(s);
            self.kx * (sx as f32 / SUB as f32) + self.ky * (sy as f32 / SUB as f32)
        })
    }

    /// The key at the corner of the box's first pixel in row `j`.
    #[inline(always)]
    fn row_key(&self, j: usize) -> f32 {
        self.k_o + self.ky * j as f32
    }

    /// The keys of the samples of pixel `i` of a row whose [`Plane::row_key`] is `krow`
    /// (`koff`: [`Plane::sample_offsets`]), and the key at the pixel's centre (a translucent
    /// fragment's).
    #[inline(always)]
    fn pixel_keys(&self, koff: &[f32; NS], krow: f32, i: usize) -> ([f32; NS], f32) {
        let kp = krow + self.kx * i as f32;
        (koff.map(|k| kp + k), kp + 0.5 * (self.kx + self.ky))
    }
}

/// The three edge functions `A x + B y + C` of a small triangle (`i32`) at the samples of a
/// box's pixels, row by row: [`EdgeRows::next_row`] gives a row's first pixel, and
/// [`EdgeRows::mask`] a pixel's sample mask, stepping to the next pixel.
struct EdgeRows {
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
    fn new(ea: [i32; 3], eb: [i32; 3], ec: [i32; 3]) -> Self {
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
    fn next_row(&mut self) -> [i32x4; 3] {
        let e = std::array::from_fn(|k| self.off[k] + i32x4::splat(self.rowe[k]));
        for k in 0..3 {
            self.rowe[k] += self.down[k];
        }
        e
    }

    /// The sample mask of the pixel whose samples' edge functions are `e`, then `e` moved to
    /// the next pixel of the row.
    #[inline(always)]
    fn mask(&self, e: &mut [i32x4; 3]) -> u8 {
        // A sample is inside when no edge function is negative: no sign bit set.
        let m = ((e[0] | e[1] | e[2]).to_bitmask() ^ FULL as u32) as u8;
        for k in 0..3 {
            e[k] += self.step[k];
        }
        m
    }
}

/// The integer type of the edge functions (i32 for small triangles, i64 otherwise).
trait EdgeInt: Copy + PartialOrd + std::ops::Add<Output = Self> + std::ops::Mul<Output = Self> {
    const ZERO: Self;
    const MAX: Self;
    const MIN: Self;
    fn from_i64(v: i64) -> Self;
}

impl EdgeInt for i32 {
    const ZERO: Self = 0;
    const MAX: Self = i32::MAX;
    const MIN: Self = i32::MIN;
    #[inline(always)]
    fn from_i64(v: i64) -> Self {
        v as i32
    }
}

impl EdgeInt for i64 {
    const ZERO: Self = 0;
    const MAX: Self = i64::MAX;
    const MIN: Self = i64::MIN;
    #[inline(always)]
    fn from_i64(v: i64) -> Self {
        v
    }
}

/// The per-band sample buffers.
struct Band {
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

/// Depth buckets of the opaque triangles (their [`Bins`] slots, nearest first). 16: the
/// 251k gyroid in its marching-cubes order draws as fast as with 256 (with none, in the
/// reverse order, 12.4 -> 27.7 ms); faces shuffled, 16 buckets draw 0.5 ms slower than 32,
/// but in the mesh's order, 0.2 ms faster.
const NBUCKET: usize = 16;
/// The [`Bins`] slot of translucent triangles.
const TRANSLUCENT: u8 = NBUCKET as u8;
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
    static BAND_BUF: std::cell::RefCell<Band> = const { std::cell::RefCell::new(Band::EMPTY) };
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
    fn reset(&mut self, w: usize, rows: usize, y0: usize) {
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
    fn tri<const OPAQUE: bool>(&mut self, t: &Tri) {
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
            vis |= ((lo | hi << 4) as u64 & cols) << (BLK * j);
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
        let (mut x, mut y, mut k) = (
            t.x.map(|v| v as i64),
            t.y.map(|v| v as i64),
            t.k.map(|v| v as f64),
        );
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
        let (px0, px1, py0, py1) = (px0 as i64, px1 as i64, py0 as i64, py1 as i64);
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
            let not_top_left = !((dy > 0) | ((dy == 0) & (dx < 0))) as i64;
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
                hits |= ((m != 0) as u64) << i;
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
                        m |= (inside as u8) << s;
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

    fn disc(&mut self, d: &Disc, opaque: bool) {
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
                    m |= ((dx * dx + dy * dy <= r2) as u8) << s;
                }
                if m != 0 {
                    self.put(row + pxl as usize, m, &keys, d.k, d.color, opaque);
                }
            }
        }
    }

    /// The columns `[lo, hi)` of band row `r` that may hold samples or fragments.
    #[inline(always)]
    fn columns(&self, r: usize) -> (usize, usize) {
        let [lo, hi] = self.span[r];
        let lo = (lo as usize).min(self.w);
        (lo, (hi as usize).clamp(lo, self.w))
    }

    /// Composites the samples into straight RGBA8 pixels (`out`: zeroed on entry).
    fn resolve(&mut self, out: &mut [u8], bg: [u8; 4], under: Option<&[u8]>) {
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
                        sum[d] += colors[s][d] as u32;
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
    let a = c[3] as f32 * inv;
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

/// Encodes a straight RGBA8 buffer as PNG.
pub fn encode_png(rgba: &[u8], width: u32, height: u32) -> Result<Vec<u8>> {
    use image::ImageEncoder;
    if rgba.len() != width as usize * height as usize * 4 {
        return Err(Error::shape(
            "rgba",
            format!("expected {width} x {height} x 4 bytes, got {}", rgba.len()),
        ));
    }
    let mut buf = Vec::new();
    image::codecs::png::PngEncoder::new_with_quality(
        &mut buf,
        image::codecs::png::CompressionType::Fast,
        image::codecs::png::FilterType::Adaptive,
    )
    .write_image(rgba, width, height, image::ExtendedColorType::Rgba8)
    .map_err(|e| Error::Io(format!("PNG encoding failed: {e}")))?;
    Ok(buf)
}

/// Decodes a PNG into `(width, height, straight RGBA8)`.
pub fn decode_png(bytes: &[u8]) -> Result<(u32, u32, Vec<u8>)> {
    let img = image::load_from_memory_with_format(bytes, image::ImageFormat::Png)
        .map_err(|e| Error::value("png", format!("not a readable PNG: {e}")))?
        .to_rgba8();
    let (w, h) = img.dimensions();
    Ok((w, h, img.into_raw()))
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
            n_block += (nx as usize <= BLK && ny as usize <= BLK) as usize;
            let kmax = max3(t.k);
            let before = b.frags.len() + b.depth.iter().filter(|d| d.is_finite()).count();
            if opaque {
                a.tri::<true>(&t);
                b.draw::<true, false>(&t, bx, kmax, 0);
            } else {
                a.tri::<false>(&t);
                b.draw::<false, false>(&t, bx, kmax, 0);
            }
            n_drawn += (b.frags.len() + b.depth.iter().filter(|d| d.is_finite()).count() > before)
                as usize;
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
            (p[0] as i32 - 127).abs() <= 1 && (p[2] as i32 - 128).abs() <= 1,
            "{p:?}"
        );
    }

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
                ((c.iter().map(|x| x[d] as u32).sum::<u32>() + 2) / 4) as u8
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

    #[test]
    fn bins_keep_drawing_order_per_band_and_slot() {
        // Primitives over several chunks, some in more than one band, some not drawn.
        let (nb, nslot, n) = (5, 3, 20_000u32);
        let place = |g: u32| {
            let h = g.wrapping_mul(2_654_435_761);
            let b0 = (h >> 8) as usize % nb;
            let b1 = (b0 + (h >> 16) as usize % 3).min(nb - 1);
            (!h.is_multiple_of(7)).then_some(((h >> 4) as u8 % nslot as u8, (b0, b1)))
        };
        let bins = Bins::new(nb, nslot, n as usize, |g0, g1, st| {
            for g in g0..g1 {
                if let Some((q, rows)) = place(g) {
                    st.push(g, q, rows);
                }
            }
        });
        assert!(bins.chunks.len() > 1);
        for b in 0..nb {
            for q in 0..nslot as u8 {
                let got: Vec<u32> = bins.slot(b, q).flatten().copied().collect();
                let want: Vec<u32> = (0..n)
                    .filter(|&g| matches!(place(g), Some((p, (b0, b1))) if p == q && (b0..=b1).contains(&b)))
                    .collect();
                assert!(!want.is_empty());
                assert_eq!(got, want, "band {b} slot {q}");
            }
        }
    }

    #[test]
    fn png_roundtrip() {
        let px: Vec<u8> = (0..4 * 3 * 2).map(|i| i as u8 * 10).collect();
        let png = encode_png(&px, 3, 2).unwrap();
        let (w, h, back) = decode_png(&png).unwrap();
        assert_eq!((w, h), (3, 2));
        assert_eq!(back, px);
    }
}
