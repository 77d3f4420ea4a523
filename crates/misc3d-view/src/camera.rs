//! The camera: misc3d's view transform (`makeViewTransform` + `trans3dMat`, misc3d-notes §4
//! step 2; computed by `misc3d_core::view` in f64 and held here in f32) followed by an
//! orthographic or perspective projection, plus orbit, zoom and pan.

use glam::{Mat3, Mat4, Vec2, Vec3, Vec4};
use misc3d_core::view as core_view;

/// One rotation of misc3d's `screen` list (core's: `X` turns the (y, z) plane, `Y` the (x, z)
/// plane by minus the angle, `Z` the (x, y) plane).
pub use misc3d_core::view::Axis;

/// `draw_scene`'s default `screen = {"z": 40, "x": -60}`.
pub const DEFAULT_SCREEN: [(Axis, f32); 2] = [(Axis::Z, 40.0), (Axis::X, -60.0)];

/// misc3d's view of `ranges` (`misc3d_core::view::view_transform` in f64, aspect 1): the
/// matrix, and its parts in f32, `view = rotation · (x − mid) / half`. Ranges core refuses (not
/// finite, or min > max) get the view of the box [−1, 1]³.
fn misc3d_view(
    ranges: &core_view::Ranges,
    screen: &[(Axis, f32)],
    scale: bool,
) -> (core_view::Mat4, Vec3, Vec3, Mat3) {
    let screen: Vec<(Axis, f64)> = screen.iter().map(|&(a, d)| (a, f64::from(d))).collect();
    let view = |r: &core_view::Ranges| {
        core_view::view_transform(r, scale, [1.0, 1.0], &screen, &core_view::IDENTITY)
    };
    let m = view(ranges)
        .or_else(|_| view(&[[-1.0, 1.0]; 3]))
        .unwrap_or(core_view::IDENTITY);
    // m = [R diag(1 / half) | −R diag(1 / half) mid] with R orthonormal: column k of the linear
    // part has length 1 / half_k
    let half: [f64; 3] =
        std::array::from_fn(|k| 1.0 / (0..3).map(|i| m[i][k] * m[i][k]).sum::<f64>().sqrt());
    let r = |i: usize, k: usize| m[i][k] * half[k];
    // mid / half = −Rᵀ t
    let mid: [f64; 3] =
        std::array::from_fn(|k| -half[k] * (0..3).map(|i| r(i, k) * m[i][3]).sum::<f64>());
    let f = |v: [f64; 3]| Vec3::new(v[0] as f32, v[1] as f32, v[2] as f32);
    let rotation = Mat3::from_cols(
        f([r(0, 0), r(1, 0), r(2, 0)]),
        f([r(0, 1), r(1, 1), r(2, 1)]),
        f([r(0, 2), r(1, 2), r(2, 2)]),
    );
    (m, f(mid), f(half), rotation)
}

/// Camera state of one view.
#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    /// Midpoints of the data ranges.
    pub mid: Vec3,
    /// Half-ranges used for scaling (per axis, or all equal to the largest when `scale = false`).
    pub half: Vec3,
    /// Current rotation (view coordinates = `rotation * (x - mid) / half`).
    pub rotation: Mat3,
    /// Centre and half-width of the plot range `rr` of the initial view.
    pub rr_mid: f32,
    /// Half width of `rr`, expanded by R's 4 % of the range at each end (`par("usr")`).
    pub rr_half: f32,
    /// Zoom factor (> 1 magnifies).
    pub zoom: f32,
    /// Pan offset in normalised device coordinates.
    pub pan: Vec2,
    /// misc3d's perspective `distance` (0 = orthographic): the eye sits at `z = 1 / distance`
    /// in view coordinates, `x' = x / (1/d - z)`, `y' = y / (1/d - z)` (after lighting).
    pub distance: f32,
    /// The data ranges and misc3d's view matrix of the first view (f64), for fitting the plot
    /// range.
    ranges: core_view::Ranges,
    matrix: core_view::Mat4,
    initial: Option<Box<Camera>>,
}

impl Camera {
    /// misc3d's view of data ranges `ranges` with the given `screen` rotations and `scale`.
    pub fn misc3d(ranges: [[f32; 3]; 2], screen: &[(Axis, f32)], scale: bool) -> Self {
        let ranges: core_view::Ranges =
            std::array::from_fn(|k| [f64::from(ranges[0][k]), f64::from(ranges[1][k])]);
        let (matrix, mid, half, rotation) = misc3d_view(&ranges, screen, scale);
        let mut cam = Camera {
            mid,
            half,
            rotation,
            rr_mid: 0.0,
            rr_half: 1.0,
            zoom: 1.0,
            pan: Vec2::ZERO,
            distance: 0.0,
            ranges,
            matrix,
            initial: None,
        };
        cam.fit();
        cam
    }

    /// The same first view in perspective with misc3d's `distance` in [0, 1] (0 keeps it
    /// orthographic); the plot range is refitted to the projected box, as misc3d does.
    pub fn with_perspective(mut self, distance: f32) -> Self {
        self.distance = if distance.is_finite() {
            distance.clamp(0.0, 1.0)
        } else {
            0.0
        };
        self.fit();
        self
    }

    /// Sets `rr` and the initial camera: misc3d's plot range (`misc3d_core::view::View`'s
    /// `range`: over x, y and z of the 8 corners of the data box through the view matrix and
    /// the perspective), expanded by R's 4 % at each end.
    fn fit(&mut self) {
        let d = f64::from(self.distance);
        let [a, b] =
            core_view::View::new(&self.ranges, self.matrix, d).map_or([-1.0, 1.0], |v| v.range);
        self.rr_mid = (0.5 * (a + b)) as f32;
        self.rr_half = (0.5 * (b - a) * 1.08) as f32;
        self.initial = None;
        self.initial = Some(Box::new(self.clone()));
    }

    /// `draw_scene`'s default camera for these ranges.
    pub fn default_for(ranges: [[f32; 3]; 2]) -> Self {
        Self::misc3d(ranges, &DEFAULT_SCREEN, true)
    }

    /// Data coordinates to view coordinates (viewer at +z).
    pub fn to_view(&self, p: Vec3) -> Vec3 {
        self.rotation * ((p - self.mid) / self.half)
    }

    /// The 4x4 data-to-view matrix (misc3d's `rot.mat` without perspective).
    pub fn view_matrix(&self) -> Mat4 {
        let scale = Mat4::from_scale(self.half.recip());
        let translate = Mat4::from_translation(-self.mid);
        Mat4::from_mat3(self.rotation) * scale * translate
    }

    /// Radius of the normalised data box: depth values stay within it under any rotation.
    pub fn depth_radius(&self) -> f32 {
        // every axis of the data maps into [-1, 1] (or a part of it when `scale = false`)
        3f32.sqrt() * 1.01
    }

    /// View coordinates to clip space for a viewport of `width` x `height` pixels: the plot range
    /// `rr` fills the shorter side, as in a square R plot.
    pub fn projection(&self, width: u32, height: u32) -> Mat4 {
        let (w, h) = (width.max(1) as f32, height.max(1) as f32);
        let s = self.zoom / self.rr_half;
        let (sx, sy) = if w >= h {
            (s * h / w, s)
        } else {
            (s, s * w / h)
        };
        let r = self.depth_radius();
        if self.distance > 0.0 {
            // misc3d's perspective: w = 1/d - z, ndc.xy = s (xy / w - rr_mid) + pan, and a
            // depth a + b / w that maps z = +r (near, clamped in front of the eye) to 0 and
            // z = -r to 1
            let e = 1.0 / self.distance;
            let near = r.min(0.98 * e);
            let b = -(e + r) * (e - near) / (r + near);
            let a = -b / (e - near);
            let (cx, cy) = (
                -sx * self.rr_mid + self.pan.x,
                -sy * self.rr_mid + self.pan.y,
            );
            return Mat4::from_cols(
                Vec4::new(sx, 0.0, 0.0, 0.0),
                Vec4::new(0.0, sy, 0.0, 0.0),
                Vec4::new(-cx, -cy, -a, -1.0),
                Vec4::new(cx * e, cy * e, a * e + b, e),
            );
        }
        // depth: z = +r (nearest) -> 0, z = -r -> 1
        Mat4::from_cols(
            Vec4::new(sx, 0.0, 0.0, 0.0),
            Vec4::new(0.0, sy, 0.0, 0.0),
            Vec4::new(0.0, 0.0, -0.5 / r, 0.0),
            Vec4::new(
                -sx * self.rr_mid + self.pan.x,
                -sy * self.rr_mid + self.pan.y,
                0.5,
                1.0,
            ),
        )
    }

    /// Rotates the view by a mouse drag of `(dx, dy)` pixels (trackball-like: about the
    /// screen's y axis for horizontal motion and its x axis for vertical motion).
    pub fn orbit(&mut self, dx: f32, dy: f32) {
        let k = 0.5f32; // degrees per pixel
        let ry = Mat3::from_rotation_y((dx * k).to_radians());
        let rx = Mat3::from_rotation_x((dy * k).to_radians());
        self.rotation = rx * ry * self.rotation;
    }

    /// Zooms by `factor` (> 1 magnifies), clamped to a sane range.
    pub fn zoom_by(&mut self, factor: f32) {
        if factor.is_finite() && factor > 0.0 {
            self.zoom = (self.zoom * factor).clamp(0.02, 200.0);
        }
    }

    /// Pans by a drag of `(dx, dy)` pixels in a viewport of `width` x `height`.
    pub fn pan_by(&mut self, dx: f32, dy: f32, width: f32, height: f32) {
        self.pan += Vec2::new(2.0 * dx / width.max(1.0), -2.0 * dy / height.max(1.0));
    }

    /// Back to the first camera.
    pub fn reset(&mut self) {
        if let Some(init) = self.initial.clone() {
            *self = *init;
            self.initial = Some(Box::new(self.clone()));
        }
    }

    /// Whether this is the first camera (no orbit, zoom or pan since).
    pub fn is_initial(&self) -> bool {
        match &self.initial {
            Some(i) => i.rotation == self.rotation && i.zoom == self.zoom && i.pan == self.pan,
            None => true,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_rotation_matches_misc3d() {
        // misc3d: z 40 first, then x -60; check one transformed axis by hand
        let r = Camera::misc3d([[-1.0; 3], [1.0; 3]], &DEFAULT_SCREEN, true).rotation;
        let (c4, s4) = (40f32.to_radians().cos(), 40f32.to_radians().sin());
        let (c6, s6) = ((-60f32).to_radians().cos(), (-60f32).to_radians().sin());
        // x axis after Rz: (c4, s4, 0); after Rx(-60): (c4, c6*s4, s6*s4)
        let x = r * Vec3::X;
        assert!((x - Vec3::new(c4, c6 * s4, s6 * s4)).length() < 1e-6, "{x}");
        // z axis: Rz keeps it, Rx: (0, -s6, c6)
        let z = r * Vec3::Z;
        assert!((z - Vec3::new(0.0, -s6, c6)).length() < 1e-6, "{z}");
    }

    #[test]
    fn parts_and_plot_range_are_cores_view() {
        // per-axis and common scaling, a flat axis, perspective: the f32 parts map points as
        // core's f64 matrix does, and rr is core's plot range expanded by 4 % at each end
        let screen = [(Axis::Y, 25.0), (Axis::X, -70.0), (Axis::Z, 10.0)];
        for (lo, hi) in [
            ([0.0, 10.0, -1.0], [2.0, 30.0, 1.0]),
            ([-3.0, 5.0, 2.0], [1.0, 5.0, 9.0]),
        ] {
            for scale in [true, false] {
                for d in [0.0, 0.4] {
                    let c = Camera::misc3d([lo, hi], &screen, scale).with_perspective(d);
                    let r: core_view::Ranges =
                        std::array::from_fn(|k| [f64::from(lo[k]), f64::from(hi[k])]);
                    let s64: Vec<(Axis, f64)> =
                        screen.iter().map(|&(a, g)| (a, f64::from(g))).collect();
                    let m = core_view::view_transform(
                        &r,
                        scale,
                        [1.0, 1.0],
                        &s64,
                        &core_view::IDENTITY,
                    )
                    .unwrap();
                    for p in [lo, hi, [0.5, 7.0, 3.0], [-2.0, 20.0, 0.0]] {
                        let want = core_view::apply(&m, p.map(f64::from));
                        let got = c.view_matrix().transform_point3(Vec3::from(p));
                        for k in 0..3 {
                            assert!((f64::from(got[k]) - want[k]).abs() < 1e-5, "{got} {want:?}");
                        }
                    }
                    let v = core_view::View::new(&r, m, f64::from(d)).unwrap();
                    let (mid, half) = (
                        (v.range[0] + v.range[1]) / 2.0,
                        (v.range[1] - v.range[0]) / 2.0,
                    );
                    assert!((f64::from(c.rr_mid) - mid).abs() < 1e-6);
                    assert!((f64::from(c.rr_half) - 1.08 * half).abs() < 1e-6);
                }
            }
        }
    }

    #[test]
    fn ranges_map_to_unit_box_and_reset_restores() {
        let mut c = Camera::misc3d([[0.0, 10.0, -1.0], [2.0, 30.0, 1.0]], &[], true);
        assert!((c.to_view(Vec3::new(2.0, 30.0, 1.0)) - Vec3::ONE).length() < 1e-6);
        assert!((c.to_view(Vec3::new(0.0, 10.0, -1.0)) + Vec3::ONE).length() < 1e-6);
        let m = c.view_matrix().transform_point3(Vec3::new(1.0, 20.0, 0.0));
        assert!(m.length() < 1e-6);
        c.orbit(30.0, -12.0);
        c.zoom_by(2.0);
        c.pan_by(5.0, 5.0, 100.0, 100.0);
        assert!(!c.is_initial());
        c.reset();
        assert!(c.is_initial());
        assert_eq!(c.zoom, 1.0);
    }
}
