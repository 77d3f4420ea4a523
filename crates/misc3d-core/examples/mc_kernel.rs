//! Times the MC33 kernel alone on raw float32 C-order cubes:
//! `cargo run --release --example mc_kernel -- FILE.f32 N LEVEL [REPEATS]` (with `MC_HASH=1`
//! it also prints a hash of the mesh's bits). A large mesh's arrays are given back for reuse
//! after each call, as the Python bindings do when numpy frees them (`MC_FRESH=1`: not).

use std::time::Instant;

use misc3d_core::isosurface::{contour, reuse};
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
    let mut hash = 0u64;
    let want_hash = std::env::var_os("MC_HASH").is_some();
    for _ in 0..reps {
        let t = Instant::now();
        let m = contour(vol, level, [&g, &g, &g], None).expect("contour");
        times.push(t.elapsed().as_secs_f64() * 1e3);
        tris = m.faces.len();
        if want_hash {
            // FNV-1a over the faces' and vertices' bits (`MC_HASH=1`): whether two builds make
            // the same mesh.
            let words = m.faces.iter().flatten().copied();
            let bits = m
                .vertices
                .iter()
                .chain(&m.normals)
                .flatten()
                .map(|v| v.to_bits());
            hash = words.chain(bits).fold(0xcbf2_9ce4_8422_2325, |h, w| {
                (h ^ u64::from(w)).wrapping_mul(0x0100_0000_01b3)
            });
        }
        // As the Python bindings do when numpy frees a mesh (`MC_FRESH=1`: dropped instead).
        if std::env::var_os("MC_FRESH").is_none() {
            reuse::give(m.vertices);
            reuse::give(m.normals);
            reuse::give(m.faces);
        }
    }
    times.sort_by(f64::total_cmp);
    println!(
        "{}: {} triangles (mesh hash {hash:016x}), median {:.1} ms, min {:.1} ms",
        a[1],
        tris,
        times[times.len() / 2],
        times[0]
    );
}
