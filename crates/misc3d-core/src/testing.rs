//! Test fixtures shared by the core's unit tests: one definition of each test mesh and field.

use crate::lighting::Material;
use crate::mesh::Vec3;
use crate::raster::scene::{MeshInput, Verts};

/// The unit cube, outward-facing.
pub(crate) fn cube_mesh() -> (Vec<Vec3>, Vec<[u32; 3]>) {
    // The square (0, 0), (1, 0), (1, 1), (0, 1) at z = 0, then at z = 1.
    let square = [[0., 0.], [1., 0.], [1., 1.], [0., 1.]];
    let v: Vec<Vec3> = [0., 1.]
        .into_iter()
        .flat_map(|z| square.map(|[x, y]| [x, y, z]))
        .collect();
    // The six sides as quads, counter-clockwise seen from outside, each split along the
    // diagonal from its first corner.
    let quads = [
        [0, 3, 2, 1],
        [4, 5, 6, 7],
        [0, 1, 5, 4],
        [1, 2, 6, 5],
        [2, 3, 7, 6],
        [3, 0, 4, 7],
    ];
    let f = quads
        .into_iter()
        .flat_map(|[a, b, c, d]| [[a, b, c], [a, c, d]])
        .collect();
    (v, f)
}

/// A UV sphere of radius `r` about `c`: its seam and poles repeat vertices (welded by
/// position), its triangles face outwards.
pub(crate) fn uv_sphere(c: [f32; 3], r: f32, n: usize) -> (Vec<[f32; 3]>, Vec<[u32; 3]>) {
    let mut v = vec![];
    for i in 0..=n {
        let th = std::f32::consts::PI * i as f32 / n as f32;
        for j in 0..=n {
            let ph = 2.0 * std::f32::consts::PI * (j % n) as f32 / n as f32;
            v.push([
                c[0] + r * th.sin() * ph.cos(),
                c[1] + r * th.sin() * ph.sin(),
                c[2] + r * th.cos(),
            ]);
        }
    }
    let id = |i: usize, j: usize| (i * (n + 1) + j) as u32;
    let mut f = vec![];
    for i in 0..n {
        for j in 0..n {
            f.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            f.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    (v, f)
}

/// An `n x n x n` volume in C order (`k` fastest) with values `f(i, j, k)`, for
/// [`crate::volume::Strided::c_order`].
pub(crate) fn grid_volume(n: usize, f: impl Fn(usize, usize, usize) -> f64) -> Vec<f64> {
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

/// An opaque red flat mesh of `v` and `f`.
pub(crate) fn red_mesh<'a>(v: &'a [[f64; 3]], f: &'a [[u32; 3]]) -> MeshInput<'a> {
    MeshInput {
        vertices: Verts::F64(v),
        faces: f,
        color: &[[1.0, 0.0, 0.0, 1.0]],
        color2: None,
        alpha: &[1.0],
        fill: true,
        col_mesh: None,
        smooth: 0,
        material: Material::DEFAULT,
    }
}
