//! `slices3d`'s planes: one plane of a volume read straight from its memory, painted with a
//! colour scale and an optional overlay.

use rayon::prelude::*;

use super::bins::ColorScale;
use super::picture::over;
use super::voxels::Voxels;
use crate::error::{Error, Result};

/// The axis held fixed by a plane.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Axis {
    /// The y-z plane at a fixed `i` (y across, z up).
    X,
    /// The x-z plane at a fixed `j` (x across, z up).
    Y,
    /// The x-y plane at a fixed `k` (x across, y up).
    Z,
}

impl Axis {
    /// The three axes in order.
    pub const ALL: [Axis; 3] = [Axis::X, Axis::Y, Axis::Z];

    /// The axis number (0, 1, 2).
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }

    /// The (across, up) volume axes of this plane.
    pub fn plane_axes(self) -> (usize, usize) {
        match self {
            Axis::X => (1, 2),
            Axis::Y => (0, 2),
            Axis::Z => (0, 1),
        }
    }
}

/// One plane of a volume as a row-major grid of values, row 0 at the top (the "up" axis grows
/// upward, as R's `image()` draws it).
#[derive(Debug, Clone, PartialEq)]
pub struct Slice {
    /// Columns (the plane's across axis).
    pub width: usize,
    /// Rows (the plane's up axis).
    pub height: usize,
    /// `width * height` values, row 0 at the top.
    pub values: Vec<f64>,
}

impl Slice {
    /// The value at column `c` (across index) and up index `u`.
    pub fn at(&self, c: usize, u: usize) -> f64 {
        self.values[(self.height - 1 - u) * self.width + c]
    }
}

/// The plane through `index` (along `axis`) at time `t`, read straight from the volume's memory.
///
/// # Errors
/// `Error::Value` for an index outside the volume.
pub fn extract_slice(v: &dyn Voxels, axis: Axis, index: usize, t: usize) -> Result<Slice> {
    let d = v.dims();
    let ax = axis.index();
    if index >= d[ax] {
        return Err(Error::value(
            "index",
            format!("{index} is outside 0..{} along axis {ax}", d[ax]),
        ));
    }
    if t >= d[3] {
        return Err(Error::value(
            "index",
            format!("time index {t} is outside 0..{}", d[3]),
        ));
    }
    let (a, b) = axis.plane_axes();
    let (w, h) = (d[a], d[b]);
    let get = |c: usize, u: usize| match axis {
        Axis::X => v.get(index, c, u, t),
        Axis::Y => v.get(c, index, u, t),
        Axis::Z => v.get(c, u, index, t),
    };
    let order = v.memory_order();
    let rank = |ax: usize| order.iter().position(|&o| o == ax).unwrap_or(ax);
    let mut values = vec![0.0; w * h];
    if rank(b) > rank(a) {
        // the up axis is the faster one in memory: read columns, so that consecutive reads
        // are near each other (this matters for the plane across the fastest axis)
        let cols: Vec<Vec<f64>> = (0..w)
            .into_par_iter()
            .map(|c| (0..h).map(|u| get(c, u)).collect())
            .collect();
        for (c, col) in cols.iter().enumerate() {
            for (u, &x) in col.iter().enumerate() {
                values[(h - 1 - u) * w + c] = x;
            }
        }
    } else {
        values.par_chunks_mut(w).enumerate().for_each(|(row, out)| {
            let u = h - 1 - row;
            for (c, o) in out.iter_mut().enumerate() {
                *o = get(c, u);
            }
        });
    }
    Ok(Slice {
        width: w,
        height: h,
        values,
    })
}

/// An overlay: a second volume's slice drawn with its own scale and opacity.
#[derive(Debug, Clone, Copy)]
pub struct Overlay<'a> {
    /// The overlay's slice (same size as the base slice).
    pub slice: &'a Slice,
    /// Its colour scale (values outside are not drawn).
    pub scale: &'a ColorScale,
    /// Its opacity in `[0, 1]`.
    pub alpha: f64,
}

/// Paints a slice: `base` with `scale` (unpainted where outside the limits or NaN: fully
/// transparent), then the optional overlay where its values are inside its limits.
/// Returns straight-alpha RGBA colours, row-major like the slice.
///
/// # Errors
/// `Error::Shape` when the overlay's slice has another size.
pub fn paint_slice(
    base: &Slice,
    scale: &ColorScale,
    overlay: Option<Overlay<'_>>,
) -> Result<Vec<[f64; 4]>> {
    if let Some(o) = &overlay {
        if (o.slice.width, o.slice.height) != (base.width, base.height) {
            return Err(Error::shape(
                "vol2",
                format!(
                    "overlay slice is {}x{}, base slice {}x{}",
                    o.slice.width, o.slice.height, base.width, base.height
                ),
            ));
        }
    }
    Ok(base
        .values
        .iter()
        .enumerate()
        .map(|(n, &v)| {
            let b = scale.color(v).unwrap_or([0.0; 4]);
            match &overlay {
                Some(o) => match o.scale.color(o.slice.values[n]) {
                    Some(c) => over(c, o.alpha, b),
                    None => b,
                },
                None => b,
            }
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::volume::Strided;

    #[test]
    fn slices_orientation() {
        // value = 100 i + 10 j + k
        let (nx, ny, nz) = (3, 4, 5);
        let mut d = vec![0.0; nx * ny * nz];
        for i in 0..nx {
            for j in 0..ny {
                for k in 0..nz {
                    d[(i * ny + j) * nz + k] = (100 * i + 10 * j + k) as f64;
                }
            }
        }
        let v = Strided::c_order(&d, &[nx, ny, nz]).unwrap();
        let s = extract_slice(&v, Axis::Z, 2, 0).unwrap();
        assert_eq!((s.width, s.height), (nx, ny));
        assert_eq!(s.at(1, 3), 132.0);
        assert_eq!(s.values[0], 32.0); // top-left: i = 0, j = ny - 1
        let s = extract_slice(&v, Axis::X, 1, 0).unwrap();
        assert_eq!((s.width, s.height), (ny, nz));
        assert_eq!(s.at(2, 4), 124.0);
        let s = extract_slice(&v, Axis::Y, 3, 0).unwrap();
        assert_eq!(s.at(2, 1), 231.0);
        assert!(extract_slice(&v, Axis::Y, 4, 0).is_err());
    }

    #[test]
    fn painting_and_overlay() {
        let base = Slice {
            width: 3,
            height: 1,
            values: vec![0.0, 1.0, f64::NAN],
        };
        let top = Slice {
            width: 3,
            height: 1,
            values: vec![5.0, 0.0, 5.0],
        };
        let sc1 = ColorScale::new(
            vec![[0.0, 0.0, 0.0, 1.0], [1.0, 1.0, 1.0, 1.0]],
            (0.0, 1.0),
            "rlim1",
        )
        .unwrap();
        let sc2 = ColorScale::new(vec![[1.0, 0.0, 0.0, 1.0]], (2.0, 10.0), "rlim2").unwrap();
        let c = paint_slice(
            &base,
            &sc1,
            Some(Overlay {
                slice: &top,
                scale: &sc2,
                alpha: 0.5,
            }),
        )
        .unwrap();
        assert_eq!(c[0], [0.5, 0.0, 0.0, 1.0]);
        assert_eq!(c[1], [1.0, 1.0, 1.0, 1.0]);
        assert_eq!(c[2], [1.0, 0.0, 0.0, 0.5]);
    }
}
