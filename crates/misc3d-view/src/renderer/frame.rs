//! One frame: the uniforms, the scene pass (uniform meshes, the indexed and vertex-pulling
//! opaque paths, wire frames, the box, sprites, then the translucent parts back to front), or
//! the compute splat of a points-only scene.

use super::target::Target;
use super::{pack, splat, GpuScene, Renderer, Settings};
use crate::camera::Camera;
use egui_wgpu::wgpu;
use glam::{Mat3, Mat4, Vec3};
use rayon::prelude::*;

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(super) struct Uniforms {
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

impl Renderer {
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
        let splatter = self.splat.get_or_init(|| splat::Splatter::new(device));
        let n_op = scene.opaque_pts.len();
        let n = n_op + scene.blend_pts.len();
        if !splat::fits(device, n) {
            return false;
        }
        let state = scene
            .splat
            .get_or_insert_with(|| splat::SplatState::new(device, n));
        // the blend list holds normalised positions (data - mid) / half of the upload
        let (mid, half) = scene.norm;
        let f = splat::Frame {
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
                splat::SpriteIn {
                    q: ((Vec3::new(p[0], p[1], p[2]) - mid) * inv_half).into(),
                    r: p[3],
                    color: pack([p[4], p[5], p[6], p[7]]),
                }
            } else {
                let t = &blend[i - n_op];
                splat::SpriteIn {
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

impl GpuScene {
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
}
