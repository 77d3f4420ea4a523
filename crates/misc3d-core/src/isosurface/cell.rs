//! One cell: its case from the corners' codes, the asymptotic decider on its ambiguous faces
//! and the interior test, then its triangles (and MC33's extra vertices) from the tables.

use super::gather::ChunkOut;
use super::{interior, table, Ctx, Sample};

const NONE: u32 = u32::MAX;

impl<T: Sample> Ctx<'_, T> {
    #[allow(clippy::too_many_arguments)]
    pub(super) fn cell(
        &self,
        tb: &table::Tables,
        id: impl Fn(usize) -> u32,
        out: &mut ChunkOut,
        p: [usize; 3],
        case: u8,
    ) {
        let am = tb.amb[case as usize];
        // The corner values, and the asymptotic decider on the ambiguous faces, branch-free
        // (on noisy data which faces are ambiguous is a coin toss): bit f when the face's
        // positive diagonal's product exceeds the other's (ties count as separated).
        let mut r = [0.0f64; 8];
        let mut fb = 0u8;
        if am != 0 {
            r = self.corners(p);
            for (f, q) in table::FACE_CORNERS.iter().enumerate() {
                let q = q.map(|c| c as usize);
                let (d02, d13) = (r[q[0]] * r[q[2]], r[q[1]] * r[q[3]]);
                let pos = (case >> q[0]) & 1 == 1;
                fb |= u8::from((pos & (d02 > d13)) | (!pos & (d13 > d02))) << f;
            }
            fb &= am;
        }
        let key = tb.key(case, am, fb);
        let mut v = tb.hot[key];
        if v.test {
            let cfg = &tb.cfg[key];
            if am == 0 {
                r = self.corners(p);
            }
            let mut comp: [Option<[u8; 8]>; 2] = [None, None];
            for (t, cd) in cfg.cands.iter().enumerate() {
                let slot = usize::from(cd.positive);
                let cc = *comp[slot].get_or_insert_with(|| interior::components(&r, cd.positive));
                if cc[cd.c1 as usize] == cc[cd.c2 as usize] {
                    v = cfg.variants[t + 1];
                    break;
                }
            }
        }
        // This cell's edge vertices: each edge the triangles use, once (the variant's mask).
        let mut local = [NONE; 16];
        let mut used = v.used;
        while used != 0 {
            let e = used.trailing_zeros() as usize;
            used &= used - 1;
            local[e] = id(e);
        }
        // Triangles in output winding (the table's or its mirror, chosen once per volume).
        let tris = if self.flip { &tb.tris_flip } else { &tb.tris };
        let ts = &tris[v.tri0 as usize..v.tri0 as usize + v.ntri as usize];
        if v.next == 0 {
            let id = |c: u8| local[c as usize & 15];
            out.faces
                .extend(ts.iter().map(|t| [id(t[0]), id(t[1]), id(t[2])]));
        } else {
            self.cell_extras(tb, v, p, &local, ts, out);
        }
    }

    /// The rest of [`Ctx::cell`] for a variant with extra (centroid) vertices: creates them,
    /// then the triangles, whose ids `12..` are those vertices.
    #[inline(never)]
    fn cell_extras(
        &self,
        tb: &table::Tables,
        v: table::Variant,
        p: [usize; 3],
        local: &[u32; 16],
        ts: &[[u8; 3]],
        out: &mut ChunkOut,
    ) {
        let mut ext = [0u32; 32];
        let ext0 = v.ext0 as usize;
        for (x, m) in tb.extras[ext0..ext0 + v.next as usize].iter().enumerate() {
            let (mut ps, mut ns, mut cnt) = ([0.0f64; 3], [0.0f64; 3], 0.0);
            let mut first = None;
            for e in 0..12 {
                if m & (1 << e) != 0 {
                    let (axis, q) = edge_origin(e, p);
                    let (pp, nn) = self.edge_point(axis, q);
                    first.get_or_insert(nn);
                    for a in 0..3 {
                        ps[a] += pp[a];
                        ns[a] += nn[a];
                    }
                    cnt += 1.0;
                }
            }
            let mut len = (ns[0] * ns[0] + ns[1] * ns[1] + ns[2] * ns[2]).sqrt();
            if len < 1e-9 {
                // Opposite normals cancel (a ring vertex between two sheets): take one.
                ns = first.unwrap_or([1.0, 0.0, 0.0]);
                len = 1.0;
            }
            let mut pos = ps.map(|c| c / cnt);
            if m & table::TOWARD_CENTRE != 0 {
                for a in 0..3 {
                    let g = self.g[a];
                    let centre = 0.5 * (g[p[a]] + g[p[a] + 1]);
                    pos[a] = 0.5 * pos[a] + 0.5 * centre;
                }
            }
            out.verts.push(self.out(pos));
            out.norms.push(self.out(ns.map(|c| c / len)));
            if self.block.is_some() {
                self.key_extra(p, x, out);
            }
            ext[x] = (out.verts.len() - 1) as u32;
        }
        let id = |i: u8| {
            if i >= 12 {
                ext[(i - 12) as usize]
            } else {
                local[i as usize]
            }
        };
        out.faces.extend(ts.iter().map(|t| t.map(id)));
    }
}

/// The grid point an edge starts from, and its axis.
#[inline]
pub(super) const fn edge_origin(e: usize, p: [usize; 3]) -> (usize, [usize; 3]) {
    let axis = e / 4;
    let (b0, b1) = (e & 1, (e >> 1) & 1);
    let [i, j, k] = p;
    let q = match axis {
        0 => [i, j + b0, k + b1],
        1 => [i + b0, j, k + b1],
        _ => [i + b0, j + b1, k],
    };
    (axis, q)
}
