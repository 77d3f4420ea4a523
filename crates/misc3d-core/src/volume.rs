//! Volumes you can look inside: `image3d`'s selection of grid points by value and `slices3d`'s
//! three orthogonal planes.
//!
//! Data is read through the [`Voxels`] trait, so any dtype and any memory order (C, Fortran,
//! transposed, strided views) works without copying the volume: [`Strided`] views a flat buffer
//! with element strides, and the Python bindings implement the trait over numpy's own views.
//! Slices are extracted one at a time ([`extract_slice`]), never the whole volume.
//!
//! Colour binning follows R's `image()` (which misc3d's `image3d` copies): with `nc` colours over
//! `lim`, a value `v` gets colour index `floor((nc - 1e-5) * (v - lim0) / (lim1 - lim0) + 1e-7)`;
//! indices outside `0..nc` and NaN are not drawn.

use std::sync::OnceLock;

use ab_glyph::{Font, FontRef, PxScale, ScaleFont};
use rand_core::{Rng, SeedableRng};
use rayon::prelude::*;

use crate::error::{Error, Result};

// ---------------------------------------------------------------------------------------------
// Reading volumes
// ---------------------------------------------------------------------------------------------

/// A 3D or 4D volume read voxel by voxel. `dims` is `(nx, ny, nz, nt)` with `nt = 1` for 3D data.
pub trait Voxels: Sync {
    /// `(nx, ny, nz, nt)`.
    fn dims(&self) -> [usize; 4];
    /// The value at `(i, j, k, t)` as `f64` (callers stay inside `dims`).
    fn get(&self, i: usize, j: usize, k: usize, t: usize) -> f64;
    /// Whether the data has a fourth (time) axis.
    fn is_4d(&self) -> bool {
        false
    }
    /// The spatial axes from the slowest to the fastest in memory (`[0, 1, 2]` for C order,
    /// `[2, 1, 0]` for Fortran order), so whole-volume passes read memory in order.
    fn memory_order(&self) -> [usize; 3] {
        [0, 1, 2]
    }
}

/// Sorts three axes by decreasing stride: the loop order that reads memory in order.
pub fn order_from_strides(strides: [usize; 3]) -> [usize; 3] {
    let mut o = [0, 1, 2];
    o.sort_by_key(|&a| std::cmp::Reverse(strides[a]));
    o
}

/// Calls `f(i, j, k, value)` for every voxel of time point `t`, in parallel over the slowest
/// memory axis and in memory order within it; `f` returns the partial results of one outer
/// index, which come back in outer-index order.
fn par_scan<R: Send>(
    v: &dyn Voxels,
    t: usize,
    f: impl Fn(&mut R, [usize; 3], f64) + Sync,
    init: impl Fn() -> R + Sync,
) -> Vec<R> {
    let d = v.dims();
    let [a0, a1, a2] = v.memory_order();
    (0..d[a0])
        .into_par_iter()
        .map(|p| {
            let mut acc = init();
            let mut idx = [0usize; 3];
            idx[a0] = p;
            for q in 0..d[a1] {
                idx[a1] = q;
                for r in 0..d[a2] {
                    idx[a2] = r;
                    f(&mut acc, idx, v.get(idx[0], idx[1], idx[2], t));
                }
            }
            acc
        })
        .collect()
}

/// A numeric element type a volume may hold.
pub trait Scalar: Copy + Send + Sync {
    /// The value as `f64`.
    fn to_f64(self) -> f64;
}

macro_rules! scalar {
    ($($t:ty),*) => {$(
        impl Scalar for $t {
            #[inline]
            fn to_f64(self) -> f64 {
                self as f64
            }
        }
    )*};
}
scalar!(f32, f64, i8, i16, i32, i64, u8, u16, u32, u64);

impl Scalar for bool {
    #[inline]
    fn to_f64(self) -> f64 {
        f64::from(u8::from(self))
    }
}

/// A view of a flat buffer as a 3D or 4D volume with element strides (any memory order).
#[derive(Debug, Clone, Copy)]
pub struct Strided<'a, T> {
    data: &'a [T],
    dims: [usize; 4],
    strides: [usize; 4],
    four_d: bool,
}

impl<'a, T: Scalar> Strided<'a, T> {
    /// Views `data` with the given dims (3 or 4 of them) and element strides (same length).
    ///
    /// # Errors
    /// `Error::Shape` on a wrong number of dims, a zero-length axis, or strides that reach
    /// outside `data`.
    pub fn new(data: &'a [T], dims: &[usize], strides: &[usize]) -> Result<Self> {
        if !(dims.len() == 3 || dims.len() == 4) || strides.len() != dims.len() {
            return Err(Error::shape(
                "vol",
                format!(
                    "expected a 3D or 4D array, got {} dims ({} strides)",
                    dims.len(),
                    strides.len()
                ),
            ));
        }
        if dims.contains(&0) {
            return Err(Error::shape("vol", format!("empty axis in shape {dims:?}")));
        }
        let mut d = [1usize; 4];
        let mut s = [0usize; 4];
        d[..dims.len()].copy_from_slice(dims);
        s[..dims.len()].copy_from_slice(strides);
        let last: usize = (0..4).map(|a| (d[a] - 1) * s[a]).sum();
        if last >= data.len() {
            return Err(Error::shape(
                "vol",
                format!(
                    "strides {strides:?} with shape {dims:?} reach element {last}, buffer has {}",
                    data.len()
                ),
            ));
        }
        Ok(Strided {
            data,
            dims: d,
            strides: s,
            four_d: dims.len() == 4,
        })
    }

    /// A C-order (last index fastest) view.
    ///
    /// # Errors
    /// As [`Strided::new`], and when the buffer length does not match the shape.
    pub fn c_order(data: &'a [T], dims: &[usize]) -> Result<Self> {
        Self::contiguous(data, dims, false)
    }

    /// A Fortran-order (first index fastest) view, R's and misc3d's layout.
    ///
    /// # Errors
    /// As [`Strided::c_order`].
    pub fn f_order(data: &'a [T], dims: &[usize]) -> Result<Self> {
        Self::contiguous(data, dims, true)
    }

    fn contiguous(data: &'a [T], dims: &[usize], fortran: bool) -> Result<Self> {
        let n: usize = dims.iter().product();
        if n != data.len() {
            return Err(Error::shape(
                "vol",
                format!("shape {dims:?} needs {n} values, buffer has {}", data.len()),
            ));
        }
        let mut strides = vec![1usize; dims.len()];
        if fortran {
            for a in 1..dims.len() {
                strides[a] = strides[a - 1] * dims[a - 1];
            }
        } else {
            for a in (0..dims.len().saturating_sub(1)).rev() {
                strides[a] = strides[a + 1] * dims[a + 1];
            }
        }
        Self::new(data, dims, &strides)
    }
}

impl<T: Scalar> Voxels for Strided<'_, T> {
    fn dims(&self) -> [usize; 4] {
        self.dims
    }
    #[inline]
    fn get(&self, i: usize, j: usize, k: usize, t: usize) -> f64 {
        let s = &self.strides;
        self.data[i * s[0] + j * s[1] + k * s[2] + t * s[3]].to_f64()
    }
    fn is_4d(&self) -> bool {
        self.four_d
    }
    fn memory_order(&self) -> [usize; 3] {
        order_from_strides([self.strides[0], self.strides[1], self.strides[2]])
    }
}

/// The smallest and largest finite values of `v` (all time points), or `None` when it has none.
pub fn finite_range(v: &dyn Voxels) -> Option<(f64, f64)> {
    let nt = v.dims()[3];
    (0..nt)
        .flat_map(|t| {
            par_scan(
                v,
                t,
                |acc: &mut (f64, f64), _, x| {
                    if x.is_finite() {
                        acc.0 = acc.0.min(x);
                        acc.1 = acc.1.max(x);
                    }
                },
                || (f64::INFINITY, f64::NEG_INFINITY),
            )
        })
        .filter(|r| r.0 <= r.1)
        .reduce(|a, b| (a.0.min(b.0), a.1.max(b.1)))
}

/// R's `quantile(v, probs, na.rm = TRUE)` (type 7, numpy's default `linear`) of the non-NaN
/// values of `v` (all time points).
///
/// # Errors
/// `Error::Value` when `v` holds only NaN or a probability lies outside `[0, 1]`.
pub fn quantiles(v: &dyn Voxels, probs: &[f64]) -> Result<Vec<f64>> {
    if let Some(p) = probs.iter().find(|p| !(0.0..=1.0).contains(*p)) {
        return Err(Error::value(
            "probs",
            format!("must lie in [0, 1], got {p}"),
        ));
    }
    let nt = v.dims()[3];
    let mut vals: Vec<f64> = Vec::new();
    for t in 0..nt {
        for part in par_scan(
            v,
            t,
            |acc: &mut Vec<f64>, _, x| {
                if !x.is_nan() {
                    acc.push(x);
                }
            },
            Vec::new,
        ) {
            vals.extend(part);
        }
    }
    if vals.is_empty() {
        return Err(Error::value("v", "all values are NaN"));
    }
    let n = vals.len();
    let mut out = Vec::with_capacity(probs.len());
    for &p in probs {
        let h = (n - 1) as f64 * p;
        let lo = h.floor() as usize;
        let (_, &mut a, rest) = vals.select_nth_unstable_by(lo, f64::total_cmp);
        let b = if lo + 1 < n && h > lo as f64 {
            rest.iter().copied().fold(f64::INFINITY, f64::min)
        } else {
            a
        };
        out.push(a + (h - lo as f64) * (b - a));
    }
    Ok(out)
}

// ---------------------------------------------------------------------------------------------
// Binning values into colours
// ---------------------------------------------------------------------------------------------

/// How values map to colour indices `0..n`.
#[derive(Debug, Clone, PartialEq)]
pub enum Bins {
    /// `n` equal bins over `[lo, hi]` with R's `image()` rule
    /// `floor((n - 1e-5) * (v - lo) / (hi - lo) + 1e-7)`.
    Uniform {
        /// Lower limit.
        lo: f64,
        /// Upper limit.
        hi: f64,
        /// Number of colours.
        n: usize,
    },
    /// Explicit strictly increasing breaks (`n + 1` of them): bin `b` holds
    /// `breaks[b] < v <= breaks[b + 1]`, the first bin also `v == breaks[0]` (R's
    /// `.bincode(v, breaks, right = TRUE, include.lowest = TRUE)`).
    Breaks(Vec<f64>),
}

impl Bins {
    /// Equal bins over `lim`; `lim` equal ends are widened as R's `image()` does (`±0.4·|v|`,
    /// or `(-1, 1)` around zero).
    ///
    /// # Errors
    /// `Error::Value` (naming `arg`) for non-finite or decreasing limits or `n == 0`.
    pub fn uniform(lim: (f64, f64), n: usize, arg: &'static str) -> Result<Self> {
        let (mut lo, mut hi) = lim;
        if !(lo.is_finite() && hi.is_finite()) || hi < lo {
            return Err(Error::value(
                arg,
                format!("limits must be finite and increasing, got ({lo}, {hi})"),
            ));
        }
        if n == 0 {
            return Err(Error::value("col", "needs at least one colour"));
        }
        if hi == lo {
            if lo == 0.0 {
                (lo, hi) = (-1.0, 1.0);
            } else {
                let d = 0.4 * lo.abs();
                (lo, hi) = (lo - d, lo + d);
            }
        }
        Ok(Bins::Uniform { lo, hi, n })
    }

    /// Explicit breaks for `n` colours.
    ///
    /// # Errors
    /// `Error::Shape` unless there are `n + 1` breaks; `Error::Value` unless they are finite and
    /// strictly increasing.
    pub fn breaks(breaks: &[f64], n: usize) -> Result<Self> {
        if breaks.len() != n + 1 {
            return Err(Error::shape(
                "breaks",
                format!(
                    "must give one more breakpoint than colours: {} colours need {}, got {}",
                    n,
                    n + 1,
                    breaks.len()
                ),
            ));
        }
        if breaks.iter().any(|b| !b.is_finite()) || breaks.windows(2).any(|w| w[1] <= w[0]) {
            return Err(Error::value(
                "breaks",
                "must be finite and strictly increasing",
            ));
        }
        Ok(Bins::Breaks(breaks.to_vec()))
    }

    /// Number of bins.
    pub fn len(&self) -> usize {
        match self {
            Bins::Uniform { n, .. } => *n,
            Bins::Breaks(b) => b.len() - 1,
        }
    }

    /// Whether there are no bins (never, for a constructed value).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The bin of `v`, or `None` when it is not drawn (NaN, outside the limits).
    #[inline]
    pub fn index(&self, v: f64) -> Option<usize> {
        match self {
            Bins::Uniform { lo, hi, n } => {
                let z = (v - lo) / (hi - lo);
                let zi = ((*n as f64 - 1e-5) * z + 1e-7).floor();
                // NaN fails both comparisons.
                (zi >= 0.0 && zi < *n as f64).then_some(zi as usize)
            }
            Bins::Breaks(b) => {
                let last = b.len() - 1;
                if v.is_nan() || v < b[0] || v > b[last] {
                    return None;
                }
                // first index with b[idx] >= v, minus one; v == b[0] goes to bin 0
                let idx = b.partition_point(|&x| x < v);
                Some(idx.saturating_sub(1).min(last - 1))
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// image3d
// ---------------------------------------------------------------------------------------------

/// The points `image3d` draws: grid positions whose values fall into a bin, with that bin.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct VolumePoints {
    /// Point coordinates (jittered when asked), x fastest (R's `which()` order).
    pub positions: Vec<[f64; 3]>,
    /// The colour/alpha index of each point.
    pub bins: Vec<u32>,
}

fn check_grid(g: &[f64], n: usize, arg: &'static str) -> Result<()> {
    if g.len() != n {
        return Err(Error::shape(
            arg,
            format!("has {} values, the volume has {n} along this axis", g.len()),
        ));
    }
    if g.iter().any(|x| !x.is_finite()) || g.windows(2).any(|w| w[1] <= w[0]) {
        return Err(Error::value(arg, "must be finite and strictly increasing"));
    }
    Ok(())
}

/// R's `jitter()` amount for a grid: a fifth of its smallest step (1/5 of 1 for one point).
fn jitter_amount(g: &[f64]) -> f64 {
    let d = g
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(f64::INFINITY, f64::min);
    if d.is_finite() {
        d / 5.0
    } else {
        0.2
    }
}

/// Selects the grid points of a 3D volume whose values fall into `bins` (misc3d's `image3d`).
///
/// `jitter = Some(seed)` adds uniform noise of a fifth of the smallest grid step per axis (R's
/// `jitter()` amount), from a PCG generator seeded with `seed`, so results are reproducible.
///
/// # Errors
/// `Error::Shape` for 4D data or grids of the wrong length; `Error::Value` for non-increasing
/// grids.
pub fn image3d_points(
    v: &dyn Voxels,
    x: &[f64],
    y: &[f64],
    z: &[f64],
    bins: &Bins,
    jitter: Option<u64>,
) -> Result<VolumePoints> {
    let [nx, ny, nz, _] = v.dims();
    if v.is_4d() {
        return Err(Error::shape("v", "expected a 3D array, got a 4D one"));
    }
    check_grid(x, nx, "x")?;
    check_grid(y, ny, "y")?;
    check_grid(z, nz, "z")?;
    // scan in memory order, then put the points in R's which() order (x fastest)
    let parts = par_scan(
        v,
        0,
        |acc: &mut Vec<(u64, u32)>, [i, j, k], x| {
            if let Some(b) = bins.index(x) {
                acc.push((((k * ny + j) * nx + i) as u64, b as u32));
            }
        },
        Vec::new,
    );
    let mut sel: Vec<(u64, u32)> = parts.concat();
    if v.memory_order() != [2, 1, 0] {
        sel.par_sort_unstable_by_key(|p| p.0);
    }
    let (nxy, nx64) = ((nx * ny) as u64, nx as u64);
    let mut out = VolumePoints {
        positions: sel
            .par_iter()
            .map(|&(key, _)| {
                let (k, r) = ((key / nxy) as usize, key % nxy);
                let (j, i) = ((r / nx64) as usize, (r % nx64) as usize);
                [x[i], y[j], z[k]]
            })
            .collect(),
        bins: sel.iter().map(|p| p.1).collect(),
    };
    if let Some(seed) = jitter {
        let amount = [jitter_amount(x), jitter_amount(y), jitter_amount(z)];
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
        for p in &mut out.positions {
            for a in 0..3 {
                // uniform in [-amount, amount), 53 random bits
                let u = (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
                p[a] += amount[a] * (2.0 * u - 1.0);
            }
        }
    }
    Ok(out)
}

// ---------------------------------------------------------------------------------------------
// Slices
// ---------------------------------------------------------------------------------------------

/// The axis held fixed by a plane.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Axis {
    /// The y-z plane at a fixed `i` (y across, z up).
    X,
    /// The x-z plane at a fixed `j` (x across, z up).
    Y,
    /// The x-y plane at a fixed `k` (x across, y up).
    Z,
}

impl Axis {
    /// The three axes in order.
    pub const ALL: [Axis; 3] = [Axis::X, Axis::Y, Axis::Z];

    /// The axis number (0, 1, 2).
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }

    /// The (across, up) volume axes of this plane.
    pub fn plane_axes(self) -> (usize, usize) {
        match self {
            Axis::X => (1, 2),
            Axis::Y => (0, 2),
            Axis::Z => (0, 1),
        }
    }
}

/// One plane of a volume as a row-major grid of values, row 0 at the top (the "up" axis grows
/// upward, as R's `image()` draws it).
#[derive(Debug, Clone, PartialEq)]
pub struct Slice {
    /// Columns (the plane's across axis).
    pub width: usize,
    /// Rows (the plane's up axis).
    pub height: usize,
    /// `width * height` values, row 0 at the top.
    pub values: Vec<f64>,
}

impl Slice {
    /// The value at column `c` (across index) and up index `u`.
    pub fn at(&self, c: usize, u: usize) -> f64 {
        self.values[(self.height - 1 - u) * self.width + c]
    }
}

/// The plane through `index` (along `axis`) at time `t`, read straight from the volume's memory.
///
/// # Errors
/// `Error::Value` for an index outside the volume.
pub fn extract_slice(v: &dyn Voxels, axis: Axis, index: usize, t: usize) -> Result<Slice> {
    let d = v.dims();
    let ax = axis.index();
    if index >= d[ax] {
        return Err(Error::value(
            "index",
            format!("{index} is outside 0..{} along axis {ax}", d[ax]),
        ));
    }
    if t >= d[3] {
        return Err(Error::value(
            "index",
            format!("time index {t} is outside 0..{}", d[3]),
        ));
    }
    let (a, b) = axis.plane_axes();
    let (w, h) = (d[a], d[b]);
    let get = |c: usize, u: usize| match axis {
        Axis::X => v.get(index, c, u, t),
        Axis::Y => v.get(c, index, u, t),
        Axis::Z => v.get(c, u, index, t),
    };
    let order = v.memory_order();
    let rank = |ax: usize| order.iter().position(|&o| o == ax).unwrap_or(ax);
    let mut values = vec![0.0; w * h];
    if rank(b) > rank(a) {
        // the up axis is the faster one in memory: read columns, so that consecutive reads
        // are near each other (this matters for the plane across the fastest axis)
        let cols: Vec<Vec<f64>> = (0..w)
            .into_par_iter()
            .map(|c| (0..h).map(|u| get(c, u)).collect())
            .collect();
        for (c, col) in cols.iter().enumerate() {
            for (u, &x) in col.iter().enumerate() {
                values[(h - 1 - u) * w + c] = x;
            }
        }
    } else {
        values.par_chunks_mut(w).enumerate().for_each(|(row, out)| {
            let u = h - 1 - row;
            for (c, o) in out.iter_mut().enumerate() {
                *o = get(c, u);
            }
        });
    }
    Ok(Slice {
        width: w,
        height: h,
        values,
    })
}

/// A colour scale: R's `image()` binning of values over limits into colours.
#[derive(Debug, Clone, PartialEq)]
pub struct ColorScale {
    /// The bins.
    pub bins: Bins,
    /// One straight-alpha RGBA colour per bin, channels in `[0, 1]`.
    pub colors: Vec<[f64; 4]>,
}

impl ColorScale {
    /// `colors` spread over `lim` with R's `image()` rule.
    ///
    /// # Errors
    /// As [`Bins::uniform`].
    pub fn new(colors: Vec<[f64; 4]>, lim: (f64, f64), arg: &'static str) -> Result<Self> {
        let bins = Bins::uniform(lim, colors.len(), arg)?;
        Ok(ColorScale { bins, colors })
    }

    /// The colour of `v`, or `None` (not painted).
    #[inline]
    pub fn color(&self, v: f64) -> Option<[f64; 4]> {
        self.bins.index(v).map(|b| self.colors[b])
    }
}

/// Resolves slices3d's `rlim` against the data: infinite ends become the data's finite range
/// (misc3d's default, the range of the values).
///
/// # Errors
/// `Error::Value` (naming `arg`) for NaN or decreasing limits, or when an infinite end meets
/// data without finite values.
pub fn resolve_limits(rlim: (f64, f64), v: &dyn Voxels, arg: &'static str) -> Result<(f64, f64)> {
    let (lo, hi) = rlim;
    if lo.is_nan() || hi.is_nan() || hi < lo {
        return Err(Error::value(
            arg,
            format!("expected (min, max) with min <= max, got ({lo}, {hi})"),
        ));
    }
    if lo.is_finite() && hi.is_finite() {
        return Ok((lo, hi));
    }
    let (dlo, dhi) = finite_range(v)
        .ok_or_else(|| Error::value(arg, "the volume has no finite values to take limits from"))?;
    let lo = if lo.is_finite() { lo } else { dlo };
    let hi = if hi.is_finite() { hi } else { dhi };
    if hi < lo {
        return Err(Error::value(
            arg,
            format!("no data within ({}, {})", rlim.0, rlim.1),
        ));
    }
    Ok((lo, hi))
}

/// Composites `top` (straight alpha, scaled by `alpha`) over `bottom` (straight alpha).
#[inline]
fn over(top: [f64; 4], alpha: f64, bottom: [f64; 4]) -> [f64; 4] {
    let at = top[3] * alpha;
    let ab = bottom[3];
    let ao = at + ab * (1.0 - at);
    if ao <= 0.0 {
        return [0.0; 4];
    }
    let mut o = [0.0; 4];
    for c in 0..3 {
        o[c] = (top[c] * at + bottom[c] * ab * (1.0 - at)) / ao;
    }
    o[3] = ao;
    o
}

/// An overlay: a second volume's slice drawn with its own scale and opacity.
#[derive(Debug, Clone, Copy)]
pub struct Overlay<'a> {
    /// The overlay's slice (same size as the base slice).
    pub slice: &'a Slice,
    /// Its colour scale (values outside are not drawn).
    pub scale: &'a ColorScale,
    /// Its opacity in `[0, 1]`.
    pub alpha: f64,
}

/// Paints a slice: `base` with `scale` (unpainted where outside the limits or NaN: fully
/// transparent), then the optional overlay where its values are inside its limits.
/// Returns straight-alpha RGBA colours, row-major like the slice.
///
/// # Errors
/// `Error::Shape` when the overlay's slice has another size.
pub fn paint_slice(
    base: &Slice,
    scale: &ColorScale,
    overlay: Option<Overlay<'_>>,
) -> Result<Vec<[f64; 4]>> {
    if let Some(o) = &overlay {
        if (o.slice.width, o.slice.height) != (base.width, base.height) {
            return Err(Error::shape(
                "vol2",
                format!(
                    "overlay slice is {}x{}, base slice {}x{}",
                    o.slice.width, o.slice.height, base.width, base.height
                ),
            ));
        }
    }
    Ok(base
        .values
        .iter()
        .enumerate()
        .map(|(n, &v)| {
            let b = scale.color(v).unwrap_or([0.0; 4]);
            match &overlay {
                Some(o) => match o.scale.color(o.slice.values[n]) {
                    Some(c) => over(c, o.alpha, b),
                    None => b,
                },
                None => b,
            }
        })
        .collect())
}

// ---------------------------------------------------------------------------------------------
// The three-plane layout
// ---------------------------------------------------------------------------------------------

/// misc3d's `layout`: which upper quadrant shows which plane (x-y is always lower left).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Layout {
    /// Upper right the y-z planes, upper left the x-z planes (misc3d's default).
    #[default]
    CounterClockwise,
    /// Upper right the x-z planes, upper left the y-z planes.
    Clockwise,
}

impl Layout {
    /// Parses misc3d's names, abbreviations allowed (`"counter"`, `"cl"`; R's `match.arg`).
    ///
    /// # Errors
    /// `Error::Value` naming `layout` for an unknown or ambiguous name.
    pub fn parse(s: &str) -> Result<Self> {
        let names = [
            ("counterclockwise", Layout::CounterClockwise),
            ("clockwise", Layout::Clockwise),
        ];
        let hits: Vec<Layout> = names
            .iter()
            .filter(|(n, _)| !s.is_empty() && n.starts_with(&s.to_ascii_lowercase()))
            .map(|&(_, l)| l)
            .collect();
        match hits.as_slice() {
            [l] => Ok(*l),
            _ => Err(Error::value(
                "layout",
                format!("expected \"counterclockwise\" or \"clockwise\" (may be abbreviated), got {s:?}"),
            )),
        }
    }

    /// The planes in the upper-left, upper-right and lower-left quadrants.
    pub fn quadrants(self) -> [Axis; 3] {
        match self {
            Layout::CounterClockwise => [Axis::Y, Axis::X, Axis::Z],
            Layout::Clockwise => [Axis::X, Axis::Y, Axis::Z],
        }
    }
}

/// A rectangle in pixels (y down).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rect {
    /// Left edge.
    pub x: f64,
    /// Top edge.
    pub y: f64,
    /// Width.
    pub w: f64,
    /// Height.
    pub h: f64,
}

impl Rect {
    /// Whether `(px, py)` lies inside.
    pub fn contains(&self, px: f64, py: f64) -> bool {
        px >= self.x && px < self.x + self.w && py >= self.y && py < self.y + self.h
    }
}

/// Where one plane sits in the picture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaneRect {
    /// The plane (by its fixed axis).
    pub axis: Axis,
    /// Its pixel rectangle (integer-aligned).
    pub rect: Rect,
}

/// The geometry of the three-plane picture.
#[derive(Debug, Clone, PartialEq)]
pub struct PlaneLayout {
    /// Picture width in pixels.
    pub width: u32,
    /// Picture height in pixels.
    pub height: u32,
    /// The title band (empty height when there is no title).
    pub title: Rect,
    /// The three planes: upper left, upper right, lower left.
    pub planes: [PlaneRect; 3],
    /// The lower-right quadrant (index, values, the 4th index).
    pub info: Rect,
    /// The volume's spatial dims.
    pub dims: [usize; 3],
}

impl PlaneLayout {
    /// Lays out the planes of a `dims` volume with voxel `spacing` so that the picture is `width`
    /// pixels wide and each plane keeps the volume's physical proportions.
    ///
    /// # Errors
    /// `Error::Value` for non-positive spacing or a width too small to draw into.
    pub fn new(
        dims: [usize; 3],
        spacing: [f64; 3],
        layout: Layout,
        width: u32,
        title_height: u32,
    ) -> Result<Self> {
        if spacing.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
            return Err(Error::value(
                "spacing",
                format!("expected three positive numbers, got {spacing:?}"),
            ));
        }
        if width < 32 {
            return Err(Error::value(
                "width",
                format!("must be at least 32, got {width}"),
            ));
        }
        let ext = [0, 1, 2].map(|a| dims[a] as f64 * spacing[a]);
        let size = |axis: Axis| {
            let (a, b) = axis.plane_axes();
            (ext[a], ext[b])
        };
        let q = layout.quadrants();
        let (ul, ur, ll) = (size(q[0]), size(q[1]), size(q[2]));
        let col0 = ul.0.max(ll.0);
        let col1 = ur.0.max(0.5 * col0);
        let row0 = ul.1.max(ur.1);
        let row1 = ll.1;
        let pad = (width as f64 / 80.0).round().max(2.0);
        let s = (width as f64 - 3.0 * pad) / (col0 + col1);
        let th = title_height as f64;
        let height = (th + 3.0 * pad + s * (row0 + row1)).ceil();
        let place = |axis: Axis, cx: f64, cy: f64, cw: f64, ch: f64| {
            let (w, h) = size(axis);
            let (w, h) = ((w * s).round().max(1.0), (h * s).round().max(1.0));
            PlaneRect {
                axis,
                rect: Rect {
                    x: (cx + (cw - w) / 2.0).round(),
                    y: (cy + (ch - h) / 2.0).round(),
                    w,
                    h,
                },
            }
        };
        let (x0, x1) = (pad, 2.0 * pad + s * col0);
        let (y0, y1) = (th + pad, th + 2.0 * pad + s * row0);
        let planes = [
            place(q[0], x0, y0, s * col0, s * row0),
            place(q[1], x1, y0, s * col1, s * row0),
            place(q[2], x0, y1, s * col0, s * row1),
        ];
        Ok(PlaneLayout {
            width,
            height: height as u32,
            title: Rect {
                x: 0.0,
                y: 0.0,
                w: width as f64,
                h: th,
            },
            planes,
            info: Rect {
                x: x1,
                y: y1,
                w: s * col1,
                h: s * row1,
            },
            dims,
        })
    }

    /// The plane under pixel `(px, py)` and the voxel index it points at (the fixed axis's
    /// entry is `current`'s): what a click moves the point to.
    pub fn pick(&self, px: f64, py: f64, current: [usize; 3]) -> Option<(Axis, [usize; 3])> {
        self.planes.iter().find_map(|p| {
            if !p.rect.contains(px, py) {
                return None;
            }
            let (a, b) = p.axis.plane_axes();
            let r = &p.rect;
            let c = (((px - r.x) / r.w) * self.dims[a] as f64).floor() as usize;
            let row = (((py - r.y) / r.h) * self.dims[b] as f64).floor() as usize;
            let mut idx = current;
            idx[a] = c.min(self.dims[a] - 1);
            idx[b] = self.dims[b] - 1 - row.min(self.dims[b] - 1);
            Some((p.axis, idx))
        })
    }

    /// The pixel centre of voxel `(c, u)` (across, up) of the plane in `rect` for `axis`.
    pub fn voxel_center(&self, axis: Axis, c: usize, u: usize) -> (f64, f64) {
        let r = self
            .planes
            .iter()
            .find(|p| p.axis == axis)
            .map(|p| p.rect)
            .unwrap_or(self.info);
        let (a, b) = axis.plane_axes();
        let (na, nb) = (self.dims[a] as f64, self.dims[b] as f64);
        (
            r.x + (c as f64 + 0.5) * r.w / na,
            r.y + (nb - u as f64 - 0.5) * r.h / nb,
        )
    }
}

/// A straight-alpha RGBA8 picture, row-major, top row first.
#[derive(Debug, Clone, PartialEq)]
pub struct Picture {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height * 4` bytes.
    pub rgba: Vec<u8>,
}

impl Picture {
    /// A picture filled with `bg`.
    pub fn new(width: u32, height: u32, bg: [f64; 4]) -> Self {
        let px = to_u8(bg);
        let mut rgba = Vec::with_capacity(width as usize * height as usize * 4);
        for _ in 0..width as usize * height as usize {
            rgba.extend_from_slice(&px);
        }
        Picture {
            width,
            height,
            rgba,
        }
    }

    /// Blends `c` (straight alpha, times `cover`) over pixel `(x, y)`; outside is ignored.
    pub fn blend(&mut self, x: i64, y: i64, c: [f64; 4], cover: f64) {
        if x < 0 || y < 0 || x >= self.width as i64 || y >= self.height as i64 {
            return;
        }
        let n = (y as usize * self.width as usize + x as usize) * 4;
        let p = &mut self.rgba[n..n + 4];
        let bottom = [0, 1, 2, 3].map(|i| p[i] as f64 / 255.0);
        p.copy_from_slice(&to_u8(over(c, cover, bottom)));
    }
}

fn to_u8(c: [f64; 4]) -> [u8; 4] {
    c.map(|x| (x.clamp(0.0, 1.0) * 255.0).round() as u8)
}

/// Paints `colors` (a `w x h` row-major grid) into `rect` of `pic`, nearest neighbour.
pub fn blit(pic: &mut Picture, rect: Rect, colors: &[[f64; 4]], w: usize, h: usize) {
    let (x0, y0) = (rect.x as i64, rect.y as i64);
    let (rw, rh) = (rect.w as i64, rect.h as i64);
    let opaque: Vec<Option<[u8; 4]>> = colors
        .iter()
        .map(|c| (c[3] >= 1.0).then(|| to_u8(*c)))
        .collect();
    let cols: Vec<usize> = (0..rw)
        .map(|px| ((((px as f64 + 0.5) / rw as f64) * w as f64) as usize).min(w - 1))
        .collect();
    let (pw, ph) = (pic.width as i64, pic.height as i64);
    for py in 0..rh {
        let y = y0 + py;
        if y < 0 || y >= ph {
            continue;
        }
        let row = ((((py as f64 + 0.5) / rh as f64) * h as f64) as usize).min(h - 1);
        for (px, &col) in cols.iter().enumerate() {
            let x = x0 + px as i64;
            if x < 0 || x >= pw {
                continue;
            }
            let n = row * w + col;
            match opaque[n] {
                Some(c) => {
                    let o = (y as usize * pic.width as usize + x as usize) * 4;
                    pic.rgba[o..o + 4].copy_from_slice(&c);
                }
                None if colors[n][3] > 0.0 => pic.blend(x, y, colors[n], 1.0),
                None => {}
            }
        }
    }
}

/// What to draw in a three-plane picture.
#[derive(Debug, Clone)]
pub struct SlicesStyle {
    /// The base volume's colours and limits.
    pub scale1: ColorScale,
    /// The overlay's colours and limits (used when an overlay volume is given).
    pub scale2: Option<ColorScale>,
    /// The overlay's opacity.
    pub alpha: f64,
    /// Draw crosshairs through the current point.
    pub cross: bool,
    /// Title (empty: no title band).
    pub main: String,
    /// Background colour (unpainted voxels show it).
    pub bg: [f64; 4],
    /// Voxel spacing `(dx, dy, dz)`.
    pub spacing: [f64; 3],
    /// Which quadrant shows which plane.
    pub layout: Layout,
    /// Picture width in pixels.
    pub width: u32,
}

/// Title band height for a picture `width` pixels wide.
pub fn title_height(width: u32, main: &str) -> u32 {
    if main.is_empty() {
        0
    } else {
        (width as f64 / 20.0).round().max(12.0) as u32
    }
}

/// Crosshair colour: green shows on both grey and heat scales.
const CROSS: [f64; 4] = [0.0, 1.0, 0.0, 1.0];
const FRAME: [f64; 4] = [0.0, 0.0, 0.0, 1.0];

fn check_index(dims: [usize; 4], index: [usize; 4]) -> Result<()> {
    for a in 0..4 {
        if index[a] >= dims[a] {
            return Err(Error::value(
                "index",
                format!("{index:?} lies outside the volume of shape {dims:?}"),
            ));
        }
    }
    Ok(())
}

/// Checks that an overlay matches the base volume: the same spatial shape, and 3D or the same
/// number of time points.
///
/// # Errors
/// `Error::Shape` naming `vol2`.
pub fn check_overlay(vol1: &dyn Voxels, vol2: &dyn Voxels) -> Result<()> {
    let (a, b) = (vol1.dims(), vol2.dims());
    if a[..3] != b[..3] || (vol2.is_4d() && a[3] != b[3]) {
        return Err(Error::shape(
            "vol2",
            format!(
                "must have vol1's shape {:?} (or its first three dims), got {:?}",
                &a[..if vol1.is_4d() { 4 } else { 3 }],
                &b[..if vol2.is_4d() { 4 } else { 3 }]
            ),
        ));
    }
    Ok(())
}

/// The painted colours of one plane at `index` (the overlay read at the same time point, or its
/// only one when it is 3D).
///
/// # Errors
/// As [`extract_slice`], [`check_overlay`].
pub fn plane_colors(
    vol1: &dyn Voxels,
    vol2: Option<&dyn Voxels>,
    style: &SlicesStyle,
    axis: Axis,
    index: [usize; 4],
) -> Result<(Slice, Vec<[f64; 4]>)> {
    let t = index[3];
    let s1 = extract_slice(vol1, axis, index[axis.index()], t)?;
    let colors = match (vol2, &style.scale2) {
        (Some(v2), Some(sc2)) => {
            let t2 = if v2.is_4d() { t } else { 0 };
            let s2 = extract_slice(v2, axis, index[axis.index()], t2)?;
            paint_slice(
                &s1,
                &style.scale1,
                Some(Overlay {
                    slice: &s2,
                    scale: sc2,
                    alpha: style.alpha,
                }),
            )?
        }
        _ => paint_slice(&s1, &style.scale1, None)?,
    };
    Ok((s1, colors))
}

/// Draws misc3d's three-plane view of `vol1` (and the overlay `vol2`) through `index`
/// (`(i, j, k, t)`, `t = 0` for 3D data) into a picture.
///
/// # Errors
/// `Error::Value` for an index outside the volume or bad spacing; `Error::Shape` when `vol2`
/// does not match `vol1`.
pub fn render_slices(
    vol1: &dyn Voxels,
    vol2: Option<&dyn Voxels>,
    style: &SlicesStyle,
    index: [usize; 4],
) -> Result<(Picture, PlaneLayout)> {
    let dims = vol1.dims();
    if let Some(v2) = vol2 {
        check_overlay(vol1, v2)?;
    }
    check_index(dims, index)?;
    let lay = PlaneLayout::new(
        [dims[0], dims[1], dims[2]],
        style.spacing,
        style.layout,
        style.width,
        title_height(style.width, &style.main),
    )?;
    let mut pic = Picture::new(lay.width, lay.height, style.bg);
    let font_px = (style.width as f64 / 45.0).max(9.0);
    for p in &lay.planes {
        let (slice, colors) = plane_colors(vol1, vol2, style, p.axis, index)?;
        blit(&mut pic, p.rect, &colors, slice.width, slice.height);
        let r = p.rect;
        frame(&mut pic, r);
        if style.cross {
            let (a, b) = p.axis.plane_axes();
            let (cx, cy) = lay.voxel_center(p.axis, index[a], index[b]);
            for py in r.y as i64..(r.y + r.h) as i64 {
                pic.blend(cx.floor() as i64, py, CROSS, 1.0);
            }
            for px in r.x as i64..(r.x + r.w) as i64 {
                pic.blend(px, cy.floor() as i64, CROSS, 1.0);
            }
        }
    }
    if !style.main.is_empty() {
        let px = lay.title.h * 0.6;
        let w = text_width(&style.main, px);
        draw_text(
            &mut pic,
            &style.main,
            ((lay.width as f64 - w) / 2.0).max(0.0),
            lay.title.h * 0.8,
            px,
            FRAME,
        );
    }
    let v1 = vol1.get(index[0], index[1], index[2], index[3]);
    let mut lines = vec![format!("index ({}, {}, {})", index[0], index[1], index[2])];
    for p in &lay.planes {
        lines.push(match p.axis {
            Axis::X => format!("y-z plane at x = {}", index[0]),
            Axis::Y => format!("x-z plane at y = {}", index[1]),
            Axis::Z => format!("x-y plane at z = {}", index[2]),
        });
    }
    if vol1.is_4d() {
        lines.push(format!("t = {} of {}", index[3], dims[3]));
    }
    lines.push(format!("vol1 = {}", fmt_value(v1)));
    if let Some(v2) = vol2 {
        let t2 = if v2.is_4d() { index[3] } else { 0 };
        lines.push(format!(
            "vol2 = {}",
            fmt_value(v2.get(index[0], index[1], index[2], t2))
        ));
    }
    for (n, l) in lines.iter().enumerate() {
        draw_text(
            &mut pic,
            l,
            lay.info.x + 4.0,
            lay.info.y + font_px * 1.4 * (n as f64 + 1.0),
            font_px,
            FRAME,
        );
    }
    Ok((pic, lay))
}

/// A voxel value as the viewer and pictures print it.
pub fn fmt_value(v: f64) -> String {
    if v.is_nan() {
        "NaN".into()
    } else if v == v.trunc() && v.abs() < 1e9 {
        format!("{v:.0}")
    } else if v.abs() >= 1e-3 && v.abs() < 1e5 {
        format!("{v:.4}")
    } else {
        format!("{v:.4e}")
    }
}

fn frame(pic: &mut Picture, r: Rect) {
    let (x0, y0) = (r.x as i64 - 1, r.y as i64 - 1);
    let (x1, y1) = ((r.x + r.w) as i64, (r.y + r.h) as i64);
    for x in x0..=x1 {
        pic.blend(x, y0, FRAME, 1.0);
        pic.blend(x, y1, FRAME, 1.0);
    }
    for y in y0..=y1 {
        pic.blend(x0, y, FRAME, 1.0);
        pic.blend(x1, y, FRAME, 1.0);
    }
}

// ---------------------------------------------------------------------------------------------
// Text (titles and labels in pictures): DejaVu Sans, rasterised by ab_glyph.
// ---------------------------------------------------------------------------------------------

const FONT_BYTES: &[u8] = include_bytes!("../data/DejaVuSans.ttf");

fn font() -> Option<&'static FontRef<'static>> {
    static F: OnceLock<Option<FontRef<'static>>> = OnceLock::new();
    F.get_or_init(|| FontRef::try_from_slice(FONT_BYTES).ok())
        .as_ref()
}

/// The advance width of `text` at `px` pixels.
pub fn text_width(text: &str, px: f64) -> f64 {
    let Some(f) = font() else { return 0.0 };
    let sf = f.as_scaled(PxScale::from(px as f32));
    text.chars()
        .map(|c| sf.h_advance(f.glyph_id(c)) as f64)
        .sum()
}

/// Draws `text` with its baseline at `y`, starting at `x`, `px` pixels high, anti-aliased.
pub fn draw_text(pic: &mut Picture, text: &str, x: f64, y: f64, px: f64, color: [f64; 4]) {
    let Some(f) = font() else { return };
    let scale = PxScale::from(px as f32);
    let sf = f.as_scaled(scale);
    let mut pen = x as f32;
    let mut prev = None;
    for ch in text.chars() {
        let id = f.glyph_id(ch);
        if let Some(p) = prev {
            pen += sf.kern(p, id);
        }
        let g = id.with_scale_and_position(scale, ab_glyph::point(pen, y as f32));
        pen += sf.h_advance(id);
        prev = Some(id);
        if let Some(og) = f.outline_glyph(g) {
            let b = og.px_bounds();
            og.draw(|gx, gy, cover| {
                pic.blend(
                    b.min.x as i64 + gx as i64,
                    b.min.y as i64 + gy as i64,
                    color,
                    cover as f64,
                );
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube(n: usize, f: impl Fn(usize, usize, usize) -> f64) -> Vec<f64> {
        let mut v = Vec::with_capacity(n * n * n);
        for i in 0..n {
            for j in 0..n {
                for k in 0..n {
                    v.push(f(i, j, k));
                }
            }
        }
        v
    }

    #[test]
    fn strided_orders_agree() {
        let c: Vec<f64> = (0..24).map(f64::from).collect(); // C order, shape (2, 3, 4)
        let vc = Strided::c_order(&c, &[2, 3, 4]).unwrap();
        // the same array in Fortran order
        let mut f = vec![0.0; 24];
        for i in 0..2 {
            for j in 0..3 {
                for k in 0..4 {
                    f[i + 2 * j + 6 * k] = c[i * 12 + j * 4 + k];
                }
            }
        }
        let vf = Strided::f_order(&f, &[2, 3, 4]).unwrap();
        for i in 0..2 {
            for j in 0..3 {
                for k in 0..4 {
                    assert_eq!(vc.get(i, j, k, 0), vf.get(i, j, k, 0));
                }
            }
        }
        assert!(Strided::new(&c, &[2, 3, 4], &[12, 4, 2]).is_err());
        assert!(Strided::c_order(&c, &[2, 3]).is_err());
        assert!(Strided::c_order(&c, &[2, 3, 2, 2, 1]).is_err());
    }

    #[test]
    fn r_image_binning() {
        let b = Bins::uniform((0.0, 1.0), 4, "vlim").unwrap();
        assert_eq!(b.index(0.0), Some(0));
        assert_eq!(b.index(0.2499), Some(0));
        assert_eq!(b.index(0.25), Some(0)); // (4 - 1e-5) * 0.25 < 1
        assert_eq!(b.index(0.2501), Some(1));
        assert_eq!(b.index(1.0), Some(3));
        assert_eq!(b.index(1.1), None);
        assert_eq!(b.index(-0.1), None);
        assert_eq!(b.index(f64::NAN), None);
        let br = Bins::breaks(&[0.0, 1.0, 3.0], 2).unwrap();
        assert_eq!(br.index(0.0), Some(0));
        assert_eq!(br.index(1.0), Some(0));
        assert_eq!(br.index(1.5), Some(1));
        assert_eq!(br.index(3.0), Some(1));
        assert_eq!(br.index(3.5), None);
        assert!(matches!(
            Bins::breaks(&[0.0, 1.0], 2),
            Err(Error::Shape { arg: "breaks", .. })
        ));
        assert!(Bins::breaks(&[0.0, 0.0, 1.0], 2).is_err());
        // equal limits widen like image()
        assert_eq!(
            Bins::uniform((2.0, 2.0), 3, "vlim").unwrap(),
            Bins::Uniform {
                lo: 1.2,
                hi: 2.8,
                n: 3
            }
        );
    }

    #[test]
    fn quantile_type7() {
        let d: Vec<f64> = vec![3.0, f64::NAN, 1.0, 2.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0];
        let v = Strided::c_order(&d, &[11, 1, 1]).unwrap();
        let q = quantiles(&v, &[0.9, 1.0, 0.0, 0.5]).unwrap();
        assert!((q[0] - 9.1).abs() < 1e-12, "{q:?}");
        assert_eq!(q[1], 10.0);
        assert_eq!(q[2], 1.0);
        assert_eq!(q[3], 5.5);
    }

    #[test]
    fn image3d_selects_and_jitters() {
        let n = 6;
        let d = cube(n, |i, j, k| (i + j + k) as f64);
        let v = Strided::c_order(&d, &[n, n, n]).unwrap();
        let g: Vec<f64> = (0..n).map(|i| i as f64).collect();
        let bins = Bins::uniform((10.0, 15.0), 5, "vlim").unwrap();
        let p = image3d_points(&v, &g, &g, &g, &bins, None).unwrap();
        let expected = d.iter().filter(|&&x| (10.0..=15.0).contains(&x)).count();
        assert_eq!(p.positions.len(), expected);
        for (pos, &b) in p.positions.iter().zip(&p.bins) {
            let s = pos[0] + pos[1] + pos[2];
            assert_eq!(bins.index(s), Some(b as usize));
        }
        // x fastest order
        assert!(p.positions[0][2] <= p.positions[p.positions.len() - 1][2]);
        let j1 = image3d_points(&v, &g, &g, &g, &bins, Some(7)).unwrap();
        let j2 = image3d_points(&v, &g, &g, &g, &bins, Some(7)).unwrap();
        assert_eq!(j1, j2);
        let mut moved = 0;
        for (a, b) in j1.positions.iter().zip(&p.positions) {
            for ax in 0..3 {
                assert!((a[ax] - b[ax]).abs() <= 0.2);
                moved += usize::from(a[ax] != b[ax]);
            }
        }
        assert!(moved > 0);
        assert!(image3d_points(&v, &g[..3], &g, &g, &bins, None).is_err());
    }

    #[test]
    fn slices_orientation() {
        // value = 100 i + 10 j + k
        let (nx, ny, nz) = (3, 4, 5);
        let mut d = vec![0.0; nx * ny * nz];
        for i in 0..nx {
            for j in 0..ny {
                for k in 0..nz {
                    d[(i * ny + j) * nz + k] = (100 * i + 10 * j + k) as f64;
                }
            }
        }
        let v = Strided::c_order(&d, &[nx, ny, nz]).unwrap();
        let s = extract_slice(&v, Axis::Z, 2, 0).unwrap();
        assert_eq!((s.width, s.height), (nx, ny));
        assert_eq!(s.at(1, 3), 132.0);
        assert_eq!(s.values[0], 32.0); // top-left: i = 0, j = ny - 1
        let s = extract_slice(&v, Axis::X, 1, 0).unwrap();
        assert_eq!((s.width, s.height), (ny, nz));
        assert_eq!(s.at(2, 4), 124.0);
        let s = extract_slice(&v, Axis::Y, 3, 0).unwrap();
        assert_eq!(s.at(2, 1), 231.0);
        assert!(extract_slice(&v, Axis::Y, 4, 0).is_err());
    }

    #[test]
    fn painting_and_overlay() {
        let base = Slice {
            width: 3,
            height: 1,
            values: vec![0.0, 1.0, f64::NAN],
        };
        let top = Slice {
            width: 3,
            height: 1,
            values: vec![5.0, 0.0, 5.0],
        };
        let sc1 = ColorScale::new(
            vec![[0.0, 0.0, 0.0, 1.0], [1.0, 1.0, 1.0, 1.0]],
            (0.0, 1.0),
            "rlim1",
        )
        .unwrap();
        let sc2 = ColorScale::new(vec![[1.0, 0.0, 0.0, 1.0]], (2.0, 10.0), "rlim2").unwrap();
        let c = paint_slice(
            &base,
            &sc1,
            Some(Overlay {
                slice: &top,
                scale: &sc2,
                alpha: 0.5,
            }),
        )
        .unwrap();
        assert_eq!(c[0], [0.5, 0.0, 0.0, 1.0]);
        assert_eq!(c[1], [1.0, 1.0, 1.0, 1.0]);
        assert_eq!(c[2], [1.0, 0.0, 0.0, 0.5]);
    }

    #[test]
    fn layout_geometry_and_pick() {
        let lay = PlaneLayout::new(
            [40, 20, 10],
            [1.0, 1.0, 2.0],
            Layout::CounterClockwise,
            400,
            0,
        )
        .unwrap();
        let [ul, ur, ll] = lay.planes;
        assert_eq!((ul.axis, ur.axis, ll.axis), (Axis::Y, Axis::X, Axis::Z));
        // proportions: x-z is 40 x 20 physical, x-y 40 x 20, y-z 20 x 20
        assert!((ul.rect.w / ul.rect.h - 2.0).abs() < 0.05);
        assert!((ur.rect.w / ur.rect.h - 1.0).abs() < 0.05);
        assert!((ll.rect.w / ll.rect.h - 2.0).abs() < 0.05);
        assert_eq!(ul.rect.w, ll.rect.w);
        assert!(ul.rect.y + ul.rect.h <= ll.rect.y);
        // pick the top-right voxel of the x-y plane
        let (ax, idx) = lay
            .pick(ll.rect.x + ll.rect.w - 0.5, ll.rect.y + 0.5, [1, 2, 3])
            .unwrap();
        assert_eq!(ax, Axis::Z);
        assert_eq!(idx, [39, 19, 3]);
        let (cx, cy) = lay.voxel_center(Axis::Z, 39, 19);
        assert_eq!(lay.pick(cx, cy, [0, 0, 3]).unwrap().1, [39, 19, 3]);
        assert!(lay.pick(0.0, 0.0, [0, 0, 0]).is_none());
        let cw = PlaneLayout::new([40, 20, 10], [1.0; 3], Layout::Clockwise, 400, 0).unwrap();
        assert_eq!(cw.planes[0].axis, Axis::X);
        assert_eq!(Layout::parse("cl").unwrap(), Layout::Clockwise);
        assert_eq!(Layout::parse("counter").unwrap(), Layout::CounterClockwise);
        assert!(Layout::parse("c").is_err());
        assert!(PlaneLayout::new([4, 4, 4], [1.0, 0.0, 1.0], Layout::Clockwise, 400, 0).is_err());
    }

    #[test]
    fn picture_has_planes_title_and_cross() {
        let n = 8;
        let d = cube(n, |i, _, _| i as f64);
        let v = Strided::c_order(&d, &[n, n, n]).unwrap();
        let gray: Vec<[f64; 4]> = (0..8)
            .map(|i| {
                let g = i as f64 / 7.0;
                [g, g, g, 1.0]
            })
            .collect();
        let style = SlicesStyle {
            scale1: ColorScale::new(gray, (0.0, 7.0), "rlim1").unwrap(),
            scale2: None,
            alpha: 1.0,
            cross: true,
            main: "Title".into(),
            bg: [1.0, 1.0, 1.0, 1.0],
            spacing: [1.0; 3],
            layout: Layout::CounterClockwise,
            width: 200,
        };
        let (pic, lay) = render_slices(&v, None, &style, [2, 3, 4, 0]).unwrap();
        assert_eq!(pic.rgba.len(), (pic.width * pic.height * 4) as usize);
        let px = |x: f64, y: f64| {
            let n = (y as usize * pic.width as usize + x as usize) * 4;
            [
                pic.rgba[n],
                pic.rgba[n + 1],
                pic.rgba[n + 2],
                pic.rgba[n + 3],
            ]
        };
        // x-y plane: voxel (5, 0) has value 5 -> gray 5/7
        let (cx, cy) = lay.voxel_center(Axis::Z, 5, 0);
        let g = (5.0f64 / 7.0 * 255.0).round() as u8;
        assert_eq!(px(cx, cy), [g, g, g, 255]);
        // crosshair through i = 2 on the x-y plane
        let (cx, _) = lay.voxel_center(Axis::Z, 2, 0);
        assert_eq!(px(cx, cy), [0, 255, 0, 255]);
        // the title left dark pixels in the title band
        let dark = (0..pic.width)
            .flat_map(|x| (0..lay.title.h as u32).map(move |y| (x, y)))
            .filter(|&(x, y)| px(x as f64, y as f64)[0] < 128)
            .count();
        assert!(dark > 10, "title not drawn");
        assert!(render_slices(&v, None, &style, [8, 0, 0, 0]).is_err());
    }
}
