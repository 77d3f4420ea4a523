//! The three-plane panel's geometry: misc3d's `layout`, the planes' pixel rectangles, and
//! picking a voxel under a pixel.

use super::slice::Axis;
use crate::error::{Error, Result};

/// misc3d's `layout`: which upper quadrant shows which plane (x-y is always lower left).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Layout {
    /// Upper right the y-z planes, upper left the x-z planes (misc3d's default).
    #[default]
    CounterClockwise,
    /// Upper right the x-z planes, upper left the y-z planes.
    Clockwise,
}

impl Layout {
    /// Parses misc3d's names, abbreviations allowed (`"counter"`, `"cl"`; R's `match.arg`).
    ///
    /// # Errors
    /// `Error::Value` naming `layout` for an unknown or ambiguous name.
    pub fn parse(s: &str) -> Result<Self> {
        let names = [
            ("counterclockwise", Layout::CounterClockwise),
            ("clockwise", Layout::Clockwise),
        ];
        let hits: Vec<Layout> = names
            .iter()
            .filter(|(n, _)| !s.is_empty() && n.starts_with(&s.to_ascii_lowercase()))
            .map(|&(_, l)| l)
            .collect();
        match hits.as_slice() {
            [l] => Ok(*l),
            _ => Err(Error::value(
                "layout",
                format!("expected \"counterclockwise\" or \"clockwise\" (may be abbreviated), got {s:?}"),
            )),
        }
    }

    /// The planes in the upper-left, upper-right and lower-left quadrants.
    pub fn quadrants(self) -> [Axis; 3] {
        match self {
            Layout::CounterClockwise => [Axis::Y, Axis::X, Axis::Z],
            Layout::Clockwise => [Axis::X, Axis::Y, Axis::Z],
        }
    }
}

/// A rectangle in pixels (y down).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rect {
    /// Left edge.
    pub x: f64,
    /// Top edge.
    pub y: f64,
    /// Width.
    pub w: f64,
    /// Height.
    pub h: f64,
}

impl Rect {
    /// Whether `(px, py)` lies inside.
    pub fn contains(&self, px: f64, py: f64) -> bool {
        px >= self.x && px < self.x + self.w && py >= self.y && py < self.y + self.h
    }
}

/// Where one plane sits in the picture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaneRect {
    /// The plane (by its fixed axis).
    pub axis: Axis,
    /// Its pixel rectangle (integer-aligned).
    pub rect: Rect,
}

/// The geometry of the three-plane picture.
#[derive(Debug, Clone, PartialEq)]
pub struct PlaneLayout {
    /// Picture width in pixels.
    pub width: u32,
    /// Picture height in pixels.
    pub height: u32,
    /// The title band (empty height when there is no title).
    pub title: Rect,
    /// The three planes: upper left, upper right, lower left.
    pub planes: [PlaneRect; 3],
    /// The lower-right quadrant (index, values, the 4th index).
    pub info: Rect,
    /// The volume's spatial dims.
    pub dims: [usize; 3],
}

impl PlaneLayout {
    /// Lays out the planes of a `dims` volume with voxel `spacing` so that the picture is `width`
    /// pixels wide and each plane keeps the volume's physical proportions.
    ///
    /// # Errors
    /// `Error::Value` for non-positive spacing or a width too small to draw into.
    pub fn new(
        dims: [usize; 3],
        spacing: [f64; 3],
        layout: Layout,
        width: u32,
        title_height: u32,
    ) -> Result<Self> {
        if spacing.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
            return Err(Error::value(
                "spacing",
                format!("expected three positive numbers, got {spacing:?}"),
            ));
        }
        if width < 32 {
            return Err(Error::value(
                "width",
                format!("must be at least 32, got {width}"),
            ));
        }
        let ext = [0, 1, 2].map(|a| dims[a] as f64 * spacing[a]);
        let size = |axis: Axis| {
            let (a, b) = axis.plane_axes();
            (ext[a], ext[b])
        };
        let q = layout.quadrants();
        let (ul, ur, ll) = (size(q[0]), size(q[1]), size(q[2]));
        let col0 = ul.0.max(ll.0);
        let col1 = ur.0.max(0.5 * col0);
        let row0 = ul.1.max(ur.1);
        let row1 = ll.1;
        let pad = (f64::from(width) / 80.0).round().max(2.0);
        let s = (f64::from(width) - 3.0 * pad) / (col0 + col1);
        let th = f64::from(title_height);
        let height = (th + 3.0 * pad + s * (row0 + row1)).ceil();
        let place = |axis: Axis, cx: f64, cy: f64, cw: f64, ch: f64| {
            let (w, h) = size(axis);
            let (w, h) = ((w * s).round().max(1.0), (h * s).round().max(1.0));
            PlaneRect {
                axis,
                rect: Rect {
                    x: (cx + (cw - w) / 2.0).round(),
                    y: (cy + (ch - h) / 2.0).round(),
                    w,
                    h,
                },
            }
        };
        let (x0, x1) = (pad, 2.0 * pad + s * col0);
        let (y0, y1) = (th + pad, th + 2.0 * pad + s * row0);
        let planes = [
            place(q[0], x0, y0, s * col0, s * row0),
            place(q[1], x1, y0, s * col1, s * row0),
            place(q[2], x0, y1, s * col0, s * row1),
        ];
        Ok(PlaneLayout {
            width,
            height: height as u32,
            title: Rect {
                x: 0.0,
                y: 0.0,
                w: f64::from(width),
                h: th,
            },
            planes,
            info: Rect {
                x: x1,
                y: y1,
                w: s * col1,
                h: s * row1,
            },
            dims,
        })
    }

    /// The plane under pixel `(px, py)` and the voxel index it points at (the fixed axis's
    /// entry is `current`'s): what a click moves the point to.
    pub fn pick(&self, px: f64, py: f64, current: [usize; 3]) -> Option<(Axis, [usize; 3])> {
        self.planes.iter().find_map(|p| {
            if !p.rect.contains(px, py) {
                return None;
            }
            let (a, b) = p.axis.plane_axes();
            let r = &p.rect;
            let c = (((px - r.x) / r.w) * self.dims[a] as f64).floor() as usize;
            let row = (((py - r.y) / r.h) * self.dims[b] as f64).floor() as usize;
            let mut idx = current;
            idx[a] = c.min(self.dims[a] - 1);
            idx[b] = self.dims[b] - 1 - row.min(self.dims[b] - 1);
            Some((p.axis, idx))
        })
    }

    /// The pixel centre of voxel `(c, u)` (across, up) of the plane in `rect` for `axis`.
    pub fn voxel_center(&self, axis: Axis, c: usize, u: usize) -> (f64, f64) {
        let r = self
            .planes
            .iter()
            .find(|p| p.axis == axis)
            .map_or(self.info, |p| p.rect);
        let (a, b) = axis.plane_axes();
        let (na, nb) = (self.dims[a] as f64, self.dims[b] as f64);
        (
            r.x + (c as f64 + 0.5) * r.w / na,
            r.y + (nb - u as f64 - 0.5) * r.h / nb,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layout_geometry_and_pick() {
        let lay = PlaneLayout::new(
            [40, 20, 10],
            [1.0, 1.0, 2.0],
            Layout::CounterClockwise,
            400,
            0,
        )
        .unwrap();
        let [ul, ur, ll] = lay.planes;
        assert_eq!((ul.axis, ur.axis, ll.axis), (Axis::Y, Axis::X, Axis::Z));
        // proportions: x-z is 40 x 20 physical, x-y 40 x 20, y-z 20 x 20
        assert!((ul.rect.w / ul.rect.h - 2.0).abs() < 0.05);
        assert!((ur.rect.w / ur.rect.h - 1.0).abs() < 0.05);
        assert!((ll.rect.w / ll.rect.h - 2.0).abs() < 0.05);
        assert_eq!(ul.rect.w, ll.rect.w);
        assert!(ul.rect.y + ul.rect.h <= ll.rect.y);
        // pick the top-right voxel of the x-y plane
        let (ax, idx) = lay
            .pick(ll.rect.x + ll.rect.w - 0.5, ll.rect.y + 0.5, [1, 2, 3])
            .unwrap();
        assert_eq!(ax, Axis::Z);
        assert_eq!(idx, [39, 19, 3]);
        let (cx, cy) = lay.voxel_center(Axis::Z, 39, 19);
        assert_eq!(lay.pick(cx, cy, [0, 0, 3]).unwrap().1, [39, 19, 3]);
        assert!(lay.pick(0.0, 0.0, [0, 0, 0]).is_none());
        let cw = PlaneLayout::new([40, 20, 10], [1.0; 3], Layout::Clockwise, 400, 0).unwrap();
        assert_eq!(cw.planes[0].axis, Axis::X);
        assert_eq!(Layout::parse("cl").unwrap(), Layout::Clockwise);
        assert_eq!(Layout::parse("counter").unwrap(), Layout::CounterClockwise);
        assert!(Layout::parse("c").is_err());
        assert!(PlaneLayout::new([4, 4, 4], [1.0, 0.0, 1.0], Layout::Clockwise, 400, 0).is_err());
    }
}
