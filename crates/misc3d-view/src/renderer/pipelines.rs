//! The renderer's shaders and pipelines: the storage-buffer paths of `scene.wgsl` (per-triangle
//! colours, wire frames, sprites, the box), the indexed `PRIMITIVE_INDEX` path (`fast.wgsl`) and
//! the uniform-mesh pipelines (`uniform.wgsl`), made per specular exponent and culled face.

use super::target::{COLOR_FORMAT, DEPTH_FORMAT};
use super::upload::MeshDraw;
use super::{BoxVertex, Renderer};
use crate::scene::Scene;
use egui_wgpu::wgpu;

/// The concatenation of `shaders/` files, each followed by a newline, at compile time (WGSL has
/// no include).
macro_rules! wgsl {
    ($($file:literal),+) => {
        concat!($(include_str!(concat!("../shaders/", $file)), "\n"),+)
    };
}

/// The storage-buffer paths: the lighting function (`lighting.wgsl`, shared by every path)
/// and `scene.wgsl`.
const SCENE_WGSL: &str = wgsl!("lighting.wgsl", "scene.wgsl");
/// The uniform-mesh paths: `uniform.wgsl` after the scene's declarations.
const UNIFORM_WGSL: &str = wgsl!("lighting.wgsl", "scene.wgsl", "uniform.wgsl");
/// The indexed path: `fast.wgsl` after the scene's declarations (the `enable` comes first).
const FAST_WGSL: &str = concat!(
    "enable primitive_index;\n",
    wgsl!("lighting.wgsl", "scene.wgsl", "fast.wgsl")
);

impl Renderer {
    /// Creates the pipelines for `samples` samples per pixel.
    pub fn new(device: &wgpu::Device, samples: u32) -> Self {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("misc3d scene.wgsl"),
            source: wgpu::ShaderSource::Wgsl(SCENE_WGSL.into()),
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
            source: wgpu::ShaderSource::Wgsl(UNIFORM_WGSL.into()),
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
                let m = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                    label: Some("misc3d fast.wgsl"),
                    source: wgpu::ShaderSource::Wgsl(FAST_WGSL.into()),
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
    pub(super) fn uni_pipelines(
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
    pub(super) fn with_samples(&self, device: &wgpu::Device, samples: u32) -> &Renderer {
        if samples == self.samples {
            self
        } else {
            self.single
                .get_or_init(|| Box::new(Renderer::new(device, samples)))
        }
    }
}

/// What tells the uniform-mesh pipelines apart.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(super) struct UniKey {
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
