//! misc3d's core: marching cubes 33, mesh builders, colours, lighting and the software
//! renderer. Pure and deterministic; no GPU or Python dependencies.
//!
//! The public surface is one module per topic, each re-exporting its own items from private
//! files of one topic: [`isosurface`] (marching cubes 33, chunked blocks), [`surface`],
//! [`tetra`] and [`kde`] (the other mesh builders), [`mesh`] (welding, edge census, normals of
//! meshes), [`color`], [`lighting`], [`view`] (misc3d's view transform), [`raster`] (the
//! software renderer, PNG and SVG), [`volume`] (image3d and slices3d), [`export`] (mesh file
//! formats), [`closure`] (closed-mesh tests for hidden-face culling), and two small services
//! the bindings and the viewer share: [`cancel`] (Ctrl-C's stop flag and progress) and
//! [`atomic`] (writing a file whole or not at all). The crate root re-exports the error type
//! and the functions most callers need.
#![warn(missing_docs)]

pub mod atomic;
pub mod cancel;
pub mod closure;
pub mod color;
mod error;
pub mod export;
mod grid;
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
pub mod mesh;
pub mod raster;
pub mod surface;
#[cfg(test)]
mod testing;
pub mod tetra;
pub mod view;
pub mod volume;

pub use error::{Error, Result};
pub use grid::check_grid;
pub use isosurface::{contour, contour_parts, Contoured, IsoMesh, Sample};
pub use mesh::{EdgeCensus, Vec3};
