//! The interior test: which corners of a cell the trilinear interpolant connects through the
//! cell's inside.
//!
//! Exact sweep along z: on the horizontal slice at height `t` the interpolant is bilinear, with
//! corner values linear in `t`. Between the heights where a vertical edge crosses the level,
//! the corners' signs are fixed; two diagonal corners of one sign (the other diagonal of the
//! other sign) are joined in some slice of such an interval exactly when the slice saddle
//! `h(t) = p(t) q(t) - u(t) w(t)` (a quadratic) exceeds the level somewhere in it. Corners
//! joined in any slice, and the same corner in consecutive intervals, are one component. The
//! result is the connectivity of `{f > level}` (or of `{f <= level}`) in the closed cell, which
//! does not depend on the sweep direction: ties follow the same rule as everywhere else (a
//! value equal to the level is below it).

/// The component label (smallest member corner) of each corner of the chosen sign, `u8::MAX`
/// for the others. `r` holds the eight corner values minus the level.
pub(crate) fn components(r: &[f64; 8], positive: bool) -> [u8; 8] {
    fn find(p: &mut [u8; 48], mut x: u8) -> u8 {
        while p[x as usize] != x {
            x = p[x as usize];
        }
        x
    }
    fn union(p: &mut [u8; 48], a: u8, b: u8) {
        let (a, b) = (find(p, a), find(p, b));
        if a != b {
            p[a.max(b) as usize] = a.min(b);
        }
    }
    // Slice `s`: adjacent corners of the class are joined; an ambiguous diagonal pair `(a, b)`
    // (other diagonal `(u, w)`) when `joined(a, b, u, w)`. (The classes by reference: by
    // value, the interior test of a noisy volume's many ambiguous cells runs slower.)
    #[allow(clippy::trivially_copy_pass_by_ref)]
    fn link(
        p: &mut [u8; 48],
        s: u8,
        cls: &[bool; 4],
        joined: &dyn Fn(usize, usize, usize, usize) -> bool,
    ) {
        for (a, b) in [(0usize, 1usize), (1, 3), (3, 2), (2, 0)] {
            if cls[a] && cls[b] {
                union(p, 4 * s + a as u8, 4 * s + b as u8);
            }
        }
        for (a, b, u, w) in [(0usize, 3usize, 1usize, 2usize), (1, 2, 0, 3)] {
            if cls[a] && cls[b] && !cls[u] && !cls[w] && joined(a, b, u, w) {
                union(p, 4 * s + a as u8, 4 * s + b as u8);
            }
        }
    }
    #[allow(clippy::trivially_copy_pass_by_ref)]
    fn carry(p: &mut [u8; 48], s: u8, cls: &[bool; 4], prev: &[bool; 4]) {
        for c in 0..4 {
            if cls[c] && prev[c] {
                union(p, 4 * (s - 1) + c as u8, 4 * s + c as u8);
            }
        }
    }
    let class = |v: f64| if positive { v > 0.0 } else { v <= 0.0 };
    // Nodes: slice s (0 = bottom face, then intervals, last = top face), corner sc: 4 s + sc.
    let mut parent: [u8; 48] = std::array::from_fn(|i| i as u8);
    let r0: [f64; 4] = [r[0], r[1], r[2], r[3]];
    let r1: [f64; 4] = [r[4], r[5], r[6], r[7]];
    let c0 = r0.map(class);
    let c1 = r1.map(class);
    // Events: heights where a vertical edge changes class.
    let mut ev: [(f64, u8); 4] = [(0.0, 0); 4];
    let mut nev = 0;
    for sc in 0..4 {
        if c0[sc] != c1[sc] {
            let t = (r0[sc] / (r0[sc] - r1[sc])).clamp(0.0, 1.0);
            ev[nev] = (t, sc as u8);
            nev += 1;
        }
    }
    let ev = &mut ev[..nev];
    ev.sort_by(|a, b| a.0.total_cmp(&b.0));

    let d: [f64; 4] = std::array::from_fn(|i| r1[i] - r0[i]);
    // The faces themselves: the decider on exact corner values (as on the cube's surface).
    let face = |v: [f64; 4]| {
        move |a: usize, b: usize, u: usize, w: usize| {
            let (sd, od) = (v[a] * v[b], v[u] * v[w]);
            if positive {
                sd > od
            } else {
                sd >= od
            }
        }
    };
    let at = |c: usize, t: f64| r0[c] + t * d[c];
    // An open interval (lo, hi) of heights: joined if the slice saddle is on the class's side
    // of the level somewhere in it.
    let interval = |lo: f64, hi: f64| {
        move |a: usize, b: usize, u: usize, w: usize| {
            let h = |t: f64| at(a, t) * at(b, t) - at(u, t) * at(w, t);
            if h(lo) > 0.0 || h(hi) > 0.0 {
                return true;
            }
            let alpha = d[a] * d[b] - d[u] * d[w];
            let beta = r0[a] * d[b] + r0[b] * d[a] - r0[u] * d[w] - r0[w] * d[u];
            let tv = -beta / (2.0 * alpha);
            let vertex = alpha < 0.0 && tv > lo && tv < hi;
            if positive {
                vertex && h(tv) > 0.0
            } else {
                (vertex && h(tv) >= 0.0) || h(0.5 * (lo + hi)) >= 0.0
            }
        }
    };
    link(&mut parent, 0, &c0, &face(r0));
    let mut cls = c0;
    let mut prev = c0;
    let mut s: u8 = 0;
    let mut lo = 0.0f64;
    // For the closed set `{f <= level}` the slice at an event height counts too: the corners
    // crossing there are exactly at the level (think of the exact checkerboard, whose middle
    // slice is all at the level).
    let at_event = |t: f64| {
        move |a: usize, b: usize, u: usize, w: usize| {
            at(a, t) * at(b, t) - at(u, t) * at(w, t) >= 0.0
        }
    };
    let mut k = 0;
    loop {
        let hi = if k < nev { ev[k].0 } else { 1.0 };
        if hi > lo {
            s += 1;
            link(&mut parent, s, &cls, &interval(lo, hi));
            carry(&mut parent, s, &cls, &prev);
            prev = cls;
            lo = hi;
        }
        if k == nev {
            break;
        }
        let mut after = cls;
        while k < nev && ev[k].0 == hi {
            let sc = ev[k].1 as usize;
            after[sc] = !after[sc];
            k += 1;
        }
        if !positive && hi > 0.0 && hi < 1.0 {
            let evc: [bool; 4] = std::array::from_fn(|c| cls[c] || after[c]);
            s += 1;
            link(&mut parent, s, &evc, &at_event(hi));
            carry(&mut parent, s, &evc, &prev);
            prev = evc;
        }
        cls = after;
    }
    // Top face.
    s += 1;
    debug_assert_eq!(cls, c1);
    link(&mut parent, s, &c1, &face(r1));
    carry(&mut parent, s, &c1, &prev);
    let mut out = [u8::MAX; 8];
    for c in 0..4 {
        if c0[c] {
            out[c] = find(&mut parent, c as u8);
        }
        if c1[c] {
            out[c + 4] = find(&mut parent, 4 * s + c as u8);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn case4_tunnel_depends_on_values() {
        // Positive corners 0 and 7 (body diagonal).
        let sep = [1.0, -1.0, -1.0, -1.0, -1.0, -1.0, -1.0, 1.0];
        let c = components(&sep, true);
        assert_ne!(c[0], c[7]);
        let tube = [10.0, -1.0, -1.0, -1.0, -1.0, -1.0, -1.0, 10.0];
        let c = components(&tube, true);
        assert_eq!(c[0], c[7]);
        // The negative corners are always connected here.
        let n = components(&tube, false);
        assert!((1..7).all(|k| n[k] == n[1]));
    }

    #[test]
    fn exact_checkerboard_separates_positives() {
        let r = [1.0, -1.0, -1.0, 1.0, -1.0, 1.0, 1.0, -1.0];
        let c = components(&r, true);
        let p: Vec<u8> = [0, 3, 5, 6].iter().map(|&k| c[k]).collect();
        assert!(p[0] != p[1] && p[0] != p[2] && p[0] != p[3] && p[1] != p[2]);
        let n = components(&r, false);
        assert!([1, 2, 4, 7].iter().all(|&k| n[k] == n[1]));
    }
}
