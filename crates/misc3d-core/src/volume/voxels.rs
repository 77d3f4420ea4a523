//! Reading volumes: the [`Voxels`] trait (any dtype, any memory order), [`Strided`] views of
//! flat buffers, and whole-volume passes in memory order (finite range, quantiles).

use rayon::prelude::*;

use crate::error::{Error, Result};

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
pub(super) fn par_scan<R: Send>(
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
            // (one body for every type: lossless for most, rounding for 64-bit integers)
            #[allow(clippy::cast_lossless)]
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

#[cfg(test)]
mod tests {
    use super::*;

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
    fn quantile_type7() {
        let d: Vec<f64> = vec![3.0, f64::NAN, 1.0, 2.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0];
        let v = Strided::c_order(&d, &[11, 1, 1]).unwrap();
        let q = quantiles(&v, &[0.9, 1.0, 0.0, 0.5]).unwrap();
        assert!((q[0] - 9.1).abs() < 1e-12, "{q:?}");
        assert_eq!(q[1], 10.0);
        assert_eq!(q[2], 1.0);
        assert_eq!(q[3], 5.5);
    }
}
