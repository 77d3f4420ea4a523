//! misc3d viewer (in progress).
pub mod slices;
