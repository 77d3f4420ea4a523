//! Property tests (fuzz) of the mesh loaders (PLY, OBJ, OFF, GLB) and of the viewer's scene
//! transport (the pipe protocol): arbitrary and mutated inputs never panic, whatever loads is
//! a valid scene (indices inside the vertex array), and what is held is bounded by a multiple
//! of the input's size. The transport's seeds are frames Python's encoder wrote (the one
//! encoder: `tests/reference/protocol/`, made by `tests/reference/protocol_frames.py`).

use std::io::Write;
use std::path::{Path, PathBuf};

use misc3d_core::export::{write_to, ExportMesh, ExportPoints, Format};
use misc3d_core::volume::Voxels;
use misc3d_view::loaders::{check_loaded, load_mesh, parse_glb, parse_obj, parse_off, parse_ply};
use misc3d_view::protocol::{decode, Command};
use misc3d_view::scene::Scene;
use proptest::prelude::*;

/// A small valid file of `format`: a coloured tetrahedron and a one-triangle mesh.
fn seed(format: Format) -> Vec<u8> {
    let v = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
    ];
    let f = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
    let n = [[0.0, 0.0, 1.0]; 4];
    let c = [
        [1.0, 0.0, 0.0, 1.0],
        [0.0, 1.0, 0.0, 1.0],
        [0.0, 0.0, 1.0, 0.5],
        [1.0, 1.0, 0.0, 1.0],
    ];
    let m = ExportMesh {
        vertices: &v,
        faces: &f,
        normals: &n,
        colors: &c,
        material: [0.3, 0.7, 0.1, 10.0, 0.0],
    };
    let one = ExportMesh {
        vertices: &v[..3],
        faces: &f[..1],
        normals: &n[..3],
        colors: &c[..1],
        material: [0.3, 0.7, 0.1, 10.0, 0.0],
    };
    let pc = [[0.5, 0.5, 0.5, 1.0]];
    let pts = ExportPoints {
        positions: &v[..2],
        colors: &pc,
    };
    let points: &[ExportPoints<'_>] = if format.supports_points() {
        std::slice::from_ref(&pts)
    } else {
        &[]
    };
    let mut out = Vec::new();
    write_to(&mut out, format, &[m, one], points).expect("in memory");
    out
}

/// An ASCII PLY with list indices of a signed type (the binary seed has unsigned ones).
fn ascii_ply() -> Vec<u8> {
    b"ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n\
property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n\
element face 2\nproperty list uchar int vertex_indices\nend_header\n\
0 0 0 255 0 0\n1 0 0 0 255 0\n0 1 0 0 0 255\n0 0 1 9 9 9\n3 0 1 2\n4 0 1 2 3\n"
        .to_vec()
}

fn temp_file(ext: &str, bytes: &[u8]) -> PathBuf {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static N: AtomicUsize = AtomicUsize::new(0);
    let dir = std::env::temp_dir().join(format!("misc3d-loaders-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let p = dir.join(format!("f{}.{ext}", N.fetch_add(1, Ordering::Relaxed)));
    let mut f = std::fs::File::create(&p).expect("temp file");
    f.write_all(bytes).expect("write");
    p
}

fn check_scene(s: &Scene, input: usize, what: &str) {
    for m in &s.meshes {
        let nv = m.vertices.len();
        assert!(
            m.faces.iter().flatten().all(|&i| (i as usize) < nv),
            "{what}: index out of range"
        );
    }
    check_loaded(s, input);
}

fn check_file(ext: &str, bytes: &[u8]) {
    // The byte parsers the fuzz targets use, then the file loader the viewer uses.
    let parsed = match ext {
        "ply" => parse_ply(bytes),
        "obj" => parse_obj(bytes),
        "glb" => parse_glb(bytes),
        _ => parse_off(&String::from_utf8_lossy(bytes)),
    };
    if let Ok(s) = &parsed {
        check_scene(s, bytes.len(), ext);
    }
    let p = temp_file(ext, bytes);
    let r = load_mesh(&p);
    let _ = std::fs::remove_file(&p);
    match r {
        Ok(s) => check_scene(&s, bytes.len(), ext),
        Err(e) => {
            assert!(!e.contains('\n'), "{ext}: a multi-line error: {e:?}");
            assert!(
                e.contains(&*p.to_string_lossy()),
                "{ext}: the error names no file: {e}"
            );
        }
    }
}

fn mutate(
    mut b: Vec<u8>,
    flips: &[(prop::sample::Index, u8)],
    cut: Option<prop::sample::Index>,
) -> Vec<u8> {
    if !b.is_empty() {
        for (i, v) in flips {
            let k = i.index(b.len());
            b[k] = *v;
        }
    }
    if let Some(c) = cut {
        b.truncate(c.index(b.len() + 1));
    }
    b
}

/// Replaces a decimal number in an ASCII file by `to` (to aim the mutations at counts and
/// indices, where the interesting failures are).
fn renumber(b: &[u8], which: prop::sample::Index, to: i64) -> Vec<u8> {
    let text = String::from_utf8_lossy(b).into_owned();
    let spans: Vec<(usize, usize)> = {
        let mut v = Vec::new();
        let bytes = text.as_bytes();
        let mut i = 0;
        while i < bytes.len() {
            if bytes[i].is_ascii_digit() {
                let s = i;
                while i < bytes.len() && bytes[i].is_ascii_digit() {
                    i += 1;
                }
                v.push((s, i));
            } else {
                i += 1;
            }
        }
        v
    };
    if spans.is_empty() {
        return b.to_vec();
    }
    let (s, e) = spans[which.index(spans.len())];
    format!("{}{}{}", &text[..s], to, &text[e..]).into_bytes()
}

fn formats() -> impl Strategy<Value = (&'static str, Vec<u8>)> {
    prop::sample::select(vec![
        ("ply", seed(Format::Ply)),
        ("ply", ascii_ply()),
        ("obj", seed(Format::Obj)),
        ("off", seed(Format::Off)),
        ("glb", seed(Format::Glb)),
    ])
}

fn interesting() -> impl Strategy<Value = i64> {
    prop_oneof![
        -3i64..12,
        Just(-1),
        Just(i64::from(u32::MAX)),
        Just(i64::from(i32::MAX)),
        Just(1 << 40),
        Just(i64::MAX),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn random_bytes_never_panic(
        ext in prop::sample::select(vec!["ply", "obj", "off", "glb"]),
        bytes in proptest::collection::vec(any::<u8>(), 0..300),
    ) {
        check_file(ext, &bytes);
    }

    #[test]
    fn mutated_files_never_panic(
        (ext, good) in formats(),
        flips in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 0..6),
        cut in proptest::option::of(any::<prop::sample::Index>()),
    ) {
        check_file(ext, &mutate(good, &flips, cut));
    }

    #[test]
    fn renumbered_text_files_never_panic(
        (ext, good) in prop::sample::select(vec![
            ("ply", ascii_ply()), ("off", seed(Format::Off)), ("obj", seed(Format::Obj)),
        ]),
        which in any::<prop::sample::Index>(),
        to in interesting(),
        which2 in any::<prop::sample::Index>(),
        to2 in interesting(),
    ) {
        let b = renumber(&renumber(&good, which, to), which2, to2);
        check_file(ext, &b);
        if ext == "off" {
            if let Ok(s) = parse_off(&String::from_utf8_lossy(&b)) {
                check_scene(&s, b.len(), "off text");
            }
        }
    }

    #[test]
    fn scene_transport_never_panics(
        seed in prop::sample::select(protocol_seeds()),
        flips in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 0..8),
        cut in proptest::option::of(any::<prop::sample::Index>()),
        opcode in proptest::option::of(0u8..8),
    ) {
        let mut frame = seed;
        if let Some(op) = opcode {
            frame[0] = op;
        }
        let frame = mutate(frame, &flips, cut);
        let len = frame.len();
        match decode(&frame) {
            Ok(Command::Scene { scene, .. }) => check_scene(&scene, len, "scene frame"),
            Ok(Command::Slices(r)) => {
                // the volumes hold at most the frame's floats
                let held: usize = [Some(&r.vol1), r.vol2.as_ref()]
                    .into_iter()
                    .flatten()
                    .map(|v| v.dims().iter().product::<usize>())
                    .sum();
                assert!(4 * held <= len, "slices frame: {held} values from {len} bytes");
            }
            _ => {}
        }
    }
}

#[test]
fn seeds_load() {
    for (ext, b) in [
        ("ply", seed(Format::Ply)),
        ("ply", ascii_ply()),
        ("obj", seed(Format::Obj)),
        ("off", seed(Format::Off)),
        ("glb", seed(Format::Glb)),
    ] {
        let p = temp_file(ext, &b);
        let s = load_mesh(&p).unwrap_or_else(|e| panic!("{ext}: {e}"));
        assert!(
            !s.meshes.is_empty() && s.meshes.iter().all(|m| !m.faces.is_empty()),
            "{ext}"
        );
        let _ = std::fs::remove_file(&p);
    }
    let _ = Path::new("");
}

#[test]
fn hostile_counts_are_refused_without_allocating() {
    // A header that claims billions of elements without properties (each would cost memory
    // but no bytes of the file) is refused.
    for text in [
        "ply\nformat ascii 1.0\nelement vertex 4000000000\nend_header\n",
        "ply\nformat binary_little_endian 1.0\nelement vertex 3000000000\nend_header\n",
        "ply\nformat binary_little_endian 1.0\nelement vertex 3000000000\nproperty float x\nend_header\n",
    ] {
        let p = temp_file("ply", text.as_bytes());
        let e = load_mesh(&p).expect_err("refused");
        assert!(e.contains("element vertex"), "{e}");
        let _ = std::fs::remove_file(&p);
    }
    let p = temp_file("off", b"OFF\n99999999999 99999999999 0\n0 0 0\n");
    assert!(load_mesh(&p).is_err());
    let _ = std::fs::remove_file(&p);
}

/// The frames Python's encoder wrote (every file of `tests/reference/protocol/`).
fn protocol_seeds() -> Vec<Vec<u8>> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/reference/protocol");
    let mut names: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "bin"))
        .collect();
    names.sort();
    assert!(names.len() >= 4, "{names:?}");
    names.iter().map(|p| std::fs::read(p).unwrap()).collect()
}

#[test]
fn python_frames_decode() {
    let seeds = protocol_seeds();
    let ok = seeds.iter().filter(|f| decode(f).is_ok()).count();
    // scene.bin and slices.bin decode; the two hostile frames are refused
    assert_eq!(ok, 2, "of {}", seeds.len());
}
