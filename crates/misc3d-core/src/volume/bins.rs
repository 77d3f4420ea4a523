//! Binning values into colours, R's `image()` rule: [`Bins`], [`ColorScale`], and slices3d's
//! limits resolved against the data.

use super::voxels::{finite_range, Voxels};
use crate::error::{Error, Result};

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

#[cfg(test)]
mod tests {
    use super::*;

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
}
