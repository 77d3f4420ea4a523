//! The camera: misc3d's view transform (`makeViewTransform` + `trans3dMat`, misc3d-notes §4
//! step 2) followed by an orthographic projection, plus orbit, zoom and pan.

use glam::{Mat3, Mat4, Vec2, Vec3, Vec4};

/// One rotation of misc3d's `screen` list.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Axis {
    /// Rotation in the (y, z) plane.
    X,
    /// Rotation in the (x, z) plane (misc3d uses minus the angle).
    Y,
    /// Rotation in the (x, y) plane.
    Z,
}

/// `draw_scene`'s default `screen = {"z": 40, "x": -60}`.
pub const DEFAULT_SCREEN: [(Axis, f32); 2] = [(Axis::Z, 40.0), (Axis::X, -60.0)];

/// misc3d's Givens rotation for one `screen` element (column-vector convention).
pub fn givens(axis: Axis, degrees: f32) -> Mat3 {
    let (i, j, t) = match axis {
        Axis::X => (1, 2, degrees),
        Axis::Y => (0, 2, -degrees),
        Axis::Z => (0, 1, degrees),
    };
    let t = t.to_radians();
    let mut m = [[0f32; 3]; 3]; // m[row][col]
    for (k, row) in m.iter_mut().enumerate() {
        row[k] = 1.0;
    }
    m[i][i] = t.cos();
    m[j][j] = t.cos();
    m[j][i] = t.sin();
    m[i][j] = -t.sin();
    Mat3::from_cols(
        Vec3::new(m[0][0], m[1][0], m[2][0]),
        Vec3::new(m[0][1], m[1][1], m[2][1]),
        Vec3::new(m[0][2], m[1][2], m[2][2]),
    )
}

/// The rotation `T_last ... T_first` of a `screen` list.
pub fn screen_rotation(screen: &[(Axis, f32)]) -> Mat3 {
    screen
        .iter()
        .fold(Mat3::IDENTITY, |acc, &(a, d)| givens(a, d) * acc)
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
    /// The data box, for refitting the plot range.
    lo: Vec3,
    hi: Vec3,
    initial: Option<Box<Camera>>,
}

impl Camera {
    /// misc3d's view of data ranges `ranges` with the given `screen` rotations and `scale`.
    pub fn misc3d(ranges: [[f32; 3]; 2], screen: &[(Axis, f32)], scale: bool) -> Self {
        let lo = Vec3::from(ranges[0]);
        let hi = Vec3::from(ranges[1]);
        let mid = (lo + hi) * 0.5;
        let mut half = (hi - lo) * 0.5;
        // A zero range (a flat surface) would divide by zero: misc3d gives NaN there; use 1.
        let max = half.max_element().max(f32::MIN_POSITIVE);
        half = half.map(|h| if h > 0.0 { h } else { max });
        if !scale {
            half = Vec3::splat(half.max_element());
        }
        let rotation = screen_rotation(screen);
        let mut cam = Camera {
            mid,
            half,
            rotation,
            rr_mid: 0.0,
            rr_half: 1.0,
            zoom: 1.0,
            pan: Vec2::ZERO,
            distance: 0.0,
            lo,
            hi,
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

    /// View coordinates through misc3d's perspective `rot.mat` (the homogeneous row
    /// `(0, 0, -1, 1/d)`: x, y **and** z divided by `1/d - z`), as its plot range `rr` sees the
    /// box corners; triangles keep their z for depth.
    pub fn project(&self, v: Vec3) -> Vec3 {
        if self.distance > 0.0 {
            v / (1.0 / self.distance - v.z)
        } else {
            v
        }
    }

    /// Sets `rr` and the initial camera: the range over x, y and z of the 8 transformed (and
    /// projected) corners of the data box.
    fn fit(&mut self) {
        let (lo, hi) = (self.lo, self.hi);
        let cam = self;
        let (mut a, mut b) = (f32::INFINITY, f32::NEG_INFINITY);
        for k in 0..8 {
            let c = Vec3::new(
                if k & 1 == 0 { lo.x } else { hi.x },
                if k & 2 == 0 { lo.y } else { hi.y },
                if k & 4 == 0 { lo.z } else { hi.z },
            );
            let v = cam.project(cam.to_view(c));
            a = a.min(v.min_element());
            b = b.max(v.max_element());
        }
        cam.rr_mid = 0.5 * (a + b);
        cam.rr_half = 0.5 * (b - a) * 1.08;
        if cam.rr_half <= 0.0 || !cam.rr_half.is_finite() {
            cam.rr_half = 1.0;
        }
        cam.initial = None;
        cam.initial = Some(Box::new(cam.clone()));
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
        let r = screen_rotation(&DEFAULT_SCREEN);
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
