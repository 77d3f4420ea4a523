//! The one place the viewer calls the isosurface code.
//!
//! PLACEHOLDER until helper "mc33"'s `misc3d_core::isosurface` lands on main: a blocky surface
//! made of the faces between cells of voxels above and below `level` (not marching cubes; only
//! here so the level slider and the viewer's pipeline can be exercised). Switch the body of
//! [`isosurface`] to the core's MC33 once it is merged.

use crate::npy::Volume;
use crate::scene::Mesh;

/// Vertex and triangle count of the last call (for the UI).
pub type Counts = (usize, usize);

/// The isosurface of frame `t` of `vol` at `level`, on the grid `x = 1..nx` (R's default), as a
/// mesh of colour `color`.
pub fn isosurface(vol: &Volume, t: usize, level: f32, color: [f32; 4]) -> Mesh {
    let [nx, ny, nz] = vol.dims;
    let v = vol.frame(t);
    let at = |x: usize, y: usize, z: usize| v[(x * ny + y) * nz + z];
    let inside = |x: i64, y: i64, z: i64| {
        x >= 0
            && y >= 0
            && z >= 0
            && (x as usize) < nx
            && (y as usize) < ny
            && (z as usize) < nz
            && at(x as usize, y as usize, z as usize) > level
    };
    let mut vertices: Vec<[f32; 3]> = Vec::new();
    let mut faces: Vec<[u32; 3]> = Vec::new();
    // a voxel centred on each grid point, of size 1; faces towards outside neighbours
    let dirs: [([i64; 3], [[f32; 3]; 4]); 6] = [
        (
            [1, 0, 0],
            [
                [0.5, -0.5, -0.5],
                [0.5, 0.5, -0.5],
                [0.5, 0.5, 0.5],
                [0.5, -0.5, 0.5],
            ],
        ),
        (
            [-1, 0, 0],
            [
                [-0.5, -0.5, -0.5],
                [-0.5, -0.5, 0.5],
                [-0.5, 0.5, 0.5],
                [-0.5, 0.5, -0.5],
            ],
        ),
        (
            [0, 1, 0],
            [
                [-0.5, 0.5, -0.5],
                [-0.5, 0.5, 0.5],
                [0.5, 0.5, 0.5],
                [0.5, 0.5, -0.5],
            ],
        ),
        (
            [0, -1, 0],
            [
                [-0.5, -0.5, -0.5],
                [0.5, -0.5, -0.5],
                [0.5, -0.5, 0.5],
                [-0.5, -0.5, 0.5],
            ],
        ),
        (
            [0, 0, 1],
            [
                [-0.5, -0.5, 0.5],
                [0.5, -0.5, 0.5],
                [0.5, 0.5, 0.5],
                [-0.5, 0.5, 0.5],
            ],
        ),
        (
            [0, 0, -1],
            [
                [-0.5, -0.5, -0.5],
                [-0.5, 0.5, -0.5],
                [0.5, 0.5, -0.5],
                [0.5, -0.5, -0.5],
            ],
        ),
    ];
    for x in 0..nx as i64 {
        for y in 0..ny as i64 {
            for z in 0..nz as i64 {
                if !inside(x, y, z) {
                    continue;
                }
                for (d, quad) in &dirs {
                    if inside(x + d[0], y + d[1], z + d[2]) {
                        continue;
                    }
                    let b = vertices.len() as u32;
                    for q in quad {
                        vertices.push([
                            (x as f32 + 1.0 + q[0]).clamp(1.0, nx as f32),
                            (y as f32 + 1.0 + q[1]).clamp(1.0, ny as f32),
                            (z as f32 + 1.0 + q[2]).clamp(1.0, nz as f32),
                        ]);
                    }
                    faces.push([b, b + 1, b + 2]);
                    faces.push([b, b + 2, b + 3]);
                }
            }
        }
    }
    Mesh::new(vertices, faces, color)
}
