//! A scene into GPU buffers: positions, normals, faces, per-triangle colours, the draw order,
//! sprite instances and the box; uniform meshes get one indexed draw each, and their closure
//! tests start in the background (`cull.rs`).

use super::bbox::bbox_lines;
use super::cull::{queue_hidden, spawn_hidden, ClosureJobs};
use super::flat::flat_faces;
use super::frame::Uniforms;
use super::sort::DepthSort;
use super::{pack, splat, GpuScene, Renderer, SpritePath, UniformDraw};
use crate::camera::Camera;
use crate::scene::Scene;
use egui_wgpu::wgpu;
use glam::Vec3;
use rayon::prelude::*;
use wgpu::util::DeviceExt;

/// Colours and material of one uniform-mesh draw (`uniform.wgsl`'s `MeshDraw`).
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(super) struct MeshDraw {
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
            splat_limit: splat::MAX_ENTRIES,
            splatted: false,
            cpu_adapter: device.adapter_info().device_type == wgpu::DeviceType::Cpu,
            tri_sort: DepthSort::default(),
            pt_sort: DepthSort::default(),
            cull_hidden: true,
        }
    }
}
