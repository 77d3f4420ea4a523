//! Where a picture's triangles come from: mesh faces over their projected (fixed-point)
//! vertices, looked up by number when binned and drawn, and wire lines as ready quads.

use super::{Tri, SUB};
use crate::mesh::Vec3;
use crate::view::Framing;

pub(super) const LIMIT: f64 = 1_048_576.0; // 2^20 px: beyond that a vertex is dropped (overflow guard)

#[inline]
pub(super) fn fixed(p: f64) -> Option<i32> {
    if p.is_finite() && p.abs() < LIMIT {
        // `round()` (half away from zero) without the libm call: `q - trunc(q)` is exact here.
        let q = p * SUB as f64;
        let t = q as i32;
        let frac = q - f64::from(t);
        Some(t + i32::from(frac >= 0.5) - i32::from(frac <= -0.5))
    } else {
        None
    }
}

/// A projected vertex: fixed-point x, y and the depth key's `f32` bits; x is [`INVALID`] for a
/// vertex that is not drawn (not finite, too far out, behind the viewer).
pub(super) type PxVert = [i32; 3];
pub(super) const INVALID: i32 = i32::MIN;

/// Where a picture's triangles come from.
pub(super) enum Source<'a> {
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
pub(super) struct Sources<'a> {
    src: Vec<Source<'a>>,
    /// `start[i]`: the number of the first triangle of source `i`; one more entry at the end.
    start: Vec<u32>,
}

impl<'a> Sources<'a> {
    pub(super) fn push(&mut self, s: Source<'a>) {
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

    pub(super) fn len(&self) -> usize {
        self.start.last().map_or(0, |&n| n as usize)
    }

    /// Calls `f` on each drawn triangle of `g0..g1`, in order (one loop per source).
    #[inline(always)]
    pub(super) fn each(&self, g0: u32, g1: u32, mut f: impl FnMut(Tri)) {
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
pub(super) fn line_quad(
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
