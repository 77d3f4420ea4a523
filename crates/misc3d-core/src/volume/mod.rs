//! Volumes you can look inside: `image3d`'s selection of grid points by value and `slices3d`'s
//! three orthogonal planes.
//!
//! Data is read through the [`Voxels`] trait, so any dtype and any memory order (C, Fortran,
//! transposed, strided views) works without copying the volume: [`Strided`] views a flat buffer
//! with element strides, and the Python bindings implement the trait over numpy's own views.
//! Slices are extracted one at a time ([`extract_slice`]), never the whole volume.
//!
//! Colour binning follows R's `image()` (which misc3d's `image3d` copies): with `nc` colours over
//! `lim`, a value `v` gets colour index `floor((nc - 1e-5) * (v - lim0) / (lim1 - lim0) + 1e-7)`;
//! indices outside `0..nc` and NaN are not drawn.
//!
//! | topic | file |
//! |---|---|
//! | [`Voxels`], [`Strided`], [`Scalar`], [`finite_range`], [`quantiles`] | `voxels.rs` |
//! | [`Bins`], [`ColorScale`], [`resolve_limits`] (`vlim`, `breaks`, `rlim`) | `bins.rs` |
//! | [`image3d_points`] (`x`, `y`, `z`, `jitter`) | `image3d.rs` |
//! | [`Axis`], [`Slice`], [`extract_slice`], [`paint_slice`], [`Overlay`] | `slice.rs` |
//! | [`Layout`], [`PlaneLayout`], [`Rect`] (`layout`, `spacing`, `width`, picking) | `layout.rs` |
//! | [`Picture`], [`blit`] | `picture.rs` |
//! | [`render_slices`], [`SlicesStyle`], [`plane_colors`], [`check_overlay`] (`vol2`, `index`, `cross`, `main`) | `panel.rs` |
//! | [`text_width`], [`draw_text`] (DejaVu Sans) | `text.rs` |

mod bins;
mod image3d;
mod layout;
mod panel;
mod picture;
mod slice;
mod text;
mod voxels;

pub use bins::{resolve_limits, Bins, ColorScale};
pub use image3d::{image3d_points, VolumePoints};
pub use layout::{Layout, PlaneLayout, PlaneRect, Rect};
pub use panel::{check_overlay, fmt_value, plane_colors, render_slices, title_height, SlicesStyle};
pub use picture::{blit, Picture};
pub use slice::{extract_slice, paint_slice, Axis, Overlay, Slice};
pub use text::{draw_text, text_width};
pub use voxels::{finite_range, order_from_strides, quantiles, Scalar, Strided, Voxels};
