//! Triangle meshes over rectangular grids: misc3d's `surfaceTriangles` and `parametric3d`.
//!
//! Grid point `(i, j)` of an `nx × ny` grid is vertex `i + nx * j` (R's `expand.grid` order,
//! `i` fastest). Cell `(i, j)` with corners A = (i, j), B = (i+1, j), C = (i+1, j+1),
//! D = (i, j+1) gives triangles (A, B, C) and (A, C, D) when `i + j` is even, otherwise
//! (A, B, D) and (B, C, D); all first triangles come first, then all second ones, exactly as
//! misc3d orders them.

use crate::error::{Error, Result};
use crate::mesh::{submesh, Vec3};

/// The faces of an `nx × ny` grid in misc3d's order (`2 (nx-1)(ny-1)` triangles).
pub fn grid_faces(nx: usize, ny: usize) -> Vec<[u32; 3]> {
    if nx < 2 || ny < 2 {
        return Vec::new();
    }
    let cells = (nx - 1) * (ny - 1);
    let mut first = Vec::with_capacity(2 * cells);
    let mut second = Vec::with_capacity(cells);
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            let id = |a: usize, b: usize| (a + nx * b) as u32;
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            if (i + j).is_multiple_of(2) {
                first.push([a, b, c]);
                second.push([a, c, d]);
            } else {
                first.push([a, b, d]);
                second.push([b, c, d]);
            }
        }
    }
    first.extend(second);
    first
}

/// A grid mesh from `nx * ny` points (`i` fastest). Triangles touching a point with a
/// non-finite coordinate are dropped (as misc3d drops NA triangles) and so are the unused
/// points. Returns the vertices, faces and the number of dropped triangles.
///
/// # Errors
/// `Error::Shape` when the points are not `nx * ny`.
pub fn grid_mesh(
    points: &[Vec3],
    nx: usize,
    ny: usize,
) -> Result<(Vec<Vec3>, Vec<[u32; 3]>, usize)> {
    if points.len() != nx * ny {
        return Err(Error::shape(
            "points",
            format!(
                "expected {nx} x {ny} = {} points, got {}",
                nx * ny,
                points.len()
            ),
        ));
    }
    let faces = grid_faces(nx, ny);
    let bad: Vec<bool> = points
        .iter()
        .map(|p| !p.iter().all(|c| c.is_finite()))
        .collect();
    if !bad.iter().any(|&b| b) {
        return Ok((points.to_vec(), faces, 0));
    }
    let keep: Vec<bool> = faces
        .iter()
        .map(|f| f.iter().all(|&k| !bad[k as usize]))
        .collect();
    let dropped = keep.iter().filter(|&&k| !k).count();
    let (v, f, _) = submesh(points, &faces, |i| keep[i]);
    Ok((v, f, dropped))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::{area, edge_census};

    #[test]
    fn order_matches_misc3d() {
        let f = grid_faces(3, 2);
        // cell (0,0) even, cell (1,0) odd; first triangles, then second ones.
        assert_eq!(f, vec![[0, 1, 4], [1, 2, 4], [0, 4, 3], [2, 5, 4]]);
    }

    #[test]
    fn flat_grid_area_and_topology() {
        let (nx, ny) = (11, 7);
        let pts: Vec<Vec3> = (0..ny)
            .flat_map(|j| (0..nx).map(move |i| [i as f64 / 10.0, j as f64 / 6.0, 0.0]))
            .collect();
        let (v, f, dropped) = grid_mesh(&pts, nx, ny).unwrap();
        assert_eq!(dropped, 0);
        assert_eq!(f.len(), 2 * 10 * 6);
        assert!((area(&v, &f) - 1.0).abs() < 1e-12);
        let c = edge_census(&f);
        assert_eq!(
            (c.boundary, c.inconsistent, c.euler()),
            (2 * (10 + 6), 0, 1)
        );
    }

    #[test]
    fn nan_points_drop_their_triangles() {
        let mut pts: Vec<Vec3> = (0..9)
            .map(|k| [f64::from(k % 3), f64::from(k / 3), 0.0])
            .collect();
        pts[4][2] = f64::NAN; // the centre point touches all 8 triangles
        let (v, f, dropped) = grid_mesh(&pts, 3, 3).unwrap();
        assert_eq!((v.len(), f.len(), dropped), (0, 0, 8));
        pts[4][2] = 0.0;
        pts[0][2] = f64::NAN;
        let (v, f, dropped) = grid_mesh(&pts, 3, 3).unwrap();
        assert_eq!((v.len(), f.len(), dropped), (8, 6, 2));
        assert!(grid_mesh(&pts, 2, 3).is_err());
    }
}
