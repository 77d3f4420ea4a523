//! misc3d's `kde3d`: a Gaussian product-kernel density estimate on a regular 3-D grid.
//!
//! `d[i, j, k] = (1/N) Σ_l φ(gx_i; x_l, h1) φ(gy_j; y_l, h2) φ(gz_k; z_l, h3)`, computed as a
//! separable product: three `n × N` kernel matrices, then one dot product of length `N` per
//! grid point, in parallel over `i`. The default bandwidth is MASS's `bandwidth.nrd / 6`.

use rayon::prelude::*;

use crate::error::{Error, Result};

/// `1 / √(2π)`.
const FRAC_1_SQRT_2PI: f64 = 0.398_942_280_401_432_7;

/// The normal density `φ(x; mean, sd)`, evaluated as R's `dnorm` does (exact splitting of
/// `x²` for `|z| ≥ 5`, so the far tail keeps its relative precision).
pub fn dnorm(x: f64, mean: f64, sd: f64) -> f64 {
    let z = ((x - mean) / sd).abs();
    if z < 5.0 {
        FRAC_1_SQRT_2PI * (-0.5 * z * z).exp() / sd
    } else if z > 38.6 {
        0.0
    } else {
        let z1 = (z * 65536.0).round() / 65536.0;
        let z2 = z - z1;
        FRAC_1_SQRT_2PI / sd * ((-0.5 * z1 * z1).exp() * ((-0.5 * z2 - z1) * z2).exp())
    }
}

/// R's `quantile(x, p, type = 7)` of an ascending slice.
pub fn quantile7(sorted: &[f64], p: f64) -> f64 {
    let n = sorted.len();
    let index = (n - 1) as f64 * p;
    let lo = index.floor() as usize;
    let hi = index.ceil() as usize;
    let h = index - lo as f64;
    if hi == lo || sorted[hi] == sorted[lo] {
        sorted[lo]
    } else {
        (1.0 - h) * sorted[lo] + h * sorted[hi]
    }
}

/// The sample standard deviation (divisor `N − 1`), two-pass.
pub fn sd(x: &[f64]) -> f64 {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let ss: f64 = x.iter().map(|v| (v - mean) * (v - mean)).sum();
    (ss / (n - 1.0)).sqrt()
}

/// MASS's `bandwidth.nrd`: `4 · 1.06 · min(sd, IQR / 1.34) · N^(-1/5)`.
pub fn bandwidth_nrd(x: &[f64]) -> f64 {
    let mut s = x.to_vec();
    s.sort_by(f64::total_cmp);
    let iqr = quantile7(&s, 0.75) - quantile7(&s, 0.25);
    4.0 * 1.06 * sd(x).min(iqr / 1.34) * (x.len() as f64).powf(-0.2)
}

/// R's `seq(from, to, length.out = n)`: `from`, `from + i·by` inside, `to` exactly last.
pub fn seq_length(from: f64, to: f64, n: usize) -> Vec<f64> {
    match n {
        0 => vec![],
        1 => vec![from],
        _ if from == to => vec![from; n],
        _ => {
            let by = (to - from) / (n - 1) as f64;
            let mut v: Vec<f64> = (0..n).map(|i| from + i as f64 * by).collect();
            v[n - 1] = to;
            v
        }
    }
}

/// `Σ a[l] b[l]` with eight independent partial sums (vectorisable).
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0f64; 8];
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in ca.zip(cb) {
        for k in 0..8 {
            acc[k] += x[k] * y[k];
        }
    }
    acc.iter().sum::<f64>() + tail
}

/// A density on a grid: axes `x, y, z` and `d` in C order, shape `(x.len(), y.len(), z.len())`.
#[derive(Debug, Clone, PartialEq)]
pub struct Kde {
    /// Grid along x.
    pub x: Vec<f64>,
    /// Grid along y.
    pub y: Vec<f64>,
    /// Grid along z.
    pub z: Vec<f64>,
    /// Density values, `d[(i * ny + j) * nz + k]`.
    pub d: Vec<f64>,
    /// The bandwidths used.
    pub h: [f64; 3],
}

fn check_data(names: [&'static str; 3], data: [&[f64]; 3]) -> Result<usize> {
    let n = data[0].len();
    for (name, d) in names.iter().zip(data) {
        if d.len() != n {
            return Err(Error::shape(
                name,
                format!(
                    "data vectors must have the same length: x has {n}, {name} has {}",
                    d.len()
                ),
            ));
        }
        if let Some(i) = d.iter().position(|v| !v.is_finite()) {
            return Err(Error::value(
                name,
                format!("data must be finite; element {i} is {}", d[i]),
            ));
        }
    }
    if n == 0 {
        return Err(Error::value("x", "no data points"));
    }
    Ok(n)
}

/// The default bandwidths `bandwidth_nrd(·) / 6` per axis.
///
/// # Errors
/// Fewer than two points, or a zero bandwidth (data with no spread, or an interquartile range
/// of zero: MASS's rule has no fallback), named by the axis.
pub fn default_bandwidths(x: &[f64], y: &[f64], z: &[f64]) -> Result<[f64; 3]> {
    check_data(["x", "y", "z"], [x, y, z])?;
    if x.len() < 2 {
        return Err(Error::value(
            "h",
            "the default bandwidth needs at least 2 points; pass h",
        ));
    }
    let mut h = [0.0; 3];
    for ((out, name), d) in h.iter_mut().zip(["x", "y", "z"]).zip([x, y, z]) {
        *out = bandwidth_nrd(d) / 6.0;
        if !(out.is_finite() && *out > 0.0) {
            return Err(Error::value(
                name,
                format!(
                    "the default bandwidth is {} (no spread or zero interquartile range); pass h",
                    *out
                ),
            ));
        }
    }
    Ok(h)
}

/// misc3d's `kde3d`. `h = None` uses [`default_bandwidths`], `lims = None` the data ranges
/// `(xmin, xmax, ymin, ymax, zmin, zmax)`.
///
/// # Errors
/// Mismatched lengths or non-finite data (named `x`, `y` or `z`), `n < 2` (`n`), bandwidths that
/// are not finite and positive (`h`), non-finite limits (`lims`).
pub fn kde3d(
    x: &[f64],
    y: &[f64],
    z: &[f64],
    h: Option<[f64; 3]>,
    n: [usize; 3],
    lims: Option<[f64; 6]>,
) -> Result<Kde> {
    let npts = check_data(["x", "y", "z"], [x, y, z])?;
    if n.iter().any(|&k| k < 2) {
        return Err(Error::value(
            "n",
            format!("grid sizes must be >= 2, got {n:?}"),
        ));
    }
    if n.iter().map(|&k| k as f64).product::<f64>() > 1e9 {
        return Err(Error::value("n", format!("grid {n:?} is too large")));
    }
    let h = match h {
        Some(h) => {
            if !h.iter().all(|v| v.is_finite() && *v > 0.0) {
                return Err(Error::value(
                    "h",
                    format!("bandwidths must be finite and > 0, got {h:?}"),
                ));
            }
            h
        }
        None => default_bandwidths(x, y, z)?,
    };
    let lims = if let Some(l) = lims {
        if !l.iter().all(|v| v.is_finite()) {
            return Err(Error::value(
                "lims",
                format!("limits must be finite, got {l:?}"),
            ));
        }
        l
    } else {
        let r = |d: &[f64]| {
            d.iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                    (a.min(v), b.max(v))
                })
        };
        let (a, b) = r(x);
        let (c, d) = r(y);
        let (e, f) = r(z);
        [a, b, c, d, e, f]
    };
    let gx = seq_length(lims[0], lims[1], n[0]);
    let gy = seq_length(lims[2], lims[3], n[1]);
    let gz = seq_length(lims[4], lims[5], n[2]);
    let kernel = |g: &[f64], data: &[f64], h: f64, scale: f64| -> Vec<f64> {
        let mut m = Vec::with_capacity(g.len() * data.len());
        for &gi in g {
            m.extend(data.iter().map(|&v| scale * dnorm(gi, v, h)));
        }
        m
    };
    let ax = kernel(&gx, x, h[0], 1.0 / npts as f64);
    let ay = kernel(&gy, y, h[1], 1.0);
    let az = kernel(&gz, z, h[2], 1.0);
    let (ny, nz) = (n[1], n[2]);
    let mut d = vec![0.0; n[0] * ny * nz];
    crate::cancel::begin(n[0]);
    d.par_chunks_mut(ny * nz).enumerate().for_each(|(i, out)| {
        if crate::cancel::requested() {
            return; // a stop asked for: the estimate is discarded
        }
        crate::cancel::advance(1);
        let axi = &ax[i * npts..(i + 1) * npts];
        let mut t = vec![0.0; npts];
        for j in 0..ny {
            let ayj = &ay[j * npts..(j + 1) * npts];
            for ((tl, a), b) in t.iter_mut().zip(axi).zip(ayj) {
                *tl = a * b;
            }
            for k in 0..nz {
                let azk = &az[k * npts..(k + 1) * npts];
                out[j * nz + k] = dot(&t, azk);
            }
        }
    });
    Ok(Kde {
        x: gx,
        y: gy,
        z: gz,
        d,
        h,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dnorm_matches_the_formula_and_its_tail() {
        assert!((dnorm(0.0, 0.0, 1.0) - FRAC_1_SQRT_2PI).abs() < 1e-16);
        assert!((dnorm(3.0, 1.0, 2.0) - FRAC_1_SQRT_2PI * (-0.5f64).exp() / 2.0).abs() < 1e-16);
        let z: f64 = 20.3;
        let plain = FRAC_1_SQRT_2PI * (-0.5 * z * z).exp();
        assert!((dnorm(z, 0.0, 1.0) / plain - 1.0).abs() < 1e-12);
        assert_eq!(dnorm(40.0, 0.0, 1.0), 0.0);
    }

    #[test]
    fn quantile_type7_matches_r() {
        // quantile(1:10, c(.25, .75)) = 3.25, 7.75
        let s: Vec<f64> = (1..=10).map(f64::from).collect();
        assert!((quantile7(&s, 0.25) - 3.25).abs() < 1e-15);
        assert!((quantile7(&s, 0.75) - 7.75).abs() < 1e-15);
    }

    #[test]
    fn bandwidth_nrd_of_one_to_ten() {
        // MASS::bandwidth.nrd(1:10) = 4 * 1.06 * min(sd, 4.5/1.34) * 10^-0.2
        let s: Vec<f64> = (1..=10).map(f64::from).collect();
        let expect = 4.0 * 1.06 * (4.5f64 / 1.34).min(3.027_650_354_097_491_7) * 10f64.powf(-0.2);
        assert!((bandwidth_nrd(&s) - expect).abs() < 1e-12);
    }

    #[test]
    fn seq_is_exact_at_both_ends() {
        let s = seq_length(0.1, 0.7, 7);
        assert_eq!(s[0], 0.1);
        assert_eq!(s[6], 0.7);
        assert!((s[3] - 0.4).abs() < 1e-15);
    }

    #[test]
    fn single_point_density_is_the_product_kernel() {
        let k = kde3d(
            &[0.0],
            &[1.0],
            &[2.0],
            Some([1.0, 2.0, 0.5]),
            [3, 4, 5],
            Some([-1.0, 1.0, 0.0, 3.0, 1.0, 3.0]),
        )
        .unwrap();
        assert_eq!(k.d.len(), 60);
        let (i, j, kk) = (2, 1, 4);
        let expect = dnorm(k.x[i], 0.0, 1.0) * dnorm(k.y[j], 1.0, 2.0) * dnorm(k.z[kk], 2.0, 0.5);
        assert!((k.d[(i * 4 + j) * 5 + kk] - expect).abs() < 1e-16);
    }

    #[test]
    fn bad_input_names_the_argument() {
        let e = kde3d(&[0.0, 1.0], &[0.0], &[0.0, 1.0], None, [5; 3], None).unwrap_err();
        assert!(e.to_string().starts_with("y:"), "{e}");
        let e = kde3d(
            &[0.0, f64::NAN],
            &[0.0, 1.0],
            &[0.0, 1.0],
            None,
            [5; 3],
            None,
        )
        .unwrap_err();
        assert!(e.to_string().starts_with("x:"), "{e}");
        let e = kde3d(&[0.0, 1.0], &[0.0, 1.0], &[0.0, 1.0], None, [1, 5, 5], None).unwrap_err();
        assert!(e.to_string().starts_with("n:"), "{e}");
        let e = kde3d(&[0.0, 1.0], &[0.0, 1.0], &[2.0, 2.0], None, [5; 3], None).unwrap_err();
        assert!(e.to_string().starts_with("z:"), "{e}");
        let e = kde3d(
            &[0.0, 1.0],
            &[0.0, 1.0],
            &[0.0, 1.0],
            Some([0.0; 3]),
            [5; 3],
            None,
        )
        .unwrap_err();
        assert!(e.to_string().starts_with("h:"), "{e}");
    }
}
