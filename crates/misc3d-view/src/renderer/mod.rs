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
//!
//! Files: `pipelines.rs` (shaders and pipelines), `upload.rs` (a scene into GPU buffers),
//! `flat.rs` (flat faces laid out to be lit per face), `cull.rs` (hidden-face culling of closed
//! meshes), `sort.rs` (the back-to-front order of the translucent parts), `frame.rs` (one
//! frame's passes), `splat.rs` (the compute splat of sprites), `target.rs` (the offscreen
//! textures), `bbox.rs` (the bounding box and its ticks).

mod bbox;
mod cull;
mod flat;
mod frame;
mod pipelines;
mod sort;
mod splat;
mod target;
mod upload;

pub use bbox::{bbox_lines, pretty, BoxVertex};
pub use target::{Target, COLOR_FORMAT, DEPTH_FORMAT};

use crate::camera::Camera;
use cull::Hidden;
use egui_wgpu::wgpu;
use glam::{Mat3, Vec3};
use pipelines::UniKey;
use sort::DepthSort;
use std::sync::{Arc, OnceLock};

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

/// RGBA in [0, 1] as RGBA8 (rounded).
pub(crate) fn pack(c: [f32; 4]) -> u32 {
    let b = c.map(|x| (x.clamp(0.0, 1.0) * 255.0).round() as u32);
    b[0] | (b[1] << 8) | (b[2] << 16) | (b[3] << 24)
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
    splat: std::sync::OnceLock<splat::Splatter>,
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
    splat: Option<splat::SplatState>,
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

impl GpuScene {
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
}
