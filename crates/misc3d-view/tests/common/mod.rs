//! Shared test helpers: the reference scenes (built from misc3d's own meshes in
//! `tests/reference/meshes` and the package's data sets in `python/misc3d/data`), the GPU lock,
//! and the one picture-comparison helper of the Rust tests.
#![allow(dead_code)]

use misc3d_view::scene::{Material, Mesh, Points, Scene};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// GPU tests run one at a time (lavapipe is slow and memory hungry when run in parallel).
pub static GPU: Mutex<()> = Mutex::new(());

pub fn gpu_lock() -> std::sync::MutexGuard<'static, ()> {
    GPU.lock().unwrap_or_else(|p| p.into_inner())
}

/// The repository's root (the tests read only what the repository carries).
pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The package's data sets (the teapot, volcano, quakes CSVs).
fn data() -> PathBuf {
    repo().join("python/misc3d/data")
}

fn read_text(path: &Path) -> String {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    if path.extension().is_some_and(|e| e == "gz") {
        let mut text = String::new();
        std::io::Read::read_to_string(&mut flate2::read::GzDecoder::new(&bytes[..]), &mut text)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        text
    } else {
        String::from_utf8(bytes).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
    }
}

fn csv_rows(path: &Path) -> Vec<Vec<f32>> {
    read_text(path)
        .lines()
        .filter_map(|l| {
            let r: Result<Vec<f32>, _> = l.split(',').map(|t| t.trim().parse::<f32>()).collect();
            r.ok()
        })
        .collect()
}

/// A misc3d triangle soup (`x1,y1,z1,...,z3` rows), welded.
pub fn soup(name: &str, color: [f32; 4]) -> Mesh {
    let path = repo()
        .join("tests/reference/meshes")
        .join(format!("{name}.gz"));
    let rows = csv_rows(&path);
    let corners: Vec<[f64; 3]> = rows
        .iter()
        .flat_map(|r| {
            (0..3).map(move |k| [r[3 * k] as f64, r[3 * k + 1] as f64, r[3 * k + 2] as f64])
        })
        .collect();
    let (v, f) = misc3d_core::mesh::weld_exact(&corners);
    let v = v
        .iter()
        .map(|p| [p[0] as f32, p[1] as f32, p[2] as f32])
        .collect();
    Mesh::new(v, f, color)
}

pub const RED: [f32; 4] = [1.0, 0.0, 0.0, 1.0];
pub const GREEN: [f32; 4] = [0.0, 1.0, 0.0, 1.0];

/// `contour3d(ball, 4, x, x, x)` with x = seq(-2, 2, len = 20): misc3d's own mesh.
pub fn ball() -> Scene {
    Scene::from_mesh(soup("a_ball_len20.csv", RED))
}

/// nmix3 at level 0.125 (translucent, heat-coloured) around an opaque copy shrunk to 60 %:
/// nested surfaces with alpha.
pub fn nested_nmix3() -> Scene {
    let mut outer = soup("d_nmix3_len40_level3_0.125.csv", [1.0, 1.0, 0.0, 1.0]);
    outer.alpha = vec![0.35];
    let mut inner = outer.clone();
    inner.alpha = vec![1.0];
    inner.color = vec![[1.0, 0.0, 0.0, 1.0]];
    let c = centroid(&inner.vertices);
    for p in &mut inner.vertices {
        for k in 0..3 {
            p[k] = c[k] + 0.6 * (p[k] - c[k]);
        }
    }
    Scene {
        meshes: vec![inner, outer],
        points: vec![],
    }
}

fn centroid(v: &[[f32; 3]]) -> [f32; 3] {
    let mut s = [0f32; 3];
    for p in v {
        for k in 0..3 {
            s[k] += p[k] / v.len() as f32;
        }
    }
    s
}

/// `makeTriangles(teapot$vertices, teapot$edges, color = "red", color2 = "green")`.
pub fn teapot() -> Scene {
    let d = data();
    let v: Vec<[f32; 3]> = csv_rows(&d.join("teapot_vertices.csv"))
        .iter()
        .map(|r| [r[0], r[1], r[2]])
        .collect();
    let f: Vec<[u32; 3]> = csv_rows(&d.join("teapot_triangles.csv"))
        .iter()
        .map(|r| [r[0] as u32, r[1] as u32, r[2] as u32])
        .collect();
    let mut m = Mesh::new(v, f, RED);
    m.color2 = vec![GREEN];
    Scene::from_mesh(m)
}

/// `surfaceTriangles(10 * 1:87, 10 * 1:61, 2 * volcano, color = "green3")`.
pub fn volcano() -> Scene {
    let z = csv_rows(&data().join("volcano.csv"));
    let (nx, ny) = (z.len(), z[0].len());
    let mut v = Vec::with_capacity(nx * ny);
    for (i, row) in z.iter().enumerate() {
        for (j, h) in row.iter().enumerate() {
            v.push([10.0 * (i + 1) as f32, 10.0 * (j + 1) as f32, 2.0 * h]);
        }
    }
    let id = |i: usize, j: usize| (i * ny + j) as u32;
    let mut f = Vec::new();
    for i in 0..nx - 1 {
        for j in 0..ny - 1 {
            f.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            f.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    let mut m = Mesh::new(v, f, [0.0, 205.0 / 255.0, 0.0, 1.0]);
    m.material = Material::default();
    Scene::from_mesh(m)
}

/// Compares `actual` with the reference PNG `tests/images/<name>.png`: a pixel differs when a
/// channel differs by more than `tol` (0-255); at most `max_frac` of the pixels may differ.
/// Writes `<name>.new.png` and `<name>.diff.png` on failure; `UPDATE_SNAPSHOTS=1` rewrites the
/// reference instead.
pub fn assert_image_close(actual: &image::RgbaImage, name: &str, tol: u8, max_frac: f64) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/images");
    let reference = dir.join(format!("{name}.png"));
    if std::env::var("UPDATE_SNAPSHOTS").is_ok_and(|v| v == "1") {
        actual.save(&reference).unwrap();
        return;
    }
    let want = image::open(&reference)
        .unwrap_or_else(|e| {
            panic!(
                "{}: {e} (run with UPDATE_SNAPSHOTS=1 to create it)",
                reference.display()
            )
        })
        .to_rgba8();
    assert_eq!(
        want.dimensions(),
        actual.dimensions(),
        "{name}: size differs"
    );
    let mut diff = image::RgbaImage::new(want.width(), want.height());
    let mut bad = 0usize;
    for (x, y, a) in actual.enumerate_pixels() {
        let b = want.get_pixel(x, y);
        let d = (0..4).map(|k| a[k].abs_diff(b[k])).max().unwrap_or(0);
        if d > tol {
            bad += 1;
            diff.put_pixel(x, y, image::Rgba([255, 0, 255, 255]));
        } else {
            let g = a[0] / 3 + a[1] / 3 + a[2] / 3;
            diff.put_pixel(x, y, image::Rgba([g, g, g, 255]));
        }
    }
    let frac = bad as f64 / (want.width() * want.height()) as f64;
    if frac > max_frac {
        actual.save(dir.join(format!("{name}.new.png"))).unwrap();
        diff.save(dir.join(format!("{name}.diff.png"))).unwrap();
        panic!(
            "{name}: {:.3} % of pixels differ by more than {tol} (allowed {:.3} %)",
            100.0 * frac,
            100.0 * max_frac
        );
    }
}

/// Pixels whose colour differs from `bg` by more than 8 in some channel.
pub fn foreground(img: &image::RgbaImage, bg: [u8; 3]) -> Vec<(u32, u32)> {
    img.enumerate_pixels()
        .filter(|(_, _, p)| (0..3).any(|k| p[k].abs_diff(bg[k]) > 8))
        .map(|(x, y, _)| (x, y))
        .collect()
}

/// The bytes of a version 1.0 `.npy` file: header `descr`, `fortran_order`, `shape` (as written,
/// e.g. `"(2, 3, 2)"`), then `body`.
pub fn npy_bytes(descr: &str, fortran: bool, shape: &str, body: &[u8]) -> Vec<u8> {
    let h = format!(
        "{{'descr': '{descr}', 'fortran_order': {}, 'shape': {shape}, }}\n",
        if fortran { "True" } else { "False" }
    );
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend((h.len() as u16).to_le_bytes());
    out.extend(h.as_bytes());
    out.extend(body);
    out
}

/// A UV sphere of radius 1 with `k` x `k` quads, outward (misc3d's front side outside), with its
/// exact normals.
pub fn uv_sphere(k: usize) -> Mesh {
    let mut v = Vec::new();
    for i in 0..=k {
        let th = std::f32::consts::PI * i as f32 / k as f32;
        for j in 0..=k {
            let ph = 2.0 * std::f32::consts::PI * j as f32 / k as f32;
            v.push([th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()]);
        }
    }
    let id = |i: usize, j: usize| (i * (k + 1) + j) as u32;
    let mut f = Vec::new();
    for i in 0..k {
        for j in 0..k {
            f.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            f.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    let mut m = Mesh::new(v.clone(), f, [0.9, 0.3, 0.1, 1.0]);
    m.normals = v;
    m
}

/// Round sprites (image3d's points) at `positions` in `colors`, of one opacity and one radius
/// (data units).
pub fn sprites(positions: Vec<[f32; 3]>, colors: Vec<[f32; 4]>, alpha: f32, radius: f32) -> Points {
    Points {
        positions,
        colors,
        alphas: vec![alpha],
        radius,
        sprites: true,
    }
}
