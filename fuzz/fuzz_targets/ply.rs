//! `.ply` meshes: never a panic; what loads is valid and bounded by the input's size.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(s) = misc3d_fuzz::loaders::parse_ply(data) {
        misc3d_fuzz::loaders::check_loaded(&s, data.len());
    }
});
