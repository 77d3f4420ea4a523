//! `.npy` volumes: never a panic; what loads holds no more than 4 bytes per byte of input.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(v) = misc3d_fuzz::npy::parse(data) {
        assert!(v.data.len() <= data.len());
        assert_eq!(v.data.len(), v.dims.iter().product::<usize>() * v.frames);
    }
});
