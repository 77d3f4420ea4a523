//! Small tetrahedra at points and along line segments: misc3d 0.9-1's `pointsTetrahedra` and
//! `linesTetrahedra`.
//!
//! Each point gets a regular tetrahedron of unit edge centred on it, with corners
//! `A = (0, 0, 0)`, `B = (1, 0, 0)`, `C = (1/2, √3/2, 0)`, `D = (1/2, 1/(2√3), √(2/3))` minus
//! their centroid and faces `(B, A, C)`, `(A, B, D)`, `(B, C, D)`, `(C, A, D)` (outward under
//! misc3d's orientation rule), scaled per axis by `size × range` of the points (just `size`
//! for a single point). Line segments are sampled with misc3d's 3-D Bresenham walk.

use crate::error::{Error, Result};
use crate::mesh::Vec3;

/// Most points (tetrahedra) one call may create; beyond it `delta` is surely a mistake.
pub const MAX_POINTS: usize = 50_000_000;

/// The unit tetrahedron's four corners, centred on the origin.
pub fn unit_tetrahedron() -> [Vec3; 4] {
    let a = 3f64.sqrt() / 2.0;
    let b = 1.0 / (2.0 * 3f64.sqrt());
    let h = (2.0f64 / 3.0).sqrt();
    let m = [0.5, (a + b) / 4.0, h / 4.0];
    let c = |p: Vec3| [p[0] - m[0], p[1] - m[1], p[2] - m[2]];
    [
        c([0.0, 0.0, 0.0]),
        c([1.0, 0.0, 0.0]),
        c([0.5, a, 0.0]),
        c([0.5, b, h]),
    ]
}

/// The faces of one tetrahedron over its corners `[A, B, C, D]`.
pub const TETRA_FACES: [[u32; 3]; 4] = [[1, 0, 2], [0, 1, 3], [1, 2, 3], [2, 0, 3]];

fn check_positive(arg: &'static str, v: [f64; 3]) -> Result<()> {
    if v.iter().all(|s| s.is_finite() && *s > 0.0) {
        Ok(())
    } else {
        Err(Error::value(
            arg,
            format!("must be finite and > 0, got {v:?}"),
        ))
    }
}

fn check_points(arg: &'static str, pts: &[Vec3]) -> Result<()> {
    match pts.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
        Some(i) => Err(Error::value(
            arg,
            format!("coordinates must be finite; point {i} is {:?}", pts[i]),
        )),
        None => Ok(()),
    }
}

/// The per-axis scale misc3d applies: `size × range` of the points per axis (`size` itself for
/// one point). An axis along which all points agree (zero range, where misc3d would make flat,
/// invisible tetrahedra) uses the largest range of the other axes; when every range is zero,
/// `size` is used as is.
pub fn tetra_scale(points: &[Vec3], size: [f64; 3]) -> [f64; 3] {
    if points.len() <= 1 {
        return size;
    }
    let mut range = [0.0f64; 3];
    for (a, r) in range.iter_mut().enumerate() {
        let (lo, hi) = points
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p[a]), hi.max(p[a]))
            });
        *r = hi - lo;
    }
    let widest = range.iter().copied().fold(0.0, f64::max);
    if widest == 0.0 {
        return size;
    }
    std::array::from_fn(|a| size[a] * if range[a] > 0.0 { range[a] } else { widest })
}

/// Tetrahedra centred on `points`: 4 vertices and 4 faces each (vertices `4k..4k+4` and faces
/// `4k..4k+4` belong to point `k`). `size` is a multiple of the data range per axis.
///
/// # Errors
/// `Error::Value` for a `size` that is not finite and positive, or a non-finite point.
pub fn points_tetrahedra(points: &[Vec3], size: [f64; 3]) -> Result<(Vec<Vec3>, Vec<[u32; 3]>)> {
    check_positive("size", size)?;
    check_points("x, y, z", points)?;
    if points.len() > MAX_POINTS {
        return Err(Error::value(
            "x",
            format!("at most {MAX_POINTS} points, got {}", points.len()),
        ));
    }
    Ok(tetrahedra(points, tetra_scale(points, size)))
}

fn tetrahedra(points: &[Vec3], s: [f64; 3]) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let unit = unit_tetrahedron();
    let mut verts = Vec::with_capacity(4 * points.len());
    let mut faces = Vec::with_capacity(4 * points.len());
    for (k, p) in points.iter().enumerate() {
        let base = (4 * k) as u32;
        for u in &unit {
            verts.push(std::array::from_fn(|a| p[a] + s[a] * u[a]));
        }
        faces.extend(TETRA_FACES.iter().map(|f| f.map(|i| base + i)));
    }
    (verts, faces)
}

/// Steps of size `delta` along an axis whose extent is `d`; zero when `d` is zero.
fn steps(d: f64, delta: f64) -> f64 {
    if d == 0.0 {
        0.0
    } else {
        d.abs() / delta
    }
}

/// Points along the segment `start → end` by misc3d's 3-D Bresenham walk: the axis with the
/// most steps (`|end − start| / delta` per axis; ties go to x, then y) advances by its `delta`
/// every step, the other two advance by theirs whenever their error term turns positive. The
/// walk takes `floor(steps)` steps (a 1e-9 tolerance absorbs rounding in `extent / delta`) and
/// returns every visited point, `start` first.
///
/// misc3d steps every axis by `delta[0]` (an `ifelse` that returns only the first element),
/// which bends lines whose deltas differ; here each axis steps by its own delta, so for one
/// delta on all three axes the points are misc3d's and otherwise they follow the segment.
///
/// # Errors
/// `Error::Value` for a `delta` that is not finite and positive, or a segment with too many
/// steps.
pub fn bresenham(start: Vec3, end: Vec3, delta: [f64; 3]) -> Result<Vec<Vec3>> {
    check_positive("delta", delta)?;
    let d: Vec3 = std::array::from_fn(|a| end[a] - start[a]);
    let s: Vec3 = std::array::from_fn(|a| steps(d[a], delta[a]));
    let inc: Vec3 = std::array::from_fn(|a| if d[a] < 0.0 { -delta[a] } else { delta[a] });
    let drive = if s[0] >= s[1] && s[0] >= s[2] {
        0
    } else if s[1] >= s[0] && s[1] >= s[2] {
        1
    } else {
        2
    };
    let total = s[drive];
    let count = (total + 1e-9).floor();
    if !(count.is_finite() && count < MAX_POINTS as f64) {
        return Err(Error::value(
            "delta",
            format!("too small: the segment {start:?} -> {end:?} would need {count} points"),
        ));
    }
    let count = count as usize;
    let others: Vec<usize> = (0..3).filter(|&a| a != drive).collect();
    let mut err: Vec<f64> = others.iter().map(|&o| 2.0 * s[o] - total).collect();
    let mut v = start;
    let mut out = Vec::with_capacity(count + 1);
    for _ in 0..count {
        out.push(v);
        for (e, &o) in err.iter_mut().zip(&others) {
            if *e > 0.0 {
                v[o] += inc[o];
                *e -= 2.0 * total;
            }
            *e += 2.0 * s[o];
        }
        v[drive] += inc[drive];
    }
    out.push(v);
    Ok(out)
}

/// misc3d's default `delta`: a tenth of the smallest extent of the segments, per axis. Segments
/// with no extent along an axis are left out of that axis' minimum (misc3d would divide by
/// zero); an axis along which no segment extends gets 1 (it never steps).
pub fn default_delta(starts: &[Vec3], ends: &[Vec3]) -> [f64; 3] {
    std::array::from_fn(|a| {
        let m = starts
            .iter()
            .zip(ends)
            .map(|(s, e)| (e[a] - s[a]).abs())
            .filter(|&d| d > 0.0)
            .fold(f64::INFINITY, f64::min);
        if m.is_finite() {
            m / 10.0
        } else {
            1.0
        }
    })
}

/// The Bresenham points of every segment `starts[k] → ends[k]`, in segment order.
///
/// # Errors
/// `Error::Shape` when `starts` and `ends` differ in length; `Error::Value` for non-finite
/// points, a bad `delta`, or too many points.
pub fn line_points(starts: &[Vec3], ends: &[Vec3], delta: Option<[f64; 3]>) -> Result<Vec<Vec3>> {
    if starts.len() != ends.len() {
        return Err(Error::shape(
            "x, y, z",
            format!("{} segment starts but {} ends", starts.len(), ends.len()),
        ));
    }
    check_points("x, y, z", starts)?;
    check_points("x, y, z", ends)?;
    let delta = delta.unwrap_or_else(|| default_delta(starts, ends));
    let mut pts = Vec::new();
    for (s, e) in starts.iter().zip(ends) {
        pts.extend(bresenham(*s, *e, delta)?);
        if pts.len() > MAX_POINTS {
            return Err(Error::value(
                "delta",
                format!("too small: more than {MAX_POINTS} points along the segments"),
            ));
        }
    }
    Ok(pts)
}

/// Tetrahedra along line segments (misc3d's `linesTetrahedra`): the Bresenham points of all
/// segments, then [`points_tetrahedra`] with `size = lwd`.
///
/// # Errors
/// As [`line_points`] and [`points_tetrahedra`], and for an `lwd` that is not finite and
/// positive.
pub fn lines_tetrahedra(
    starts: &[Vec3],
    ends: &[Vec3],
    delta: Option<[f64; 3]>,
    lwd: [f64; 3],
) -> Result<(Vec<Vec3>, Vec<[u32; 3]>)> {
    check_positive("lwd", lwd)?;
    let pts = line_points(starts, ends, delta)?;
    Ok(tetrahedra(&pts, tetra_scale(&pts, lwd)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::{area, edge_census, signed_volume};

    #[test]
    fn unit_tetrahedron_is_regular_and_centred() {
        let t = unit_tetrahedron();
        for i in 0..4 {
            for j in i + 1..4 {
                let d: f64 = (0..3).map(|a| (t[i][a] - t[j][a]).powi(2)).sum();
                assert!((d.sqrt() - 1.0).abs() < 1e-14, "edge {i}{j}: {}", d.sqrt());
            }
        }
        for a in 0..3 {
            let c: f64 = t.iter().map(|p| p[a]).sum();
            assert!(c.abs() < 1e-15);
        }
    }

    #[test]
    fn one_point_tetrahedron_is_closed_outward_and_sized() {
        let (v, f) = points_tetrahedra(&[[1.0, 2.0, 3.0]], [2.0; 3]).unwrap();
        assert_eq!((v.len(), f.len()), (4, 4));
        let c = edge_census(&f);
        assert!(c.is_closed_manifold());
        // Regular tetrahedron of edge 2: volume a³/(6√2), area √3 a².
        let vol = signed_volume(&v, &f);
        assert!((vol - 8.0 / (6.0 * 2f64.sqrt())).abs() < 1e-12, "{vol}");
        assert!((area(&v, &f) - 3f64.sqrt() * 4.0).abs() < 1e-12);
    }

    #[test]
    fn scale_uses_the_data_range() {
        let pts = [[0.0, 0.0, 0.0], [10.0, 20.0, 40.0]];
        assert_eq!(tetra_scale(&pts, [0.1; 3]), [1.0, 2.0, 4.0]);
        // A flat axis borrows the widest range.
        let flat = [[0.0, 0.0, 5.0], [10.0, 20.0, 5.0]];
        assert_eq!(tetra_scale(&flat, [0.1; 3]), [1.0, 2.0, 2.0]);
        assert_eq!(tetra_scale(&[[1.0; 3], [1.0; 3]], [0.5; 3]), [0.5; 3]);
    }

    #[test]
    fn bad_size_and_points_are_errors() {
        assert!(points_tetrahedra(&[[0.0; 3]], [0.0, 1.0, 1.0]).is_err());
        assert!(points_tetrahedra(&[[f64::NAN, 0.0, 0.0]], [1.0; 3]).is_err());
        assert!(bresenham([0.0; 3], [1.0; 3], [0.0; 3]).is_err());
        assert!(bresenham([0.0; 3], [1e9; 3], [1e-3; 3]).is_err());
    }

    #[test]
    fn bresenham_along_an_axis_is_evenly_spaced() {
        let p = bresenham([0.0; 3], [1.0, 0.0, 0.0], [0.1; 3]).unwrap();
        assert_eq!(p.len(), 11);
        for (i, q) in p.iter().enumerate() {
            assert!((q[0] - 0.1 * i as f64).abs() < 1e-12);
            assert_eq!((q[1], q[2]), (0.0, 0.0));
        }
    }

    #[test]
    fn bresenham_diagonal_hits_both_ends() {
        // 10 x-steps, 5 y-steps, 0 z-steps: y moves every other step.
        let p = bresenham([0.0; 3], [10.0, -5.0, 0.0], [1.0; 3]).unwrap();
        assert_eq!(p.len(), 11);
        let last = p[10];
        assert!((last[0] - 10.0).abs() < 1e-12 && (last[1] + 5.0).abs() < 1e-12);
        for w in p.windows(2) {
            assert!((w[1][0] - w[0][0] - 1.0).abs() < 1e-12);
            let dy = w[1][1] - w[0][1];
            assert!(dy == 0.0 || (dy + 1.0).abs() < 1e-12);
        }
        // Every point stays within one step of the true line y = -x / 2.
        for q in &p {
            assert!((q[1] + q[0] / 2.0).abs() <= 1.0);
        }
    }

    #[test]
    fn per_axis_delta_follows_the_segment() {
        let p = bresenham([0.0; 3], [10.0, 2.0, 5.0], [1.0, 0.2, 0.5]).unwrap();
        assert_eq!(p.len(), 11);
        let last = p[10];
        assert!((last[0] - 10.0).abs() < 1e-9);
        assert!((last[1] - 2.0).abs() < 1e-9);
        assert!((last[2] - 5.0).abs() < 1e-9);
    }

    #[test]
    fn default_delta_is_a_tenth_of_the_smallest_extent() {
        let s = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]];
        let e = [[2.0, 4.0, 0.0], [-1.0, 8.0, 0.0]];
        assert_eq!(default_delta(&s, &e), [0.1, 0.4, 1.0]);
    }

    #[test]
    fn lines_tetrahedra_counts() {
        let (v, f) = lines_tetrahedra(&[[0.0; 3]], &[[1.0, 1.0, 1.0]], None, [0.01; 3]).unwrap();
        // delta = 0.1 on every axis: 11 points.
        assert_eq!((v.len(), f.len()), (44, 44));
        assert!(lines_tetrahedra(&[[0.0; 3]], &[], None, [0.01; 3]).is_err());
    }
}
