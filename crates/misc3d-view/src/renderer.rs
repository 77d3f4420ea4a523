//! The wgpu scene renderer: one MSAA colour + depth offscreen target per view, resolved into a
//! texture that egui composites (window) or that is read back (screenshots).
//!
//! Transparency: translucent triangles of all meshes are drawn after the opaque ones, depth
//! tested but not depth written, **sorted back to front by centroid depth** (re-sorted whenever
//! the rotation changes), like misc3d's painter's algorithm; nested translucent surfaces blend
//! correctly except where triangles intersect.
//!
//! Closed opaque meshes (every edge shared by two consistently wound triangles: most
//! isosurfaces of densities, spheres, tori) skip the triangles that face away from the eye
//! while the eye is outside them: those are all hidden behind front-facing ones, so the picture
//! is the same for about half the rasteriser's work (`Hidden`; `misc3d_core::closure` tests
//! closedness on a background thread after each upload). Open, translucent or wire-frame
//! meshes draw every triangle.
//!
//! Sprites (image3d's points) are sorted the same way and blended in one depth order with the
//! translucent triangles (`blend_runs`). Scenes of points only are drawn single-sampled and,
//! by default, not through the rasteriser but by a tile-binned compute splat (`splat.rs`) that
//! gives the same picture: a million instanced sprites cost lavapipe's single-threaded
//! per-primitive front end most of a second (on GPUs, whose rasterisers do not have that
//! cost, the instanced draw stays the default). Scenes with triangles keep the instanced
//! sprites (multisampled, interleaved with the translucent triangles). [`SpritePath`]
//! overrides the choice.

use crate::camera::Camera;
use crate::scene::Scene;
use egui_wgpu::wgpu;
use glam::{Mat3, Mat4, Vec3};
use rayon::prelude::*;
use std::sync::{Arc, OnceLock};
use wgpu::util::DeviceExt;

/// Colour format of the offscreen target (sRGB-encoded values blended as R blends them).
pub const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
/// Depth format.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// Per-view drawing options.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// Background colour (RGBA in [0, 1]).
    pub background: [f32; 4],
    /// Light direction in view coordinates and intensity (misc3d's `light`).
    pub light: [f32; 4],
    /// Draw the bounding box with axis ticks.
    pub bbox: bool,
    /// Size of non-sprite points in pixels.
    pub point_px: f32,
    /// misc3d's depth cueing (`depth` in [0, 1], 0 = off): triangles fade towards the
    /// background with depth.
    pub depth: f32,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            background: [1.0, 1.0, 1.0, 1.0],
            light: [0.0, 0.0, 1.0, 1.0],
            bbox: false,
            point_px: 3.0,
            depth: 0.0,
        }
    }
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Uniforms {
    view: [[f32; 4]; 4],
    proj: [[f32; 4]; 4],
    nmat: [[f32; 4]; 4],
    light: [f32; 4],
    viewport: [f32; 4],
    counts: [u32; 4],
    half: [f32; 4],
    cue: [f32; 4],
    cue_bg: [f32; 4],
}

/// Colours and material of one uniform-mesh draw (`uniform.wgsl`'s `MeshDraw`).
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct MeshDraw {
    /// Front and back colours (alpha 1).
    front: [f32; 4],
    back: [f32; 4],
    /// ambient, diffuse, specular, exponent
    mat: [f32; 4],
    /// sr, smooth, 0, 0
    extra: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct MeshParams {
    mat: [f32; 4],
    extra: [f32; 4],
    col_mesh: [f32; 4],
}

/// A vertex of the bounding-box line list.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct BoxVertex {
    /// Position in data coordinates.
    pub p: [f32; 3],
    /// RGBA colour.
    pub color: [f32; 4],
}

/// RGBA in [0, 1] as RGBA8 (rounded).
pub(crate) fn pack(c: [f32; 4]) -> u32 {
    let b = c.map(|x| (x.clamp(0.0, 1.0) * 255.0).round() as u32);
    b[0] | (b[1] << 8) | (b[2] << 16) | (b[3] << 24)
}

/// The MSAA colour, depth and resolve textures of one view.
pub struct Target {
    /// Size in pixels.
    pub size: [u32; 2],
    /// Samples per pixel.
    pub samples: u32,
    msaa: Option<wgpu::TextureView>,
    depth: wgpu::TextureView,
    /// The single-sampled result.
    pub resolved: wgpu::Texture,
    /// View of `resolved`.
    pub resolved_view: wgpu::TextureView,
}

impl Target {
    /// Allocates a target of `size` pixels with `samples` (1 or 4) samples.
    pub fn new(device: &wgpu::Device, size: [u32; 2], samples: u32) -> Self {
        let size = [size[0].max(1), size[1].max(1)];
        let extent = wgpu::Extent3d {
            width: size[0],
            height: size[1],
            depth_or_array_layers: 1,
        };
        let srgb = [COLOR_FORMAT.add_srgb_suffix()];
        let tex = |label, format, samples, usage| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: extent,
                mip_level_count: 1,
                sample_count: samples,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                // the resolved picture is also read through an sRGB view (the window's blit)
                view_formats: if samples == 1 && format == COLOR_FORMAT {
                    &srgb
                } else {
                    &[]
                },
            })
        };
        let att = wgpu::TextureUsages::RENDER_ATTACHMENT;
        let msaa = (samples > 1).then(|| {
            tex("misc3d msaa", COLOR_FORMAT, samples, att).create_view(&Default::default())
        });
        // single-sampled targets (scenes of points only) may be drawn by the compute splat
        // (`splat.rs`), which reads the depth and writes the picture as a storage texture
        let splat = if samples == 1 {
            wgpu::TextureUsages::TEXTURE_BINDING
        } else {
            wgpu::TextureUsages::empty()
        };
        let depth = tex("misc3d depth", DEPTH_FORMAT, samples, att | splat)
            .create_view(&Default::default());
        let storage = if samples == 1 {
            wgpu::TextureUsages::STORAGE_BINDING
        } else {
            wgpu::TextureUsages::empty()
        };
        let resolved = tex(
            "misc3d resolved",
            COLOR_FORMAT,
            1,
            att | wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_SRC | storage,
        );
        let resolved_view = resolved.create_view(&Default::default());
        Target {
            size,
            samples,
            msaa,
            depth,
            resolved,
            resolved_view,
        }
    }

    /// The depth attachment.
    pub(crate) fn depth_view(&self) -> &wgpu::TextureView {
        &self.depth
    }
}

/// How the sprites of a points-only scene are drawn.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SpritePath {
    /// The renderer's choice: the compute splat on CPU adapters, instanced on GPUs (see
    /// [`GpuScene::uses_splat`]).
    #[default]
    Auto,
    /// One instanced triangle per sprite through the rasteriser.
    Instanced,
    /// The tile-binned compute splat (`splat.rs`), where the scene allows it (points only).
    Compute,
}

/// Pipelines shared by every view on one device.
pub struct Renderer {
    layout: wgpu::BindGroupLayout,
    /// Group 1 of the uniform-mesh path: one `MeshDraw` at a dynamic offset.
    draw_layout: wgpu::BindGroupLayout,
    /// Uniform-mesh pipelines by [`UniKey`]: cueing and the exponent are pipeline constants,
    /// so the common case pays nothing for cueing and `x^e` folds into a few multiplications.
    uni_cache: std::sync::Mutex<std::collections::HashMap<UniKey, wgpu::RenderPipeline>>,
    uni_pl: wgpu::PipelineLayout,
    uni_module: wgpu::ShaderModule,
    tri_opaque: wgpu::RenderPipeline,
    tri_blend: wgpu::RenderPipeline,
    wire: wgpu::RenderPipeline,
    bbox: wgpu::RenderPipeline,
    pt_opaque: wgpu::RenderPipeline,
    pt_blend: wgpu::RenderPipeline,
    /// The indexed opaque path (devices with `PRIMITIVE_INDEX`).
    fast: Option<wgpu::RenderPipeline>,
    /// Samples per pixel of the pipelines (4 where the adapter allows it).
    pub samples: u32,
    /// Single-sampled pipelines for scenes of points only (made on first use): round sprites
    /// are cut out by `discard`, which MSAA does not smooth, while 4 samples make lavapipe blend
    /// each sprite fragment four times (image3d's 1M points: 4x the frame time).
    single: std::sync::OnceLock<Box<Renderer>>,
    /// The compute splat of points-only scenes (made on first use).
    splat: std::sync::OnceLock<crate::splat::Splatter>,
}

impl Renderer {
    /// Creates the pipelines for `samples` samples per pixel.
    pub fn new(device: &wgpu::Device, samples: u32) -> Self {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("misc3d scene.wgsl"),
            source: wgpu::ShaderSource::Wgsl(include_str!("shaders/scene.wgsl").into()),
        });
        let vis = wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT;
        let mut entries = vec![wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: vis,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        }];
        for b in 1..=6 {
            entries.push(wgpu::BindGroupLayoutEntry {
                binding: b,
                visibility: vis,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Storage { read_only: true },
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            });
        }
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("misc3d scene layout"),
            entries: &entries,
        });
        let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("misc3d scene pipeline layout"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let draw_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("misc3d mesh draw layout"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: true,
                    min_binding_size: wgpu::BufferSize::new(std::mem::size_of::<MeshDraw>() as u64),
                },
                count: None,
            }],
        });
        let uni_pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("misc3d uniform-mesh pipeline layout"),
            bind_group_layouts: &[Some(&layout), Some(&draw_layout)],
            immediate_size: 0,
        });
        let uni_module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("misc3d uniform.wgsl"),
            source: wgpu::ShaderSource::Wgsl(
                format!(
                    "{}\n{}",
                    include_str!("shaders/scene.wgsl"),
                    include_str!("shaders/uniform.wgsl")
                )
                .into(),
            ),
        });
        // the default material's pipelines now, others on first use
        let default_exp = crate::scene::Material::default().exponent;
        let mut cache = std::collections::HashMap::new();
        for smooth in [false, true] {
            for cue in [false, true] {
                let key = UniKey {
                    smooth,
                    cue,
                    exponent: default_exp.to_bits(),
                    cull: None,
                };
                let p = uni_pipeline(device, &uni_pl, &uni_module, samples, key);
                cache.insert(key, p);
            }
        }
        let uni_cache = std::sync::Mutex::new(cache);
        let blend = Some(wgpu::BlendState::ALPHA_BLENDING);
        let box_attrs = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x4];
        let pt_attrs = wgpu::vertex_attr_array![0 => Float32x4, 1 => Float32x4];
        let pt_layout = wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<[f32; 8]>() as u64,
            step_mode: wgpu::VertexStepMode::Instance,
            attributes: &pt_attrs,
        };
        let box_layout = wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<BoxVertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &box_attrs,
        };
        let make = |label: &str,
                    vs: &str,
                    fs: &str,
                    topology: wgpu::PrimitiveTopology,
                    depth_write: bool,
                    blend: Option<wgpu::BlendState>,
                    buffers: &[Option<wgpu::VertexBufferLayout>]| {
            let stage = PipelineStage {
                label,
                module: &module,
                vs,
                fs,
                buffers,
                constants: &[],
            };
            let prim = wgpu::PrimitiveState {
                topology,
                ..Default::default()
            };
            scene_pipeline(device, &pl, stage, prim, depth_write, blend, samples)
        };
        use wgpu::PrimitiveTopology::{LineList, TriangleList};
        let fast = device
            .features()
            .contains(wgpu::Features::PRIMITIVE_INDEX)
            .then(|| {
                let src = format!(
                    "enable primitive_index;\n{}\n{}",
                    include_str!("shaders/scene.wgsl"),
                    include_str!("shaders/fast.wgsl")
                );
                let m = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                    label: Some("misc3d fast.wgsl"),
                    source: wgpu::ShaderSource::Wgsl(src.into()),
                });
                let stage = PipelineStage {
                    label: "misc3d tri fast",
                    module: &m,
                    vs: "vs_fast",
                    fs: "fs_fast",
                    buffers: &[],
                    constants: &[],
                };
                scene_pipeline(device, &pl, stage, Default::default(), true, None, samples)
            });
        Renderer {
            fast,
            tri_opaque: make(
                "misc3d tri opaque",
                "vs_tri",
                "fs_tri",
                TriangleList,
                true,
                None,
                &[],
            ),
            tri_blend: make(
                "misc3d tri blend",
                "vs_tri",
                "fs_tri",
                TriangleList,
                false,
                blend,
                &[],
            ),
            wire: make(
                "misc3d wire",
                "vs_wire",
                "fs_color",
                LineList,
                true,
                blend,
                &[],
            ),
            bbox: make(
                "misc3d box",
                "vs_box",
                "fs_color",
                LineList,
                true,
                blend,
                &[Some(box_layout)],
            ),
            pt_opaque: make(
                "misc3d points",
                "vs_pt",
                "fs_pt",
                TriangleList,
                true,
                None,
                &[Some(pt_layout.clone())],
            ),
            pt_blend: make(
                "misc3d points blend",
                "vs_pt",
                "fs_pt",
                TriangleList,
                false,
                blend,
                &[Some(pt_layout)],
            ),
            layout,
            draw_layout,
            uni_cache,
            uni_pl,
            uni_module,
            samples,
            single: std::sync::OnceLock::new(),
            splat: std::sync::OnceLock::new(),
        }
    }

    /// Whether the indexed opaque path (`PRIMITIVE_INDEX`) is in use.
    pub fn has_fast_path(&self) -> bool {
        self.fast.is_some()
    }

    /// The uniform-mesh pipelines (without, with depth cueing) for `smooth` and `exponent`,
    /// culling `cull`.
    fn uni_pipelines(
        &self,
        device: &wgpu::Device,
        smooth: bool,
        exponent: f32,
        cull: Option<wgpu::Face>,
    ) -> [wgpu::RenderPipeline; 2] {
        [false, true].map(|cue| {
            let key = UniKey {
                smooth,
                cue,
                exponent: exponent.to_bits(),
                cull,
            };
            let cached = self
                .uni_cache
                .lock()
                .ok()
                .and_then(|c| c.get(&key).cloned());
            cached.unwrap_or_else(|| {
                let p = uni_pipeline(device, &self.uni_pl, &self.uni_module, self.samples, key);
                if let Ok(mut c) = self.uni_cache.lock() {
                    c.insert(key, p.clone());
                }
                p
            })
        })
    }

    /// Samples per pixel a scene is drawn with: 1 for scenes of points only (see `single`),
    /// else the renderer's.
    pub fn samples_for(&self, scene: &Scene) -> u32 {
        if scene.n_triangles() == 0 && !scene.points.is_empty() {
            1
        } else {
            self.samples
        }
    }

    /// The pipelines for `samples` samples per pixel.
    fn with_samples(&self, device: &wgpu::Device, samples: u32) -> &Renderer {
        if samples == self.samples {
            self
        } else {
            self.single
                .get_or_init(|| Box::new(Renderer::new(device, samples)))
        }
    }

    /// Encodes one frame of `scene` seen by `cam` into `target` (made with `scene.samples()`
    /// samples).
    pub fn render(
        &self,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        target: &Target,
        scene: &mut GpuScene,
        cam: &Camera,
        settings: &Settings,
    ) {
        match self.single.get() {
            Some(r) if scene.samples == r.samples && scene.samples != self.samples => {
                r.draw(queue, encoder, target, scene, cam, settings);
            }
            _ => self.draw(queue, encoder, target, scene, cam, settings),
        }
    }

    fn draw(
        &self,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        target: &Target,
        scene: &mut GpuScene,
        cam: &Camera,
        settings: &Settings,
    ) {
        debug_assert_eq!(
            target.samples, self.samples,
            "target of another sample count"
        );
        scene.sort_for(queue, cam);
        let zmax = if settings.depth > 0.0 {
            scene.max_depth(cam)
        } else {
            0.0
        };
        let view = cam.view_matrix();
        let proj = cam.projection(target.size[0], target.size[1]);
        // normals: inverse transpose of R·diag(1/half) = R·diag(half)
        let nmat = Mat4::from_mat3(cam.rotation * Mat3::from_diagonal(cam.half));
        let l = Vec3::from_slice(&settings.light[..3]).normalize_or(Vec3::Z);
        let u = Uniforms {
            view: view.to_cols_array_2d(),
            proj: proj.to_cols_array_2d(),
            nmat: nmat.to_cols_array_2d(),
            light: [l.x, l.y, l.z, settings.light[3]],
            viewport: [
                target.size[0] as f32,
                target.size[1] as f32,
                settings.point_px,
                2e-4,
            ],
            counts: [scene.n_opaque + scene.n_blend, 0, 0, 0],
            half: {
                let h = (l + Vec3::Z).normalize_or_zero();
                [h.x, h.y, h.z, 0.0]
            },
            cue: if settings.depth > 0.0 {
                [settings.depth, zmax, 0.0, 0.0]
            } else {
                [0.0; 4]
            },
            cue_bg: settings.background,
        };
        queue.write_buffer(&scene.uniforms, 0, bytemuck::bytes_of(&u));
        scene.splatted = scene.uses_splat()
            && self.splat(queue, encoder, target, scene, settings, proj * view, proj);
        if scene.splatted {
            return;
        }
        scene.upload_instances(queue);
        let (clip, device) = (proj * view, scene.device.clone());
        for d in &mut scene.draws {
            d.culling = false;
            let Some(Some(h)) = d.hidden.get() else {
                continue;
            };
            if scene.cull_hidden && h.applies(clip, target.size) {
                let (smooth, exp) = (d.smooth, d.exponent);
                d.culled
                    .get_or_insert_with(|| self.uni_pipelines(&device, smooth, exp, Some(h.face)));
                d.culling = true;
            }
        }
        let (view_tex, resolve) = match &target.msaa {
            Some(m) => (m, Some(&target.resolved_view)),
            None => (&target.resolved_view, None),
        };
        let mut pass = clear_pass(
            encoder,
            "misc3d scene pass",
            view_tex,
            resolve,
            &target.depth,
            wgpu::StoreOp::Discard,
            settings.background,
        );
        pass.set_bind_group(0, &scene.bind_group, &[]);
        if !scene.draws.is_empty() {
            pass.set_vertex_buffer(0, scene.pos.slice(..));
            pass.set_vertex_buffer(1, scene.nrm.slice(..));
            pass.set_index_buffer(scene.faces.slice(..), wgpu::IndexFormat::Uint32);
            for d in &scene.draws {
                let pipelines = match (&d.culled, d.culling) {
                    (Some(c), true) => c,
                    _ => &d.pipelines,
                };
                pass.set_pipeline(&pipelines[usize::from(settings.depth > 0.0)]);
                pass.set_bind_group(1, &scene.draw_group, &[d.offset]);
                pass.draw_indexed(3 * d.first..3 * (d.first + d.count), 0, 0..1);
            }
        }
        let mut first = 0;
        if let (Some(fast), Some(ib)) = (&self.fast, &scene.fast_index) {
            if scene.n_fast > 0 {
                pass.set_pipeline(fast);
                pass.set_index_buffer(ib.slice(..), wgpu::IndexFormat::Uint32);
                pass.draw_indexed(0..3 * scene.n_fast, 0, 0..1);
                first = scene.n_fast;
            }
        }
        if scene.n_opaque > first {
            pass.set_pipeline(&self.tri_opaque);
            pass.draw(3 * first..3 * scene.n_opaque, 0..1);
        }
        if scene.n_wire > 0 {
            pass.set_pipeline(&self.wire);
            pass.draw(0..6 * scene.n_wire, 0..1);
        }
        if settings.bbox && scene.n_box > 0 {
            pass.set_pipeline(&self.bbox);
            pass.set_vertex_buffer(0, scene.box_vertices.slice(..));
            pass.draw(0..scene.n_box, 0..1);
        }
        if scene.n_pt_opaque > 0 {
            pass.set_pipeline(&self.pt_opaque);
            pass.set_vertex_buffer(0, scene.inst.slice(..));
            pass.draw(0..3, 0..scene.n_pt_opaque);
        }
        // Translucent triangles and sprites, back to front together.
        for &(points, a, b) in &scene.blend_runs {
            if points {
                pass.set_pipeline(&self.pt_blend);
                pass.set_vertex_buffer(0, scene.inst.slice(..));
                pass.draw(0..3, scene.n_pt_opaque + a..scene.n_pt_opaque + b);
            } else {
                pass.set_pipeline(&self.tri_blend);
                pass.draw(3 * (scene.n_opaque + a)..3 * (scene.n_opaque + b), 0..1);
            }
        }
    }
}

impl Renderer {
    /// Draws a points-only scene with the compute splat (`splat.rs`); false (nothing encoded)
    /// where its tile lists would exceed the device's storage-buffer limit.
    #[allow(clippy::too_many_arguments)]
    fn splat(
        &self,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        target: &Target,
        scene: &mut GpuScene,
        settings: &Settings,
        view_proj: Mat4,
        proj: Mat4,
    ) -> bool {
        let device = &scene.device;
        let splatter = self
            .splat
            .get_or_init(|| crate::splat::Splatter::new(device));
        let n_op = scene.opaque_pts.len();
        let n = n_op + scene.blend_pts.len();
        if !crate::splat::fits(device, n) {
            return false;
        }
        let state = scene
            .splat
            .get_or_insert_with(|| crate::splat::SplatState::new(device, n));
        // the blend list holds normalised positions (data - mid) / half of the upload
        let (mid, half) = scene.norm;
        let f = crate::splat::Frame {
            q_proj: view_proj * Mat4::from_translation(mid) * Mat4::from_scale(half),
            proj,
            point_px: settings.point_px,
            background: settings.background,
            order: scene.order_gen,
            target,
        };
        let (host, opaque, blend) = (&scene.inst_host, &scene.opaque_pts, &scene.blend_pts);
        let inv_half = half.recip();
        let inst = |i: usize| {
            if i < n_op {
                let p = &host[opaque[i] as usize];
                crate::splat::SpriteIn {
                    q: ((Vec3::new(p[0], p[1], p[2]) - mid) * inv_half).into(),
                    r: p[3],
                    color: pack([p[4], p[5], p[6], p[7]]),
                }
            } else {
                let t = &blend[i - n_op];
                crate::splat::SpriteIn {
                    q: t.0,
                    r: t.3,
                    color: t.2,
                }
            }
        };
        if !state.prepare(device, n, &inst, &f, scene.splat_limit) {
            return false;
        }
        let load_base = settings.bbox && scene.n_box > 0;
        if load_base {
            let base = state.scratch(device, target.size);
            // The splat reads the box's depth: it is kept.
            let mut pass = clear_pass(
                encoder,
                "misc3d splat base pass",
                base,
                None,
                &target.depth,
                wgpu::StoreOp::Store,
                settings.background,
            );
            pass.set_bind_group(0, &scene.bind_group, &[]);
            pass.set_pipeline(&self.bbox);
            pass.set_vertex_buffer(0, scene.box_vertices.slice(..));
            pass.draw(0..scene.n_box, 0..1);
        }
        state.encode(device, queue, encoder, splatter, &f, n_op as u32, load_base);
        true
    }
}

/// A render pass into `view` (resolved into `resolve` when multisampled) and `depth`, both
/// cleared: the colour to `background`, the depth to 1; `depth_store` says whether the depth
/// outlives the pass.
fn clear_pass<'e>(
    encoder: &'e mut wgpu::CommandEncoder,
    label: &str,
    view: &wgpu::TextureView,
    resolve: Option<&wgpu::TextureView>,
    depth: &wgpu::TextureView,
    depth_store: wgpu::StoreOp,
    background: [f32; 4],
) -> wgpu::RenderPass<'e> {
    let bg = background.map(f64::from);
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(label),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view,
            depth_slice: None,
            resolve_target: resolve,
            ops: wgpu::Operations {
                load: wgpu::LoadOp::Clear(wgpu::Color {
                    r: bg[0],
                    g: bg[1],
                    b: bg[2],
                    a: bg[3],
                }),
                store: wgpu::StoreOp::Store,
            },
        })],
        depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
            view: depth,
            depth_ops: Some(wgpu::Operations {
                load: wgpu::LoadOp::Clear(1.0),
                store: depth_store,
            }),
            stencil_ops: None,
        }),
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    })
}

/// What tells the uniform-mesh pipelines apart.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
struct UniKey {
    /// Interpolated normals (`smooth >= 2`) or flat ones.
    smooth: bool,
    /// Depth cueing compiled in.
    cue: bool,
    /// The specular exponent's bits.
    exponent: u32,
    /// The face culled (closed opaque meshes seen from outside, see `Cull`).
    cull: Option<wgpu::Face>,
}

/// A uniform-mesh pipeline: flat or interpolated normals, with or without depth cueing, for
/// one specular exponent (pipeline constants of `uniform.wgsl`).
fn uni_pipeline(
    device: &wgpu::Device,
    layout: &wgpu::PipelineLayout,
    module: &wgpu::ShaderModule,
    samples: u32,
    key: UniKey,
) -> wgpu::RenderPipeline {
    let constants = [
        ("depth_cueing", if key.cue { 1.0 } else { 0.0 }),
        ("spec_exponent", f64::from(f32::from_bits(key.exponent))),
    ];
    let pos_attr = wgpu::vertex_attr_array![0 => Float32x3];
    let nrm_attr = wgpu::vertex_attr_array![1 => Float32x3];
    let vb = |attributes| wgpu::VertexBufferLayout {
        array_stride: 12,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes,
    };
    // positions and normals (vertex normals, or the face normals of the flat faces' first
    // corners, see `GpuScene::new`)
    let buffers = [Some(vb(&pos_attr)), Some(vb(&nrm_attr))];
    let (vs, fs) = if key.smooth {
        ("vs_uni_smooth", "fs_uni_smooth")
    } else {
        ("vs_uni_face", "fs_uni_face")
    };
    let stage = PipelineStage {
        label: vs,
        module,
        vs,
        fs,
        buffers: &buffers,
        constants: &constants,
    };
    let triangles = wgpu::PrimitiveState {
        cull_mode: key.cull,
        ..Default::default()
    };
    scene_pipeline(device, layout, stage, triangles, true, None, samples)
}

/// The shaders of a scene pipeline: entry points of `module`, vertex buffers, pipeline
/// constants.
struct PipelineStage<'a> {
    label: &'a str,
    module: &'a wgpu::ShaderModule,
    vs: &'a str,
    fs: &'a str,
    buffers: &'a [Option<wgpu::VertexBufferLayout<'a>>],
    constants: &'a [(&'a str, f64)],
}

/// A pipeline of the scene pass: one `COLOR_FORMAT` target, `DEPTH_FORMAT` depth tested
/// `LessEqual`, `samples` per pixel.
fn scene_pipeline(
    device: &wgpu::Device,
    layout: &wgpu::PipelineLayout,
    stage: PipelineStage<'_>,
    primitive: wgpu::PrimitiveState,
    depth_write: bool,
    blend: Option<wgpu::BlendState>,
    samples: u32,
) -> wgpu::RenderPipeline {
    let options = wgpu::PipelineCompilationOptions {
        constants: stage.constants,
        ..Default::default()
    };
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(stage.label),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module: stage.module,
            entry_point: Some(stage.vs),
            compilation_options: options.clone(),
            buffers: stage.buffers,
        },
        primitive,
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(depth_write),
            depth_compare: Some(wgpu::CompareFunction::LessEqual),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: wgpu::MultisampleState {
            count: samples,
            ..Default::default()
        },
        fragment: Some(wgpu::FragmentState {
            module: stage.module,
            entry_point: Some(stage.fs),
            compilation_options: options,
            targets: &[Some(wgpu::ColorTargetState {
                format: COLOR_FORMAT,
                blend,
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// Appends the faces of the flat uniform mesh `m` (its vertices at `base` in `pos` and `nrm`,
/// normals 0), laid out to be lit per face in the vertex stage (`vs_uni_face`): each face's
/// first (provoking) vertex carries its normal `(b - a) × (c - b)`, and flat interpolation hands
/// the lit colours to the whole face. Each vertex serves the first face that uses it: that face
/// takes it (rotated to the front, winding kept) when it has no earlier such corner; faces
/// without one get a copy of their first corner at the end of `pos` (about half the faces: a
/// closed mesh has half as many vertices as faces). Corner positions are unchanged, so the
/// storage paths (wire frames) see the same triangles.
fn flat_faces(
    m: &crate::scene::Mesh,
    base: u32,
    pos: &mut Vec<f32>,
    nrm: &mut Vec<f32>,
    faces: &mut Vec<u32>,
) {
    use std::sync::atomic::{AtomicU32, Ordering::Relaxed};
    let normal = |f: &[u32; 3]| {
        let at = |k: u32| Vec3::from(m.vertices[k as usize]);
        let (a, b, c) = (at(f[0]), at(f[1]), at(f[2]));
        (b - a).cross(c - b).to_array()
    };
    // the first face of each vertex
    let first: Vec<AtomicU32> = (0..m.vertices.len())
        .into_par_iter()
        .map(|_| AtomicU32::new(u32::MAX))
        .collect();
    m.faces.par_iter().enumerate().for_each(|(i, f)| {
        for &v in f {
            first[v as usize].fetch_min(i as u32, Relaxed);
        }
    });
    let first: Vec<u32> = first.into_par_iter().map(AtomicU32::into_inner).collect();
    // per face, the corner it provokes from (3: none, a copy)
    let corner: Vec<u8> = m
        .faces
        .par_iter()
        .enumerate()
        .map(|(i, f)| {
            (0..3u8)
                .find(|&k| first[f[k as usize] as usize] == i as u32)
                .unwrap_or(3)
        })
        .collect();
    let own = &mut nrm[3 * base as usize..];
    own.par_chunks_mut(3).enumerate().for_each(|(v, n)| {
        let i = first[v] as usize;
        if let Some(f) = m.faces.get(i) {
            if corner[i] < 3 && f[corner[i] as usize] as usize == v {
                n.copy_from_slice(&normal(f));
            }
        }
    });
    let first_copy = (pos.len() / 3) as u32;
    let mut copied: Vec<u32> = Vec::new();
    faces.reserve(3 * m.faces.len());
    for (i, (f, &k)) in m.faces.iter().zip(&corner).enumerate() {
        if k < 3 {
            let k = k as usize;
            faces.extend([f[k], f[(k + 1) % 3], f[(k + 2) % 3]].map(|x| x + base));
        } else {
            faces.extend([first_copy + copied.len() as u32, f[1] + base, f[2] + base]);
            copied.push(i as u32);
        }
    }
    let face = |&i: &u32| &m.faces[i as usize];
    pos.reserve(3 * copied.len());
    pos.extend(
        copied
            .iter()
            .map(face)
            .flat_map(|f| m.vertices[f[0] as usize]),
    );
    let normals: Vec<[f32; 3]> = copied.par_iter().map(face).map(normal).collect();
    nrm.extend(normals.iter().flatten());
}

/// The closure tests of an upload's uniform meshes (`Hidden`): each mesh's vertices and
/// faces, and where its answer goes.
type ClosureJobs = Vec<(Arc<OnceLock<Option<Hidden>>>, Vec<[f32; 3]>, Vec<[u32; 3]>)>;

/// Queues the closure test of `m` in `jobs`; returns where its answer will be.
fn queue_hidden(jobs: &mut ClosureJobs, m: &crate::scene::Mesh) -> Arc<OnceLock<Option<Hidden>>> {
    let cell = Arc::new(OnceLock::new());
    jobs.push((cell.clone(), m.vertices.clone(), m.faces.clone()));
    cell
}

/// Runs `jobs` one after the other on one thread of their own (however many meshes a scene
/// has), for a camera of orientation sign `negative`; a panic answers "not closed".
fn spawn_hidden(jobs: ClosureJobs, negative: bool) {
    if jobs.is_empty() {
        return;
    }
    let cells: Vec<_> = jobs.iter().map(|j| j.0.clone()).collect();
    let run = move || {
        for (out, vertices, faces) in jobs {
            let h = std::panic::catch_unwind(|| Hidden::of(&vertices, &faces, negative));
            let _ = out.set(h.unwrap_or(None));
        }
    };
    if std::thread::Builder::new()
        .name("misc3d closure tests".into())
        .spawn(run)
        .is_err()
    {
        for c in cells {
            let _ = c.set(None);
        }
    }
}

/// One indexed draw of a uniform mesh: its triangles `first..first + count` of the face buffer.
struct UniformDraw {
    first: u32,
    count: u32,
    /// Byte offset of its `MeshDraw` in the draw buffer.
    offset: u32,
    /// Without and with depth cueing.
    pipelines: [wgpu::RenderPipeline; 2],
    /// Interpolated normals, and the specular exponent (to make the culling pipelines).
    smooth: bool,
    exponent: f32,
    /// Whether the mesh is closed, and how to cull its hidden faces: tested on a thread of
    /// its own after the upload (a few milliseconds per 100k triangles), so that the first
    /// frame of a new mesh does not wait for it; frames before the answer draw every face.
    hidden: Arc<OnceLock<Option<Hidden>>>,
    /// The culling pipelines (without, with depth cueing), made when first used.
    culled: Option<[wgpu::RenderPipeline; 2]>,
    /// Whether this frame culls (set per frame by `Renderer::draw`).
    culling: bool,
}

/// Hidden-face culling of a closed opaque mesh (`misc3d_core::closure`): seen from outside
/// every solid it bounds, each of its triangles that face away from the eye lies behind one
/// that faces it (the first surface a ray from the eye crosses, it enters), so a pipeline that
/// culls them draws the same picture for about half the work.
#[derive(Debug)]
struct Hidden {
    /// The face to cull.
    face: wgpu::Face,
    /// The sign of `det(proj · view)` the face was chosen for (negative: a mirror would swap
    /// the faces).
    negative: bool,
    /// The mesh's data box.
    lo: Vec3,
    hi: Vec3,
    /// The welding tolerance in data units (0: closed as indexed): the surface may have holes
    /// of about this size.
    tol: f32,
}

impl Hidden {
    /// Welding tolerance, relative to the mesh's extent: more than the rounding of `f32`
    /// coordinates (a UV sphere's seam at `2π` and poles at `sin π` computed in `f32` miss
    /// each other by ~1e-7 of its size).
    const REL_TOL: f32 = 1e-6;

    /// How to cull the hidden faces of the mesh `(vertices, faces)` for a camera of
    /// orientation sign `negative`, when it is closed.
    fn of(vertices: &[[f32; 3]], faces: &[[u32; 3]], negative: bool) -> Option<Hidden> {
        let (mut lo, mut hi) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
        for v in vertices {
            lo = lo.min(Vec3::from(*v));
            hi = hi.max(Vec3::from(*v));
        }
        let tol = Self::REL_TOL * (hi - lo).max_element();
        let closed = misc3d_core::closure::closed_facing(vertices, faces, tol)?;
        // Normalised device coordinates are left-handed (depth grows away from the eye), so
        // triangles facing out of a solid and towards the eye turn counter-clockwise on the
        // screen (y up, wgpu's front face) exactly when the map reverses orientation.
        let outward = closed.facing == misc3d_core::closure::Facing::Outward;
        let face = if outward == negative {
            wgpu::Face::Back
        } else {
            wgpu::Face::Front
        };
        Some(Hidden {
            face,
            negative,
            lo,
            hi,
            tol: if closed.welded { tol } else { 0.0 },
        })
    }

    /// Whether culling keeps the picture under the clip transform `m` (data to clip space) on
    /// a target of `size` pixels: the orientation is the one the face was chosen for, the
    /// mesh's box lies between the near and far planes (nothing clipped open, and the eye
    /// outside the box), and welded holes stay under 1/64 pixel.
    fn applies(&self, m: Mat4, size: [u32; 2]) -> bool {
        if (m.determinant() < 0.0) != self.negative {
            return false;
        }
        let (mut wmin, mut ndc) = (f32::INFINITY, 0f32);
        for k in 0..8 {
            let pick = |bit: u32, a: f32, b: f32| if k & bit == 0 { a } else { b };
            let c = Vec3::new(
                pick(1, self.lo.x, self.hi.x),
                pick(2, self.lo.y, self.hi.y),
                pick(4, self.lo.z, self.hi.z),
            );
            let p = m * c.extend(1.0);
            if !(p.w > 0.0 && p.z > 1e-4 * p.w && p.z < (1.0 - 1e-4) * p.w) {
                return false;
            }
            wmin = wmin.min(p.w);
            ndc = ndc.max((p.x / p.w).abs()).max((p.y / p.w).abs());
        }
        if self.tol > 0.0 {
            // d(x / w) <= (|row x| + |x / w| |row w|) |d| / w, per screen axis
            let (rx, ry, rw) = (m.row(0), m.row(1), m.row(3));
            let len = |r: glam::Vec4| r.truncate().length();
            let span = |r: glam::Vec4, px: u32| {
                (len(r) + ndc * len(rw)) * self.tol * 3f32.sqrt() / wmin * px as f32 * 0.5
            };
            if span(rx, size[0]).max(span(ry, size[1])) > 1.0 / 64.0 {
                return false;
            }
        }
        true
    }
}

/// A scene uploaded to the GPU, with the depth-sorted draw order of its translucent parts.
pub struct GpuScene {
    /// Samples per pixel its target must have (`Renderer::samples_for`).
    samples: u32,
    pos: wgpu::Buffer,
    nrm: wgpu::Buffer,
    faces: wgpu::Buffer,
    draws: Vec<UniformDraw>,
    draw_group: wgpu::BindGroup,
    uniforms: wgpu::Buffer,
    order: wgpu::Buffer,
    /// Point instances (xyz, radius; rgba) in draw order.
    inst: wgpu::Buffer,
    /// The instances by point id.
    inst_host: Vec<[f32; 8]>,
    box_vertices: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    n_opaque: u32,
    n_fast: u32,
    fast_index: Option<wgpu::Buffer>,
    n_blend: u32,
    n_wire: u32,
    n_box: u32,
    n_pt_opaque: u32,
    n_pt_blend: u32,
    /// Normalised centroids (data / half-range) of the translucent triangles, with their ids.
    blend_tris: Vec<([f32; 3], u32)>,
    /// The translucent points: normalised position, id, RGBA8, radius (view units); carried
    /// through the sort so that the compute splat reads them in order.
    blend_pts: Vec<([f32; 3], u32, u32, f32)>,
    /// The upload's camera's `mid` and `half`: normalised positions are (data - mid) / half.
    norm: (Vec3, Vec3),
    /// Draw order of the translucent parts: runs `(points?, first, end)` of the sorted
    /// triangles and points, back to front together (see `blend_runs`).
    blend_runs: Vec<(bool, u32, u32)>,
    order_host: Vec<u32>,
    sorted_for: Option<Mat3>,
    /// Normalised centroids of the filled triangles (depth cueing's max z).
    centroids: Vec<Vec3>,
    /// The max z of `centroids` for a rotation.
    max_z: Option<(Mat3, f32)>,
    /// Number of triangles uploaded.
    pub n_triangles: usize,
    /// The device it lives on (the compute splat allocates per frame size).
    device: wgpu::Device,
    /// Ids of the opaque points, in draw order.
    opaque_pts: Vec<u32>,
    /// Whether `inst` lags behind the last sort.
    inst_dirty: bool,
    /// Counts the sorts (the compute splat re-bins when it changes).
    order_gen: u64,
    /// How its sprites are drawn.
    sprite_path: SpritePath,
    /// The compute splat's buffers (made on first use).
    splat: Option<crate::splat::SplatState>,
    /// The most tile-list entries the splat may take before the instanced draw takes over.
    splat_limit: u64,
    /// Whether the last frame's sprites were drawn by the splat.
    splatted: bool,
    /// Whether the device is a CPU rasteriser (lavapipe): the splat's default there.
    cpu_adapter: bool,
    tri_sort: DepthSort<([f32; 3], u32)>,
    pt_sort: DepthSort<([f32; 3], u32, u32, f32)>,
    /// Whether closed opaque meshes skip their hidden faces (see `Cull`).
    cull_hidden: bool,
}

fn storage(
    device: &wgpu::Device,
    label: &str,
    data: &[u8],
    extra: wgpu::BufferUsages,
) -> wgpu::Buffer {
    let usage = wgpu::BufferUsages::STORAGE | extra;
    // zero-sized bindings are not allowed
    let pad = [0u8; 16];
    let contents = if data.is_empty() { &pad[..] } else { data };
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents,
        usage,
    })
}

impl GpuScene {
    /// Uploads `scene` for drawing with `renderer`; `cam` fixes the scaling (sprite radii).
    pub fn new(device: &wgpu::Device, renderer: &Renderer, scene: &Scene, cam: &Camera) -> Self {
        let samples = renderer.samples_for(scene);
        let renderer = renderer.with_samples(device, samples);
        let mut pos: Vec<f32> = Vec::new();
        let mut nrm: Vec<f32> = Vec::new();
        let mut faces: Vec<u32> = Vec::new();
        let mut tris: Vec<u32> = Vec::new();
        let mut params: Vec<MeshParams> = Vec::new();
        let mut opaque: Vec<u32> = Vec::new();
        let mut opaque_slow: Vec<u32> = Vec::new();
        let mut fast_faces: Vec<u32> = Vec::new();
        let has_fast = renderer.fast.is_some();
        let mut wire: Vec<u32> = Vec::new();
        let mut blend_tris = Vec::new();
        let mut tri_id = 0u32;
        let inv_half = cam.half.recip();
        let stride = (std::mem::size_of::<MeshDraw>() as u32)
            .next_multiple_of(device.limits().min_uniform_buffer_offset_alignment);
        let mut draws = Vec::new();
        let mut draw_host: Vec<u8> = Vec::new();
        let negative = (cam.projection(1, 1) * cam.view_matrix()).determinant() < 0.0;
        let mut closure_jobs = ClosureJobs::new();
        for (mi, m) in scene.meshes.iter().enumerate() {
            let base = (pos.len() / 3) as u32;
            pos.extend(m.vertices.iter().flatten());
            if m.smooth > 0 {
                nrm.extend(m.vertex_normals().iter().flatten());
            } else {
                nrm.resize(pos.len(), 0.0);
            }
            let mat = m.material;
            params.push(MeshParams {
                mat: [mat.ambient, mat.diffuse, mat.specular, mat.exponent],
                extra: [
                    mat.sr,
                    m.smooth as f32,
                    if m.col_mesh.is_some() { 1.0 } else { 0.0 },
                    0.0,
                ],
                col_mesh: m.col_mesh.unwrap_or([0.0, 0.0, 0.0, 1.0]),
            });
            // one front colour, one back colour, one opacity, opaque: one indexed draw with
            // its colours in a uniform block (contour3d's output)
            let uniform = m.fill
                && m.smooth != 1
                && m.color.len() == 1
                && m.color2.len() <= 1
                && m.alpha.len() == 1
                && !m.translucent()
                && !m.faces.is_empty();
            if uniform {
                draws.push(UniformDraw {
                    first: tri_id,
                    count: m.faces.len() as u32,
                    offset: draw_host.len() as u32,
                    pipelines: renderer.uni_pipelines(device, m.smooth >= 2, mat.exponent, None),
                    smooth: m.smooth >= 2,
                    exponent: mat.exponent,
                    hidden: queue_hidden(&mut closure_jobs, m),
                    culled: None,
                    culling: false,
                });
                let d = MeshDraw {
                    front: m.front(0),
                    back: m.back(0),
                    mat: [mat.ambient, mat.diffuse, mat.specular, mat.exponent],
                    extra: [mat.sr, m.smooth as f32, 0.0, 0.0],
                };
                draw_host.extend_from_slice(bytemuck::bytes_of(&d));
                draw_host.resize(draw_host.len().next_multiple_of(stride as usize), 0);
            }
            if uniform && m.smooth == 0 {
                flat_faces(m, base, &mut pos, &mut nrm, &mut faces);
            } else {
                faces.extend(m.faces.iter().flatten().map(|&k| k + base));
            }
            for (i, f) in m.faces.iter().enumerate() {
                let (front, back) = (m.front(i), m.back(i));
                tris.extend([pack(front), pack(back), mi as u32]);
                if uniform {
                    if m.col_mesh.is_some() {
                        wire.push(tri_id);
                    }
                } else if m.fill {
                    if front[3] < 1.0 || back[3] < 1.0 {
                        let c = f
                            .iter()
                            .fold(Vec3::ZERO, |s, &k| s + Vec3::from(m.vertices[k as usize]));
                        blend_tris.push((((c / 3.0 - cam.mid) * inv_half).into(), tri_id));
                    } else if has_fast && m.smooth != 1 {
                        opaque.push(tri_id);
                        fast_faces.extend(f.iter().map(|&k| k + base));
                    } else {
                        opaque_slow.push(tri_id);
                    }
                    if m.col_mesh.is_some() {
                        wire.push(tri_id);
                    }
                } else {
                    wire.push(tri_id);
                }
                tri_id += 1;
            }
        }
        spawn_hidden(closure_jobs, negative);
        let centroids: Vec<Vec3> = scene
            .meshes
            .par_iter()
            .filter(|m| m.fill)
            .flat_map_iter(|m| {
                m.faces.iter().map(|f| {
                    let c = f
                        .iter()
                        .fold(Vec3::ZERO, |s, &k| s + Vec3::from(m.vertices[k as usize]));
                    (c / 3.0 - cam.mid) * inv_half
                })
            })
            .collect();
        let n_fast = opaque.len() as u32;
        opaque.extend(opaque_slow);
        let n_opaque = opaque.len() as u32;
        let n_blend = blend_tris.len() as u32;
        let n_wire = wire.len() as u32;
        let mut order_host = opaque;
        order_host.extend(blend_tris.iter().map(|t| t.1));
        order_host.extend(wire);

        // points: (xyz, radius in view units), rgba
        let mut pts: Vec<[f32; 8]> = Vec::new();
        let mut opaque_pts = Vec::new();
        let mut blend_pts = Vec::new();
        let gmean = (cam.half.x * cam.half.y * cam.half.z).cbrt();
        for p in &scene.points {
            let r = if p.sprites { p.radius / gmean } else { 0.0 };
            for (i, q) in p.positions.iter().enumerate() {
                let id = pts.len() as u32;
                let c = p.rgba(i);
                pts.push([q[0], q[1], q[2], r, c[0], c[1], c[2], c[3]]);
                if c[3] < 1.0 {
                    let qn = ((Vec3::from(*q) - cam.mid) * inv_half).into();
                    blend_pts.push((qn, id, pack(c), r));
                } else {
                    opaque_pts.push(id);
                }
            }
        }
        let n_pt_opaque = opaque_pts.len() as u32;
        let n_pt_blend = blend_pts.len() as u32;
        let inst_order: Vec<[f32; 8]> = opaque_pts
            .iter()
            .chain(blend_pts.iter().map(|t| &t.1))
            .map(|&i| pts[i as usize])
            .collect();

        let box_v = bbox_lines(scene.ranges());
        let uniforms = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("misc3d uniforms"),
            size: std::mem::size_of::<Uniforms>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let b_pos = storage(
            device,
            "misc3d positions",
            bytemuck::cast_slice(&pos),
            wgpu::BufferUsages::VERTEX,
        );
        let b_nrm = storage(
            device,
            "misc3d normals",
            bytemuck::cast_slice(&nrm),
            wgpu::BufferUsages::VERTEX,
        );
        let b_faces = storage(
            device,
            "misc3d faces",
            bytemuck::cast_slice(&faces),
            wgpu::BufferUsages::INDEX,
        );
        let b_tris = storage(
            device,
            "misc3d triangles",
            bytemuck::cast_slice(&tris),
            wgpu::BufferUsages::empty(),
        );
        let b_params = storage(
            device,
            "misc3d meshes",
            bytemuck::cast_slice(&params),
            wgpu::BufferUsages::empty(),
        );
        let order = storage(
            device,
            "misc3d order",
            bytemuck::cast_slice(&order_host),
            wgpu::BufferUsages::COPY_DST,
        );
        let inst = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("misc3d point instances"),
            contents: if inst_order.is_empty() {
                &[0u8; 32]
            } else {
                bytemuck::cast_slice(&inst_order)
            },
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
        });
        let fast_index = (!fast_faces.is_empty()).then(|| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("misc3d fast index"),
                contents: bytemuck::cast_slice(&fast_faces),
                usage: wgpu::BufferUsages::INDEX,
            })
        });
        let box_vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("misc3d box"),
            contents: bytemuck::cast_slice(&box_v),
            usage: wgpu::BufferUsages::VERTEX,
        });
        let bufs = [
            &uniforms, &b_pos, &b_nrm, &b_faces, &b_tris, &b_params, &order,
        ];
        let entries: Vec<_> = bufs
            .iter()
            .enumerate()
            .map(|(i, b)| wgpu::BindGroupEntry {
                binding: i as u32,
                resource: b.as_entire_binding(),
            })
            .collect();
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("misc3d scene bind group"),
            layout: &renderer.layout,
            entries: &entries,
        });
        if draw_host.is_empty() {
            draw_host.resize(stride as usize, 0);
        }
        let b_draws = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("misc3d mesh draws"),
            contents: &draw_host,
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let draw_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("misc3d mesh draw group"),
            layout: &renderer.draw_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &b_draws,
                    offset: 0,
                    size: wgpu::BufferSize::new(std::mem::size_of::<MeshDraw>() as u64),
                }),
            }],
        });
        GpuScene {
            samples,
            pos: b_pos.clone(),
            nrm: b_nrm.clone(),
            faces: b_faces.clone(),
            draws,
            draw_group,
            uniforms,
            order,
            inst,
            inst_host: pts,
            box_vertices,
            bind_group,
            n_opaque,
            n_fast,
            fast_index,
            n_blend,
            n_wire,
            n_box: box_v.len() as u32,
            n_pt_opaque,
            n_pt_blend,
            blend_tris,
            blend_pts,
            blend_runs: vec![],
            order_host,
            sorted_for: None,
            centroids,
            max_z: None,
            n_triangles: tri_id as usize,
            device: device.clone(),
            norm: (cam.mid, cam.half),
            opaque_pts,
            inst_dirty: false,
            order_gen: 0,
            sprite_path: SpritePath::Auto,
            splat: None,
            splat_limit: crate::splat::MAX_ENTRIES,
            splatted: false,
            cpu_adapter: device.adapter_info().device_type == wgpu::DeviceType::Cpu,
            tri_sort: DepthSort::default(),
            pt_sort: DepthSort::default(),
            cull_hidden: true,
        }
    }

    /// misc3d's max z for depth cueing: the largest view depth of a filled triangle's
    /// centroid (cached per rotation).
    fn max_depth(&mut self, cam: &Camera) -> f32 {
        if let Some((r, z)) = self.max_z {
            if r == cam.rotation {
                return z;
            }
        }
        let row = cam.rotation.row(2);
        let z = self
            .centroids
            .par_iter()
            .map(|c| row.dot(*c))
            .reduce(|| f32::NEG_INFINITY, f32::max);
        let z = if z.is_finite() { z } else { 0.0 };
        self.max_z = Some((cam.rotation, z));
        z
    }

    /// Turns the culling of closed meshes' hidden faces on (the default) or off: the pictures
    /// are the same; off, every triangle goes through the rasteriser.
    pub fn set_hidden_face_culling(&mut self, on: bool) {
        self.cull_hidden = on;
    }

    /// How many meshes a frame of `cam` on a target of `size` pixels draws with their hidden
    /// faces culled.
    pub fn culled_meshes(&self, cam: &Camera, size: [u32; 2]) -> usize {
        let clip = cam.projection(size[0], size[1]) * cam.view_matrix();
        let on = |h: &Option<Hidden>| {
            self.cull_hidden && h.as_ref().is_some_and(|h| h.applies(clip, size))
        };
        self.draws
            .iter()
            .filter(|d| d.hidden.get().is_some_and(on))
            .count()
    }

    /// Waits until every mesh's closure test (run in the background after the upload) has
    /// answered, so that the next frame culls wherever it can.
    pub fn wait_for_closure_tests(&self) {
        for d in &self.draws {
            d.hidden.wait();
        }
    }

    /// Samples per pixel of the target to draw it into.
    pub fn samples(&self) -> u32 {
        self.samples
    }

    /// Chooses how the sprites are drawn (tests and benchmarks compare the two paths).
    pub fn set_sprite_path(&mut self, path: SpritePath) {
        self.sprite_path = path;
    }

    /// Whether the compute splat draws this scene: only scenes of points (no triangles, so
    /// no translucent triangles to interleave with and a single-sampled target); there
    /// [`SpritePath::Auto`] picks it on CPU adapters (lavapipe), where the rasteriser's
    /// per-primitive front end is the bottleneck, and the instanced draw on GPUs, whose
    /// rasterisers draw a million sprites in a few milliseconds (the splat is correct there
    /// too: [`SpritePath::Compute`]).
    pub fn uses_splat(&self) -> bool {
        let eligible = self.n_triangles == 0
            && self.samples == 1
            && !(self.opaque_pts.is_empty() && self.blend_pts.is_empty());
        eligible
            && match self.sprite_path {
                SpritePath::Auto => self.cpu_adapter,
                SpritePath::Instanced => false,
                SpritePath::Compute => true,
            }
    }

    /// Whether the last frame drew the sprites with the compute splat (false where it fell
    /// back to the instanced draw: see [`GpuScene::set_splat_entry_limit`]).
    pub fn splatted(&self) -> bool {
        self.splatted
    }

    /// Caps the splat's tile lists at `entries` (by default 32M, and the device's
    /// storage-buffer limit): frames that would need more draw the sprites instanced (huge
    /// sprites in a zoomed-in view). Tests use it to reach the fallback.
    pub fn set_splat_entry_limit(&mut self, entries: u64) {
        self.splat_limit = entries;
        if let Some(s) = &mut self.splat {
            s.forget();
        }
    }

    /// Writes the instances in the last sort's order (the instanced path).
    fn upload_instances(&mut self, queue: &wgpu::Queue) {
        if !self.inst_dirty {
            return;
        }
        self.inst_dirty = false;
        let sorted: Vec<[f32; 8]> = self
            .blend_pts
            .par_iter()
            .map(|t| self.inst_host[t.1 as usize])
            .collect();
        queue.write_buffer(
            &self.inst,
            32 * u64::from(self.n_pt_opaque),
            bytemuck::cast_slice(&sorted),
        );
    }

    /// Re-sorts the translucent triangles and points back to front when the rotation changed.
    fn sort_for(&mut self, queue: &wgpu::Queue, cam: &Camera) {
        if self.sorted_for == Some(cam.rotation) {
            return;
        }
        self.sorted_for = Some(cam.rotation);
        let r = cam.rotation.row(2);
        let depth = |c: &[f32; 3]| r.dot(Vec3::from(*c));
        if self.n_blend > 1 {
            self.tri_sort.sort(&mut self.blend_tris, |t| depth(&t.0));
            let o = self.n_opaque as usize;
            for (dst, t) in self.order_host[o..o + self.blend_tris.len()]
                .iter_mut()
                .zip(&self.blend_tris)
            {
                *dst = t.1;
            }
            queue.write_buffer(
                &self.order,
                4 * o as u64,
                bytemuck::cast_slice(&self.order_host[o..o + self.blend_tris.len()]),
            );
        }
        if self.n_pt_blend > 1 {
            self.pt_sort.sort(&mut self.blend_pts, |t| depth(&t.0));
            self.inst_dirty = true;
        }
        self.order_gen += 1;
        let (nt, np) = (self.blend_tris.len() as u32, self.blend_pts.len() as u32);
        self.blend_runs = if nt > 0 && np > 0 {
            let dt: Vec<f32> = self.blend_tris.par_iter().map(|t| depth(&t.0)).collect();
            let dp: Vec<f32> = self.blend_pts.par_iter().map(|t| depth(&t.0)).collect();
            blend_runs(&dt, &dp)
        } else if nt > 0 {
            vec![(false, 0, nt)]
        } else if np > 0 {
            vec![(true, 0, np)]
        } else {
            vec![]
        };
    }
}

/// Sorts by depth, back to front, keeping its buffers from frame to frame (a million points'
/// fresh buffers cost page faults every frame).
struct DepthSort<T> {
    a: Vec<(u32, u32)>,
    b: Vec<(u32, u32)>,
    spare: Vec<T>,
}

impl<T> Default for DepthSort<T> {
    fn default() -> Self {
        DepthSort {
            a: vec![],
            b: vec![],
            spare: vec![],
        }
    }
}

impl<T: Copy + Send + Sync> DepthSort<T> {
    /// Sorts `items` by `depth` ascending (back to front), ties in their previous order: an
    /// LSD radix sort of (order-preserving key bits, index) pairs in three 11-bit passes, the
    /// keys computed once (a comparison sort recomputed two depths per comparison: 50-70 ms
    /// for image3d's 1M points, against 30-48 ms).
    fn sort(&mut self, items: &mut Vec<T>, depth: impl Fn(&T) -> f32 + Sync) {
        const BITS: u32 = 11;
        const BUCKETS: usize = 1 << BITS;
        if items.len() < 2 {
            return;
        }
        // f32 total order as u32 order: flip all bits of negatives, the sign bit of positives
        let key = |d: f32| {
            let b = d.to_bits();
            if b >> 31 == 1 {
                !b
            } else {
                b | 0x8000_0000
            }
        };
        let (a, b) = (&mut self.a, &mut self.b);
        items
            .par_iter()
            .enumerate()
            .map(|(i, t)| (key(depth(t)), i as u32))
            .collect_into_vec(a);
        let mut counts = vec![[0usize; BUCKETS]; 3];
        for &(k, _) in a.iter() {
            for (pass, c) in counts.iter_mut().enumerate() {
                c[((k >> (BITS * pass as u32)) as usize) & (BUCKETS - 1)] += 1;
            }
        }
        b.resize(a.len(), (0, 0));
        for (pass, c) in counts.iter().enumerate() {
            let shift = BITS * pass as u32;
            if c.contains(&a.len()) {
                continue; // all keys share these bits
            }
            let mut next = [0usize; BUCKETS];
            let mut sum = 0;
            for (n, &k) in next.iter_mut().zip(c) {
                *n = sum;
                sum += k;
            }
            for &e in a.iter() {
                let d = ((e.0 >> shift) as usize) & (BUCKETS - 1);
                b[next[d]] = e;
                next[d] += 1;
            }
            std::mem::swap(a, b);
        }
        let old = &*items;
        a.par_iter()
            .map(|&(_, i)| old[i as usize])
            .collect_into_vec(&mut self.spare);
        std::mem::swap(items, &mut self.spare);
    }
}

/// The most draw calls the translucent parts take per frame (`blend_runs`).
const MAX_BLEND_RUNS: usize = 512;

/// Interleaves two back-to-front sorted depth lists (translucent triangles `dt`, sprites
/// `dp`) into runs `(points?, first, end)` drawn in turn, so that sprites and triangles blend
/// in one depth order. Depths are binned into `MAX_BLEND_RUNS / 2` slabs, within a slab the
/// triangles first: at most `MAX_BLEND_RUNS` draws, exact whenever the two kinds do not share
/// a slab.
fn blend_runs(dt: &[f32], dp: &[f32]) -> Vec<(bool, u32, u32)> {
    let (nt, np) = (dt.len(), dp.len());
    if nt == 0 || np == 0 {
        return match (nt, np) {
            (0, 0) => vec![],
            (_, 0) => vec![(false, 0, nt as u32)],
            _ => vec![(true, 0, np as u32)],
        };
    }
    let lo = dt[0].min(dp[0]);
    let hi = dt[nt - 1].max(dp[np - 1]);
    let slabs = (MAX_BLEND_RUNS / 2) as f32;
    let scale = if hi > lo { slabs / (hi - lo) } else { 0.0 };
    let bin = |d: f32| (((d - lo) * scale) as usize).min(MAX_BLEND_RUNS / 2 - 1);
    let (mut i, mut j, mut runs) = (0, 0, vec![]);
    while i < nt || j < np {
        if j == np || (i < nt && bin(dt[i]) <= bin(dp[j])) {
            let s = i;
            while i < nt && (j == np || bin(dt[i]) <= bin(dp[j])) {
                i += 1;
            }
            runs.push((false, s as u32, i as u32));
        } else {
            let s = j;
            while j < np && (i == nt || bin(dp[j]) < bin(dt[i])) {
                j += 1;
            }
            runs.push((true, s as u32, j as u32));
        }
    }
    runs
}

/// R's `pretty()` in short: about `n` round tick values covering `[lo, hi]`.
pub fn pretty(lo: f32, hi: f32, n: usize) -> Vec<f32> {
    let span = hi - lo;
    if !span.is_finite() || span <= 0.0 {
        return vec![lo];
    }
    let raw = span / n.max(1) as f32;
    let mag = 10f32.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|k| k as f32 * step).collect()
}

/// The 12 edges of the data box plus tick marks on three of its edges, as a line list.
pub fn bbox_lines(r: [[f32; 3]; 2]) -> Vec<BoxVertex> {
    let [lo, hi] = r;
    let black = [0.0, 0.0, 0.0, 1.0];
    let corner = |k: usize| {
        [
            if k & 1 == 0 { lo[0] } else { hi[0] },
            if k & 2 == 0 { lo[1] } else { hi[1] },
            if k & 4 == 0 { lo[2] } else { hi[2] },
        ]
    };
    let mut v = Vec::new();
    for a in 0..8usize {
        for bit in [1usize, 2, 4] {
            if a & bit == 0 {
                v.push(BoxVertex {
                    p: corner(a),
                    color: black,
                });
                v.push(BoxVertex {
                    p: corner(a | bit),
                    color: black,
                });
            }
        }
    }
    // ticks along the x edge at (y=lo, z=lo), the y edge at (x=lo, z=lo), the z edge at (x=lo, y=lo),
    // pointing outwards by 3 % of the perpendicular range
    for axis in 0..3 {
        let other = [(axis + 1) % 3, (axis + 2) % 3];
        for t in pretty(lo[axis], hi[axis], 5) {
            let mut p = lo;
            p[axis] = t;
            let mut q = p;
            q[other[0]] -= 0.03 * (hi[other[0]] - lo[other[0]]);
            v.push(BoxVertex { p, color: black });
            v.push(BoxVertex { p: q, color: black });
        }
    }
    v
}

#[cfg(test)]
mod tests {
    use super::{blend_runs, flat_faces, DepthSort, MAX_BLEND_RUNS};
    use glam::Vec3;

    #[test]
    fn flat_faces_provoke_from_distinct_vertices_with_their_normals() {
        // a fan of 8 triangles around vertex 0 plus a strip: many faces share vertices
        let mut v = vec![[0.0f32, 0.0, 0.0]];
        for k in 0..9 {
            let a = k as f32 * 0.7;
            v.push([a.cos(), a.sin(), 0.1 * k as f32]);
        }
        let mut f: Vec<[u32; 3]> = (1..9).map(|k| [0, k, k + 1]).collect();
        f.extend((1..8).map(|k| [k, k + 2, k + 1]));
        let m = crate::scene::Mesh::new(v.clone(), f.clone(), [1.0; 4]);
        // one mesh before it, so that `base` counts
        let base = 3u32;
        let mut pos = vec![9.0f32; 3 * base as usize];
        pos.extend(v.iter().flatten());
        let mut nrm = vec![0.0f32; pos.len()];
        let mut out = vec![];
        flat_faces(&m, base, &mut pos, &mut nrm, &mut out);
        assert_eq!(out.len(), 3 * f.len());
        let at = |buf: &[f32], k: u32| Vec3::from_slice(&buf[3 * k as usize..3 * k as usize + 3]);
        let mut provoking = std::collections::HashSet::new();
        let copies = (base as usize + v.len()) as u32;
        for (t, g) in out.chunks(3).zip(&f) {
            // the same triangle, same winding: a rotation of the input, the first corner
            // possibly a copy at the same place
            let p: Vec<Vec3> = t.iter().map(|&k| at(&pos, k)).collect();
            let q: Vec<Vec3> = g.iter().map(|&k| Vec3::from(v[k as usize])).collect();
            assert!(
                (0..3).any(|r| (0..3).all(|i| p[i] == q[(i + r) % 3])),
                "{t:?} is not a rotation of {g:?}"
            );
            assert!(t[1] < copies && t[2] < copies && t[1] >= base && t[2] >= base);
            // the provoking vertex carries the face normal, and provokes no other face
            let n = (q[1] - q[0]).cross(q[2] - q[1]);
            assert!((at(&nrm, t[0]) - n).length() < 1e-6, "{t:?}");
            assert!(provoking.insert(t[0]), "vertex {} provokes two faces", t[0]);
        }
        // the shared vertices that provoke nothing keep normal 0; copies follow the vertices
        let used: usize = out.chunks(3).filter(|t| t[0] < copies).count();
        assert!(
            used >= 8,
            "only {used} faces provoke from their own corners"
        );
        assert_eq!(pos.len() / 3, copies as usize + f.len() - used);
    }

    #[test]
    fn depth_sort_orders_like_total_cmp_and_keeps_ties_in_order() {
        let d: Vec<f32> = (0..5000)
            .map(|i| ((i * 7919) % 1013) as f32 * 0.37 - 150.0)
            .chain([0.0, -0.0, f32::MAX, f32::MIN, 1e-30, -1e-30])
            .collect();
        let mut items: Vec<(f32, u32)> =
            d.iter().enumerate().map(|(i, &x)| (x, i as u32)).collect();
        let mut want = items.clone();
        want.sort_by(|a, b| a.0.total_cmp(&b.0)); // stable
        let mut sorter = DepthSort::default();
        sorter.sort(&mut items, |t| t.0);
        assert_eq!(items, want);
        // again, from the sorted order with reused buffers
        items.reverse();
        let mut want = items.clone();
        want.sort_by(|a, b| a.0.total_cmp(&b.0));
        sorter.sort(&mut items, |t| t.0);
        assert_eq!(items, want);
    }

    #[test]
    fn blend_runs_interleave_in_depth_order_and_stay_bounded() {
        assert!(blend_runs(&[], &[]).is_empty());
        assert_eq!(blend_runs(&[0.0, 1.0], &[]), vec![(false, 0, 2)]);
        assert_eq!(blend_runs(&[], &[0.5]), vec![(true, 0, 1)]);
        // Sprites between triangles, well apart: exact order.
        let runs = blend_runs(&[0.0, 0.1, 0.9, 1.0], &[0.5, 0.6]);
        assert_eq!(runs, vec![(false, 0, 2), (true, 0, 2), (false, 2, 4)]);
        // Finely interleaved: every item once, in order per kind, runs capped.
        let dt: Vec<f32> = (0..10_000).map(|i| i as f32 * 2.0).collect();
        let dp: Vec<f32> = (0..10_000).map(|i| i as f32 * 2.0 + 1.0).collect();
        let runs = blend_runs(&dt, &dp);
        assert!(runs.len() <= MAX_BLEND_RUNS, "{}", runs.len());
        for kind in [false, true] {
            let mut next = 0;
            for &(k, a, b) in runs.iter().filter(|r| r.0 == kind) {
                assert!(k == kind && a == next && b > a);
                next = b;
            }
            assert_eq!(next, 10_000);
        }
    }
}
