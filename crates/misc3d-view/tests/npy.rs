//! The `.npy` loader: C and Fortran order, dtypes, 4D frames and errors; and a property test
//! (fuzz): arbitrary and mutated files never panic, and what is allocated is bounded by the
//! file's size.

mod common;

use common::npy_bytes;
use misc3d_view::npy::parse;
use proptest::prelude::*;

#[test]
fn c_and_fortran_order_agree() {
    // v[x, y, z] = 100x + 10y + z for shape (2, 3, 2)
    let val = |x: usize, y: usize, z: usize| (100 * x + 10 * y + z) as i16;
    let mut c = Vec::new();
    for x in 0..2 {
        for y in 0..3 {
            for z in 0..2 {
                c.extend(val(x, y, z).to_le_bytes());
            }
        }
    }
    let mut f = Vec::new();
    for z in 0..2 {
        for y in 0..3 {
            for x in 0..2 {
                f.extend(val(x, y, z).to_le_bytes());
            }
        }
    }
    let a = parse(&npy_bytes("<i2", false, "(2, 3, 2)", &c)).unwrap();
    let b = parse(&npy_bytes("<i2", true, "(2, 3, 2)", &f)).unwrap();
    assert_eq!(a, b);
    let (x, y, z) = (1, 2, 1);
    assert_eq!(a.data[(x * 3 + y) * 2 + z], 121.0);
}

#[test]
fn dtypes_and_byte_order() {
    let cases: Vec<(&str, Vec<u8>)> = vec![
        ("|u1", vec![7]),
        ("|i1", vec![0xf9]),
        ("|b1", vec![1]),
        (">u2", 7u16.to_be_bytes().to_vec()),
        ("<f2", vec![0x00, 0x47]), // 7.0 in binary16
        (">f8", 7f64.to_be_bytes().to_vec()),
        ("<i8", (-7i64).to_le_bytes().to_vec()),
    ];
    for (d, one) in cases {
        let body: Vec<u8> = std::iter::repeat_n(one.clone(), 8).flatten().collect();
        let v =
            parse(&npy_bytes(d, false, "(2, 2, 2)", &body)).unwrap_or_else(|e| panic!("{d}: {e}"));
        let want = match d {
            "|i1" | "<i8" => -7.0,
            "|b1" => 1.0,
            _ => 7.0,
        };
        assert!(v.data.iter().all(|&x| x == want), "{d}: {:?}", v.data);
    }
}

#[test]
fn four_d_frames() {
    // shape (2,2,2,3), C order: t fastest; value = t
    let body: Vec<u8> = (0..24)
        .flat_map(|i| ((i % 3) as f32).to_le_bytes())
        .collect();
    let v = parse(&npy_bytes("<f4", false, "(2, 2, 2, 3)", &body)).unwrap();
    assert_eq!(v.frames, 3);
    assert!(v.frame(2).iter().all(|&x| x == 2.0));
}

#[test]
fn bad_inputs_are_errors() {
    let good = npy_bytes("<f4", false, "(2, 2, 2)", &[0u8; 32]);
    assert!(parse(&good).is_ok());
    let cases: Vec<(Vec<u8>, &str)> = vec![
        (b"hello".to_vec(), "magic"),
        (good[..good.len() - 1].to_vec(), "truncated data"),
        (good[..20].to_vec(), "truncated header"),
        (
            npy_bytes("<c16", false, "(2, 2, 2)", &[0u8; 256]),
            "unsupported dtype",
        ),
        (
            npy_bytes("|O", false, "(2, 2, 2)", &[0u8; 64]),
            "unsupported dtype",
        ),
        (npy_bytes("<f4", false, "(2, 2)", &[0u8; 16]), "3D or 4D"),
        (
            npy_bytes("<f4", false, "(100000, 100000, 100000)", &[0u8; 64]),
            "truncated data",
        ),
        (
            npy_bytes(
                "<f8",
                false,
                "(4294967296, 4294967296, 4294967296)",
                &[0u8; 64],
            ),
            "too large",
        ),
        (
            npy_bytes("<f4", false, "(2, x, 2)", &[0u8; 64]),
            "bad shape",
        ),
    ];
    for (bytes, want) in cases {
        let e = parse(&bytes).unwrap_err();
        assert!(e.contains(want), "{want}: got {e}");
    }
}

/// A valid file of `shape` (items of `itemsize` bytes, all 0x3f).
fn valid(descr: &str, shape: &[usize], itemsize: usize, fortran: bool) -> Vec<u8> {
    let s: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
    let body = vec![0x3fu8; shape.iter().product::<usize>() * itemsize];
    npy_bytes(descr, fortran, &format!("({})", s.join(", ")), &body)
}

fn check(bytes: &[u8]) {
    if let Ok(v) = parse(bytes) {
        // at most 4 bytes out per byte in (1-byte dtypes become f32)
        assert!(v.data.len() * 4 <= 4 * bytes.len());
        assert_eq!(v.data.len(), v.dims.iter().product::<usize>() * v.frames);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 3000, ..ProptestConfig::default() })]

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        check(&bytes);
        let mut b = b"\x93NUMPY\x01\x00".to_vec();
        b.extend(&bytes);
        check(&b);
    }

    #[test]
    fn mutated_files_never_panic(
        d in prop::sample::select(vec![("<f4", 4), ("|u1", 1), (">i2", 2), ("<f8", 8), ("<f2", 2), ("|b1", 1)]),
        shape in proptest::collection::vec(1usize..5, 2..6),
        fortran in any::<bool>(),
        flips in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 0..6),
        cut in any::<prop::sample::Index>(),
        do_cut in any::<bool>(),
    ) {
        let mut b = valid(d.0, &shape, d.1, fortran);
        for (i, v) in flips {
            let k = i.index(b.len());
            b[k] = v;
        }
        if do_cut {
            b.truncate(cut.index(b.len() + 1));
        }
        check(&b);
    }

    #[test]
    fn huge_shapes_are_refused_without_allocating(a in 5usize..usize::MAX / 4, k in 2usize..1000) {
        let b = npy_bytes("<f4", false, &format!("({a}, {k}, {k})"), &[0u8; 64]);
        prop_assert!(parse(&b).is_err());
    }
}
