//! The field's arithmetic on a volume's context: values less the level, a cell's corners,
//! gradients (central differences, one-sided at walls and next to NaN), and the points where
//! the level cuts an edge, with their interpolated normals, in the output axis order.

use super::{Ctx, Sample};

/// The stand-in for an infinite value (less the level) in the arithmetic of a cell's face
/// decider and interior test.
///
/// `+inf` is above every finite level and `-inf` below (as numpy's comparisons say), so the
/// sign codes take infinities as they are; but `inf / inf`, `inf - inf` and `0 * inf` are NaN,
/// which would stall the interior test's sweep (and put vertices at NaN). There an infinite
/// value is `±INF_STAND_IN`: far beyond the values data hold, small enough that products of
/// two of them and their sums stay finite; every decision is then the same deterministic one
/// for the two cells that share a face, so the mesh stays closed. (The edge points themselves
/// are placed exactly: see [`Ctx::edge_point_raw`].)
const INF_STAND_IN: f64 = 1e150;

/// `r`, with an infinity replaced by [`INF_STAND_IN`] of its sign (NaN and finite values
/// unchanged).
#[inline(always)]
fn finite(r: f64) -> f64 {
    if r.is_infinite() {
        INF_STAND_IN.copysign(r)
    } else {
        r
    }
}

/// Output axis orders of [`Ctx::emit_in`]: internal axes reversed (a C-order volume), the
/// same (Fortran order), or another permutation.
pub(super) const REVERSED: u8 = 0;
pub(super) const SAME: u8 = 1;
pub(super) const PERMUTED: u8 = 2;

/// A row of edges of a contiguous volume whose ends lie inside the grid in y and z: the
/// flat index of the row's first point, the offset of an edge's far end, and the
/// central-difference reciprocals in y and z at both ends.
pub(super) struct FlatRow {
    pub(super) row0: usize,
    pub(super) far: usize,
    pub(super) inv: [[f64; 2]; 2],
}

/// An edge point before its normal is normalised (see [`Ctx::edge_point_raw`]).
#[derive(Clone, Copy, Default)]
pub(super) struct RawPoint {
    pub(super) pos: [f64; 3],
    /// The interpolated gradient, negated.
    n: [f64; 3],
    /// Whether the field falls along the edge (the fallback normal's direction).
    falling: bool,
}

impl RawPoint {
    /// The unit normal: `n` normalised, or the edge's direction toward decreasing values
    /// when `n` is zero or not finite.
    #[inline(always)]
    pub(super) fn normal(&self, axis: usize) -> [f64; 3] {
        let [n0, n1, n2] = self.n;
        let len = (n0 * n0 + n1 * n1 + n2 * n2).sqrt();
        if len > 0.0 && len.is_finite() {
            let inv = 1.0 / len;
            [n0 * inv, n1 * inv, n2 * inv]
        } else {
            let d = if self.falling { 1.0 } else { -1.0 };
            [0, 1, 2].map(|a| if a == axis { d } else { 0.0 })
        }
    }
}

impl<T: Sample> Ctx<'_, T> {
    #[inline(always)]
    fn r(&self, p: [usize; 3]) -> f64 {
        match self.fast {
            Some((d, st)) => d[p[0] * st[0] + p[1] * st[1] + p[2] * st[2]].to_f64() - self.level,
            None => self.v[p].to_f64() - self.level,
        }
    }

    /// The values (less the level) at the eight corners of the cell at `p`.
    #[inline(always)]
    pub(super) fn corners(&self, p: [usize; 3]) -> [f64; 8] {
        match self.fast {
            Some((d, st)) => {
                let b = p[0] * st[0] + p[1] * st[1] + p[2] * st[2];
                let c = &d[b..=b + self.coff[7]];
                self.coff.map(|o| finite(c[o].to_f64() - self.level))
            }
            None => std::array::from_fn(|c| {
                finite(self.r([p[0] + (c & 1), p[1] + (c >> 1 & 1), p[2] + (c >> 2 & 1)]))
            }),
        }
    }

    /// The field's gradient at grid point `p`: central differences inside the grid, one-sided
    /// (or 0) at the walls and next to NaNs.
    #[inline(always)]
    fn grad(&self, p: [usize; 3]) -> [f64; 3] {
        let inside = p[0] > 0
            && p[0] + 1 < self.n[0]
            && p[1] > 0
            && p[1] + 1 < self.n[1]
            && p[2] > 0
            && p[2] + 1 < self.n[2];
        // Fast path: central differences inside a contiguous volume, read straight from
        // memory (the same arithmetic as `grad_slow`'s central differences, so the same bits).
        if let (true, Some((d, st))) = (inside, self.fast) {
            let b = p[0] * st[0] + p[1] * st[1] + p[2] * st[2];
            let c = |a: usize| (d[b + st[a]].to_f64() - d[b - st[a]].to_f64()) * self.inv2[a][p[a]];
            let (gx, gy, gz) = (c(0), c(1), c(2));
            if gx.is_finite() && gy.is_finite() && gz.is_finite() {
                return [gx, gy, gz];
            }
        }
        self.grad_slow(p, inside)
    }

    #[inline(never)]
    fn grad_slow(&self, p: [usize; 3], inside: bool) -> [f64; 3] {
        let mut g = [0.0; 3];
        if inside {
            let raw = |q: [usize; 3]| match self.fast {
                Some((d, st)) => d[q[0] * st[0] + q[1] * st[1] + q[2] * st[2]].to_f64(),
                None => self.v[q].to_f64(),
            };
            for (a, ga) in g.iter_mut().enumerate() {
                let (mut lo, mut hi) = (p, p);
                lo[a] -= 1;
                hi[a] += 1;
                *ga = (raw(hi) - raw(lo)) * self.inv2[a][p[a]];
            }
            if g.iter().all(|v| v.is_finite()) {
                return g;
            }
        }
        match self.fast {
            Some((d, st)) => {
                let b = p[0] * st[0] + p[1] * st[1] + p[2] * st[2];
                // (the same values as `self.r`, from flat indices)
                let at = |a: usize, q: usize| {
                    let f = b + q * st[a] - p[a] * st[a];
                    d[f].to_f64() - self.level
                };
                self.one_sided(p, &mut g, at);
            }
            None => self.one_sided(p, &mut g, |a, q| {
                let mut pp = p;
                pp[a] = q;
                self.r(pp)
            }),
        }
        g
    }

    /// Per axis, the first finite of the central, forward and backward differences at `p`
    /// (each computed only when the one before it is missing or not finite), else 0; `at(a,
    /// q)` is the value (less the level) at `p` moved to `q` along axis `a`.
    #[inline(always)]
    fn one_sided(&self, p: [usize; 3], g: &mut [f64; 3], at: impl Fn(usize, usize) -> f64) {
        for (a, ga) in g.iter_mut().enumerate() {
            let (n, x, c) = (self.n[a], self.g[a], p[a]);
            let diff = |hi: usize, lo: usize| (at(a, hi) - at(a, lo)) / (x[hi] - x[lo]);
            let finite = |v: &f64| v.is_finite();
            *ga = (c > 0 && c + 1 < n)
                .then(|| diff(c + 1, c - 1))
                .filter(finite)
                .or_else(|| (c + 1 < n).then(|| diff(c + 1, c)).filter(finite))
                .or_else(|| (c > 0).then(|| diff(c, c - 1)).filter(finite))
                .unwrap_or(0.0);
        }
    }

    /// Position and unit normal of the point on the edge from `p` along `axis`, in the
    /// internal axis order (kept in registers: no permuted stores in the hot path).
    #[inline(always)]
    pub(super) fn edge_point(&self, axis: usize, p: [usize; 3]) -> ([f64; 3], [f64; 3]) {
        let raw = self.edge_point_at(axis, p);
        (raw.pos, raw.normal(axis))
    }

    /// [`Ctx::edge_point`] before its normal is normalised, from the grid (any layout, any
    /// point).
    #[inline(always)]
    pub(super) fn edge_point_at(&self, axis: usize, p: [usize; 3]) -> RawPoint {
        let mut q = p;
        q[axis] += 1;
        let (g0, g1) = (self.grad(p), self.grad(q));
        let (r0, r1) = (self.r(p), self.r(q));
        self.edge_point_raw(axis, p, [g0, g1], [r0, r1])
    }

    /// The position of the edge point and its interpolated, not yet normalised, normal, from
    /// the gradients and the values (less the level) at the ends.
    #[inline(always)]
    pub(super) fn edge_point_raw(
        &self,
        axis: usize,
        p: [usize; 3],
        [g0, g1]: [[f64; 3]; 2],
        [r0, r1]: [f64; 2],
    ) -> RawPoint {
        let mut s = r0 / (r0 - r1);
        if !(r0.is_finite() && r1.is_finite()) {
            // An infinite end (never NaN: the cells beside NaN are skipped): the limit of the
            // interpolation, the vertex at the finite end; between -inf and +inf, the middle.
            s = match (r0.is_finite(), r1.is_finite()) {
                (true, false) => 0.0,
                (false, true) => 1.0,
                _ => 0.5,
            };
        }
        let at = |a: usize| {
            let x = self.g[a];
            if a == axis {
                x[p[a]] + s * (x[p[a] + 1] - x[p[a]])
            } else {
                x[p[a]]
            }
        };
        let n = |a: usize| -(g0[a] + s * (g1[a] - g0[a]));
        RawPoint {
            pos: [at(0), at(1), at(2)],
            n: [n(0), n(1), n(2)],
            falling: r0 > r1,
        }
    }

    /// An internal-order vector in the output axis order, as `f32`.
    #[inline(always)]
    pub(super) fn out(&self, v: [f64; 3]) -> [f32; 3] {
        let inv = self.inv_perm;
        [v[inv[0]] as f32, v[inv[1]] as f32, v[inv[2]] as f32]
    }

    /// [`Ctx::out`] for the output axis order `ORDER` (see [`Ctx::emit_in`]).
    #[inline(always)]
    pub(super) fn out_in<const ORDER: u8>(&self, v: [f64; 3]) -> [f32; 3] {
        match ORDER {
            REVERSED => [v[2] as f32, v[1] as f32, v[0] as f32],
            SAME => [v[0] as f32, v[1] as f32, v[2] as f32],
            _ => self.out(v),
        }
    }

    /// The row `(j, k)` of edges along `axis` in a contiguous volume, when both ends of its
    /// edges lie inside the grid in y and z (`None` otherwise).
    #[inline(always)]
    pub(super) fn edge_row(&self, axis: usize, j: usize, k: usize) -> Option<FlatRow> {
        let (_, st) = self.fast?;
        let [_, nj, nk] = self.n;
        let (jq, kq) = (j + usize::from(axis == 1), k + usize::from(axis == 2));
        if st[0] != 1 || j == 0 || k == 0 || jq + 1 >= nj || kq + 1 >= nk {
            return None;
        }
        let inv = |j: usize, k: usize| [self.inv2[1][j], self.inv2[2][k]];
        Some(FlatRow {
            row0: j * st[1] + k * st[2],
            far: st[axis],
            inv: [inv(j, k), inv(jq, kq)],
        })
    }

    /// The central differences at flat index `b` = a grid point at x `i` inside the grid in
    /// every axis, with `inv` its y and z reciprocals (the arithmetic of [`Ctx::grad`], so
    /// the same bits where they are finite), and the value there less the level.
    #[inline(always)]
    pub(super) fn flat_end(
        &self,
        d: &[T],
        st: [usize; 3],
        b: usize,
        inv: [f64; 2],
        i: usize,
    ) -> ([f64; 3], f64) {
        let x = <[T; 3]>::try_from(&d[b - 1..b + 2]).expect("three values");
        let c = |o: usize| d[b + o].to_f64() - d[b - o].to_f64();
        let gx = (x[2].to_f64() - x[0].to_f64()) * self.inv2[0][i];
        let gy = c(st[1]) * inv[0];
        let gz = c(st[2]) * inv[1];
        ([gx, gy, gz], x[1].to_f64() - self.level)
    }
}
