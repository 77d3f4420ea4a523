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
// ndarray's views are borrowed handles, passed by value as ndarray's own functions take them
// (a reference would change the public signatures of `contour` and its kin).
#[allow(clippy::needless_pass_by_value)]
pub mod isosurface;
pub mod kde;
pub mod lighting;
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
pub use grid::check_grid;
pub use isosurface::{contour, contour_parts, Contoured, IsoMesh, Sample};
pub use mesh::{EdgeCensus, Vec3};
