//! Marching cubes 33: topology on single cells and random fields, parity with misc3d.

use std::collections::HashMap;

use misc3d_core::isosurface::contour;
use misc3d_core::mesh::{self, edge_census, face_components};
use ndarray::{s, Array3, ArrayView3, ShapeBuilder};

/// A small deterministic generator (splitmix64).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn unif(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (u, v) = (self.unif().max(1e-300), self.unif());
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    }
}

fn index_grid(n: usize) -> Vec<f64> {
    (0..n).map(|i| i as f64).collect()
}

// (a view by value, as `contour` takes it)
#[allow(clippy::needless_pass_by_value)]
fn run(v: ArrayView3<'_, f64>, level: f64) -> misc3d_core::IsoMesh {
    let sh = v.shape();
    let (gx, gy, gz) = (index_grid(sh[0]), index_grid(sh[1]), index_grid(sh[2]));
    contour(v, level, [&gx, &gy, &gz], None).unwrap()
}

fn verts64(m: &misc3d_core::IsoMesh) -> Vec<[f64; 3]> {
    m.vertices.iter().map(|v| v.map(f64::from)).collect()
}

/// Boundary edges (one triangle) that do not lie in a wall of the `dims` index box.
fn inner_boundary(m: &misc3d_core::IsoMesh, dims: [usize; 3]) -> usize {
    let mut uses: HashMap<(u32, u32), u32> = HashMap::new();
    for f in &m.faces {
        if f[0] == f[1] || f[1] == f[2] || f[0] == f[2] {
            continue;
        }
        for k in 0..3 {
            let (a, b) = (f[k], f[(k + 1) % 3]);
            *uses.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    let on_wall = |a: u32, b: u32| {
        let (p, q) = (m.vertices[a as usize], m.vertices[b as usize]);
        (0..3).any(|ax| {
            let hi = (dims[ax] - 1) as f32;
            (p[ax] == 0.0 && q[ax] == 0.0) || (p[ax] == hi && q[ax] == hi)
        })
    };
    uses.iter()
        .filter(|(&(a, b), &n)| n == 1 && !on_wall(a, b))
        .count()
}

/// The guarantees of API.md for a mesh of a field on an index grid.
fn assert_sound(m: &misc3d_core::IsoMesh, dims: [usize; 3], exact_ties: bool, what: &str) {
    assert_clean(m, what);
    assert_eq!(
        inner_boundary(m, dims),
        0,
        "{what}: boundary edges inside the grid"
    );
    assert_eq!(m.vertices.len(), m.normals.len());
    for n in &m.normals {
        let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        assert!((l - 1.0).abs() < 1e-4, "{what}: normal {n:?} not unit");
    }
    if !exact_ties {
        let v = verts64(m);
        for f in &m.faces {
            let a = mesh::area(&v, &[*f]);
            assert!(a > 0.0, "{what}: zero-area triangle {f:?} without ties");
        }
    }
}

/// What holds for any mesh, NaNs and masks included: no non-manifold, inconsistently wound or
/// duplicate edges, every vertex used by a triangle, finite coordinates.
fn assert_clean(m: &misc3d_core::IsoMesh, what: &str) {
    let c = edge_census(&m.faces);
    assert_eq!(
        (c.nonmanifold, c.inconsistent, c.duplicate_faces),
        (0, 0, 0),
        "{what}: {c:?}"
    );
    let mut used = vec![false; m.vertices.len()];
    m.faces
        .iter()
        .flatten()
        .for_each(|&k| used[k as usize] = true);
    assert!(used.iter().all(|&u| u), "{what}: unused vertices");
    assert!(
        m.vertices.iter().flatten().all(|c| c.is_finite()),
        "{what}: non-finite vertex"
    );
}

// ---------------------------------------------------------------------------------------------
// Single cells: the 33 configurations of MC33, checked against a brute-force count.

/// Trilinear interpolant of corner values `r` (corner `x + 2y + 4z`).
fn tri(r: &[f64; 8], x: f64, y: f64, z: f64) -> f64 {
    let l = |a: f64, b: f64, t: f64| a + t * (b - a);
    let c00 = l(r[0], r[1], x);
    let c10 = l(r[2], r[3], x);
    let c01 = l(r[4], r[5], x);
    let c11 = l(r[6], r[7], x);
    l(l(c00, c10, y), l(c01, c11, y), z)
}

/// Components of `{f > 0}` plus components of `{f <= 0}` in the cell, by flood fill on an
/// `n³` sample grid (corners included).
fn brute_regions(r: &[f64; 8], n: usize) -> usize {
    let idx = |i: usize, j: usize, k: usize| (k * n + j) * n + i;
    let h = 1.0 / (n - 1) as f64;
    let pos: Vec<bool> = (0..n * n * n)
        .map(|t| {
            let (i, j, k) = (t % n, (t / n) % n, t / (n * n));
            tri(r, i as f64 * h, j as f64 * h, k as f64 * h) > 0.0
        })
        .collect();
    let mut seen = vec![false; pos.len()];
    let mut count = 0;
    for start in 0..pos.len() {
        if seen[start] {
            continue;
        }
        count += 1;
        let mut stack = vec![start];
        seen[start] = true;
        while let Some(t) = stack.pop() {
            let (i, j, k) = (t % n, (t / n) % n, t / (n * n));
            let mut nb = vec![];
            if i > 0 {
                nb.push(idx(i - 1, j, k));
            }
            if i + 1 < n {
                nb.push(idx(i + 1, j, k));
            }
            if j > 0 {
                nb.push(idx(i, j - 1, k));
            }
            if j + 1 < n {
                nb.push(idx(i, j + 1, k));
            }
            if k > 0 {
                nb.push(idx(i, j, k - 1));
            }
            if k + 1 < n {
                nb.push(idx(i, j, k + 1));
            }
            for u in nb {
                if !seen[u] && pos[u] == pos[t] {
                    seen[u] = true;
                    stack.push(u);
                }
            }
        }
    }
    count
}

fn cell_array(r: &[f64; 8]) -> Array3<f64> {
    Array3::from_shape_fn((2, 2, 2), |(i, j, k)| r[i + 2 * j + 4 * k])
}

/// Boundary loops of a mesh (chains of one-triangle edges).
fn boundary_loops(m: &misc3d_core::IsoMesh) -> usize {
    let mut uses: HashMap<(u32, u32), u32> = HashMap::new();
    for f in &m.faces {
        for k in 0..3 {
            let (a, b) = (f[k], f[(k + 1) % 3]);
            *uses.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    let bnd: Vec<[u32; 3]> = uses
        .iter()
        .filter(|(_, &n)| n == 1)
        .map(|(&(a, b), _)| [a, b, b])
        .collect();
    face_components(&bnd, m.vertices.len()).1
}

/// (components, boundary loops, Euler characteristic, joined faces) of a single cell.
fn cell_signature(r: &[f64; 8]) -> (usize, usize, i64) {
    let m = run(cell_array(r).view(), 0.0);
    let c = edge_census(&m.faces);
    assert_eq!(c.nonmanifold, 0);
    assert_eq!(c.inconsistent, 0);
    let comps = face_components(&m.faces, m.vertices.len()).1;
    (comps, boundary_loops(&m), c.euler())
}

fn joined_faces(r: &[f64; 8]) -> usize {
    let faces = [
        [0, 2, 6, 4],
        [1, 3, 7, 5],
        [0, 1, 5, 4],
        [2, 3, 7, 6],
        [0, 1, 3, 2],
        [4, 5, 7, 6],
    ];
    faces
        .iter()
        .filter(|q| {
            let v = q.map(|c| r[c]);
            let amb = (v[0] > 0.0) == (v[2] > 0.0)
                && (v[1] > 0.0) == (v[3] > 0.0)
                && (v[0] > 0.0) != (v[1] > 0.0);
            let (p, n) = if v[0] > 0.0 {
                ((0, 2), (1, 3))
            } else {
                ((1, 3), (0, 2))
            };
            amb && v[p.0] * v[p.1] > v[n.0] * v[n.1]
        })
        .count()
}

#[test]
fn mc33_configurations_on_single_cells() {
    // (base case, positive corners, expected (joined faces, components, loops) subcases).
    // Loops bound discs (Euler 1) or tubes (Euler 0, two loops): chi = 2 C - L.
    // (joined faces, components, loops)
    type Subcase = (usize, usize, usize);
    let cases: &[(&str, &[usize], &[Subcase])] = &[
        ("1", &[0], &[(0, 1, 1)]),
        ("2", &[0, 1], &[(0, 1, 1)]),
        ("3 (3.1, 3.2)", &[0, 3], &[(0, 2, 2), (1, 1, 1)]),
        ("4 (4.1.1, 4.1.2)", &[0, 7], &[(0, 2, 2), (0, 1, 2)]),
        ("5", &[0, 1, 2], &[(0, 1, 1)]),
        (
            "6 (6.1.1, 6.1.2, 6.2)",
            &[0, 1, 7],
            &[(0, 2, 2), (0, 1, 2), (1, 1, 1)],
        ),
        (
            "7 (7.1, 7.2, 7.3, 7.4.1, 7.4.2)",
            &[1, 2, 4],
            &[(0, 3, 3), (1, 2, 2), (2, 1, 1), (3, 2, 2), (3, 1, 2)],
        ),
        ("8", &[0, 1, 2, 3], &[(0, 1, 1)]),
        ("9", &[0, 1, 2, 4], &[(0, 1, 1)]),
        (
            "10 (10.1.1, 10.1.2, 10.2)",
            &[0, 4, 3, 7],
            &[(0, 2, 2), (0, 1, 2), (1, 1, 1)],
        ),
        ("11", &[0, 1, 3, 5], &[(0, 1, 1)]),
        (
            "12 (12.1.1, 12.1.2, 12.2/12.3)",
            &[0, 4, 5, 3],
            &[(0, 2, 2), (0, 1, 2), (1, 1, 1)],
        ),
        (
            "13 (13.1, 13.2, 13.3, 13.4, 13.5.1, 13.5.2)",
            &[0, 3, 5, 6],
            // 13.4: three joined faces around a corner or in a path (one 12-point loop);
            // 13.5: three joined faces in a triangle (three loops), 13.5.2 with a tube.
            &[
                (0, 4, 4),
                (1, 3, 3),
                (2, 2, 2),
                (3, 1, 1),
                (3, 3, 3),
                (3, 2, 3),
            ],
        ),
        ("14", &[0, 4, 5, 7], &[(0, 1, 1)]),
    ];
    let mut rng = Rng(33);
    let mut total = 0;
    let mut unresolved = vec![];
    for (name, posc, expected) in cases {
        let mut found: HashMap<(usize, usize, usize), usize> = HashMap::new();
        for trial in 0..1000usize {
            // Magnitudes spread over two decades so that tunnels and joined faces occur.
            let spread = if trial.is_multiple_of(2) { 1.0 } else { 1.8 };
            let r: [f64; 8] = std::array::from_fn(|c| {
                let mag = (spread * rng.normal()).exp();
                if posc.contains(&c) {
                    mag
                } else {
                    -mag
                }
            });
            let (comps, loops, chi) = cell_signature(&r);
            assert_eq!(
                chi,
                2 * comps as i64 - loops as i64,
                "{name}: {r:?} has a piece that is neither a disc nor a tube"
            );
            // Brute force on a 25³ sample grid, then 81³ where they disagree: the sampler can
            // miss a connection thinner than its spacing (near-degenerate saddles).
            if brute_regions(&r, 25) - 1 != comps && brute_regions(&r, 81) - 1 != comps {
                unresolved.push(r);
            }
            *found.entry((joined_faces(&r), comps, loops)).or_default() += 1;
            total += 1;
        }
        for e in *expected {
            assert!(
                found.contains_key(e),
                "{name}: subcase {e:?} never produced; found {found:?}"
            );
        }
        // The complemented configuration gives the same pieces, reversed.
        let r: [f64; 8] = std::array::from_fn(|c| if posc.contains(&c) { 1.5 } else { -1.0 });
        let neg = r.map(|v| -v);
        let (a, b) = (cell_signature(&r), cell_signature(&neg));
        assert_eq!((a.0, a.1), (b.0, b.1), "{name}: complement");
    }
    assert!(total > 13_000);
    // A disagreement that survives 81³ sampling is a feature thinner than 1/80 of the cell
    // (a corner value 1000 times smaller than the others, a saddle within 1e-3 of the level);
    // they stay below 0.5 % of the cells.
    assert!(
        unresolved.len() * 1000 < total,
        "{} of {total} cells disagree with brute force: {:?}",
        unresolved.len(),
        &unresolved[..unresolved.len().min(5)]
    );
    println!(
        "{} of {total} cells unresolved by sampling",
        unresolved.len()
    );
}

#[test]
fn misc3d_single_cells() {
    // misc3d-r.md, "Single cells (2x2x2, level 0)": values in R (column-major) order, which
    // is our corner order x + 2y + 4z. Expected pieces follow the trilinear interpolant.
    let cells: &[(&str, [f64; 8], usize, usize)] = &[
        (
            "checkerboard_exact",
            [1., -1., -1., 1., -1., 1., 1., -1.],
            4,
            4,
        ),
        (
            "checkerboard_pos_small",
            [0.5, -1., -1., 0.5, -1., 0.5, 0.5, -1.],
            4,
            4,
        ),
        // All six faces join the positive corners: four discs around the negative corners.
        (
            "checkerboard_pos_large",
            [1., -0.5, -0.5, 1., -0.5, 1., 1., -0.5],
            4,
            4,
        ),
        (
            "case4_diag_separated",
            [1., -1., -1., -1., -1., -1., -1., 1.],
            2,
            2,
        ),
        (
            "case4_diag_tube",
            [10., -1., -1., -1., -1., -1., -1., 10.],
            1,
            2,
        ),
        // Exact face tie: the saddle at the level joins the corners below it.
        (
            "case3_face_exact",
            [1., -1., -1., 1., -1., -1., -1., -1.],
            2,
            2,
        ),
        (
            "case3_face_connected",
            [1., -0.5, -0.5, 1., -1., -1., -1., -1.],
            1,
            1,
        ),
        (
            "case3_face_separated",
            [0.5, -1., -1., 0.5, -1., -1., -1., -1.],
            2,
            2,
        ),
    ];
    for (name, r, comps, loops) in cells {
        let (c, l, _) = cell_signature(r);
        assert_eq!((c, l), (*comps, *loops), "{name}");
        // Triangle counts of misc3d where its tables are right (fans: k points, k - 2).
        let m = run(cell_array(r).view(), 0.0);
        if *name == "case4_diag_tube" {
            assert_eq!(m.faces.len(), 6);
        }
        if *name == "checkerboard_pos_small" {
            assert_eq!(m.faces.len(), 4);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Random fields.

fn random_field(rng: &mut Rng, n: [usize; 3], ints: bool) -> Array3<f64> {
    Array3::from_shape_fn((n[0], n[1], n[2]), |_| {
        if ints {
            (rng.next() % 5) as f64 - 2.0
        } else {
            rng.normal()
        }
    })
}

#[test]
fn random_fields_are_manifold() {
    let mut rng = Rng(7);
    let sizes = [
        [2, 2, 2],
        [3, 2, 2],
        [3, 3, 3],
        [4, 5, 3],
        [6, 6, 6],
        [9, 7, 8],
    ];
    let mut cases = 0;
    for round in 0..300 {
        for &n in &sizes {
            let ints = round % 3 == 0;
            let v = random_field(&mut rng, n, ints);
            for level in [0.0, 0.5, -1.0] {
                let m = run(v.view(), level);
                let what = format!("round {round} size {n:?} level {level} ints {ints}");
                assert_sound(&m, n, ints, &what);
                cases += 1;
            }
        }
    }
    assert!(cases >= 5000);
}

#[test]
fn rows_that_end_at_or_past_a_word_are_manifold() {
    // The edges of a plane are marked 64 to a word: rows of 63, 64, 65, 127, 128 and 129
    // points (the last x edge at a word's end, or the last point alone in a word), random
    // signs everywhere, so the last points are above the level in about half the rows.
    // Integers (ties at level 0), and values at least 0.25 from the level: nearer ones may
    // put a vertex within an f32 step of a grid point at x ~ 128 (a zero-area triangle).
    let mut rng = Rng(11);
    for ni in [63, 64, 65, 127, 128, 129] {
        // (C order: the rows run along the last axis)
        let n = [3, 4, ni];
        for round in 0..20 {
            let ints = round % 2 == 0;
            let mut v = random_field(&mut rng, n, ints);
            if !ints {
                v.mapv_inplace(|x| x.signum() * (0.25 + x.abs()));
            }
            for level in [0.0, 0.5] {
                if !ints && level != 0.0 {
                    continue;
                }
                let m = run(v.view(), level);
                let what = format!("round {round} size {n:?} level {level}");
                assert_sound(&m, n, ints, &what);
                assert!(m.faces.len() > 100, "{what}: {} faces", m.faces.len());
            }
        }
    }
}

#[test]
fn scratch_kept_from_other_fields_does_not_change_the_mesh() {
    // The kernel keeps its per-worker scratch between calls on planes of the same size; what
    // an earlier field (other signs, NaNs, more vertices) left there must not show.
    let mut rng = Rng(5);
    let n = [70, 33, 40];
    let a = random_field(&mut rng, n, false);
    let mut b = random_field(&mut rng, n, true);
    for _ in 0..50 {
        let p = n.map(|m| (rng.unif() * m as f64) as usize);
        b[p] = f64::NAN;
    }
    let first = run(a.view(), 0.2);
    for level in [0.0, 0.5, -1.0] {
        let other = run(b.view(), level);
        assert!(other.faces.len() > 1000);
        assert!(
            run(a.view(), 0.2) == first,
            "after the other field at {level}"
        );
    }
}

#[test]
fn crack_reproducers_of_misc3d_are_closed() {
    // misc3d-r.md: 3x2x2 grids (R array order) on which misc3d cracks at level 0.
    let grids = [
        [
            0.203, -2.309, -0.057, 0.063, 0.71, -0.592, 0.299, 0.643, 2.113, 0.918, -1.573, 0.993,
        ],
        [
            -1.254, -0.381, 0.209, -0.125, 2.186, 0.082, 2.112, 1.034, -0.198, -1.039, -0.134,
            -0.582,
        ],
    ];
    for g in grids {
        let v = Array3::from_shape_fn((3, 2, 2), |(i, j, k)| g[i + 3 * j + 6 * k]);
        let m = run(v.view(), 0.0);
        assert!(!m.faces.is_empty());
        assert_sound(&m, [3, 2, 2], false, "crack reproducer");
    }
}

fn signature(m: &misc3d_core::IsoMesh) -> (usize, usize, i64, usize, usize) {
    let c = edge_census(&m.faces);
    let comps = face_components(&m.faces, m.vertices.len()).1;
    (
        m.faces.len(),
        m.vertices.len(),
        c.euler(),
        c.boundary,
        comps,
    )
}

#[test]
fn rotations_transposes_and_mirrors_keep_topology() {
    let mut rng = Rng(11);
    for round in 0..60 {
        let n = [5 + round % 3, 6, 4 + round % 4];
        let v = random_field(&mut rng, n, false);
        let base = signature(&run(v.view(), 0.1));
        let views: Vec<(&str, ArrayView3<'_, f64>)> = vec![
            ("transpose xyz->zyx", v.view().reversed_axes()),
            ("permute yzx", v.view().permuted_axes([1, 2, 0])),
            ("mirror x", v.slice(s![..;-1, .., ..])),
            ("mirror z", v.slice(s![.., .., ..;-1])),
            (
                "rotate 90 about z",
                v.slice(s![..;-1, .., ..]).permuted_axes([1, 0, 2]),
            ),
        ];
        for (name, w) in views {
            let m = run(w, 0.1);
            assert_eq!(signature(&m), base, "round {round}: {name}");
        }
        // The same data in Fortran order.
        let mut f = Array3::<f64>::zeros((n[0], n[1], n[2]).f());
        f.assign(&v);
        let mf = run(f.view(), 0.1);
        assert_eq!(signature(&mf), base, "round {round}: Fortran order");
        let (a, b) = (
            mesh::area(&verts64(&run(v.view(), 0.1)), &run(v.view(), 0.1).faces),
            mesh::area(&verts64(&mf), &mf.faces),
        );
        // Fans may start at another point of a rotated loop: areas agree closely, not exactly.
        assert!((a - b).abs() < 0.02 * a.max(1.0), "{a} vs {b}");
    }
}

// ---------------------------------------------------------------------------------------------
// Smooth data: parity with misc3d 0.9-1 (misc3d-r.md).

fn seq(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| a + (b - a) * i as f64 / (n - 1) as f64)
        .collect()
}

fn ball(n: usize) -> (Array3<f64>, Vec<f64>) {
    let x = seq(-2.0, 2.0, n);
    let v = Array3::from_shape_fn((n, n, n), |(i, j, k)| {
        x[i] * x[i] + x[j] * x[j] + x[k] * x[k]
    });
    (v, x)
}

#[test]
fn ball_matches_misc3d() {
    // (len, triangles, unique vertices, area, |volume|) from misc3d-r.json. Vertices are the
    // same edge points (the same interpolation); only the choice of quad diagonals differs
    // from misc3d's tables, which moves area and volume by well under 0.05 %.
    for (n, ntri, nv, area, vol) in [
        (20, 3308, 1656, 50.032_838_460_095_5, 33.231_535_570_493_8),
        (
            64,
            37_148,
            18_576,
            50.244_357_788_905_6,
            33.484_990_013_658_6,
        ),
        (
            128,
            151_724,
            75_864,
            50.260_284_494_934_1,
            33.504_088_567_176_5,
        ),
    ] {
        let (v, x) = ball(n);
        let m = contour(v.view(), 4.0, [&x, &x, &x], None).unwrap();
        assert_eq!(m.faces.len(), ntri, "len {n}");
        assert_eq!(m.vertices.len(), nv, "len {n}");
        let vv = verts64(&m);
        let a = mesh::area(&vv, &m.faces);
        let sv = mesh::signed_volume(&vv, &m.faces);
        assert!(
            (a - area).abs() < 5e-4 * area,
            "len {n}: area {a} vs {area}"
        );
        assert!(sv < 0.0, "normals must point toward decreasing f (inwards)");
        assert!(
            (sv.abs() - vol).abs() < 5e-4 * vol,
            "len {n}: volume {sv} vs {vol}"
        );
        let c = edge_census(&m.faces);
        assert!(c.is_closed_manifold());
        assert_eq!(c.euler(), 2);
        // Gradient normals point inwards, like the faces.
        for (p, nn) in m.vertices.iter().zip(&m.normals) {
            assert!(p[0] * nn[0] + p[1] * nn[1] + p[2] * nn[2] < 0.0);
        }
    }
}

#[test]
fn corner_masked_ball_matches_misc3d() {
    let (v, x) = ball(20);
    let mask = Array3::from_shape_fn((20, 20, 20), |(i, j, k)| {
        x[i] > 0.0 || x[j] > 0.0 || x[k] > 0.0
    });
    let m = contour(v.view(), 4.0, [&x, &x, &x], Some(mask.view())).unwrap();
    assert_eq!(m.faces.len(), 2839);
    assert_eq!(m.vertices.len(), 1449);
    let vv = verts64(&m);
    let a = mesh::area(&vv, &m.faces);
    assert!((a - 42.756_117_954_346_9).abs() < 5e-4 * 42.76, "area {a}");
    let c = edge_census(&m.faces);
    assert_eq!((c.boundary, c.nonmanifold, c.inconsistent), (57, 0, 0));
    assert_eq!(c.euler(), 1);
}

fn dnorm(x: f64, m: f64, s: f64) -> f64 {
    (-0.5 * ((x - m) / s).powi(2)).exp() / (s * (2.0 * std::f64::consts::PI).sqrt())
}

#[test]
fn nmix3_levels_match_misc3d() {
    let x = seq(-2.0, 2.0, 40);
    let (m_, s_) = (0.5, 0.5);
    let f = |a: f64, b: f64, c: f64| {
        0.4 * dnorm(a, m_, s_) * dnorm(b, m_, s_) * dnorm(c, m_, s_)
            + 0.3 * dnorm(a, -m_, s_) * dnorm(b, -m_, s_) * dnorm(c, -m_, s_)
            + 0.3 * dnorm(a, m_, s_) * dnorm(b, -1.5 * m_, s_) * dnorm(c, m_, s_)
    };
    let v = Array3::from_shape_fn((40, 40, 40), |(i, j, k)| f(x[i], x[j], x[k]));
    // (level, triangles, area, |volume|, components, chi) from misc3d-r.json.
    for (level, ntri, area, vol, comps, chi) in [
        (0.05, 5552, 19.731_240_459_657_8, 6.853_745_956_380_15, 1, 2),
        (0.0875, 3632, 13.091_002_321_273, 3.319_971_166_587_85, 1, 2),
        (
            0.125,
            2004,
            7.266_009_870_394_22,
            1.240_329_564_052_85,
            2,
            4,
        ),
        (
            0.1625,
            612,
            2.115_465_618_043_16,
            0.247_883_548_003_954,
            2,
            4,
        ),
        (
            0.2,
            100,
            0.329_923_602_175_488,
            0.016_777_216_797_254_6,
            1,
            2,
        ),
    ] {
        let m = contour(v.view(), level, [&x, &x, &x], None).unwrap();
        assert_eq!(m.faces.len(), ntri, "level {level}");
        let vv = verts64(&m);
        let a = mesh::area(&vv, &m.faces);
        let sv = mesh::signed_volume(&vv, &m.faces);
        assert!(
            (a - area).abs() < 2e-3 * area,
            "level {level}: area {a} vs {area}"
        );
        assert!(sv > 0.0, "nmix3 blobs: normals outwards");
        assert!(
            (sv - vol).abs() < 2e-3 * vol,
            "level {level}: volume {sv} vs {vol}"
        );
        let c = edge_census(&m.faces);
        assert!(c.is_closed_manifold());
        assert_eq!(c.euler(), chi);
        assert_eq!(face_components(&m.faces, m.vertices.len()).1, comps);
    }
}

#[test]
fn torus_and_gyroid_topology() {
    // Torus (R = 1, r = 0.4): chi 0, one component.
    let x = seq(-1.6, 1.6, 41);
    let v = Array3::from_shape_fn((41, 41, 41), |(i, j, k)| {
        let q = (x[i] * x[i] + x[j] * x[j]).sqrt() - 1.0;
        q * q + x[k] * x[k]
    });
    let m = contour(v.view(), 0.16, [&x, &x, &x], None).unwrap();
    let c = edge_census(&m.faces);
    assert!(c.is_closed_manifold());
    assert_eq!(c.euler(), 0);
    // The benchmark gyroid at 128³ (float32 as in shared/bench/volumes.py): chi = -199.
    let n = 128;
    let g = seq(-3.0 * std::f64::consts::PI, 3.0 * std::f64::consts::PI, n);
    let v = Array3::from_shape_fn((n, n, n), |(i, j, k)| {
        let (a, b, c) = (g[i], g[j], g[k]);
        ((a.sin() * b.cos()) + (b.sin() * c.cos()) + (c.sin() * a.cos())) as f32
    });
    let gi = index_grid(n);
    let m = contour(v.view(), 0.0, [&gi, &gi, &gi], None).unwrap();
    let c = edge_census(&m.faces);
    assert_eq!((c.nonmanifold, c.inconsistent), (0, 0));
    assert_eq!(c.euler(), -199);
}

#[test]
fn dtypes_nan_and_bad_input() {
    let (v, x) = ball(12);
    let base = contour(v.view(), 4.0, [&x, &x, &x], None).unwrap();
    let v32 = v.mapv(|a| a as f32);
    let m32 = contour(v32.view(), 4.0, [&x, &x, &x], None).unwrap();
    assert_eq!(m32.faces.len(), base.faces.len());
    let vi = v.mapv(|a| (a * 10.0).round() as i32);
    let mi = contour(vi.view(), 40.5, [&x, &x, &x], None).unwrap();
    assert!(edge_census(&mi.faces).is_closed_manifold());
    let vb = v.mapv(|a| a < 4.0);
    let mb = contour(vb.view(), 0.5, [&x, &x, &x], None).unwrap();
    assert!(edge_census(&mb.faces).is_closed_manifold());
    // NaN cells are skipped; the rest stays manifold away from them.
    let mut vn = v.clone();
    vn[[6, 6, 1]] = f64::NAN;
    let mn = contour(vn.view(), 4.0, [&x, &x, &x], None).unwrap();
    assert!(mn.faces.len() < base.faces.len());
    assert_eq!(edge_census(&mn.faces).nonmanifold, 0);
    // Levels outside the range: empty.
    assert!(contour(v.view(), 100.0, [&x, &x, &x], None)
        .unwrap()
        .faces
        .is_empty());
    assert!(contour(v.view(), -1.0, [&x, &x, &x], None)
        .unwrap()
        .faces
        .is_empty());
    // Bad grids.
    let short = seq(0.0, 1.0, 11);
    let e = contour(v.view(), 4.0, [&x, &short, &x], None).unwrap_err();
    assert!(e.to_string().starts_with("y:"), "{e}");
    let mut dec = x.clone();
    dec.swap(3, 4);
    let e = contour(v.view(), 4.0, [&x, &x, &dec], None).unwrap_err();
    assert!(e.to_string().starts_with("z:"), "{e}");
    let badmask = Array3::from_elem((12, 12, 11), true);
    let e = contour(v.view(), 4.0, [&x, &x, &x], Some(badmask.view())).unwrap_err();
    assert!(e.to_string().starts_with("mask:"), "{e}");
}

#[test]
fn exact_ties_do_not_depend_on_memory_order() {
    // Small integers at a level they hit exactly: C and Fortran order walk the cells along
    // different axes; the tie rule must give the same topology.
    let mut rng = Rng(5);
    for it in 0..20_000 {
        let dims = [2 + it % 2, 2, 3];
        let v = random_field(&mut rng, dims, true);
        let mut f = Array3::<f64>::zeros((dims[0], dims[1], dims[2]).f());
        f.assign(&v);
        let (a, b) = (run(v.view(), -1.0), run(f.view(), -1.0));
        assert_sound(&a, dims, true, "ties, C order");
        assert_eq!(signature(&a), signature(&b), "{v:?}");
    }
}

#[test]
fn nan_and_masked_cells_leave_a_clean_mesh() {
    // Invalid points across slab-chunk boundaries: vertices referenced by one chunk whose
    // neighbour chunk skips the cells around them must still exist exactly once.
    let mut rng = Rng(17);
    for round in 0..200usize {
        let n = [5 + round % 4, 6, 20 + round % 7];
        let mut v = random_field(&mut rng, n, round.is_multiple_of(2));
        let mask = Array3::from_shape_fn((n[0], n[1], n[2]), |_| rng.unif() > 0.1);
        for _ in 0..3 {
            let p = [
                (rng.next() as usize) % n[0],
                (rng.next() as usize) % n[1],
                (rng.next() as usize) % n[2],
            ];
            v[p] = f64::NAN;
        }
        let (gx, gy, gz) = (index_grid(n[0]), index_grid(n[1]), index_grid(n[2]));
        let m = contour(v.view(), 0.3, [&gx, &gy, &gz], Some(mask.view())).unwrap();
        assert_clean(&m, &format!("round {round}"));
        // The same cells without the mask give a superset of triangles.
        let full = contour(v.view(), 0.3, [&gx, &gy, &gz], None).unwrap();
        assert!(full.faces.len() >= m.faces.len());
    }
}

#[test]
fn nan_and_masked_random_fields_have_no_unused_vertices() {
    // Cells with a NaN or masked-out corner are skipped: the vertices on edges that only such
    // cells touch must not be created, across chunk boundaries too (many slabs).
    let mut rng = Rng(11);
    for round in 0..400 {
        let n = [3 + round % 5, 2 + round % 4, 6 + round % 7];
        let mut v = random_field(&mut rng, n, round % 2 == 0);
        let mask = Array3::from_shape_fn((n[0], n[1], n[2]), |_| !rng.next().is_multiple_of(9));
        for x in &mut v {
            if rng.next().is_multiple_of(13) {
                *x = f64::NAN;
            }
        }
        let g = [index_grid(n[0]), index_grid(n[1]), index_grid(n[2])];
        for m in [
            contour(v.view(), 0.0, [&g[0], &g[1], &g[2]], None).unwrap(),
            contour(v.view(), 0.5, [&g[0], &g[1], &g[2]], Some(mask.view())).unwrap(),
        ] {
            assert_clean(&m, &format!("round {round}"));
        }
    }
}

#[test]
fn the_mesh_does_not_depend_on_the_thread_count_or_how_it_is_gathered() {
    // Chunks are passed on in order whatever finishes first, then either held and gathered
    // by `fill` (small meshes) or appended as they come (large ones); ids crossing chunk
    // boundaries are shifted by the vertices before them.
    let mut rng = Rng(7);
    let v = random_field(&mut rng, [23, 19, 140], false);
    let g: Vec<Vec<f64>> = v.shape().iter().map(|&n| index_grid(n)).collect();
    let grids = [&g[0][..], &g[1][..], &g[2][..]];
    let on = |threads: usize, hold: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let before = misc3d_core::isosurface::set_hold_limit(hold);
            let parts = misc3d_core::contour_parts(v.view(), 0.1, grids, None).unwrap();
            misc3d_core::isosurface::set_hold_limit(before);
            let held = matches!(parts, misc3d_core::Contoured::Parts { .. });
            (parts.into_mesh(), held)
        })
    };
    let (one, held) = on(1, usize::MAX);
    assert!(held, "a small mesh is held in parts");
    assert_clean(&one, "one thread");
    assert!(one.faces.len() > 10_000, "{} faces", one.faces.len());
    for threads in [1, 2, 3, 8] {
        for hold in [usize::MAX, 0, 200_000] {
            let (m, held) = on(threads, hold);
            assert_eq!(held, hold == usize::MAX, "{threads} threads, hold {hold}");
            assert!(m == one, "{threads} threads, hold {hold}: another mesh");
        }
    }
}

#[test]
fn parts_fill_caller_arrays_with_the_same_mesh() {
    let mut rng = Rng(7);
    let v = random_field(&mut rng, [23, 19, 40], false);
    let g: Vec<Vec<f64>> = v.shape().iter().map(|&n| index_grid(n)).collect();
    let grids = [&g[0][..], &g[1][..], &g[2][..]];
    let whole = contour(v.view(), 0.1, grids, None).unwrap();
    let parts = misc3d_core::contour_parts(v.view(), 0.1, grids, None).unwrap();
    let (nv, nf) = parts.counts();
    assert_eq!((nv, nf), (whole.vertices.len(), whole.faces.len()));
    // arrays of the wrong size are refused, naming them
    let bad = misc3d_core::contour_parts(v.view(), 0.1, grids, None).unwrap();
    let (mut a, mut b, mut c) = (vec![[0.0; 3]; nv], vec![[0.0; 3]; nv], vec![[0; 3]; nf + 1]);
    let e = bad.fill(&mut a, &mut b, &mut c).unwrap_err().to_string();
    assert!(
        e.starts_with("vertices:") && e.contains(&format!("{nf} faces")),
        "{e}"
    );
    let (mut a, mut b, mut c) = (vec![[9.0; 3]; nv], vec![[9.0; 3]; nv], vec![[9; 3]; nf]);
    parts.fill(&mut a, &mut b, &mut c).unwrap();
    assert_eq!((a, b, c), (whole.vertices, whole.normals, whole.faces));
}

#[test]
fn contiguous_and_strided_volumes_give_the_same_bits() {
    // A contiguous volume takes the fast paths (sign codes and gradients read straight from
    // memory); a strided view of the same values takes the generic ones. Same arithmetic, so
    // the same mesh to the bit: uneven grids, NaNs (the slow gradients mid-volume) and walls.
    let mut rng = Rng(11);
    for (it, dims) in [[70, 9, 8], [9, 66, 7], [5, 6, 130], [33, 31, 29]]
        .into_iter()
        .enumerate()
    {
        let mut v = random_field(&mut rng, dims, false);
        // a smooth part, so that most cut edges are off the walls and away from NaNs
        for ((i, j, k), x) in v.indexed_iter_mut() {
            *x += ((i as f64) * 0.3).sin() + ((j as f64) * 0.2).cos() * ((k as f64) * 0.25).sin();
        }
        if it % 2 == 1 {
            for _ in 0..40 {
                let p = dims.map(|n| (rng.unif() * n as f64) as usize);
                v[p] = f64::NAN;
            }
        }
        let g: Vec<Vec<f64>> = dims
            .iter()
            .map(|&n| {
                let mut x = 0.0;
                (0..n)
                    .map(|_| {
                        x += 0.5 + rng.unif();
                        x
                    })
                    .collect()
            })
            .collect();
        let grids = [&g[0][..], &g[1][..], &g[2][..]];
        let mut wide = Array3::<f64>::zeros((dims[0], dims[1], 2 * dims[2]));
        wide.slice_mut(s![.., .., ..;2]).assign(&v);
        let strided = wide.slice(s![.., .., ..;2]);
        assert!(strided.as_slice_memory_order().is_none());
        let (a, b) = (
            contour(v.view(), 0.2, grids, None).unwrap(),
            contour(strided, 0.2, grids, None).unwrap(),
        );
        assert!(a.faces.len() > 100, "{dims:?}: {} faces", a.faces.len());
        let bits = |m: &misc3d_core::IsoMesh| {
            let f = |x: &Vec<[f32; 3]>| x.iter().flatten().map(|c| c.to_bits()).collect::<Vec<_>>();
            (f(&m.vertices), f(&m.normals), m.faces.clone())
        };
        assert!(
            bits(&a) == bits(&b),
            "{dims:?}: contiguous and strided meshes differ"
        );
    }
}
