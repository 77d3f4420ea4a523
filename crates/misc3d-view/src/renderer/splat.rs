//! Tile-binned compute splatting of the sprites of points-only scenes (image3d).
//!
//! The instanced draw of a million sprites spends its time in lavapipe's per-primitive front end
//! (vertex fetch, triangle setup and binning), which is largely single-threaded. Here the CPU
//! projects the sprites in draw order (opaque ones first, then the translucent ones back to
//! front, the order `GpuScene` sorts them in), lists for every `TILE_W` x `TILE_H` pixel tile the
//! sprites that touch it, in that order, and a compute pass (`shaders/splat.wgsl`, one
//! invocation per tile, its pixels in registers) walks each tile's list doing per pixel what the
//! depth test and blending of the instanced draw do, in the same order. Per-pixel order and arithmetic
//! are those of the draw (8-bit rounding after every blend), so both give the same picture; the
//! tiles run on all of lavapipe's threads. `GpuScene` uses it by default on CPU adapters only
//! (on a GPU it is plain WGSL compute and correct, but the rasteriser has no such bottleneck
//! and the layout below is tuned for llvmpipe's SIMD lanes).
//!
//! The binning runs in `chunks` parallel pieces of the draw order: chunk `c` lists its sprites
//! per tile in its own region of `entries`, and the shader walks the chunks in order, so the
//! lists stay in draw order without any atomics or sort.

use super::target::{Target, COLOR_FORMAT};
use egui_wgpu::wgpu;
use glam::{Mat4, Vec4};
use rayon::prelude::*;

/// Tile width in pixels (`splat.wgsl`'s `TILE_W`).
pub const TILE_W: u32 = 8;
/// Tile height in pixels (`TILE_H`). One invocation keeps a tile's pixels in registers and
/// loads each sprite of the tile's list once; every pixel pays a (masked) blend per listed
/// sprite. Measured on lavapipe against 8 x 2 and 8 x 8 (same runs, alternating with the
/// instanced draw): 8 x 4 and 8 x 8 were alike and 1.3-1.5x faster than 8 x 2 for both the
/// 50³ example (30-pixel sprites) and 1M points (6-pixel sprites); 8 x 4 has the shorter
/// shader.
pub const TILE_H: u32 = 4;
/// The most tile-list entries a frame may take by default (128 MiB); beyond it the sprites are
/// drawn instanced.
pub(crate) const MAX_ENTRIES: u64 = 1 << 25;
/// Tiles side by side per workgroup (`splat.wgsl`'s `STRIP`).
const STRIP: u32 = 8;

/// A projected sprite (`splat.wgsl`'s `Sprite`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct Sprite {
    x: f32,
    y: f32,
    z: f32,
    r: f32,
    color: u32,
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Params {
    size: [u32; 2],
    tiles_x: u32,
    n_tiles: u32,
    chunks: u32,
    n_opaque: u32,
    load_base: u32,
    _pad: u32,
    background: [f32; 4],
}

/// The compute pipeline (one per device).
pub(crate) struct Splatter {
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
}

impl Splatter {
    /// Compiles `splat.wgsl`.
    pub(crate) fn new(device: &wgpu::Device) -> Self {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("misc3d splat.wgsl"),
            source: wgpu::ShaderSource::Wgsl(shader_source().into()),
        });
        let cs = wgpu::ShaderStages::COMPUTE;
        let buffer = |binding, ty| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: cs,
            ty: wgpu::BindingType::Buffer {
                ty,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let texture = |binding, sample_type| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: cs,
            ty: wgpu::BindingType::Texture {
                sample_type,
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            },
            count: None,
        };
        let read = wgpu::BufferBindingType::Storage { read_only: true };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("misc3d splat layout"),
            entries: &[
                buffer(0, wgpu::BufferBindingType::Uniform),
                buffer(1, read),
                buffer(2, read),
                buffer(3, read),
                texture(4, wgpu::TextureSampleType::Float { filterable: false }),
                texture(5, wgpu::TextureSampleType::Depth),
                wgpu::BindGroupLayoutEntry {
                    binding: 6,
                    visibility: cs,
                    ty: wgpu::BindingType::StorageTexture {
                        access: wgpu::StorageTextureAccess::WriteOnly,
                        format: COLOR_FORMAT,
                        view_dimension: wgpu::TextureViewDimension::D2,
                    },
                    count: None,
                },
            ],
        });
        let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("misc3d splat pipeline layout"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("misc3d splat"),
            layout: Some(&pl),
            module: &module,
            entry_point: Some("splat"),
            compilation_options: Default::default(),
            cache: None,
        });
        Splatter { pipeline, layout }
    }
}

/// `splat.wgsl` with `TILE_W`, `TILE_H` filled in and its per-pixel lines written out: pixel
/// (column j, row r) of the tile is `q{r}_{j}`.
fn shader_source() -> String {
    let pixels = |line: &dyn Fn(u32, u32) -> String| {
        let mut out = vec![];
        for r in 0..TILE_H {
            for j in 0..TILE_W {
                out.push(line(r, j));
            }
        }
        out
    };
    let init = pixels(&|r, j| format!("var q{r}_{j} = Px(bg, 1.0);"));
    let load = pixels(&|r, j| {
        format!("if (y0 + {r}u < p.size.y) {{ q{r}_{j} = load_px(x0 + {j}u, y0 + {r}u); }}")
    });
    let store = pixels(&|r, j| {
        format!("if (y0 + {r}u < p.size.y) {{ store_px(q{r}_{j}, x0 + {j}u, y0 + {r}u); }}")
    });
    // per row: the columns whose pixel centres lie inside the circle, |x + 0.5 - s.x| <= h
    // with h the half chord in pixels, then the blends
    let rows: Vec<String> = (0..TILE_H)
        .map(|r| {
            let blends: String = (0..TILE_W)
                .map(|j| {
                    format!("q{r}_{j} = blend_px(q{r}_{j}, {j}, lo, hi, s.z, zw, sw, keep);\n")
                })
                .collect();
            format!(
                "{{\nlet dy = py + {r}.0 - s.y;\nlet h2 = r2 - dy * dy;\nif (h2 >= 0.0) {{\n\
                 let h = sqrt(h2);\nlet lo = i32(ceil(s.x - h - 0.5)) - i32(x0);\n\
                 let hi = i32(floor(s.x + h - 0.5)) - i32(x0);\n\
                 if (lo <= hi && lo < i32(TILE_W) && hi >= 0) {{\n{blends}}}\n}}\n}}"
            )
        })
        .collect();
    let mut src = include_str!("../shaders/splat.wgsl")
        .replace("@TILE_W", &TILE_W.to_string())
        .replace("@TILE_H", &TILE_H.to_string());
    for (mark, lines) in [
        ("//@INIT", init),
        ("//@LOAD", load),
        ("//@ROWS", rows),
        ("//@STORE", store),
    ] {
        src = src.replace(mark, &lines.join("\n"));
    }
    src
}

/// One point to splat: normalised position (the matrix `Frame::q_proj` takes it to clip
/// space), radius in view units (0: a plain point of `Frame::point_px`), RGBA8.
pub(crate) struct SpriteIn {
    pub q: [f32; 3],
    pub r: f32,
    pub color: u32,
}

/// What the binning of a frame depends on.
#[derive(Clone, Copy, PartialEq)]
struct FrameKey {
    q_proj: Mat4,
    proj: Mat4,
    size: [u32; 2],
    point_px: f32,
    /// `GpuScene`'s sort generation.
    order: u64,
}

/// The host side of a binned frame (kept to reuse the allocations).
#[derive(Default)]
struct Binned {
    sprites: Vec<Sprite>,
    /// Tile rectangle per sprite: x0, y0, x1, y1 (inclusive); x0 > x1 when it covers nothing.
    rects: Vec<[u16; 4]>,
    starts: Vec<u32>,
    entries: Vec<u32>,
    chunks: u32,
}

/// Per-scene buffers of the compute path.
pub(crate) struct SplatState {
    sprites: wgpu::Buffer,
    starts: Option<wgpu::Buffer>,
    entries: Option<wgpu::Buffer>,
    params: wgpu::Buffer,
    scratch: Option<([u32; 2], wgpu::TextureView)>,
    host: Binned,
    /// The frame binned last, and whether its lists fitted.
    key: Option<(FrameKey, bool)>,
    /// Whether the GPU buffers hold `host`.
    uploaded: bool,
    /// The uploads' staging belt and its chunk size.
    belt: Option<(u64, wgpu::util::StagingBelt)>,
}

/// The frame a compute splat draws: camera matrices, target, settings.
pub(crate) struct Frame<'a> {
    /// Normalised positions to clip space.
    pub q_proj: Mat4,
    pub proj: Mat4,
    pub point_px: f32,
    pub background: [f32; 4],
    /// `GpuScene`'s sort generation (changes whenever the draw order does).
    pub order: u64,
    pub target: &'a Target,
}

fn tiles(size: [u32; 2]) -> [u32; 2] {
    [size[0].div_ceil(TILE_W), size[1].div_ceil(TILE_H)]
}

/// Projects one point like `vs_pt`: `None` when it covers no pixel centre of the target or
/// lies outside the depth range.
fn project(inst: &SpriteIn, f: &Frame<'_>, size: [f32; 2]) -> Option<(Sprite, [u16; 4])> {
    let clip = f.q_proj * Vec4::new(inst.q[0], inst.q[1], inst.q[2], 1.0);
    let w = clip.w;
    if w.is_nan() || w <= 0.0 {
        return None;
    }
    let iw = 1.0 / w;
    let z = clip.z * iw;
    if !(0.0..=1.0).contains(&z) {
        return None;
    }
    // the radius added to clip xy, then the perspective divide and the viewport transform
    let (cx, cy) = if inst.r > 0.0 {
        (inst.r * f.proj.x_axis.x, inst.r * f.proj.y_axis.y)
    } else {
        (f.point_px / size[0], f.point_px / size[1])
    };
    // (the same in x and y: the camera scales both axes by the shorter side, and
    // `compute_splat_matches_instanced_sprites` draws into a target that is not square)
    let (hw, hh) = (0.5 * size[0], 0.5 * size[1]);
    let rx = cx * iw * hw;
    let ry = cy * iw * hh;
    let x = (clip.x * iw + 1.0) * hw;
    let y = (1.0 - clip.y * iw) * hh;
    if !(rx > 0.0 && ry > 0.0 && rx.is_finite() && ry.is_finite() && x.is_finite() && y.is_finite())
    {
        return None;
    }
    // pixels whose centres lie within the radius on each axis: ceil and floor of values
    // clamped to [-1, size] (inline: without SSE4.1, f32::ceil is a libm call)
    let ceil = |v: f32, hi: f32| {
        let v = v.clamp(-1.0, hi);
        let t = v as i32;
        t + i32::from((t as f32) < v)
    };
    let floor = |v: f32, hi: f32| {
        let v = v.clamp(-1.0, hi);
        let t = v as i32;
        t - i32::from((t as f32) > v)
    };
    let x0 = ceil(x - rx - 0.5, size[0]).max(0);
    let x1 = floor(x + rx - 0.5, size[0]).min(size[0] as i32 - 1);
    let y0 = ceil(y - ry - 0.5, size[1]).max(0);
    let y1 = floor(y + ry - 0.5, size[1]).min(size[1] as i32 - 1);
    if x0 > x1 || y0 > y1 {
        return None;
    }
    let (tw, th) = (TILE_W as i32, TILE_H as i32);
    let rect = [x0 / tw, y0 / th, x1 / tw, y1 / th].map(|v| v as u16);
    let s = Sprite {
        x,
        y,
        z,
        r: rx,
        color: inst.color,
    };
    Some((s, rect))
}

impl Binned {
    /// Projects the `n` instances `inst(0..n)` (in draw order) and lists them per tile; false
    /// (and nothing listed) where the lists would pass `max_entries` (huge sprites: a zoomed-in
    /// view).
    fn bin(
        &mut self,
        n: usize,
        inst: &(impl Fn(usize) -> SpriteIn + Sync),
        f: &Frame<'_>,
        max_entries: u64,
    ) -> bool {
        let size = f.target.size;
        let [tx, ty] = tiles(size);
        let nt = (tx * ty) as usize;
        let sizef = [size[0] as f32, size[1] as f32];
        let threads = rayon::current_num_threads().max(1);
        let chunks = (2 * threads).min(n.div_ceil(4096)).clamp(1, 16);
        let len = n.div_ceil(chunks).max(1);
        self.sprites.resize(n, Sprite::default());
        self.rects.resize(n, [1, 0, 0, 0]);
        let counts: Option<Vec<Vec<u32>>> = self
            .sprites
            .par_chunks_mut(len)
            .zip(self.rects.par_chunks_mut(len))
            .enumerate()
            .map(|(c, (sp, rc))| {
                let mut count = vec![0u32; nt];
                let mut area = 0u64;
                for (k, (s, r)) in sp.iter_mut().zip(rc.iter_mut()).enumerate() {
                    match project(&inst(c * len + k), f, sizef) {
                        Some((p, rect)) => {
                            *s = p;
                            *r = rect;
                            let w = u64::from(rect[2] - rect[0]) + 1;
                            area += w * (u64::from(rect[3] - rect[1]) + 1);
                            if area > max_entries {
                                return None;
                            }
                            for yy in rect[1]..=rect[3] {
                                let row = yy as usize * tx as usize;
                                for xx in rect[0]..=rect[2] {
                                    count[row + xx as usize] += 1;
                                }
                            }
                        }
                        None => *r = [1, 0, 0, 0],
                    }
                }
                Some(count)
            })
            .collect();
        let Some(counts) = counts else {
            return false;
        };
        let entries: u64 = counts.iter().flatten().map(|&k| u64::from(k)).sum();
        if entries > max_entries {
            return false;
        }
        let nc = counts.len().max(1);
        self.chunks = nc as u32;
        self.starts.clear();
        self.starts.reserve(nc * nt + 1);
        let mut total = 0u32;
        for count in &counts {
            for &k in count {
                self.starts.push(total);
                total += k;
            }
        }
        if counts.is_empty() {
            self.starts.resize(nt, 0);
        }
        self.starts.push(total);
        self.entries.resize(total as usize, 0);
        // chunk c's region of `entries`
        let mut regions = Vec::with_capacity(nc);
        let mut rest = &mut self.entries[..];
        for c in 0..counts.len() {
            let n_c = (self.starts[(c + 1) * nt] - self.starts[c * nt]) as usize;
            let (head, tail) = rest.split_at_mut(n_c);
            regions.push(head);
            rest = tail;
        }
        let starts = &self.starts;
        let rects = &self.rects;
        regions.into_par_iter().enumerate().for_each(|(c, region)| {
            let base = starts[c * nt];
            let mut cursor: Vec<u32> = starts[c * nt..(c + 1) * nt]
                .iter()
                .map(|s| s - base)
                .collect();
            let first = c * len;
            for (k, r) in rects[first..(first + len).min(n)].iter().enumerate() {
                for yy in r[1]..=r[3] {
                    let row = yy as usize * tx as usize;
                    for xx in r[0]..=r[2] {
                        let t = row + xx as usize;
                        region[cursor[t] as usize] = (first + k) as u32;
                        cursor[t] += 1;
                    }
                }
            }
        });
        true
    }
}

/// Whether the device can hold `n` projected sprites in one storage binding.
pub(crate) fn fits(device: &wgpu::Device, n: usize) -> bool {
    let bytes = (n * std::mem::size_of::<Sprite>()) as u64;
    let l = device.limits();
    bytes <= l.max_storage_buffer_binding_size && bytes <= l.max_buffer_size
}

impl SplatState {
    /// Buffers for `n` sprites.
    pub(crate) fn new(device: &wgpu::Device, n: usize) -> Self {
        let buf = |label, size: u64, usage| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: size.max(16),
                usage: usage | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        SplatState {
            sprites: buf(
                "misc3d splat sprites",
                (n * std::mem::size_of::<Sprite>()) as u64,
                wgpu::BufferUsages::STORAGE,
            ),
            starts: None,
            entries: None,
            params: buf(
                "misc3d splat params",
                std::mem::size_of::<Params>() as u64,
                wgpu::BufferUsages::UNIFORM,
            ),
            scratch: None,
            host: Binned::default(),
            key: None,
            uploaded: false,
            belt: None,
        }
    }

    /// The colour texture the render pass before the splat draws into (the bounding box), of
    /// the target's size.
    pub(crate) fn scratch(&mut self, device: &wgpu::Device, size: [u32; 2]) -> &wgpu::TextureView {
        if self.scratch.as_ref().is_none_or(|s| s.0 != size) {
            let tex = device.create_texture(&wgpu::TextureDescriptor {
                label: Some("misc3d splat base"),
                size: wgpu::Extent3d {
                    width: size[0],
                    height: size[1],
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: COLOR_FORMAT,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                    | wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[],
            });
            self.scratch = Some((size, tex.create_view(&Default::default())));
        }
        &self.scratch.as_ref().expect("just made").1
    }

    /// Bins the frame (unless it is the one binned last): false where its tile lists would
    /// pass the device's storage-buffer limit (or 32M entries), and then the caller draws the
    /// sprites instanced.
    pub(crate) fn prepare(
        &mut self,
        device: &wgpu::Device,
        n: usize,
        inst: &(impl Fn(usize) -> SpriteIn + Sync),
        f: &Frame<'_>,
        max_entries: u64,
    ) -> bool {
        let key = FrameKey {
            q_proj: f.q_proj,
            proj: f.proj,
            size: f.target.size,
            point_px: f.point_px,
            order: f.order,
        };
        if let Some((k, ok)) = self.key {
            if k == key {
                return ok;
            }
        }
        self.uploaded = false;
        let limit = device.limits().max_storage_buffer_binding_size;
        let [tx, ty] = tiles(f.target.size);
        // the tile starts must fit as well: at most 16 chunks
        let ok = 4 * (16 * u64::from(tx * ty) + 1) <= limit
            && self.host.bin(n, inst, f, (limit / 4).min(max_entries));
        // a failure is kept too: the same view is not binned again only to fail
        self.key = Some((key, ok));
        ok
    }

    /// Forgets the last binning (the next frame bins again).
    pub(crate) fn forget(&mut self) {
        self.key = None;
        self.uploaded = false;
    }

    /// Uploads the binned frame and encodes the compute pass that writes the target's picture;
    /// `load_base`: start from `scratch` and the target's depth (a render pass drew into them).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn encode(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        splatter: &Splatter,
        f: &Frame<'_>,
        n_opaque: u32,
        load_base: bool,
    ) {
        let size = f.target.size;
        let [tx, ty] = tiles(size);
        let h = &self.host;
        let upload = !self.uploaded;
        self.uploaded = true;
        let grow = |slot: &mut Option<wgpu::Buffer>, data: &[u32], label| {
            let need = (4 * data.len()).max(16) as u64;
            if slot.as_ref().is_none_or(|b| b.size() < need) {
                debug_assert!(upload, "re-binned without re-uploading");
                *slot = Some(
                    device.create_buffer(&wgpu::BufferDescriptor {
                        label: Some(label),
                        // room to grow, within what one binding may hold
                        size: need
                            .next_power_of_two()
                            .min(device.limits().max_storage_buffer_binding_size & !3)
                            .max(need),
                        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                        mapped_at_creation: false,
                    }),
                );
            }
            slot.as_ref().expect("just made").clone()
        };
        let starts = grow(&mut self.starts, &h.starts, "misc3d splat starts");
        let entries = grow(&mut self.entries, &h.entries, "misc3d splat entries");
        if upload {
            // through a staging belt kept from frame to frame: `queue.write_buffer` stages
            // into fresh memory each time, and a million sprites' 40 MB of fresh pages cost
            // lavapipe page faults every frame
            let data: [&[u8]; 3] = [
                bytemuck::cast_slice(&h.sprites),
                bytemuck::cast_slice(&h.starts),
                bytemuck::cast_slice(&h.entries),
            ];
            let total: u64 = data.iter().map(|d| d.len() as u64).sum();
            if self.belt.as_ref().is_none_or(|b| b.0 < total) {
                let chunk = (total + total / 4).next_power_of_two().max(1 << 20);
                self.belt = Some((chunk, wgpu::util::StagingBelt::new(device.clone(), chunk)));
            }
            let belt = &mut self.belt.as_mut().expect("just made").1;
            for (buf, d) in [&self.sprites, &starts, &entries].into_iter().zip(data) {
                if let Some(n) = wgpu::BufferSize::new(d.len() as u64) {
                    belt.write_buffer(encoder, buf, 0, n).copy_from_slice(d);
                }
            }
            belt.finish_and_recall_on_submit(encoder);
        }
        let p = Params {
            size,
            tiles_x: tx,
            n_tiles: tx * ty,
            chunks: h.chunks,
            n_opaque,
            load_base: u32::from(load_base),
            _pad: 0,
            background: f.background,
        };
        queue.write_buffer(&self.params, 0, bytemuck::bytes_of(&p));
        let base = self.scratch(device, size).clone();
        let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("misc3d splat bind group"),
            layout: &splatter.layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: self.params.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: self.sprites.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: starts.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: entries.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 4,
                    resource: wgpu::BindingResource::TextureView(&base),
                },
                wgpu::BindGroupEntry {
                    binding: 5,
                    resource: wgpu::BindingResource::TextureView(f.target.depth_view()),
                },
                wgpu::BindGroupEntry {
                    binding: 6,
                    resource: wgpu::BindingResource::TextureView(&f.target.resolved_view),
                },
            ],
        });
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("misc3d splat pass"),
            timestamp_writes: None,
        });
        pass.set_pipeline(&splatter.pipeline);
        pass.set_bind_group(0, &bind, &[]);
        pass.dispatch_workgroups(tx.div_ceil(STRIP), ty, 1);
    }
}
