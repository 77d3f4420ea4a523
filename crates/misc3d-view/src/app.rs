//! The egui application: a list of views, each drawn offscreen by [`crate::renderer`] and
//! composited through an `egui_wgpu` paint callback (egui's custom3d_wgpu pattern).
//!
//! Structure for more panels: [`App`] holds `views` and a [`Mode`]; a new mode (the slices
//! panel of issue 6) adds a variant and a `ui_*` function, without touching the scene view.

use crate::camera::Camera;
use crate::contour;
use crate::npy::Volume;
use crate::protocol::{Command, Incoming, Reply};
use crate::renderer::{pretty, GpuScene, Renderer, Settings, Target};
use crate::scene::Scene;
use egui_wgpu::wgpu;
use std::collections::HashMap;
use std::sync::mpsc::{Receiver, Sender};
use std::sync::Arc;

/// What the central area shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// The 3D scene of the active view.
    Scene3d,
    /// slices3d's three planes ([`crate::slices`]).
    Slices,
}

/// slices3d's panel with what its software picture (screenshots) needs.
pub struct SlicesView {
    /// The interactive panel.
    pub panel: crate::slices::SlicesPanel,
    vol1: crate::slices::VolumeData,
    vol2: Option<crate::slices::VolumeData>,
    style: misc3d_core::volume::SlicesStyle,
}

impl SlicesView {
    /// Builds the panel of a `SLICES` request.
    pub fn new(r: crate::protocol::SlicesRequest) -> Result<Self, String> {
        let style = r.opts.style.clone();
        let panel = crate::slices::SlicesPanel::new(r.vol1.clone(), r.vol2.clone(), r.opts)?;
        Ok(SlicesView {
            panel,
            vol1: r.vol1,
            vol2: r.vol2,
            style,
        })
    }

    /// The software picture of the panel's current point (misc3d_core::volume::render_slices).
    pub fn picture(&self) -> Result<image::RgbaImage, String> {
        use misc3d_core::volume::Voxels;
        let (pic, _) = misc3d_core::volume::render_slices(
            &self.vol1,
            self.vol2.as_ref().map(|v| v as &dyn Voxels),
            &self.style,
            self.panel.index(),
        )
        .map_err(|e| e.to_string())?;
        image::RgbaImage::from_raw(pic.width, pic.height, pic.rgba)
            .ok_or_else(|| "bad slices picture".to_string())
    }
}

/// A volume whose isosurface a view shows, with the controls' state.
#[derive(Clone, Debug)]
pub struct VolumeSource {
    /// The volume.
    pub volume: Arc<Volume>,
    /// Current level.
    pub level: f32,
    /// Frame (4D volumes).
    pub frame: usize,
    /// Surface colour (alpha included).
    pub color: [f32; 4],
    /// Level at which the current mesh was made.
    contoured: Option<(f32, usize, [f32; 4])>,
}

impl VolumeSource {
    /// A source at `level` (the middle of the range when None).
    pub fn new(volume: Volume, level: Option<f32>, color: [f32; 4]) -> Self {
        let (lo, hi) = volume.range(0);
        VolumeSource {
            level: level.unwrap_or(0.5 * (lo + hi)),
            volume: Arc::new(volume),
            frame: 0,
            color,
            contoured: None,
        }
    }
}

/// One 3D view: its scene, camera and drawing options.
pub struct View {
    /// Window or tab title.
    pub title: String,
    /// The scene (`Arc` so that paint callbacks share it without copying).
    pub scene: Arc<Scene>,
    /// The camera.
    pub camera: Camera,
    /// Drawing options.
    pub settings: Settings,
    /// The volume behind the isosurface, if any.
    pub source: Option<VolumeSource>,
    /// Bumped whenever `scene` changes (the GPU copy is re-uploaded).
    pub revision: u64,
    id: u64,
}

static NEXT_ID: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);

impl View {
    /// A view of `scene` with `draw_scene`'s default camera.
    pub fn new(title: impl Into<String>, scene: Scene) -> Self {
        let camera = Camera::default_for(scene.ranges());
        View {
            title: title.into(),
            scene: Arc::new(scene),
            camera,
            settings: Settings::default(),
            source: None,
            revision: 1,
            id: NEXT_ID.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
        }
    }

    /// A view of the isosurface of `source`.
    pub fn from_volume(title: impl Into<String>, mut source: VolumeSource) -> Self {
        let scene = Scene::from_mesh(make_surface(&mut source));
        let mut v = View::new(title, scene);
        // the camera spans the whole grid, so that moving the level does not move the picture
        let [nx, ny, nz] = source.volume.dims;
        v.camera = Camera::default_for([[1.0; 3], [nx as f32, ny as f32, nz as f32]]);
        v.source = Some(source);
        v
    }

    /// Replaces (or, with `add`, extends) the scene; the camera keeps its rotation and zoom.
    pub fn set_scene(&mut self, scene: Scene, add: bool) {
        let mut s = if add {
            (*self.scene).clone()
        } else {
            Scene::default()
        };
        s.extend(scene);
        let keep = self.camera.clone();
        self.camera = Camera::default_for(s.ranges());
        if add {
            self.camera.rotation = keep.rotation;
            self.camera.zoom = keep.zoom;
            self.camera.pan = keep.pan;
        }
        self.scene = Arc::new(s);
        self.revision += 1;
    }

    /// Re-contours when the level, frame or colour changed; true if the mesh changed.
    pub fn update_surface(&mut self) -> bool {
        let Some(src) = self.source.as_mut() else {
            return false;
        };
        if src.contoured == Some((src.level, src.frame, src.color)) {
            return false;
        }
        let m = make_surface(src);
        self.scene = Arc::new(Scene::from_mesh(m));
        self.revision += 1;
        true
    }
}

fn make_surface(src: &mut VolumeSource) -> crate::scene::Mesh {
    src.contoured = Some((src.level, src.frame, src.color));
    let mut m = contour::isosurface(
        &src.volume,
        src.frame,
        src.level,
        [src.color[0], src.color[1], src.color[2], 1.0],
    );
    m.alpha = vec![src.color[3]];
    m
}

/// The application.
pub struct App {
    /// All views (one is shown at a time).
    pub views: Vec<View>,
    /// Index of the view shown.
    pub active: usize,
    /// What the central area shows.
    pub mode: Mode,
    /// slices3d's panel (mode [`Mode::Slices`]).
    pub slices: Option<SlicesView>,
    inbox: Option<Receiver<Incoming>>,
    outbox: Option<Sender<Reply>>,
    gpu: Option<egui_wgpu::RenderState>,
    shot_renderer: Option<Renderer>,
    /// Set when a `Close` command arrived.
    pub closing: bool,
}

impl App {
    /// An app over `views`; `inbox`/`outbox` connect it to a Python process (`--serve`).
    pub fn new(
        views: Vec<View>,
        inbox: Option<Receiver<Incoming>>,
        outbox: Option<Sender<Reply>>,
    ) -> Self {
        App {
            views,
            active: 0,
            mode: Mode::Scene3d,
            slices: None,
            inbox,
            outbox,
            gpu: None,
            shot_renderer: None,
            closing: false,
        }
    }

    /// Attaches eframe's wgpu state: installs the paint-callback resources.
    pub fn with_render_state(mut self, rs: Option<egui_wgpu::RenderState>) -> Self {
        if let Some(rs) = &rs {
            let samples = crate::offscreen::msaa_samples(&rs.adapter);
            let res = Resources::new(&rs.device, rs.target_format, samples);
            rs.renderer.write().callback_resources.insert(res);
            self.shot_renderer = Some(Renderer::new(&rs.device, samples));
        }
        self.gpu = rs;
        self
    }

    /// The active view.
    pub fn view(&self) -> Option<&View> {
        self.views.get(self.active)
    }

    fn reply(&self, r: Reply) {
        if let Some(o) = &self.outbox {
            let _ = o.send(r);
        }
    }

    /// Applies the commands that arrived from Python.
    pub fn poll_commands(&mut self, ctx: &egui::Context) {
        let Some(inbox) = self.inbox.take() else {
            return;
        };
        while let Ok(cmd) = inbox.try_recv() {
            let r = match cmd {
                Ok(cmd) => self.apply(cmd, ctx),
                Err(e) => Reply::Err(e),
            };
            self.reply(r);
        }
        self.inbox = Some(inbox);
    }

    fn apply(&mut self, cmd: Command, ctx: &egui::Context) -> Reply {
        match cmd {
            Command::Scene {
                add,
                scene,
                settings,
                view,
            } => {
                apply_scene(&mut self.views, add, scene, settings, view);
                self.active = self.views.len() - 1;
                self.mode = Mode::Scene3d;
                ctx.request_repaint();
                Reply::Ok(format!(
                    "{} triangles",
                    self.views[self.active].scene.n_triangles()
                ))
            }
            Command::Slices(r) => match SlicesView::new(*r) {
                Ok(s) => {
                    self.slices = Some(s);
                    self.mode = Mode::Slices;
                    ctx.request_repaint();
                    Reply::Ok("slices".into())
                }
                Err(e) => Reply::Err(e),
            },
            Command::Screenshot {
                path,
                width,
                height,
            } => match self.screenshot(width, height) {
                Ok(img) => match crate::save_image(&img, std::path::Path::new(&path)) {
                    Ok(()) => Reply::Ok(path),
                    Err(e) => Reply::Err(format!("screenshot: {e}")),
                },
                Err(e) => Reply::Err(e),
            },
            Command::Info => Reply::Ok(match &self.gpu {
                Some(rs) => crate::offscreen::describe(&rs.adapter.get_info()),
                None => "no GPU".into(),
            }),
            Command::Close => {
                self.closing = true;
                ctx.send_viewport_cmd(egui::ViewportCommand::Close);
                Reply::Ok("closing".into())
            }
        }
    }

    /// Renders the active view at `width` x `height` with the window's device.
    pub fn screenshot(&mut self, width: u32, height: u32) -> Result<image::RgbaImage, String> {
        if let (Mode::Slices, Some(s)) = (self.mode, &self.slices) {
            return s.picture();
        }
        let (Some(rs), Some(r)) = (&self.gpu, &self.shot_renderer) else {
            return Err("screenshot: no GPU device".into());
        };
        let view = self.views.get(self.active).ok_or("screenshot: no scene")?;
        let mut gpu = GpuScene::new(&rs.device, r, &view.scene, &view.camera);
        let target = Target::new(&rs.device, [width, height], gpu.samples());
        let mut enc = rs.device.create_command_encoder(&Default::default());
        r.render(
            &rs.queue,
            &mut enc,
            &target,
            &mut gpu,
            &view.camera,
            &view.settings,
        );
        crate::offscreen::read_texture(&rs.device, &rs.queue, enc, &target.resolved, target.size)
    }

    /// The whole UI (also driven headless by egui_kittest tests).
    pub fn ui(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        self.poll_commands(&ctx);
        if self.mode == Mode::Scene3d {
            egui::Panel::left("misc3d controls")
                .resizable(true)
                .default_size(220.0)
                .show(ui, |ui| {
                    self.controls(ui);
                });
        }
        egui::CentralPanel::default().show(ui, |ui| match self.mode {
            Mode::Scene3d => self.scene_ui(ui),
            Mode::Slices => {
                if let Some(s) = self.slices.as_mut() {
                    egui::ScrollArea::both().show(ui, |ui| s.panel.ui(ui));
                }
            }
        });
    }

    fn controls(&mut self, ui: &mut egui::Ui) {
        ui.heading("misc3d");
        if self.views.len() > 1 {
            egui::ComboBox::from_label("view")
                .selected_text(
                    self.views
                        .get(self.active)
                        .map(|v| v.title.clone())
                        .unwrap_or_default(),
                )
                .show_ui(ui, |ui| {
                    for (i, v) in self.views.iter().enumerate() {
                        ui.selectable_value(&mut self.active, i, &v.title);
                    }
                });
        }
        let Some(view) = self.views.get_mut(self.active) else {
            ui.label("no scene");
            return;
        };
        ui.label(format!("{} triangles", view.scene.n_triangles()));
        if ui.button("Reset view").clicked() {
            view.camera.reset();
        }
        ui.checkbox(&mut view.settings.bbox, "Bounding box");
        ui.horizontal(|ui| {
            ui.label("Background");
            let mut c = egui::Rgba::from_rgba_unmultiplied(
                view.settings.background[0],
                view.settings.background[1],
                view.settings.background[2],
                view.settings.background[3],
            );
            if egui::color_picker::color_edit_button_rgba(
                ui,
                &mut c,
                egui::color_picker::Alpha::Opaque,
            )
            .changed()
            {
                view.settings.background = c.to_rgba_unmultiplied();
            }
        });
        if let Some(src) = view.source.as_mut() {
            ui.separator();
            ui.label("Isosurface");
            let (lo, hi) = src.volume.range(src.frame);
            ui.add(egui::Slider::new(&mut src.level, lo..=hi).text("level"));
            if src.volume.frames > 1 {
                ui.add(egui::Slider::new(&mut src.frame, 0..=src.volume.frames - 1).text("frame"));
            }
            ui.horizontal(|ui| {
                ui.label("Colour");
                let mut c = [src.color[0], src.color[1], src.color[2]];
                if ui.color_edit_button_rgb(&mut c).changed() {
                    src.color[..3].copy_from_slice(&c);
                }
            });
            ui.add(egui::Slider::new(&mut src.color[3], 0.0..=1.0).text("alpha"));
            view.update_surface();
        }
        ui.separator();
        ui.small("drag: orbit · wheel: zoom · right/middle or shift-drag: pan");
    }

    fn scene_ui(&mut self, ui: &mut egui::Ui) {
        let Some(view) = self.views.get_mut(self.active) else {
            return;
        };
        let rect = ui.available_rect_before_wrap();
        let resp = ui.allocate_rect(rect, egui::Sense::click_and_drag());
        let d = resp.drag_delta();
        let shift = ui.input(|i| i.modifiers.shift);
        if resp.dragged_by(egui::PointerButton::Secondary)
            || resp.dragged_by(egui::PointerButton::Middle)
            || (resp.dragged_by(egui::PointerButton::Primary) && shift)
        {
            view.camera.pan_by(d.x, d.y, rect.width(), rect.height());
        } else if resp.dragged_by(egui::PointerButton::Primary) {
            view.camera.orbit(d.x, d.y);
        }
        if resp.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                view.camera.zoom_by((scroll * 0.005).exp());
            }
        }
        if resp.double_clicked() {
            view.camera.reset();
        }
        if self.gpu.is_some() {
            let ppp = ui.ctx().pixels_per_point();
            let size = [
                (rect.width() * ppp).round() as u32,
                (rect.height() * ppp).round() as u32,
            ];
            ui.painter().add(egui_wgpu::Callback::new_paint_callback(
                rect,
                SceneCallback {
                    id: view.id,
                    revision: view.revision,
                    scene: view.scene.clone(),
                    camera: view.camera.clone(),
                    settings: view.settings.clone(),
                    size,
                },
            ));
        }
        if view.settings.bbox {
            // tick labels, projected like the scene
            let [lo, hi] = view.scene.ranges();
            let proj = view
                .camera
                .projection(rect.width() as u32, rect.height() as u32)
                * view.camera.view_matrix();
            let painter = ui.painter_at(rect);
            for axis in 0..3 {
                for t in pretty(lo[axis], hi[axis], 5) {
                    let mut p = lo;
                    p[axis] = t;
                    let other = (axis + 1) % 3;
                    p[other] -= 0.08 * (hi[other] - lo[other]);
                    let c = proj.project_point3(glam::Vec3::from(p));
                    let pos = egui::pos2(
                        rect.center().x + c.x * rect.width() / 2.0,
                        rect.center().y - c.y * rect.height() / 2.0,
                    );
                    painter.text(
                        pos,
                        egui::Align2::CENTER_CENTER,
                        format!("{t}"),
                        egui::FontId::proportional(11.0),
                        egui::Color32::BLACK,
                    );
                }
            }
        }
    }
}

/// Applies a scene command to a list of views (window and headless server share it).
pub fn apply_scene(
    views: &mut Vec<View>,
    add: bool,
    scene: Scene,
    settings: Option<Settings>,
    view: Option<crate::protocol::FirstView>,
) {
    let fresh = !add || views.is_empty();
    match views.last_mut() {
        Some(v) if add => v.set_scene(scene, true),
        Some(v) => v.set_scene(scene, false),
        None => views.push(View::new("misc3d", scene)),
    }
    let Some(v) = views.last_mut() else { return };
    if fresh {
        if let Some(f) = view {
            v.camera =
                Camera::misc3d(v.scene.ranges(), &f.screen, f.scale).with_perspective(f.distance);
        }
    }
    if let Some(s) = settings {
        if fresh {
            v.settings = s;
        } else {
            // adding keeps the window's background and box
            v.settings.light = s.light;
        }
    }
}

impl eframe::App for App {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        App::ui(self, ui);
        if self.inbox.is_some() {
            // keep polling the pipe
            ui.ctx()
                .request_repaint_after(std::time::Duration::from_millis(30));
        }
    }
}

/// GPU resources of the window, kept in egui_wgpu's callback resources.
struct Resources {
    renderer: Renderer,
    blit: wgpu::RenderPipeline,
    blit_layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
    srgb: wgpu::Buffer,
    /// The window's format is sRGB: the blit reads the picture through an sRGB view (decoded
    /// by the sampler hardware, or lavapipe's table) so the target re-encodes the same bytes.
    srgb_target: bool,
    views: HashMap<u64, ViewGpu>,
}

struct ViewGpu {
    revision: u64,
    scene: GpuScene,
    target: Target,
    blit_group: wgpu::BindGroup,
    used: bool,
}

impl Resources {
    fn new(device: &wgpu::Device, target_format: wgpu::TextureFormat, samples: u32) -> Self {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("misc3d blit.wgsl"),
            source: wgpu::ShaderSource::Wgsl(include_str!("shaders/blit.wgsl").into()),
        });
        let blit_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("misc3d blit layout"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: true },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
            ],
        });
        let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("misc3d blit pipeline layout"),
            bind_group_layouts: &[Some(&blit_layout)],
            immediate_size: 0,
        });
        let blit = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("misc3d blit"),
            layout: Some(&pl),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: Default::default(),
            depth_stencil: None,
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format: target_format,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        });
        use wgpu::util::DeviceExt;
        let srgb = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("misc3d blit srgb flag"),
            contents: bytemuck::cast_slice(&[u32::from(target_format.is_srgb()), 0, 0, 0]),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        Resources {
            renderer: Renderer::new(device, samples),
            blit,
            blit_layout,
            sampler,
            srgb,
            srgb_target: target_format.is_srgb(),
            views: HashMap::new(),
        }
    }
}

struct SceneCallback {
    id: u64,
    revision: u64,
    scene: Arc<Scene>,
    camera: Camera,
    settings: Settings,
    size: [u32; 2],
}

impl egui_wgpu::CallbackTrait for SceneCallback {
    fn prepare(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        _screen: &egui_wgpu::ScreenDescriptor,
        encoder: &mut wgpu::CommandEncoder,
        resources: &mut egui_wgpu::CallbackResources,
    ) -> Vec<wgpu::CommandBuffer> {
        let Some(res) = resources.get_mut::<Resources>() else {
            return vec![];
        };
        let size = [self.size[0].max(1), self.size[1].max(1)];
        let stale = match res.views.get(&self.id) {
            Some(v) => v.revision != self.revision || v.target.size != size,
            None => true,
        };
        if stale {
            let scene = match res.views.remove(&self.id) {
                Some(v) if v.revision == self.revision => v.scene,
                _ => GpuScene::new(device, &res.renderer, &self.scene, &self.camera),
            };
            let target = Target::new(device, size, scene.samples());
            let srgb_view = res.srgb_target.then(|| {
                target.resolved.create_view(&wgpu::TextureViewDescriptor {
                    format: Some(crate::renderer::COLOR_FORMAT.add_srgb_suffix()),
                    ..Default::default()
                })
            });
            let blit_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("misc3d blit group"),
                layout: &res.blit_layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: wgpu::BindingResource::TextureView(
                            srgb_view.as_ref().unwrap_or(&target.resolved_view),
                        ),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: wgpu::BindingResource::Sampler(&res.sampler),
                    },
                    wgpu::BindGroupEntry {
                        binding: 2,
                        resource: res.srgb.as_entire_binding(),
                    },
                ],
            });
            res.views.insert(
                self.id,
                ViewGpu {
                    revision: self.revision,
                    scene,
                    target,
                    blit_group,
                    used: true,
                },
            );
        }
        let Resources {
            renderer, views, ..
        } = res;
        if let Some(v) = views.get_mut(&self.id) {
            v.used = true;
            renderer.render(
                queue,
                encoder,
                &v.target,
                &mut v.scene,
                &self.camera,
                &self.settings,
            );
        }
        vec![]
    }

    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        pass: &mut wgpu::RenderPass<'static>,
        resources: &egui_wgpu::CallbackResources,
    ) {
        let Some(res) = resources.get::<Resources>() else {
            return;
        };
        if let Some(v) = res.views.get(&self.id) {
            pass.set_pipeline(&res.blit);
            pass.set_bind_group(0, &v.blit_group, &[]);
            pass.draw(0..3, 0..1);
        }
    }
}
