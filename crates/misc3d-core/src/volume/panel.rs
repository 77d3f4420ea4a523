//! misc3d's three-plane `slices3d` picture: the planes, crosshairs, title and the lower-right
//! panel of index and values.

use super::bins::ColorScale;
use super::layout::{Layout, PlaneLayout, Rect};
use super::picture::{blit, Picture};
use super::slice::{extract_slice, paint_slice, Axis, Overlay, Slice};
use super::text::{draw_text, text_width};
use super::voxels::Voxels;
use crate::error::{Error, Result};

/// What to draw in a three-plane picture.
#[derive(Debug, Clone)]
pub struct SlicesStyle {
    /// The base volume's colours and limits.
    pub scale1: ColorScale,
    /// The overlay's colours and limits (used when an overlay volume is given).
    pub scale2: Option<ColorScale>,
    /// The overlay's opacity.
    pub alpha: f64,
    /// Draw crosshairs through the current point.
    pub cross: bool,
    /// Title (empty: no title band).
    pub main: String,
    /// Background colour (unpainted voxels show it).
    pub bg: [f64; 4],
    /// Voxel spacing `(dx, dy, dz)`.
    pub spacing: [f64; 3],
    /// Which quadrant shows which plane.
    pub layout: Layout,
    /// Picture width in pixels.
    pub width: u32,
}

/// Title band height for a picture `width` pixels wide.
pub fn title_height(width: u32, main: &str) -> u32 {
    if main.is_empty() {
        0
    } else {
        (f64::from(width) / 20.0).round().max(12.0) as u32
    }
}

/// Crosshair colour: green shows on both grey and heat scales.
const CROSS: [f64; 4] = [0.0, 1.0, 0.0, 1.0];
const FRAME: [f64; 4] = [0.0, 0.0, 0.0, 1.0];

fn check_index(dims: [usize; 4], index: [usize; 4]) -> Result<()> {
    for a in 0..4 {
        if index[a] >= dims[a] {
            return Err(Error::value(
                "index",
                format!("{index:?} lies outside the volume of shape {dims:?}"),
            ));
        }
    }
    Ok(())
}

/// Checks that an overlay matches the base volume: the same spatial shape, and 3D or the same
/// number of time points.
///
/// # Errors
/// `Error::Shape` naming `vol2`.
pub fn check_overlay(vol1: &dyn Voxels, vol2: &dyn Voxels) -> Result<()> {
    let (a, b) = (vol1.dims(), vol2.dims());
    if a[..3] != b[..3] || (vol2.is_4d() && a[3] != b[3]) {
        return Err(Error::shape(
            "vol2",
            format!(
                "must have vol1's shape {:?} (or its first three dims), got {:?}",
                &a[..if vol1.is_4d() { 4 } else { 3 }],
                &b[..if vol2.is_4d() { 4 } else { 3 }]
            ),
        ));
    }
    Ok(())
}

/// The painted colours of one plane at `index` (the overlay read at the same time point, or its
/// only one when it is 3D).
///
/// # Errors
/// As [`extract_slice`], [`check_overlay`].
pub fn plane_colors(
    vol1: &dyn Voxels,
    vol2: Option<&dyn Voxels>,
    style: &SlicesStyle,
    axis: Axis,
    index: [usize; 4],
) -> Result<(Slice, Vec<[f64; 4]>)> {
    let t = index[3];
    let s1 = extract_slice(vol1, axis, index[axis.index()], t)?;
    let colors = match (vol2, &style.scale2) {
        (Some(v2), Some(sc2)) => {
            let t2 = if v2.is_4d() { t } else { 0 };
            let s2 = extract_slice(v2, axis, index[axis.index()], t2)?;
            paint_slice(
                &s1,
                &style.scale1,
                Some(Overlay {
                    slice: &s2,
                    scale: sc2,
                    alpha: style.alpha,
                }),
            )?
        }
        _ => paint_slice(&s1, &style.scale1, None)?,
    };
    Ok((s1, colors))
}

/// Draws misc3d's three-plane view of `vol1` (and the overlay `vol2`) through `index`
/// (`(i, j, k, t)`, `t = 0` for 3D data) into a picture.
///
/// # Errors
/// `Error::Value` for an index outside the volume or bad spacing; `Error::Shape` when `vol2`
/// does not match `vol1`.
pub fn render_slices(
    vol1: &dyn Voxels,
    vol2: Option<&dyn Voxels>,
    style: &SlicesStyle,
    index: [usize; 4],
) -> Result<(Picture, PlaneLayout)> {
    let dims = vol1.dims();
    if let Some(v2) = vol2 {
        check_overlay(vol1, v2)?;
    }
    check_index(dims, index)?;
    let lay = PlaneLayout::new(
        [dims[0], dims[1], dims[2]],
        style.spacing,
        style.layout,
        style.width,
        title_height(style.width, &style.main),
    )?;
    let mut pic = Picture::new(lay.width, lay.height, style.bg);
    let font_px = (f64::from(style.width) / 45.0).max(9.0);
    for p in &lay.planes {
        let (slice, colors) = plane_colors(vol1, vol2, style, p.axis, index)?;
        blit(&mut pic, p.rect, &colors, slice.width, slice.height);
        let r = p.rect;
        frame(&mut pic, r);
        if style.cross {
            let (a, b) = p.axis.plane_axes();
            let (cx, cy) = lay.voxel_center(p.axis, index[a], index[b]);
            for py in r.y as i64..(r.y + r.h) as i64 {
                pic.blend(cx.floor() as i64, py, CROSS, 1.0);
            }
            for px in r.x as i64..(r.x + r.w) as i64 {
                pic.blend(px, cy.floor() as i64, CROSS, 1.0);
            }
        }
    }
    if !style.main.is_empty() {
        let px = lay.title.h * 0.6;
        let w = text_width(&style.main, px);
        draw_text(
            &mut pic,
            &style.main,
            ((f64::from(lay.width) - w) / 2.0).max(0.0),
            lay.title.h * 0.8,
            px,
            FRAME,
        );
    }
    let v1 = vol1.get(index[0], index[1], index[2], index[3]);
    let mut lines = vec![format!("index ({}, {}, {})", index[0], index[1], index[2])];
    for p in &lay.planes {
        lines.push(match p.axis {
            Axis::X => format!("y-z plane at x = {}", index[0]),
            Axis::Y => format!("x-z plane at y = {}", index[1]),
            Axis::Z => format!("x-y plane at z = {}", index[2]),
        });
    }
    if vol1.is_4d() {
        lines.push(format!("t = {} of {}", index[3], dims[3]));
    }
    lines.push(format!("vol1 = {}", fmt_value(v1)));
    if let Some(v2) = vol2 {
        let t2 = if v2.is_4d() { index[3] } else { 0 };
        lines.push(format!(
            "vol2 = {}",
            fmt_value(v2.get(index[0], index[1], index[2], t2))
        ));
    }
    for (n, l) in lines.iter().enumerate() {
        draw_text(
            &mut pic,
            l,
            lay.info.x + 4.0,
            lay.info.y + font_px * 1.4 * (n as f64 + 1.0),
            font_px,
            FRAME,
        );
    }
    Ok((pic, lay))
}

/// A voxel value as the viewer and pictures print it.
pub fn fmt_value(v: f64) -> String {
    if v.is_nan() {
        "NaN".into()
    } else if v == v.trunc() && v.abs() < 1e9 {
        format!("{v:.0}")
    } else if v.abs() >= 1e-3 && v.abs() < 1e5 {
        format!("{v:.4}")
    } else {
        format!("{v:.4e}")
    }
}

fn frame(pic: &mut Picture, r: Rect) {
    let (x0, y0) = (r.x as i64 - 1, r.y as i64 - 1);
    let (x1, y1) = ((r.x + r.w) as i64, (r.y + r.h) as i64);
    for x in x0..=x1 {
        pic.blend(x, y0, FRAME, 1.0);
        pic.blend(x, y1, FRAME, 1.0);
    }
    for y in y0..=y1 {
        pic.blend(x0, y, FRAME, 1.0);
        pic.blend(x1, y, FRAME, 1.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::grid_volume;
    use crate::volume::Strided;

    #[test]
    fn picture_has_planes_title_and_cross() {
        let n = 8;
        let d = grid_volume(n, |i, _, _| i as f64);
        let v = Strided::c_order(&d, &[n, n, n]).unwrap();
        let gray: Vec<[f64; 4]> = (0..8)
            .map(|i| {
                let g = f64::from(i) / 7.0;
                [g, g, g, 1.0]
            })
            .collect();
        let style = SlicesStyle {
            scale1: ColorScale::new(gray, (0.0, 7.0), "rlim1").unwrap(),
            scale2: None,
            alpha: 1.0,
            cross: true,
            main: "Title".into(),
            bg: [1.0, 1.0, 1.0, 1.0],
            spacing: [1.0; 3],
            layout: Layout::CounterClockwise,
            width: 200,
        };
        let (pic, lay) = render_slices(&v, None, &style, [2, 3, 4, 0]).unwrap();
        assert_eq!(pic.rgba.len(), (pic.width * pic.height * 4) as usize);
        let px = |x: f64, y: f64| {
            let n = (y as usize * pic.width as usize + x as usize) * 4;
            [
                pic.rgba[n],
                pic.rgba[n + 1],
                pic.rgba[n + 2],
                pic.rgba[n + 3],
            ]
        };
        // x-y plane: voxel (5, 0) has value 5 -> gray 5/7
        let (cx, cy) = lay.voxel_center(Axis::Z, 5, 0);
        let g = (5.0f64 / 7.0 * 255.0).round() as u8;
        assert_eq!(px(cx, cy), [g, g, g, 255]);
        // crosshair through i = 2 on the x-y plane
        let (cx, _) = lay.voxel_center(Axis::Z, 2, 0);
        assert_eq!(px(cx, cy), [0, 255, 0, 255]);
        // the title left dark pixels in the title band
        let dark = (0..pic.width)
            .flat_map(|x| (0..lay.title.h as u32).map(move |y| (x, y)))
            .filter(|&(x, y)| px(f64::from(x), f64::from(y))[0] < 128)
            .count();
        assert!(dark > 10, "title not drawn");
        assert!(render_slices(&v, None, &style, [8, 0, 0, 0]).is_err());
    }
}
