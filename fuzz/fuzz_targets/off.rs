//! `.off` meshes: never a panic; what loads is valid and bounded by the input's size.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    if let Ok(s) = misc3d_fuzz::loaders::parse_off(&text) {
        misc3d_fuzz::loaders::check_loaded(&s, data.len());
    }
});
