//! Times the MC33 kernel alone on raw float32 C-order cubes:
//! `cargo run --release --example mc_kernel -- FILE.f32 N LEVEL [REPEATS]`.

use std::time::Instant;

use misc3d_core::isosurface::contour;
use ndarray::ArrayView3;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    if a.len() < 4 {
        eprintln!("usage: mc_kernel FILE.f32 N LEVEL [REPEATS]");
        std::process::exit(2);
    }
    let n: usize = a[2].parse().expect("N");
    let level: f64 = a[3].parse().expect("LEVEL");
    let reps: usize = a.get(4).map_or(7, |r| r.parse().expect("REPEATS"));
    let bytes = std::fs::read(&a[1]).expect("read volume");
    let data: Vec<f32> = bytes
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    let vol = ArrayView3::from_shape((n, n, n), &data).expect("shape");
    let g: Vec<f64> = (0..n).map(|i| i as f64).collect();
    let mut times = vec![];
    let mut tris = 0;
    for _ in 0..reps {
        let t = Instant::now();
        let m = contour(vol, level, [&g, &g, &g], None).expect("contour");
        times.push(t.elapsed().as_secs_f64() * 1e3);
        tris = m.faces.len();
    }
    times.sort_by(|x, y| x.total_cmp(y));
    println!(
        "{}: {} triangles, median {:.1} ms, min {:.1} ms",
        a[1],
        tris,
        times[times.len() / 2],
        times[0]
    );
}
