//! The `misc3d-view` binary: `misc3d-view volume.npy`, `misc3d-view mesh.ply`, ...

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    std::process::exit(misc3d_view::run(args));
}
