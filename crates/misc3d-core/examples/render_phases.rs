//! Times the standard engine's phases on a gyroid isosurface at 800×800:
//! `cargo run --release --example render_phases -- N [REPEATS]`
//! (N = 94, 128, 188 give about 250k, 470k and 1M triangles). `ORDER=reverse` or
//! `ORDER=shuffle` draws the faces in reverse or shuffled order instead of the mesher's.

use std::time::Instant;

/// The Python module's allocator (see misc3d-py's lib.rs). With the system allocator the
/// timings include page faults that `draw_scene` does not have: glibc hands the large buffers
/// back to the kernel between pictures (2,700 faults and 9.5 ms of system time per 251k
/// picture on one thread).
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

use misc3d_core::isosurface::contour;
use misc3d_core::lighting::{Light, LightingKind, Material};
use misc3d_core::raster::scene::{self, ComposeOptions, MeshInput, Verts, ViewSpec};
use misc3d_core::raster::{rasterize, RasterOptions};
use misc3d_core::view::{Axis, Frame, Framing, IDENTITY};
use ndarray::Array3;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let n: usize = a.get(1).map_or(94, |v| v.parse().expect("N"));
    let reps: usize = a.get(2).map_or(20, |v| v.parse().expect("REPEATS"));
    let pi3 = 3.0 * std::f64::consts::PI;
    let g: Vec<f64> = (0..n)
        .map(|i| -pi3 + 2.0 * pi3 * i as f64 / (n - 1) as f64)
        .collect();
    let vol = Array3::from_shape_fn((n, n, n), |(i, j, k)| {
        let (x, y, z) = (g[i], g[j], g[k]);
        (x.sin() * y.cos() + y.sin() * z.cos() + z.sin() * x.cos()) as f32
    });
    let mut m = contour(vol.view(), 0.0, [&g, &g, &g], None).expect("contour");
    if let Ok(v) = std::env::var("ORDER") {
        let n = m.faces.len();
        let mut s: u64 = 12345;
        if v == "shuffle" {
            for i in (1..n).rev() {
                s = s
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1_442_695_040_888_963_407);
                let j = (s >> 33) as usize % (i + 1);
                m.faces.swap(i, j);
            }
        } else {
            m.faces.reverse();
        }
    }
    let color = [[0.8156, 0.5333, 0.3137, 1.0]];
    let alpha = [1.0];
    let input = MeshInput {
        vertices: Verts::F32(&m.vertices),
        faces: &m.faces,
        color: &color,
        color2: None,
        alpha: &alpha,
        fill: true,
        col_mesh: None,
        smooth: 0,
        material: Material::DEFAULT,
    };
    let spec = ViewSpec {
        screen: vec![(Axis::Z, 40.0), (Axis::X, -60.0)],
        scale: true,
        aspect: [1.0, 1.0],
        r_mat: IDENTITY,
        add: false,
        distance: 0.0,
    };
    let light = Light::from_slice(&[0.0, 0.0, 1.0]).unwrap();
    let mut t = [0f64; 4];
    let mut tmin = [f64::INFINITY; 4];
    for r in 0..reps + 2 {
        let t0 = Instant::now();
        if std::env::var("MISC3D_PROFILE").is_ok() {
            // The ranges alone (`prepare_scene` below computes them again).
            scene::scene_ranges(&[input], &[], [None; 3]).unwrap();
            eprintln!("ranges {:.2} ms", t0.elapsed().as_secs_f64() * 1e3);
        }
        let t0 = Instant::now();
        let mut prep = scene::prepare_scene(&[input], &[], [None; 3], &spec).unwrap();
        let t1 = t0.elapsed().as_secs_f64();
        prep.light_builtin(LightingKind::Phong, light).unwrap();
        let pic = prep.compose(&ComposeOptions::default()).unwrap();
        let t2 = t0.elapsed().as_secs_f64();
        let range = prep.view.range;
        let opts = RasterOptions {
            width: 800,
            height: 800,
            framing: Framing::new(range, 800, 800, Frame::Standard),
            background: [0, 0, 0, 0],
            line_width: 800.0 / 600.0,
        };
        let px = rasterize(&pic, &opts, None).unwrap();
        let t3 = t0.elapsed().as_secs_f64();
        if r == 0 {
            let h = px.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
                (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
            });
            println!("picture hash {h:016x}");
        }
        std::hint::black_box(px);
        if r >= 2 {
            t[0] += t1;
            t[1] += t2 - t1;
            t[2] += t3 - t2;
            t[3] += t3;
            for (k, v) in [t1, t2 - t1, t3 - t2, t3].into_iter().enumerate() {
                tmin[k] = tmin[k].min(v);
            }
        }
    }
    let ms = |v: f64| v / reps as f64 * 1e3;
    println!(
        "{} triangles: prepare {:.2} ms, compose {:.2} ms, raster {:.2} ms, total {:.2} ms",
        m.faces.len(),
        ms(t[0]),
        ms(t[1]),
        ms(t[2]),
        ms(t[3])
    );
    println!(
        "  min: prepare {:.2} ms, compose {:.2} ms, raster {:.2} ms, total {:.2} ms",
        tmin[0] * 1e3,
        tmin[1] * 1e3,
        tmin[2] * 1e3,
        tmin[3] * 1e3
    );
}
