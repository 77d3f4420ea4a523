//! The `misc3d-view` binary: bad input gives exit code 2 and a message; volumes and the mesh
//! formats render headless with `--screenshot`.

mod common;

use common::npy_bytes;

use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_misc3d-view"));
    c.env_remove("MISC3D_VIEW");
    c
}

/// The message of `misc3d-view FILE --screenshot`, asserted to exit with status 2 and
/// without a panic.
fn refused(file: &Path, name: &str) -> String {
    let out = bin()
        .arg(file)
        .arg("--screenshot")
        .arg(tmp("never.png"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "{name}: {err}");
    assert!(!err.contains("panicked"), "{name}: {err}");
    err
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("misc3d-view-cli-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

#[test]
fn bad_npy_files_exit_2_with_a_message() {
    // a C-order .npy of `descr` and `shape` followed by `n` zero bytes
    let npy = |descr: &str, shape: &str, n: usize| npy_bytes(descr, false, shape, &vec![0u8; n]);
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("garbage.npy", b"not numpy at all".to_vec(), "bad magic"),
        (
            "truncated.npy",
            npy("<f4", "(4, 4, 4)", 100),
            "truncated data",
        ),
        (
            "huge.npy",
            npy("<f8", "(100000, 100000, 100000)", 8),
            "truncated data",
        ),
        (
            "complex.npy",
            npy("<c8", "(2, 2, 2)", 64),
            "unsupported dtype",
        ),
        ("flat.npy", npy("<f4", "(8,)", 32), "3D or 4D"),
    ];
    for (name, bytes, want) in cases {
        let p = tmp(name);
        std::fs::write(&p, bytes).unwrap();
        let err = refused(&p, name);
        assert!(err.contains(want), "{name}: {err}");
    }
    let out = bin().arg(tmp("missing.npy")).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let out = bin().args(["--size", "12"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--size"));
}

fn red_fraction(png: &Path) -> f64 {
    let img = image::open(png).unwrap().to_rgba8();
    let red = img
        .pixels()
        .filter(|p| p[0] > 100 && p[1] < 80 && p[2] < 80)
        .count();
    red as f64 / (img.width() * img.height()) as f64
}

#[test]
fn screenshots_of_a_volume_and_of_mesh_files() {
    let _g = common::gpu_lock();
    // a ball volume, uint8, 3D
    let n = 20usize;
    let mut body = Vec::new();
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                let c = |a: usize| a as f32 - 9.5;
                let r2 = c(i) * c(i) + c(j) * c(j) + c(k) * c(k);
                body.push(if r2 < 49.0 { 200u8 } else { 0 });
            }
        }
    }
    let vol = tmp("ball.npy");
    std::fs::write(&vol, npy_bytes("|u1", false, "(20, 20, 20)", &body)).unwrap();
    let out_png = tmp("ball.png");
    let out = bin()
        .arg(&vol)
        .args(["--level", "100", "--size", "96x80", "--screenshot"])
        .arg(&out_png)
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let img = image::open(&out_png).unwrap();
    assert_eq!((img.width(), img.height()), (96, 80));
    assert!(red_fraction(&out_png) > 0.1, "no surface in the picture");

    // the same tetrahedron in OFF, PLY (ascii, face colours) and OBJ
    let off = "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
    let ply = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n\
               element face 4\nproperty list uchar int vertex_indices\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n\
               0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1 255 0 0\n3 0 1 3 255 0 0\n3 0 3 2 255 0 0\n3 1 2 3 255 0 0\n";
    let obj = "mtllib t.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nusemtl r\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
    std::fs::write(tmp("t.mtl"), "newmtl r\nKd 1 0 0\n").unwrap();
    for (name, text) in [("t.off", off), ("t.ply", ply), ("t.obj", obj)] {
        let p = tmp(name);
        std::fs::write(&p, text).unwrap();
        let png = tmp(&format!("{name}.png"));
        let mut c = bin();
        c.arg(&p)
            .args(["--size", "64x64", "--screenshot"])
            .arg(&png);
        if name == "t.off" {
            c.args(["--color", "red"]);
        }
        let out = c.output().unwrap();
        assert_eq!(
            out.status.code(),
            Some(0),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        if name != "t.off" {
            assert!(red_fraction(&png) > 0.05, "{name}: no red surface");
        }
    }
}

/// A tiny `<f4` volume file of `n`^3 values `f(i, j, k)`.
fn npy_volume(name: &str, n: usize, f: impl Fn(usize, usize, usize) -> f32) -> PathBuf {
    let mut body = Vec::new();
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                body.extend(f(i, j, k).to_le_bytes());
            }
        }
    }
    let p = tmp(name);
    std::fs::write(
        &p,
        npy_bytes("<f4", false, &format!("({n}, {n}, {n})"), &body),
    )
    .unwrap();
    p
}

#[test]
fn help_and_version_go_to_stdout_and_list_every_mode() {
    for flag in ["--help", "-h"] {
        let out = bin().arg(flag).output().unwrap();
        assert_eq!(out.status.code(), Some(0));
        let text = String::from_utf8_lossy(&out.stdout);
        for mode in [
            "--slices",
            "--serve",
            "--info",
            "--screenshot",
            "--offscreen",
            "--version",
        ] {
            assert!(text.contains(mode), "{flag}: {mode} missing from\n{text}");
        }
        assert!(
            out.stderr.is_empty(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let out = bin().args(["--slices", "--help"]).output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&out.stdout).contains("--screenshot OUT.png"));
    let out = bin().arg("--version").output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert_eq!(
        String::from_utf8_lossy(&out.stdout).trim(),
        format!("misc3d-view {}", env!("CARGO_PKG_VERSION"))
    );
}

#[test]
fn no_display_is_one_line_and_exit_2() {
    let vol = npy_volume("nodisplay.npy", 6, |i, j, k| (i + j + k) as f32);
    for args in [
        vec![vol.to_string_lossy().into_owned()],
        vec!["--slices".into(), vol.to_string_lossy().into_owned()],
    ] {
        let out = bin()
            .args(&args)
            .env_remove("DISPLAY")
            .env_remove("WAYLAND_DISPLAY")
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
        assert!(
            err.contains("no display") && err.contains("xvfb-run") && err.contains("--screenshot")
        );
        assert!(!err.contains(".rs:") && !err.contains("winit"), "{err}");
    }
}

#[test]
fn slices_take_a_screenshot_headless() {
    let vol = npy_volume("slices.npy", 12, |i, j, k| (i * 100 + j * 10 + k) as f32);
    let png = tmp("slices.png");
    let _ = std::fs::remove_file(&png);
    let out = bin()
        .args(["--slices"])
        .arg(&vol)
        .args(["--scale", "0.3", "--screenshot"])
        .arg(&png)
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let img = image::open(&png).unwrap().to_rgba8();
    assert!(img.width() > 100 && img.height() > 100);
    // the planes are grey ramps: many distinct grey levels
    let mut greys: Vec<u8> = img
        .pixels()
        .filter(|p| p[0] == p[1] && p[1] == p[2])
        .map(|p| p[0])
        .collect();
    greys.sort_unstable();
    greys.dedup();
    assert!(greys.len() > 20, "{} grey levels", greys.len());
}

#[test]
fn headless_screenshots_are_quiet_without_xdg_runtime_dir() {
    let _g = common::gpu_lock();
    let vol = npy_volume("quiet.npy", 12, |i, j, k| {
        let c = |a: usize| a as f32 - 5.5;
        c(i) * c(i) + c(j) * c(j) + c(k) * c(k)
    });
    let png = tmp("quiet.png");
    let out = bin()
        .arg(&vol)
        .args(["--level", "16", "--size", "48x48", "--screenshot"])
        .arg(&png)
        .env_remove("XDG_RUNTIME_DIR")
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .env_remove("WGPU_BACKEND")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(err.trim().is_empty(), "headless run printed: {err}");
    assert!(png.exists());
}

/// The inputs on which cargo fuzz made the third-party parsers panic (fuzz/crashes/) are
/// refused with one line and exit 2, like every other malformed file.
#[test]
fn fuzz_crash_inputs_are_refused_with_one_line() {
    let crashes = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/crashes");
    for (name, ext) in [
        ("ply-header-uint-overflow", "ply"),
        ("obj-tobj-mul-overflow", "obj"),
        ("glb-gltf-sub-overflow", "glb"),
    ] {
        let p = tmp(&format!("{name}.{ext}"));
        std::fs::copy(crashes.join(name), &p).unwrap();
        let err = refused(&p, name);
        assert_eq!(err.trim().lines().count(), 1, "{name}: {err}");
    }
}
