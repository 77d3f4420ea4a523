//! Property test (fuzz) of the `.npy` loader: arbitrary and mutated files never panic, and what
//! is allocated is bounded by the file's size.

use misc3d_view::npy::parse;
use proptest::prelude::*;

fn valid(descr: &str, shape: &[usize], itemsize: usize, fortran: bool) -> Vec<u8> {
    let s: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
    let h = format!(
        "{{'descr': '{descr}', 'fortran_order': {}, 'shape': ({}), }}\n",
        if fortran { "True" } else { "False" },
        s.join(", ")
    );
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend((h.len() as u16).to_le_bytes());
    out.extend(h.as_bytes());
    out.extend(std::iter::repeat_n(
        0x3fu8,
        shape.iter().product::<usize>() * itemsize,
    ));
    out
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
        let h = format!("{{'descr': '<f4', 'fortran_order': False, 'shape': ({a}, {k}, {k}), }}\n");
        let mut b = b"\x93NUMPY\x01\x00".to_vec();
        b.extend((h.len() as u16).to_le_bytes());
        b.extend(h.as_bytes());
        b.extend([0u8; 64]);
        prop_assert!(parse(&b).is_err());
    }
}
