//! The one place the viewer calls the isosurface code: misc3d-core's marching cubes 33
//! ([`misc3d_core::contour`]), on R's default grid `x = 1..nx`.

use crate::npy::Volume;
use crate::scene::Mesh;

/// The isosurface of frame `t` of `vol` at `level`, as a mesh of colour `color` with the
/// field-gradient normals (smooth shading). An empty mesh where the level is outside the data.
pub fn isosurface(vol: &Volume, t: usize, level: f32, color: [f32; 4]) -> Mesh {
    let [nx, ny, nz] = vol.dims;
    let grids: [Vec<f64>; 3] = vol.dims.map(|n| (1..=n).map(|i| i as f64).collect());
    let view = ndarray::ArrayView3::from_shape((nx, ny, nz), vol.frame(t));
    let iso = view
        .ok()
        .and_then(|v| {
            misc3d_core::contour(v, f64::from(level), [&grids[0], &grids[1], &grids[2]], None).ok()
        })
        .unwrap_or_default();
    let mut m = Mesh::new(iso.vertices, iso.faces, color);
    m.normals = iso.normals;
    m.smooth = 2;
    m
}
