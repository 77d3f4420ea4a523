//! Marching cubes 33 triangulations, generated rather than transcribed.
//!
//! For a cell configuration (the 8 corner signs, the asymptotic-decider bit of each ambiguous
//! face and the result of the interior test) the generator
//!
//! 1. cuts every face: one segment on a face with two cut edges; on an ambiguous face (four cut
//!    edges) two segments that isolate the positive corners, or the negative ones when the
//!    decider says the positive corners are joined;
//! 2. orients each segment so that the positive side lies on its left seen from outside, and
//!    chains the segments into closed loops on the cube's surface;
//! 3. caps each loop with a fan (`k` points give `k - 2` triangles, marching cubes' counts on
//!    smooth data), or with a centroid vertex for loops of eight points or more; or, where the
//!    interior test joins two same-sign surface regions through the cell, replaces the two
//!    caps between them by a tube (MC33's tunnels).
//!
//! Corners are numbered `x + 2y + 4z`; edges `4 * axis + (the other two coordinates)`: x-edges
//! `y + 2z`, y-edges `4 + x + 2z`, z-edges `8 + x + 2y`. Faces are `2 * axis + side`.

use std::sync::OnceLock;

/// Edges whose loops are longer than this get a centroid vertex instead of a fan.
const MAX_FAN: usize = 7;

/// The two corners of each edge (lower index first).
pub(crate) const EDGE_CORNERS: [[u8; 2]; 12] = {
    let mut t = [[0u8; 2]; 12];
    let mut e = 0;
    while e < 12 {
        let axis = e / 4;
        let a = (e % 4) as u8;
        let (b0, b1) = (a & 1, (a >> 1) & 1);
        let c0 = match axis {
            0 => (b0 << 1) | (b1 << 2),
            1 => b0 | (b1 << 2),
            _ => b0 | (b1 << 1),
        };
        t[e] = [c0, c0 | (1 << axis)];
        e += 1;
    }
    t
};

/// The corners of each face in cyclic order: diagonals are `(q0, q2)` and `(q1, q3)`.
pub(crate) const FACE_CORNERS: [[u8; 4]; 6] = {
    let mut t = [[0u8; 4]; 6];
    let mut f = 0;
    while f < 6 {
        let axis = f / 2;
        let side = (f % 2) as u8;
        let (u, v) = match axis {
            0 => (1, 2),
            1 => (0, 2),
            _ => (0, 1),
        };
        let cyc = [(0u8, 0u8), (1, 0), (1, 1), (0, 1)];
        let mut m = 0;
        while m < 4 {
            let (du, dv) = cyc[m];
            t[f][m] = (side << axis) | (du << u) | (dv << v);
            m += 1;
        }
        f += 1;
    }
    t
};

fn corner_pos(c: u8) -> [f64; 3] {
    [
        f64::from(c & 1),
        f64::from((c >> 1) & 1),
        f64::from((c >> 2) & 1),
    ]
}

fn edge_mid(e: u8) -> [f64; 3] {
    let [a, b] = EDGE_CORNERS[e as usize];
    let (p, q) = (corner_pos(a), corner_pos(b));
    [
        (p[0] + q[0]) / 2.0,
        (p[1] + q[1]) / 2.0,
        (p[2] + q[2]) / 2.0,
    ]
}

/// The two faces (as a bit mask) that contain edge `e`.
fn edge_faces(e: u8) -> u8 {
    let [a, b] = EDGE_CORNERS[e as usize];
    let mut m = 0;
    for (f, q) in FACE_CORNERS.iter().enumerate() {
        if q.contains(&a) && q.contains(&b) {
            m |= 1 << f;
        }
    }
    m
}

/// Whether the points on edges `a` and `b` lie on a common face: a chord between them would
/// lie in that face, where the neighbouring cell could use it too.
fn same_face(a: u8, b: u8) -> bool {
    edge_faces(a) & edge_faces(b) != 0
}

fn edge_between(c1: u8, c2: u8) -> u8 {
    let d = c1 ^ c2;
    debug_assert!(d.is_power_of_two());
    let axis = d.trailing_zeros() as u8;
    let lo = c1.min(c2);
    let bit = |k: u8| (lo >> k) & 1;
    match axis {
        0 => bit(1) + 2 * bit(2),
        1 => 4 + bit(0) + 2 * bit(2),
        _ => 8 + bit(0) + 2 * bit(1),
    }
}

/// The faces whose four corners alternate in sign (two cut diagonals): the decider's faces.
pub(crate) fn ambiguous_faces(signs: u8) -> u8 {
    let mut m = 0;
    for (f, q) in FACE_CORNERS.iter().enumerate() {
        let s = q.map(|c| (signs >> c) & 1);
        if s[0] == s[2] && s[1] == s[3] && s[0] != s[1] {
            m |= 1 << f;
        }
    }
    m
}

/// One way to triangulate a configuration.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Variant {
    /// First triangle in [`Tables::tris`].
    pub tri0: u32,
    /// First extra vertex in [`Tables::extras`].
    pub ext0: u16,
    /// The edges (bits 0..12) that the triangles use.
    pub used: u16,
    /// Number of triangles.
    pub ntri: u8,
    /// Number of extra (centroid) vertices; their ids are `12..12 + next`.
    pub next: u8,
    /// In [`Tables::hot`]: whether the key's configuration needs an interior test.
    pub test: bool,
}

// The hot table's entry stays small (it is read once per cell).
const _: () = assert!(std::mem::size_of::<Variant>() == 12);

/// An interior-test candidate: if corners `c1` and `c2` (same sign `sigma`, different regions
/// on the cube's surface) are connected through the cell, use variant `variant`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Candidate {
    /// `true`: the positive set (`f > level`) is tested, else the rest (`f <= level`).
    pub positive: bool,
    /// A corner of the first region.
    pub c1: u8,
    /// A corner of the second region.
    pub c2: u8,
}

/// The triangulations of one (signs, face bits) configuration.
#[derive(Debug, Clone, Default)]
pub(crate) struct Config {
    /// Interior-test candidates, tried in order; candidate `t` selects `variants[t + 1]`.
    pub cands: Vec<Candidate>,
    /// `variants[0]`: every loop capped; then one per candidate (a tube).
    pub variants: Vec<Variant>,
}

/// All configurations, by key ([`Tables::key`]: one per sign configuration and subset of its
/// ambiguous faces, 656 in all).
#[derive(Debug)]
pub(crate) struct Tables {
    /// Ambiguous-face mask per sign configuration.
    pub amb: [u8; 256],
    /// The first key of each sign configuration.
    off: [u16; 256],
    /// `PEXT[am * 64 + fb]`: the rank of face bits `fb` among the subsets of `am` (the bits
    /// of `fb` at `am`'s set bits, packed).
    pext: Vec<u8>,
    /// The configurations.
    pub cfg: Vec<Config>,
    /// Per key: the capped variant, marked when an interior test is needed (the hot loop reads
    /// only this compact array, 12 bytes per key, 8 KB in all: it stays in the L1 cache).
    pub hot: Vec<Variant>,
    /// Triangles: vertex ids `0..12` are edges, `12..` extra vertices of the variant.
    pub tris: Vec<[u8; 3]>,
    /// `tris` with the opposite winding (the last two corners swapped).
    pub tris_flip: Vec<[u8; 3]>,
    /// Extra vertices: the mask of the edges whose points they average.
    pub extras: Vec<u16>,
}

impl Tables {
    /// The key of sign configuration `signs` (whose ambiguous faces are `am`) with the face
    /// bits `fb` (a subset of `am`: the faces whose positive diagonal the decider joins).
    #[inline(always)]
    pub fn key(&self, signs: u8, am: u8, fb: u8) -> usize {
        let r = if am == 0 {
            0
        } else {
            self.pext[am as usize * 64 + fb as usize]
        };
        self.off[signs as usize] as usize + r as usize
    }
}

/// The tables, generated on first use (a few milliseconds).
pub(crate) fn tables() -> &'static Tables {
    static T: OnceLock<Tables> = OnceLock::new();
    T.get_or_init(build)
}

struct Uf([u8; 8]);
impl Uf {
    fn new() -> Self {
        Uf([0, 1, 2, 3, 4, 5, 6, 7])
    }
    fn find(&mut self, mut x: u8) -> u8 {
        while self.0[x as usize] != x {
            x = self.0[x as usize];
        }
        x
    }
    fn union(&mut self, a: u8, b: u8) {
        let (a, b) = (self.find(a), self.find(b));
        if a != b {
            self.0[a.max(b) as usize] = a.min(b);
        }
    }
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn dist2(a: u8, b: u8) -> f64 {
    let d = sub(edge_mid(a), edge_mid(b));
    dot(d, d)
}

/// Orients the segment between the points on edges `ep`, `eq` of face `f` so that corner `c`
/// lies on its left (seen from outside) when `c` is positive, on its right otherwise.
fn orient(ep: u8, eq: u8, c: u8, positive: bool, f: usize) -> (u8, u8) {
    let (p, q) = (edge_mid(ep), edge_mid(eq));
    let m = [
        (p[0] + q[0]) / 2.0,
        (p[1] + q[1]) / 2.0,
        (p[2] + q[2]) / 2.0,
    ];
    let mut n = [0.0; 3];
    n[f / 2] = if f.is_multiple_of(2) { -1.0 } else { 1.0 };
    let side = dot(cross(sub(q, p), n), sub(corner_pos(c), m));
    debug_assert!(side != 0.0);
    if (side > 0.0) == positive {
        (ep, eq)
    } else {
        (eq, ep)
    }
}

/// The oriented loops of a configuration.
pub(crate) fn loops(signs: u8, facebits: u8) -> Vec<Vec<u8>> {
    let pos = |c: u8| (signs >> c) & 1 == 1;
    let mut next = [u8::MAX; 12];
    let mut add = |(a, b): (u8, u8)| {
        assert_eq!(
            next[a as usize],
            u8::MAX,
            "edge point with two outgoing segments"
        );
        next[a as usize] = b;
    };
    for (f, q) in FACE_CORNERS.iter().enumerate() {
        let s = q.map(pos);
        let e: [u8; 4] = std::array::from_fn(|m| edge_between(q[m], q[(m + 1) % 4]));
        let cut: Vec<usize> = (0..4).filter(|&m| s[m] != s[(m + 1) % 4]).collect();
        match cut.len() {
            0 => {}
            2 => {
                let c = *q.iter().find(|&&c| pos(c)).expect("a positive corner");
                add(orient(e[cut[0]], e[cut[1]], c, true, f));
            }
            4 => {
                let joined = (facebits >> f) & 1 == 1;
                for m in 0..4 {
                    // Isolate the positive corners when separated, the negative ones when joined.
                    if s[m] != joined {
                        add(orient(e[(m + 3) % 4], e[m], q[m], s[m], f));
                    }
                }
            }
            _ => unreachable!(),
        }
    }
    let mut seen = [false; 12];
    let mut out = Vec::new();
    for start in 0..12u8 {
        if next[start as usize] == u8::MAX || seen[start as usize] {
            continue;
        }
        let mut l = vec![];
        let mut e = start;
        while !seen[e as usize] {
            seen[e as usize] = true;
            l.push(e);
            e = next[e as usize];
            assert_ne!(e, u8::MAX, "open loop");
        }
        assert_eq!(e, start, "segments do not chain into loops");
        out.push(l);
    }
    out
}

fn cap(l: &[u8], tris: &mut Vec<[u8; 3]>, extras: &mut Vec<u16>, ext0: usize) {
    let m = l.len();
    // A fan from the first apex whose chords leave every face (no chord may lie in a face).
    let apex = (0..m).find(|&a| (2..m - 1).all(|i| !same_face(l[a], l[(a + i) % m])));
    match apex {
        Some(a) if m <= MAX_FAN => {
            for i in 1..m - 1 {
                tris.push([l[a], l[(a + i) % m], l[(a + i + 1) % m]]);
            }
        }
        _ => {
            let x = 12 + (extras.len() - ext0) as u8;
            extras.push(l.iter().fold(0u16, |msk, &e| msk | (1 << e)) | TOWARD_CENTRE);
            for i in 0..m {
                tris.push([l[i], l[(i + 1) % m], x]);
            }
        }
    }
}

/// Joins loops `a` and `b` (both in their own orientation) by a strip of `|a| + |b|` triangles
/// whose rungs never join two points of one face; the shortest such strip. `None` if there is
/// none.
fn tube(a: &[u8], b: &[u8]) -> Option<Vec<[u8; 3]>> {
    let b: Vec<u8> = b.iter().rev().copied().collect();
    let (na, nb) = (a.len(), b.len());
    let mut best: Option<(f64, Vec<[u8; 3]>)> = None;
    for i0 in 0..na {
        for j0 in 0..nb {
            let av = |i: usize| a[(i0 + i) % na];
            let bv = |j: usize| b[(j0 + j) % nb];
            // The strip starts with a triangle on `a` and ends with one on `b`, so no rung
            // comes twice (every strip has such a start).
            let ok = |i: usize, j: usize| {
                let again = (i == na && j == 0) || (i == 0 && j > 0);
                !again && !same_face(av(i), bv(j))
            };
            if !ok(0, 0) {
                continue;
            }
            // cost[i][j]: shortest strip from rung (0, 0) to rung (i, j); back pointers.
            let mut cost = vec![vec![f64::INFINITY; nb + 1]; na + 1];
            let mut from_a = vec![vec![false; nb + 1]; na + 1];
            cost[0][0] = 0.0;
            for i in 0..=na {
                for j in 0..=nb {
                    if (i, j) == (0, 0) || !(ok(i, j) || (i, j) == (na, nb)) {
                        continue;
                    }
                    let len = dist2(av(i), bv(j)).sqrt();
                    if i > 0 && (i, j) != (na, nb) && cost[i - 1][j] + len < cost[i][j] {
                        cost[i][j] = cost[i - 1][j] + len;
                        from_a[i][j] = true;
                    }
                    if j > 0 && cost[i][j - 1] + len < cost[i][j] {
                        cost[i][j] = cost[i][j - 1] + len;
                        from_a[i][j] = false;
                    }
                }
            }
            let c = cost[na][nb];
            if c.is_finite() && best.as_ref().is_none_or(|(bc, _)| c < *bc - 1e-12) {
                let (mut i, mut j) = (na, nb);
                let mut t = vec![];
                while (i, j) != (0, 0) {
                    if from_a[i][j] {
                        t.push([av(i - 1), av(i), bv(j)]);
                        i -= 1;
                    } else {
                        t.push([bv(j - 1), av(i), bv(j)]);
                        j -= 1;
                    }
                }
                t.reverse();
                best = Some((c, t));
            }
        }
    }
    best.map(|(_, t)| t)
}

/// Extra-vertex flag: the vertex is pulled halfway toward the cell's centre.
pub(crate) const TOWARD_CENTRE: u16 = 1 << 15;

/// A tube through a ring of extra vertices (the midpoints of a loft's rungs, pulled toward the
/// cell's centre) where no strip avoids chords in the faces (7.4.2, ...): `3 (|a| + |b|)`
/// triangles, every edge unique to the cell.
fn ring_tube(a: &[u8], b: &[u8], tris: &mut Vec<[u8; 3]>, extras: &mut Vec<u16>, ext0: usize) {
    // (cost, steps: advance along `a`?, rung (i, j) before the step)
    type Loft = (f64, Vec<(bool, usize, usize)>);
    let b: Vec<u8> = b.iter().rev().copied().collect();
    let (na, nb) = (a.len(), b.len());
    // The shortest plain loft, starting on `a` and ending on `b`.
    let mut best: Option<Loft> = None;
    for i0 in 0..na {
        for j0 in 0..nb {
            let (mut i, mut j, mut cost, mut steps) = (0, 0, 0.0, vec![]);
            while (i, j) != (na, nb) {
                let adv_a = if i == na || (j == 0 && i + 1 == na) {
                    false
                } else if j == nb || i == 0 {
                    true
                } else {
                    dist2(a[(i0 + i + 1) % na], b[(j0 + j) % nb])
                        <= dist2(a[(i0 + i) % na], b[(j0 + j + 1) % nb])
                };
                steps.push((adv_a, i, j));
                if adv_a {
                    i += 1;
                } else {
                    j += 1;
                }
                cost += dist2(a[(i0 + i) % na], b[(j0 + j) % nb]).sqrt();
            }
            if best.as_ref().is_none_or(|(c, _)| cost < *c - 1e-12) {
                best = Some((
                    cost,
                    steps
                        .into_iter()
                        .map(|(f, i, j)| (f, (i0 + i) % na, (j0 + j) % nb))
                        .collect(),
                ));
            }
        }
    }
    let (_, steps) = best.expect("a loft");
    let n = steps.len();
    // Ring vertex t: midpoint of rung t (the rung before step t).
    let base = 12 + (extras.len() - ext0) as u8;
    for &(_, i, j) in &steps {
        extras.push((1u16 << a[i]) | (1u16 << b[j]) | TOWARD_CENTRE);
    }
    for (t, &(adv_a, i, j)) in steps.iter().enumerate() {
        let (m0, m1) = (base + t as u8, base + ((t + 1) % n) as u8);
        if adv_a {
            let (ai, ai1, bj) = (a[i], a[(i + 1) % na], b[j]);
            tris.extend([[ai, ai1, m1], [ai, m1, m0], [m0, m1, bj]]);
        } else {
            let (ai, bj, bj1) = (a[i], b[j], b[(j + 1) % nb]);
            tris.extend([[m0, ai, m1], [bj, m0, m1], [bj, m1, bj1]]);
        }
    }
}

fn build() -> Tables {
    let mut amb = [0u8; 256];
    let mut cfg = Vec::new();
    let mut off = [0u16; 256];
    let mut tris = Vec::new();
    let mut extras = Vec::new();
    for signs in 0..=255u8 {
        let am = ambiguous_faces(signs);
        amb[signs as usize] = am;
        off[signs as usize] = u16::try_from(cfg.len()).expect("keys fit u16");
        if signs == 0 || signs == 255 {
            cfg.push(Config::default());
            continue;
        }
        // The subsets of `am` in increasing order: their ranks are `PEXT`'s.
        for fb in (0..64u8).filter(|fb| fb & !am == 0) {
            let ls = loops(signs, fb);
            let pos = |c: u8| (signs >> c) & 1 == 1;
            let mut uf = Uf::new();
            for ec in EDGE_CORNERS {
                if pos(ec[0]) == pos(ec[1]) {
                    uf.union(ec[0], ec[1]);
                }
            }
            for (f, q) in FACE_CORNERS.iter().enumerate() {
                if am & (1 << f) != 0 {
                    let joined = (fb >> f) & 1 == 1;
                    // Join the diagonal of the sign the decider connects.
                    let (d0, d1) = ((q[0], q[2]), (q[1], q[3]));
                    let d = if pos(q[0]) == joined { d0 } else { d1 };
                    uf.union(d.0, d.1);
                }
            }
            // Each loop: (positive corner, negative corner) next to it, and their regions.
            let sides: Vec<(u8, u8, u8, u8)> = ls
                .iter()
                .map(|l| {
                    let [c0, c1] = EDGE_CORNERS[l[0] as usize];
                    let (p, n) = if pos(c0) { (c0, c1) } else { (c1, c0) };
                    (p, n, uf.find(p), uf.find(n))
                })
                .collect();
            let mut c = Config::default();
            let mut pairs = vec![];
            for a in 0..ls.len() {
                for b in a + 1..ls.len() {
                    let (pa, na, rpa, rna) = sides[a];
                    let (pb, nb, rpb, rnb) = sides[b];
                    let cand = if rna == rnb && rpa != rpb {
                        Candidate {
                            positive: true,
                            c1: pa,
                            c2: pb,
                        }
                    } else if rpa == rpb && rna != rnb {
                        Candidate {
                            positive: false,
                            c1: na,
                            c2: nb,
                        }
                    } else {
                        continue;
                    };
                    c.cands.push(cand);
                    pairs.push((a, b));
                }
            }
            let mut variant = |tubed: Option<(usize, usize)>| {
                let (tri0, ext0) = (tris.len(), extras.len());
                for (k, l) in ls.iter().enumerate() {
                    match tubed {
                        Some((a, b)) if k == a => match tube(&ls[a], &ls[b]) {
                            Some(t) => tris.extend(t),
                            None => ring_tube(&ls[a], &ls[b], &mut tris, &mut extras, ext0),
                        },
                        Some((_, b)) if k == b => {}
                        _ => cap(l, &mut tris, &mut extras, ext0),
                    }
                }
                let used = tris[tri0..]
                    .as_flattened()
                    .iter()
                    .filter(|&&id| id < 12)
                    .fold(0u16, |m, &id| m | 1 << id);
                Variant {
                    tri0: tri0 as u32,
                    ext0: u16::try_from(ext0).expect("extra vertices fit u16"),
                    used,
                    ntri: u8::try_from(tris.len() - tri0).expect("triangles per cell fit u8"),
                    next: u8::try_from(extras.len() - ext0).expect("extras per cell fit u8"),
                    test: false,
                }
            };
            c.variants.push(variant(None));
            for &p in &pairs {
                c.variants.push(variant(Some(p)));
            }
            cfg.push(c);
        }
    }
    let hot = cfg
        .iter()
        .map(|c| Variant {
            test: !c.cands.is_empty(),
            ..c.variants.first().copied().unwrap_or_default()
        })
        .collect();
    let pext = (0..64 * 64)
        .map(|k| {
            let (am, fb) = (k / 64, k % 64);
            let mut r = 0;
            for f in (0..6).rev() {
                if am & (1 << f) != 0 {
                    r = r << 1 | (fb >> f) & 1;
                }
            }
            r as u8
        })
        .collect();
    Tables {
        amb,
        off,
        pext,
        cfg,
        hot,
        tris_flip: tris.iter().map(|&[a, b, c]| [a, c, b]).collect(),
        tris,
        extras,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edges_and_faces_are_consistent() {
        for (e, [a, b]) in EDGE_CORNERS.iter().enumerate() {
            assert_eq!(edge_between(*a, *b) as usize, e);
        }
        for q in FACE_CORNERS {
            for m in 0..4 {
                assert_eq!((q[m] ^ q[(m + 1) % 4]).count_ones(), 1);
            }
        }
    }

    #[test]
    fn single_corner_triangle_faces_away_from_it() {
        let t = tables();
        let v = t.cfg[t.key(1, 0, 0)].variants[0];
        assert_eq!(v.ntri, 1);
        let [a, b, c] = t.tris[v.tri0 as usize].map(edge_mid);
        let n = cross(sub(b, a), sub(c, b));
        assert!(n.iter().all(|&x| x > 0.0), "{n:?}");
    }

    #[test]
    fn keys_are_dense_and_distinct() {
        let t = tables();
        let mut seen = vec![false; t.cfg.len()];
        for signs in 0..=255u8 {
            let am = t.amb[signs as usize];
            for fb in (0..64u8).filter(|fb| fb & !am == 0) {
                let k = t.key(signs, am, fb);
                assert!(!seen[k], "key {k} twice");
                seen[k] = true;
            }
        }
        assert!(seen.iter().all(|&s| s));
        assert_eq!(t.cfg.len(), 656);
        assert_eq!(t.hot.len(), 656);
    }

    #[test]
    fn triangle_counts_of_unambiguous_cases() {
        // MC base cases 1, 2, 5, 8, 9, 11, 14 in some orientation.
        let t = tables();
        for (signs, n) in [
            (1u8, 1),
            (3, 2),
            (7, 3),
            (15, 2),
            (0b1011_0001, 4),
            (0b0111_0001, 4),
        ] {
            assert_eq!(t.amb[signs as usize], 0);
            assert_eq!(
                t.cfg[t.key(signs, 0, 0)].variants[0].ntri,
                n,
                "signs {signs}"
            );
        }
    }
}
