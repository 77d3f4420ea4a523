//! misc3d's view transform (`makeViewTransform`, `trans3dMat`, `makePerspMatrix`) and the
//! projection of points to the plot plane.
//!
//! Matrices are row-major `[[f64; 4]; 4]` applied to column vectors, as misc3d's `rot.mat`.

use crate::error::{Error, Result};
use crate::mesh::Vec3;

/// A 4×4 homogeneous matrix, row-major, applied to column vectors.
pub type Mat4 = [[f64; 4]; 4];

/// The identity matrix.
pub const IDENTITY: Mat4 = [
    [1.0, 0.0, 0.0, 0.0],
    [0.0, 1.0, 0.0, 0.0],
    [0.0, 0.0, 1.0, 0.0],
    [0.0, 0.0, 0.0, 1.0],
];

/// A rotation axis of `screen`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    /// About x.
    X,
    /// About y.
    Y,
    /// About z.
    Z,
}

impl Axis {
    /// Parses `"x"`, `"y"` or `"z"`.
    ///
    /// # Errors
    /// `Error::Value` naming `screen` for any other name.
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "x" => Ok(Axis::X),
            "y" => Ok(Axis::Y),
            "z" => Ok(Axis::Z),
            _ => Err(Error::value(
                "screen",
                format!("unknown rotation axis {s:?}; expected \"x\", \"y\" or \"z\""),
            )),
        }
    }
}

/// `a · b` for 4×4 matrices.
pub fn matmul(a: &Mat4, b: &Mat4) -> Mat4 {
    let mut c = [[0.0; 4]; 4];
    for (i, row) in c.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            // R's matrix product sums in k order.
            let mut s = 0.0;
            for k in 0..4 {
                s += a[i][k] * b[k][j];
            }
            *x = s;
        }
    }
    c
}

/// The transpose.
pub fn transpose(a: &Mat4) -> Mat4 {
    let mut t = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            t[i][j] = a[j][i];
        }
    }
    t
}

/// misc3d's `trans3dMat`: premultiplies `p` by one Givens rotation per `screen` entry, in order.
/// For `x` the plane is (2, 3) with angle θ, for `y` (1, 3) with −θ, for `z` (1, 2) with θ
/// (degrees).
pub fn screen_matrix(screen: &[(Axis, f64)], p: &Mat4) -> Mat4 {
    let mut m = *p;
    for &(axis, deg) in screen {
        let (i, j, g) = match axis {
            Axis::X => (1, 2, deg),
            Axis::Y => (0, 2, -deg),
            Axis::Z => (0, 1, deg),
        };
        let g = g * std::f64::consts::PI / 180.0;
        let (s, c) = g.sin_cos();
        let mut t = IDENTITY;
        t[i][i] = c;
        t[j][j] = c;
        t[j][i] = s;
        t[i][j] = -s;
        m = matmul(&t, &m);
    }
    m
}

/// Data ranges `[min, max]` per axis.
pub type Ranges = [[f64; 2]; 3];

/// misc3d's `makeViewTransform`: maps each axis' range to [−1, 1] (y to ±`aspect[0]`, z to
/// ±`aspect[1]`); with `scale = false` one common factor keeps the aspect ratios. Then
/// `trans3dMat(screen, r_mat · A)`.
///
/// # Errors
/// `Error::Value` naming `xlim`, `ylim` or `zlim` for a range that is not finite and
/// increasing, or `aspect` for one that is not two positive numbers.
pub fn view_transform(
    ranges: &Ranges,
    scale: bool,
    aspect: [f64; 2],
    screen: &[(Axis, f64)],
    r_mat: &Mat4,
) -> Result<Mat4> {
    for (k, r) in ranges.iter().enumerate() {
        if !(r[0].is_finite() && r[1].is_finite()) || r[1] < r[0] {
            let name = ["xlim", "ylim", "zlim"][k];
            return Err(Error::value(
                name,
                format!(
                    "expected a finite range [min, max], got [{}, {}]",
                    r[0], r[1]
                ),
            ));
        }
    }
    if !(aspect[0] > 0.0 && aspect[1] > 0.0 && aspect[0].is_finite() && aspect[1].is_finite()) {
        return Err(Error::value("aspect", "expected two positive numbers"));
    }
    let m: Vec3 = [
        (ranges[0][0] + ranges[0][1]) / 2.0,
        (ranges[1][0] + ranges[1][1]) / 2.0,
        (ranges[2][0] + ranges[2][1]) / 2.0,
    ];
    let mut s: Vec3 = [
        0.5 * (ranges[0][1] - ranges[0][0]),
        0.5 * (ranges[1][1] - ranges[1][0]),
        0.5 * (ranges[2][1] - ranges[2][0]),
    ];
    let smax = s[0].max(s[1]).max(s[2]);
    if scale {
        s = [s[0], s[1] / aspect[0], s[2] / aspect[1]];
    } else {
        s = [smax; 3];
    }
    // A flat axis (zero range) would divide by zero (misc3d draws nothing then): use the
    // largest half-range instead, or 1 for a single point.
    let fallback = if smax > 0.0 { smax } else { 1.0 };
    for x in &mut s {
        if *x == 0.0 {
            *x = fallback;
        }
    }
    let mut a = IDENTITY;
    for k in 0..3 {
        a[k][k] = 1.0 / s[k];
        a[k][3] = -m[k] / s[k];
    }
    Ok(screen_matrix(screen, &matmul(r_mat, &a)))
}

/// misc3d's `makePerspMatrix(d)`.
pub fn persp_matrix(d: f64) -> Mat4 {
    [
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, -1.0, 1.0 / d],
    ]
}

/// [`apply`] for a matrix whose last row is `(0, 0, 0, 1)` and a finite `v` (w = 1 exactly, so
/// the same result without the divisions).
#[inline]
pub fn apply_affine(m: &Mat4, v: Vec3) -> Vec3 {
    let r = |i: usize| m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2] + m[i][3];
    [r(0), r(1), r(2)]
}

/// misc3d's `trans3dto3d`: `m · (x, y, z, 1)`, divided by w.
#[inline]
pub fn apply(m: &Mat4, v: Vec3) -> Vec3 {
    let r = |i: usize| m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2] + m[i][3];
    let w = r(3);
    [r(0) / w, r(1) / w, r(2) / w]
}

/// misc3d's `addPerspective`: `x / (1/d − z)`, `y / (1/d − z)`, z unchanged (identity for d = 0).
#[inline]
pub fn perspective(v: Vec3, d: f64) -> Vec3 {
    if d > 0.0 {
        let w = 1.0 / d - v[2];
        [v[0] / w, v[1] / w, v[2]]
    } else {
        v
    }
}

/// The depth key of a view-space point: larger is nearer the viewer, affine in screen space over
/// a planar triangle (`z` for orthographic views, `1 / (1/d − z)` for perspective ones).
#[inline]
pub fn depth_key(z: f64, d: f64) -> f64 {
    if d > 0.0 {
        1.0 / (1.0 / d - z)
    } else {
        z
    }
}

/// A complete view: the matrix misc3d builds, the perspective distance and the plot range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    /// The view matrix before perspective (`rot.mat` right after `makeViewTransform`).
    pub matrix: Mat4,
    /// Perspective distance (0 = orthographic).
    pub distance: f64,
    /// `range(box)`: the range over x, y and z of the 8 range corners through the full matrix.
    pub range: [f64; 2],
}

impl View {
    /// Builds the view for `ranges` (misc3d's `drawScene` up to `renderScene`). With `add`, the
    /// given matrix is used as is (misc3d's `rot.mat <- R.mat`).
    ///
    /// # Errors
    /// `Error::Value` naming `distance` outside [0, 1].
    pub fn new(ranges: &Ranges, matrix: Mat4, distance: f64) -> Result<Self> {
        if !(0.0..=1.0).contains(&distance) {
            return Err(Error::value(
                "distance",
                format!("must lie in [0, 1], got {distance}"),
            ));
        }
        let full = self::full_matrix(&matrix, distance);
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for &x in &ranges[0] {
            for &y in &ranges[1] {
                for &z in &ranges[2] {
                    let p = apply(&full, [x, y, z]);
                    for c in p {
                        lo = lo.min(c);
                        hi = hi.max(c);
                    }
                }
            }
        }
        if !(lo.is_finite() && hi.is_finite()) || hi <= lo {
            lo = -1.0;
            hi = 1.0;
        }
        Ok(View {
            matrix,
            distance,
            range: [lo, hi],
        })
    }

    /// The matrix misc3d returns, `t(persp · rot.mat)`.
    pub fn returned(&self) -> Mat4 {
        transpose(&full_matrix(&self.matrix, self.distance))
    }

    /// View coordinates of a data point (before perspective).
    #[inline]
    pub fn to_view(&self, v: Vec3) -> Vec3 {
        apply(&self.matrix, v)
    }
}

/// `persp(d) · m` for d > 0, else `m`.
pub fn full_matrix(m: &Mat4, d: f64) -> Mat4 {
    if d > 0.0 {
        matmul(&persp_matrix(d), m)
    } else {
        *m
    }
}

/// Where the plot range lands in the picture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Framing {
    /// Pixel x of plot x = 0 is `cx + sx * x`.
    pub cx: f64,
    /// Pixel y of plot y is `cy - s * y` (y up in the plot, down in the picture).
    pub cy: f64,
    /// Pixels per plot unit.
    pub s: f64,
}

/// How the plot range is framed: misc3d's base-graphics plot (`"standard"`: the range expanded
/// by 4 % on each side fills the picture) or its grid viewport (`"grid"`: the range fills 80 %).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Frame {
    /// `plot(rr, rr)`: 4 % expansion.
    Standard,
    /// `viewport(w = .8, h = .8)`.
    Grid,
}

impl Framing {
    /// Frames `range` (on both axes, keeping the aspect ratio, centred) in a `width × height`
    /// picture.
    pub fn new(range: [f64; 2], width: u32, height: u32, frame: Frame) -> Self {
        let (lo, hi) = (range[0], range[1]);
        let (ulo, uhi, frac) = match frame {
            Frame::Standard => {
                let e = 0.04 * (hi - lo);
                (lo - e, hi + e, 1.0)
            }
            Frame::Grid => (lo, hi, 0.8),
        };
        let side = f64::from(width.min(height)) * frac;
        let s = side / (uhi - ulo);
        let mid = (ulo + uhi) / 2.0;
        Framing {
            cx: f64::from(width) / 2.0 - s * mid,
            cy: f64::from(height) / 2.0 + s * mid,
            s,
        }
    }

    /// Pixel coordinates of a plot point.
    #[inline]
    pub fn px(&self, x: f64, y: f64) -> [f64; 2] {
        [self.cx + self.s * x, self.cy - self.s * y]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_view_matches_misc3d_ball() {
        // ball20_default: x = seq(-2, 2, len = 20), the isosurface's ranges are not the grid's,
        // but for a symmetric range the linear part is the rotation over the half-range.
        let m = view_transform(
            &[[-1.0, 1.0]; 3],
            true,
            [1.0, 1.0],
            &[(Axis::Z, 40.0), (Axis::X, -60.0)],
            &IDENTITY,
        )
        .unwrap();
        let t = transpose(&m);
        // t(rot.mat)[1, 1:3] of misc3d's default view (scaled by the half-range).
        let c40 = 40f64.to_radians().cos();
        assert!((t[0][0] - c40).abs() < 1e-12);
        assert!((m[2][2] - (-60f64).to_radians().cos()).abs() < 1e-12);
    }

    #[test]
    fn distance_checked() {
        assert!(View::new(&[[0.0, 1.0]; 3], IDENTITY, 1.5).is_err());
        assert!(Axis::parse("w").is_err());
    }
}
