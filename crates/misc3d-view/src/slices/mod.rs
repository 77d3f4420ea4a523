//! slices3d's panel: the three orthogonal planes of a volume through the current point, laid out
//! as misc3d's `layout` says, with crosshairs, sliders for the indices (and the fourth index of
//! 4D data), click-to-move, the voxel values under the cursor, and an optional overlay volume.
//!
//! Each plane is a texture that is re-uploaded only when its slice changes (its index, the time
//! point), never the whole volume per frame; crosshairs and labels are painted by egui on top.
//! The pixel geometry and colours come from `misc3d_core::volume`, so the panel and the
//! software picture (`slices3d(engine="standard")`) agree.

use std::time::{Duration, Instant};

use egui::{
    pos2, vec2, Align2, Color32, ColorImage, FontId, Rect, Sense, Stroke, StrokeKind,
    TextureHandle, TextureOptions,
};
use misc3d_core::color;
use misc3d_core::volume::{
    self as vol, Axis, ColorScale, Layout, PlaneLayout, SlicesStyle, Voxels,
};

/// A volume held by the viewer: f32 values, C order `(nx, ny, nz)` (z fastest), frames of 4D
/// data one after another.
#[derive(Debug, Clone, PartialEq)]
pub struct VolumeData {
    data: Vec<f32>,
    dims: [usize; 3],
    frames: usize,
    four_d: bool,
}

impl VolumeData {
    /// Wraps `data` of `frames` C-order `(nx, ny, nz)` frames; `four_d` says whether the data
    /// had a fourth axis (a slider is shown for it).
    ///
    /// # Errors
    /// When the length does not match or an axis is empty.
    pub fn new(
        data: Vec<f32>,
        dims: [usize; 3],
        frames: usize,
        four_d: bool,
    ) -> Result<Self, String> {
        let n = dims.iter().product::<usize>() * frames;
        if n == 0 || n != data.len() {
            return Err(format!(
                "volume: shape {dims:?} x {frames} frames needs {n} values, got {}",
                data.len()
            ));
        }
        Ok(VolumeData {
            data,
            dims,
            frames,
            four_d: four_d || frames > 1,
        })
    }
}

impl Voxels for VolumeData {
    fn dims(&self) -> [usize; 4] {
        [self.dims[0], self.dims[1], self.dims[2], self.frames]
    }
    #[inline]
    fn get(&self, i: usize, j: usize, k: usize, t: usize) -> f64 {
        let [_, ny, nz] = self.dims;
        let nx = self.dims[0];
        f64::from(self.data[((t * nx + i) * ny + j) * nz + k])
    }
    fn is_4d(&self) -> bool {
        self.four_d
    }
}

/// What the panel shows besides the volumes (misc3d's `slices3d` arguments).
#[derive(Debug, Clone)]
pub struct SlicesOptions {
    /// Colours and limits of `vol1`, of the overlay, opacity, crosshairs, title, spacing and
    /// layout (the picture width is ignored: `scale` sizes the panel).
    pub style: SlicesStyle,
    /// The panel is `800 * scale` points wide (at most the available width).
    pub scale: f32,
    /// The starting point `(i, j, k, t)`; `None` = the centre, `t = 0`.
    pub index: Option<[usize; 4]>,
}

impl SlicesOptions {
    /// misc3d's defaults for `vol1` (grey colours over its range), titled `main`.
    ///
    /// # Errors
    /// When the volume has no finite values.
    pub fn defaults(vol1: &dyn Voxels, main: &str) -> Result<Self, String> {
        let gray = color::gray_colors(512, 0.3, 0.9, 2.2, None)
            .iter()
            .map(|c| color::parse_color(c, "col1"))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| e.to_string())?;
        let lim = vol::resolve_limits((f64::NEG_INFINITY, f64::INFINITY), vol1, "rlim1")
            .map_err(|e| e.to_string())?;
        let scale1 = ColorScale::new(gray, lim, "rlim1").map_err(|e| e.to_string())?;
        Ok(SlicesOptions {
            style: SlicesStyle {
                scale1,
                scale2: None,
                alpha: 1.0,
                cross: true,
                main: main.to_string(),
                bg: [1.0, 1.0, 1.0, 1.0],
                spacing: [1.0; 3],
                layout: Layout::CounterClockwise,
                width: 640,
            },
            scale: 0.8,
            index: None,
        })
    }
}

/// The slices panel's state.
pub struct SlicesPanel {
    vol1: VolumeData,
    vol2: Option<VolumeData>,
    opts: SlicesOptions,
    index: [usize; 4],
    textures: [Option<TextureHandle>; 3],
    dirty: [bool; 3],
    hover: Option<[usize; 3]>,
    uploads: usize,
    last_update: Duration,
    area: Option<(egui::Pos2, PlaneLayout)>,
}

impl std::fmt::Debug for SlicesPanel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SlicesPanel")
            .field("dims", &self.vol1.dims())
            .field("index", &self.index)
            .field("uploads", &self.uploads)
            .finish()
    }
}

const CROSS: Color32 = Color32::from_rgb(0, 255, 0);

impl SlicesPanel {
    /// A panel for `vol1` (and the overlay `vol2`).
    ///
    /// # Errors
    /// When `vol2` does not match `vol1` or the starting index lies outside.
    pub fn new(
        vol1: VolumeData,
        vol2: Option<VolumeData>,
        opts: SlicesOptions,
    ) -> Result<Self, String> {
        if let Some(v2) = &vol2 {
            vol::check_overlay(&vol1, v2).map_err(|e| e.to_string())?;
        }
        let d = vol1.dims();
        let index = opts.index.unwrap_or([d[0] / 2, d[1] / 2, d[2] / 2, 0]);
        if (0..4).any(|a| index[a] >= d[a]) {
            return Err(format!("index: {index:?} lies outside the volume {d:?}"));
        }
        Ok(SlicesPanel {
            vol1,
            vol2,
            opts,
            index,
            textures: [None, None, None],
            dirty: [true; 3],
            hover: None,
            uploads: 0,
            last_update: Duration::ZERO,
            area: None,
        })
    }

    /// The current point `(i, j, k, t)`.
    pub fn index(&self) -> [usize; 4] {
        self.index
    }

    /// The software picture of the current point (`misc3d_core::volume::render_slices`, the
    /// standard engine's `slices3d` picture).
    pub fn picture(&self) -> Result<image::RgbaImage, String> {
        use misc3d_core::volume::Voxels;
        let (pic, _) = misc3d_core::volume::render_slices(
            &self.vol1,
            self.vol2.as_ref().map(|v| v as &dyn Voxels),
            &self.opts.style,
            self.index,
        )
        .map_err(|e| e.to_string())?;
        image::RgbaImage::from_raw(pic.width, pic.height, pic.rgba)
            .ok_or_else(|| "bad slices picture".to_string())
    }

    /// Moves the point; only the planes whose slice changed are re-uploaded.
    pub fn set_index(&mut self, index: [usize; 4]) {
        let d = self.vol1.dims();
        let new = [0, 1, 2, 3].map(|a| index[a].min(d[a] - 1));
        self.mark(self.index, new);
        self.index = new;
    }

    /// The voxel under the cursor in the last frame.
    pub fn hovered(&self) -> Option<[usize; 3]> {
        self.hover
    }

    /// How many plane textures have been uploaded so far.
    pub fn uploads(&self) -> usize {
        self.uploads
    }

    /// Time spent extracting, colouring and uploading slices in the last frame that changed one.
    pub fn last_update(&self) -> Duration {
        self.last_update
    }

    /// Where the planes were painted in the last frame: the top-left corner of the painted area
    /// (egui points) and the layout within it.
    pub fn area(&self) -> Option<&(egui::Pos2, PlaneLayout)> {
        self.area.as_ref()
    }

    /// The screen position of the centre of voxel `(c, u)` (across, up) on `axis`'s plane.
    pub fn voxel_pos(&self, axis: Axis, c: usize, u: usize) -> Option<egui::Pos2> {
        let (o, lay) = self.area.as_ref()?;
        let (x, y) = lay.voxel_center(axis, c, u);
        Some(pos2(o.x + x as f32, o.y + y as f32))
    }

    fn mark(&mut self, old: [usize; 4], new: [usize; 4]) {
        if old[3] != new[3] {
            self.dirty = [true; 3];
        }
        for a in 0..3 {
            if old[a] != new[a] {
                self.dirty[a] = true;
            }
        }
    }

    /// The values of both volumes at a voxel, as the panel prints them.
    pub fn describe(&self, idx: [usize; 3]) -> String {
        let t = self.index[3];
        let mut s = format!(
            "({}, {}, {}): vol1 = {}",
            idx[0],
            idx[1],
            idx[2],
            vol::fmt_value(self.vol1.get(idx[0], idx[1], idx[2], t))
        );
        if let Some(v2) = &self.vol2 {
            let t2 = if v2.is_4d() { t } else { 0 };
            s += &format!(
                ", vol2 = {}",
                vol::fmt_value(v2.get(idx[0], idx[1], idx[2], t2))
            );
        }
        s
    }

    fn refresh(&mut self, ctx: &egui::Context) {
        if !self.dirty.iter().any(|&d| d) {
            return;
        }
        let start = Instant::now();
        for axis in Axis::ALL {
            let a = axis.index();
            if !self.dirty[a] {
                continue;
            }
            let v2 = self.vol2.as_ref().map(|v| v as &dyn Voxels);
            let Ok((slice, colors)) =
                vol::plane_colors(&self.vol1, v2, &self.opts.style, axis, self.index)
            else {
                continue;
            };
            let bg = self.opts.style.bg;
            let mut rgba = Vec::with_capacity(colors.len() * 4);
            for c in &colors {
                // unpainted voxels show the background, as in the software picture
                let a = c[3];
                for ch in 0..3 {
                    let v = c[ch] * a + bg[ch] * (1.0 - a);
                    rgba.push((v.clamp(0.0, 1.0) * 255.0).round() as u8);
                }
                rgba.push(((a + bg[3] * (1.0 - a)).clamp(0.0, 1.0) * 255.0).round() as u8);
            }
            let img = ColorImage::from_rgba_unmultiplied([slice.width, slice.height], &rgba);
            match &mut self.textures[a] {
                // same size: overwrite in place (egui-wgpu then writes into the existing
                // texture instead of creating a new one and its bind group)
                Some(t) if t.size() == img.size => {
                    t.set_partial([0, 0], img, TextureOptions::NEAREST);
                }
                Some(t) => t.set(img, TextureOptions::NEAREST),
                None => {
                    self.textures[a] = Some(ctx.load_texture(
                        format!("slices3d-{a}"),
                        img,
                        TextureOptions::NEAREST,
                    ));
                }
            }
            self.dirty[a] = false;
            self.uploads += 1;
        }
        self.last_update = start.elapsed();
    }

    /// Draws the panel into `ui` and handles its input.
    pub fn ui(&mut self, ui: &mut egui::Ui) {
        let d = self.vol1.dims();
        if !self.opts.style.main.is_empty() {
            ui.heading(self.opts.style.main.clone());
        }
        let old = self.index;
        ui.horizontal_wrapped(|ui| {
            for (a, name) in ["x", "y", "z"].iter().enumerate() {
                ui.add(egui::Slider::new(&mut self.index[a], 0..=d[a] - 1).text(*name));
            }
            if self.vol1.is_4d() {
                ui.add(egui::Slider::new(&mut self.index[3], 0..=d[3] - 1).text("t"));
            }
        });
        self.mark(old, self.index);

        let width = (800.0 * self.opts.scale)
            .min(ui.available_width())
            .max(64.0);
        let Ok(lay) = PlaneLayout::new(
            [d[0], d[1], d[2]],
            self.opts.style.spacing,
            self.opts.style.layout,
            width as u32,
            0,
        ) else {
            ui.label("slices3d: bad spacing");
            return;
        };
        let (resp, painter) = ui.allocate_painter(
            vec2(lay.width as f32, lay.height as f32),
            Sense::click_and_drag(),
        );
        let o = resp.rect.min;
        let rel = |p: egui::Pos2| ((p.x - o.x) as f64, (p.y - o.y) as f64);
        if resp.clicked() || resp.dragged() {
            if let Some(p) = resp.interact_pointer_pos() {
                let (x, y) = rel(p);
                let cur = [self.index[0], self.index[1], self.index[2]];
                if let Some((_, idx)) = lay.pick(x, y, cur) {
                    self.set_index([idx[0], idx[1], idx[2], self.index[3]]);
                }
            }
        }
        self.hover = resp.hover_pos().and_then(|p| {
            let (x, y) = rel(p);
            let cur = [self.index[0], self.index[1], self.index[2]];
            lay.pick(x, y, cur).map(|(_, idx)| idx)
        });
        self.refresh(ui.ctx());

        let bg = self
            .opts
            .style
            .bg
            .map(|c| (c.clamp(0.0, 1.0) * 255.0).round() as u8);
        let to_rect = |r: vol::Rect| {
            Rect::from_min_size(
                pos2(o.x + r.x as f32, o.y + r.y as f32),
                vec2(r.w as f32, r.h as f32),
            )
        };
        let bg = Color32::from_rgba_unmultiplied(bg[0], bg[1], bg[2], bg[3]);
        if bg.is_opaque() {
            // the background only around the (then opaque) planes: on lavapipe each pixel egui
            // paints costs, and the planes cover 40 % of the panel. One unfeathered mesh, so
            // the pieces show no seams.
            let planes: Vec<Rect> = lay
                .planes
                .iter()
                .filter(|p| self.textures[p.axis.index()].is_some())
                .map(|p| to_rect(p.rect))
                .collect();
            painter.add(background_around(resp.rect, &planes, bg));
        } else {
            painter.rect_filled(resp.rect, 0.0, bg);
        }
        let uv = Rect::from_min_max(pos2(0.0, 0.0), pos2(1.0, 1.0));
        for p in &lay.planes {
            let r = to_rect(p.rect);
            if let Some(t) = &self.textures[p.axis.index()] {
                painter.image(t.id(), r, uv, Color32::WHITE);
            }
            painter.rect_stroke(
                r,
                0.0,
                Stroke::new(1.0, Color32::BLACK),
                StrokeKind::Outside,
            );
            if self.opts.style.cross {
                let (a, b) = p.axis.plane_axes();
                let (cx, cy) = lay.voxel_center(p.axis, self.index[a], self.index[b]);
                let (cx, cy) = (o.x + cx as f32, o.y + cy as f32);
                let s = Stroke::new(1.0, CROSS);
                painter.line_segment([pos2(cx, r.top()), pos2(cx, r.bottom())], s);
                painter.line_segment([pos2(r.left(), cy), pos2(r.right(), cy)], s);
            }
        }
        let info = to_rect(lay.info);
        let mut lines = vec![format!(
            "point {}",
            self.describe([self.index[0], self.index[1], self.index[2]])
        )];
        if self.vol1.is_4d() {
            lines.push(format!("t = {} of {}", self.index[3], d[3]));
        }
        if let Some(h) = self.hover {
            lines.push(format!("cursor {}", self.describe(h)));
        }
        for (n, l) in lines.iter().enumerate() {
            painter.text(
                info.min + vec2(4.0, 4.0 + 16.0 * n as f32),
                Align2::LEFT_TOP,
                l,
                FontId::proportional(12.0),
                Color32::BLACK,
            );
        }
        self.area = Some((o, lay));
        // the same facts as widgets, so screen readers (and UI tests) find them
        ui.label(lines[0].clone());
        if let Some(h) = self.hover {
            ui.label(format!("cursor {}", self.describe(h)));
        }
    }
}

/// `area` minus the `holes`, filled with `color`, as one mesh of the cells of the grid the
/// rectangles' edges make (no feathering, so adjacent cells leave no seam).
fn background_around(area: Rect, holes: &[Rect], color: Color32) -> egui::Shape {
    let clip = |v: f32, lo: f32, hi: f32| v.clamp(lo, hi);
    let mut xs = vec![area.left(), area.right()];
    let mut ys = vec![area.top(), area.bottom()];
    for h in holes {
        xs.extend([
            clip(h.left(), area.left(), area.right()),
            clip(h.right(), area.left(), area.right()),
        ]);
        ys.extend([
            clip(h.top(), area.top(), area.bottom()),
            clip(h.bottom(), area.top(), area.bottom()),
        ]);
    }
    xs.sort_by(f32::total_cmp);
    xs.dedup();
    ys.sort_by(f32::total_cmp);
    ys.dedup();
    let mut mesh = egui::Mesh::default();
    for y in ys.windows(2) {
        for x in xs.windows(2) {
            let cell = Rect::from_min_max(pos2(x[0], y[0]), pos2(x[1], y[1]));
            if !holes.iter().any(|h| h.contains_rect(cell)) {
                mesh.add_colored_rect(cell, color);
            }
        }
    }
    egui::Shape::mesh(mesh)
}

mod cli;
pub use cli::{panel_from_args, request_from_args, run_cli, SLICES_USAGE};

#[cfg(test)]
mod tests {
    use super::*;
    use egui_kittest::kittest::Queryable;
    use egui_kittest::Harness;

    fn ramp(n: [usize; 3], frames: usize) -> VolumeData {
        let mut d = Vec::new();
        for t in 0..frames {
            for i in 0..n[0] {
                for j in 0..n[1] {
                    for k in 0..n[2] {
                        d.push((1000 * t + 100 * i + 10 * j + k) as f32);
                    }
                }
            }
        }
        VolumeData::new(d, n, frames, frames > 1).unwrap()
    }

    fn panel(n: [usize; 3], frames: usize) -> SlicesPanel {
        let v = ramp(n, frames);
        let opts = SlicesOptions::defaults(&v, "Three Planes View").unwrap();
        SlicesPanel::new(v, None, opts).unwrap()
    }

    fn harness(p: SlicesPanel) -> Harness<'static, SlicesPanel> {
        Harness::builder()
            .with_size(vec2(900.0, 900.0))
            .build_ui_state(|ui, p: &mut SlicesPanel| p.ui(ui), p)
    }

    #[test]
    fn sliders_move_the_point_and_upload_only_changed_planes() {
        let mut h = harness(panel([8, 6, 5], 1));
        h.run();
        assert_eq!(h.state().index(), [4, 3, 2, 0]);
        assert_eq!(h.state().uploads(), 3);
        h.get_by_role_and_label(egui::accesskit::Role::Slider, "x")
            .set_value_accesskit(6.0);
        h.run();
        assert_eq!(h.state().index(), [6, 3, 2, 0]);
        assert_eq!(h.state().uploads(), 4, "only the y-z plane changes with x");
        h.get_by_role_and_label(egui::accesskit::Role::Slider, "z")
            .set_value_accesskit(0.0);
        h.run();
        assert_eq!(h.state().index(), [6, 3, 0, 0]);
        assert_eq!(h.state().uploads(), 5);
        assert!(h
            .query_by_label_contains("point (6, 3, 0): vol1 = 630")
            .is_some());
        // no slider for t on 3D data
        assert!(h
            .query_by_role_and_label(egui::accesskit::Role::Slider, "t")
            .is_none());
    }

    #[test]
    fn fourth_index_slider_refreshes_every_plane() {
        let mut h = harness(panel([4, 4, 4], 3));
        h.run();
        let before = h.state().uploads();
        h.get_by_role_and_label(egui::accesskit::Role::Slider, "t")
            .set_value_accesskit(2.0);
        h.run();
        assert_eq!(h.state().index()[3], 2);
        assert_eq!(h.state().uploads(), before + 3);
        assert!(h.query_by_label_contains("vol1 = 2222").is_some());
    }

    #[test]
    fn click_moves_the_point_and_hover_shows_values() {
        let mut h = harness(panel([10, 10, 10], 1));
        h.run();
        let pos = h.state().voxel_pos(Axis::Z, 2, 7).unwrap();
        h.hover_at(pos);
        h.run();
        assert_eq!(h.state().hovered(), Some([2, 7, 5]));
        assert!(h
            .query_by_label_contains("cursor (2, 7, 5): vol1 = 275")
            .is_some());
        h.drag_at(pos);
        h.drop_at(pos);
        h.run();
        assert_eq!(h.state().index(), [2, 7, 5, 0]);
        // click on the y-z plane (upper right) moves j and k
        let pos = h.state().voxel_pos(Axis::X, 1, 8).unwrap();
        h.hover_at(pos);
        h.drag_at(pos);
        h.drop_at(pos);
        h.run();
        assert_eq!(h.state().index(), [2, 1, 8, 0]);
    }

    #[test]
    fn background_leaves_the_planes_out() {
        let area = Rect::from_min_max(pos2(0.0, 0.0), pos2(100.0, 80.0));
        let holes = [
            Rect::from_min_max(pos2(2.0, 2.0), pos2(48.0, 38.0)),
            Rect::from_min_max(pos2(52.0, 2.0), pos2(98.0, 38.0)),
            Rect::from_min_max(pos2(2.0, 42.0), pos2(48.0, 78.0)),
        ];
        let egui::Shape::Mesh(m) = background_around(area, &holes, Color32::WHITE) else {
            panic!("expected a mesh");
        };
        // each quad is 4 vertices: sum the quads' areas
        let quad = |q: &[egui::epaint::Vertex]| {
            Rect::from_points(&q.iter().map(|v| v.pos).collect::<Vec<_>>())
        };
        let covered: f32 = m.vertices.chunks(4).map(|q| quad(q).area()).sum();
        let holes_area: f32 = holes.iter().map(|h| h.area()).sum();
        assert!(
            (covered - (area.area() - holes_area)).abs() < 1e-3,
            "{covered}"
        );
        // no quad inside a plane
        for q in m.vertices.chunks(4) {
            let c = quad(q).center();
            assert!(!holes.iter().any(|h| h.contains(c)), "{c:?}");
        }
    }

    #[test]
    fn overlay_and_bad_input() {
        let v = ramp([4, 5, 6], 1);
        let opts = SlicesOptions::defaults(&v, "").unwrap();
        let bad = ramp([4, 5, 5], 1);
        assert!(SlicesPanel::new(v.clone(), Some(bad), opts.clone()).is_err());
        let p = SlicesPanel::new(v.clone(), Some(ramp([4, 5, 6], 1)), opts.clone()).unwrap();
        assert!(p.describe([1, 2, 3]).contains("vol2 = 123"));
        let mut o = opts;
        o.index = Some([4, 0, 0, 0]);
        assert!(SlicesPanel::new(v, None, o).is_err());
        assert!(VolumeData::new(vec![0.0; 7], [2, 2, 2], 1, false).is_err());
    }
}
