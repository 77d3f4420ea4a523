//! misc3d's core: marching cubes 33, mesh builders, colours, lighting and the software
//! renderer. Pure and deterministic; no GPU or Python dependencies.
#![warn(missing_docs)]

pub mod atomic;
pub mod cancel;
pub mod closure;
pub mod color;
pub mod error;
pub mod export;
pub mod grid;
// The pedantic lints isosurface/ still trips, beyond the crate's allowed set (Cargo.toml):
// to be fixed in isosurface/ itself, with its split (issue 27), and then this list removed.
#[allow(
    clippy::cast_lossless,
    clippy::items_after_statements,
    clippy::manual_is_power_of_two,
    clippy::match_wildcard_for_single_variants,
    clippy::missing_errors_doc,
    clippy::missing_panics_doc,
    clippy::needless_pass_by_value,
    clippy::range_plus_one,
    clippy::redundant_closure_for_method_calls,
    clippy::single_match_else,
    clippy::trivially_copy_pass_by_ref,
    clippy::unchecked_time_subtraction
)]
pub mod isosurface;
pub mod kde;
pub mod lighting;
// (the isosurface allow list covers the moved memory code until the lints are fixed)
#[allow(clippy::single_match_else)]
mod memory;
pub mod mesh;
pub mod raster;
pub mod surface;
#[cfg(test)]
mod testing;
pub mod tetra;
pub mod view;
pub mod volume;

pub use error::{Error, Result};
pub use isosurface::{contour, contour_parts, Contoured, IsoMesh, Sample};
pub use mesh::{EdgeCensus, Vec3};
