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
pub use isosurface::{contour, contour_parts, Contoured, IsoMesh, Sample};
pub use mesh::{EdgeCensus, Vec3};
