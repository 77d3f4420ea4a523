//! Frame time of the viewer's renderer against a minimal raw-wgpu peer (indexed vertex buffer,
//! one pipeline, the same MSAA 4x target) at 1024x1024, for 200k, 1M and 5M triangles.
//! Also: re-contour latency (nmix3 256³), image3d sprite frame times and the slices panel's
//! redraw after a slider move.
//! `cargo bench -p misc3d-view --bench view_frame` (keep it short: `MISC3D_BENCH_SIZES=200000`,
//! `MISC3D_BENCH_ONLY=frames,recontour,image3d,slices`, `MISC3D_BENCH_N=128`).
//! image3d: `MISC3D_BENCH_POINTS=small|large` picks one case, `MISC3D_BENCH_PATH=instanced|compute`
//! one sprite path, `MISC3D_BENCH_RADIUS`, `MISC3D_BENCH_OPAQUE` change the sprites, and
//! `MISC3D_SPLAT_DEBUG=1` prints each compute frame split into encoding and submit + wait.

use egui_wgpu::wgpu;
use misc3d_view::camera::Camera;
use misc3d_view::offscreen::{describe, Headless};
use misc3d_view::renderer::{GpuScene, Settings, Target};
use misc3d_view::scene::{Mesh, Scene};
use std::time::Instant;
use wgpu::util::DeviceExt;

/// The tests' scenes and meshes (`tests/common`).
#[path = "../tests/common/mod.rs"]
mod common;

/// A red UV sphere with about `n` triangles (no stored normals).
fn sphere(n: usize) -> Mesh {
    let k = ((n as f64 / 2.0).sqrt()).ceil() as usize;
    let mut m = common::uv_sphere(k);
    m.normals.clear();
    m.color = vec![[1.0, 0.0, 0.0, 1.0]];
    m
}

fn wait(h: &Headless) {
    h.device.poll(wgpu::PollType::wait_indefinitely()).unwrap();
}

/// CPU time of the whole process (all threads: lavapipe's rasteriser threads included) in ms,
/// from /proc/self/stat (Linux; NaN elsewhere). Unlike wall time it barely moves with the load
/// other processes put on the machine, so it compares shader variants on a busy box.
fn cpu_ms() -> f64 {
    let Ok(s) = std::fs::read_to_string("/proc/self/stat") else {
        return f64::NAN;
    };
    // fields after the parenthesised command name; utime and stime are fields 14 and 15
    let rest = s.rsplit_once(')').map_or("", |r| r.1);
    let f: Vec<f64> = rest
        .split_whitespace()
        .skip(11)
        .take(2)
        .filter_map(|x| x.parse().ok())
        .collect();
    if f.len() < 2 {
        return f64::NAN;
    }
    (f[0] + f[1]) * 10.0 // USER_HZ = 100
}

/// Runs `f` and returns (wall ms, process CPU ms).
fn timed(f: impl FnOnce() -> f64) -> (f64, f64) {
    let c0 = cpu_ms();
    let w = f();
    (w, cpu_ms() - c0)
}

fn median(mut t: Vec<f64>) -> f64 {
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

const RAW: &str = r#"
struct U { mvp: mat4x4<f32> };
@group(0) @binding(0) var<uniform> u: U;
struct O { @builtin(position) p: vec4<f32>, @location(0) n: vec3<f32> };
@vertex fn vs(@location(0) p: vec3<f32>, @location(1) n: vec3<f32>) -> O {
    var o: O; o.p = u.mvp * vec4<f32>(p, 1.0); o.n = n; return o;
}
@fragment fn fs(i: O) -> @location(0) vec4<f32> {
    let d = max(normalize(i.n).z, 0.0);
    return vec4<f32>(0.3 + 0.7 * d, 0.0, 0.0, 1.0);
}
"#;

/// The minimal raw-wgpu peer: one indexed vertex buffer (position + normal), one trivial
/// pipeline, the viewer's MSAA colour + depth target.
struct Raw {
    pipe: wgpu::RenderPipeline,
    bg: wgpu::BindGroup,
    vb: wgpu::Buffer,
    ib: wgpu::Buffer,
    ub: wgpu::Buffer,
    msaa: wgpu::TextureView,
    resolve: wgpu::TextureView,
    depth: wgpu::TextureView,
    n: u32,
    cam: Camera,
}

fn raw_peer(h: &Headless, m: &Mesh) -> Raw {
    let d = &h.device;
    let normals = m.vertex_normals();
    let verts: Vec<f32> = m
        .vertices
        .iter()
        .zip(&normals)
        .flat_map(|(p, n)| [p[0], p[1], p[2], n[0], n[1], n[2]])
        .collect();
    let vb = d.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: None,
        contents: bytemuck::cast_slice(&verts),
        usage: wgpu::BufferUsages::VERTEX,
    });
    let ib = d.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: None,
        contents: bytemuck::cast_slice(m.faces.as_flattened()),
        usage: wgpu::BufferUsages::INDEX,
    });
    let ub = d.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: 64,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let module = d.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: None,
        source: wgpu::ShaderSource::Wgsl(RAW.into()),
    });
    let bgl = d.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: None,
        entries: &[wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::VERTEX,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        }],
    });
    let bg = d.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &bgl,
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: ub.as_entire_binding(),
        }],
    });
    let pl = d.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: None,
        bind_group_layouts: &[Some(&bgl)],
        immediate_size: 0,
    });
    let attrs = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3];
    let samples = h.renderer.samples;
    let pipe = d.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: None,
        layout: Some(&pl),
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs"),
            compilation_options: Default::default(),
            buffers: &[Some(wgpu::VertexBufferLayout {
                array_stride: 24,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &attrs,
            })],
        },
        primitive: Default::default(),
        depth_stencil: Some(wgpu::DepthStencilState {
            format: misc3d_view::renderer::DEPTH_FORMAT,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::LessEqual),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: wgpu::MultisampleState {
            count: samples,
            ..Default::default()
        },
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs"),
            compilation_options: Default::default(),
            targets: &[Some(misc3d_view::renderer::COLOR_FORMAT.into())],
        }),
        multiview_mask: None,
        cache: None,
    });
    let size = wgpu::Extent3d {
        width: 1024,
        height: 1024,
        depth_or_array_layers: 1,
    };
    let tex = |format, samples| {
        d.create_texture(&wgpu::TextureDescriptor {
            label: None,
            size,
            mip_level_count: 1,
            sample_count: samples,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            view_formats: &[],
        })
        .create_view(&Default::default())
    };
    let msaa = tex(misc3d_view::renderer::COLOR_FORMAT, samples);
    let resolve = tex(misc3d_view::renderer::COLOR_FORMAT, 1);
    let depth = tex(misc3d_view::renderer::DEPTH_FORMAT, samples);
    let cam = Camera::default_for(Scene::from_mesh(m.clone()).ranges());
    Raw {
        pipe,
        bg,
        vb,
        ib,
        ub,
        msaa,
        resolve,
        depth,
        n: 3 * m.faces.len() as u32,
        cam,
    }
}

impl Raw {
    /// One frame with rotation `i`: submit and wait, milliseconds.
    fn frame(&self, h: &Headless, i: usize) -> f64 {
        let d = &h.device;
        let mut c = self.cam.clone();
        c.orbit(i as f32, 0.0);
        let mvp = c.projection(1024, 1024) * c.view_matrix();
        h.queue
            .write_buffer(&self.ub, 0, bytemuck::cast_slice(&mvp.to_cols_array()));
        let t0 = Instant::now();
        let mut enc = d.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: None,
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &self.msaa,
                    depth_slice: None,
                    resolve_target: Some(&self.resolve),
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::WHITE),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &self.depth,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Discard,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&self.pipe);
            pass.set_bind_group(0, &self.bg, &[]);
            pass.set_vertex_buffer(0, self.vb.slice(..));
            pass.set_index_buffer(self.ib.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..self.n, 0, 0..1);
        }
        h.queue.submit([enc.finish()]);
        wait(h);
        t0.elapsed().as_secs_f64() * 1e3
    }
}

/// The viewer's renderer on one uploaded scene.
struct Viewer {
    gpu: GpuScene,
    target: Target,
    cam: Camera,
    /// Upload time, milliseconds.
    upload: f64,
}

fn viewer(h: &Headless, m: &Mesh, alpha: f32) -> Viewer {
    let mut m = m.clone();
    m.alpha = vec![alpha];
    let scene = Scene::from_mesh(m);
    let cam = Camera::default_for(scene.ranges());
    let t0 = Instant::now();
    let gpu = GpuScene::new(&h.device, &h.renderer, &scene, &cam);
    wait(h);
    let upload = t0.elapsed().as_secs_f64() * 1e3;
    gpu.wait_for_closure_tests();
    eprintln!(
        "alpha {alpha}: {} of 1 meshes culled; closure test done {:.1} ms after the upload",
        gpu.culled_meshes(&cam, [1024, 1024]),
        t0.elapsed().as_secs_f64() * 1e3 - upload
    );
    let target = Target::new(&h.device, [1024, 1024], gpu.samples());
    Viewer {
        gpu,
        target,
        cam,
        upload,
    }
}

impl Viewer {
    /// The commands of one frame with the camera turned by `degrees`.
    fn encode(&mut self, h: &Headless, degrees: f32) -> wgpu::CommandEncoder {
        let mut c = self.cam.clone();
        c.orbit(degrees, 0.0);
        let mut enc = h.device.create_command_encoder(&Default::default());
        h.renderer.render(
            &h.queue,
            &mut enc,
            &self.target,
            &mut self.gpu,
            &c,
            &Settings::default(),
        );
        enc
    }

    /// One frame with rotation `i`, timed in two parts: encoding (CPU work: sorting, binning)
    /// and submit + wait (the GPU), each (wall ms, process CPU ms).
    fn split_frame(&mut self, h: &Headless, i: usize) -> ((f64, f64), (f64, f64)) {
        let mut enc = None;
        let e = timed(|| {
            let t0 = Instant::now();
            enc = Some(self.encode(h, i as f32 + 0.5));
            t0.elapsed().as_secs_f64() * 1e3
        });
        let enc = enc.expect("encoded");
        let g = timed(|| {
            let t0 = Instant::now();
            h.queue.submit([enc.finish()]);
            wait(h);
            t0.elapsed().as_secs_f64() * 1e3
        });
        (e, g)
    }

    /// One frame with rotation `i`: submit and wait, milliseconds.
    fn frame(&mut self, h: &Headless, i: usize) -> f64 {
        let t0 = Instant::now();
        let enc = self.encode(h, i as f32);
        h.queue.submit([enc.finish()]);
        wait(h);
        t0.elapsed().as_secs_f64() * 1e3
    }
}

/// misc3d's nmix3(x, y, z, .5, .5) on an n³ grid over [-2, 2]³ (x = 1..n in the viewer).
fn nmix3(n: usize) -> misc3d_view::npy::Volume {
    let d = |x: f32, m: f32| {
        (-(x - m) * (x - m) / (2.0 * 0.25)).exp() / (0.5 * (2.0 * std::f32::consts::PI).sqrt())
    };
    let g: Vec<f32> = (0..n)
        .map(|i| -2.0 + 4.0 * i as f32 / (n - 1) as f32)
        .collect();
    let mut data = Vec::with_capacity(n * n * n);
    for &x in &g {
        for &y in &g {
            for &z in &g {
                data.push(
                    0.4 * d(x, 0.5) * d(y, 0.5) * d(z, 0.5)
                        + 0.3 * d(x, -0.5) * d(y, -0.5) * d(z, -0.5)
                        + 0.3 * d(x, 0.5) * d(y, -0.75) * d(z, 0.5),
                );
            }
        }
    }
    misc3d_view::npy::Volume {
        dims: [n, n, n],
        frames: 1,
        data,
    }
}

fn recontour(h: &Headless) {
    let n: usize = std::env::var("MISC3D_BENCH_N")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(256);
    if n == 0 {
        return;
    }
    let vol = nmix3(n);
    println!("\nre-contour latency, nmix3 {n}³ (contour with misc3d-core MC33 + GPU upload), level moved each time:");
    println!("| level | triangles | contour ms | upload ms | total ms |");
    println!("|---:|---:|---:|---:|---:|");
    let cam = Camera::default_for([[1.0; 3], [n as f32; 3]]);
    for level in [0.02f32, 0.021, 0.05, 0.051, 0.1] {
        let t0 = Instant::now();
        let m = misc3d_view::contour::isosurface(&vol, 0, level, [1.0, 0.0, 0.0, 1.0]);
        let tc = t0.elapsed().as_secs_f64() * 1e3;
        let nt = m.faces.len();
        let scene = Scene::from_mesh(m);
        let t1 = Instant::now();
        let gpu = GpuScene::new(&h.device, &h.renderer, &scene, &cam);
        wait(h);
        let tu = t1.elapsed().as_secs_f64() * 1e3;
        drop(gpu);
        println!("| {level} | {nt} | {tc:.1} | {tu:.1} | {:.1} |", tc + tu);
    }
}

/// Whether a section runs: `MISC3D_BENCH_ONLY=frames,recontour,image3d,slices` picks some.
fn section(name: &str) -> bool {
    std::env::var("MISC3D_BENCH_ONLY").map_or(true, |s| s.split(',').any(|x| x == name))
}

fn main() {
    let h = Headless::new().expect("GPU");
    println!("adapter: {}", describe(&h.adapter.get_info()));
    println!(
        "indexed opaque path (PRIMITIVE_INDEX): {}",
        h.renderer.has_fast_path()
    );
    if section("frames") {
        frames(&h);
    }
    if section("recontour") {
        recontour(&h);
    }
    if section("image3d") {
        image3d(&h);
    }
    if section("slices") {
        slices(&h);
    }
}

fn frames(h: &Headless) {
    println!("target 1024x1024, MSAA {}x; median of the frames after a warm-up frame, each with a new rotation", h.renderer.samples);
    let sizes: Vec<usize> = std::env::var("MISC3D_BENCH_SIZES")
        .ok()
        .map(|s| s.split(',').filter_map(|x| x.parse().ok()).collect())
        .unwrap_or_else(|| vec![200_000, 1_000_000, 5_000_000]);
    println!("| triangles | raw wgpu ms | viewer ms | ratio | ratio of fastest frames | CPU time ratio | viewer fps | upload ms | viewer alpha 0.5 ms (sorted) | open surface: viewer ms | ratio | CPU time ratio |");
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for n in sizes {
        let m = sphere(n);
        let frames = if n > 2_000_000 {
            3
        } else if n > 500_000 {
            7
        } else {
            11
        };
        // raw and viewer frames alternate, so both see the same machine load
        let raw = raw_peer(h, &m);
        let mut v = viewer(h, &m, 1.0);
        let mut vb = viewer(h, &m, 0.5);
        // the sphere without its north polar cap: an open surface, which is not culled
        let mut open = m.clone();
        let cap = open.faces.len() / ((open.faces.len() / 2) as f64).sqrt() as usize;
        open.faces.drain(..cap);
        let mut vo = viewer(h, &open, 1.0);
        let (mut tr, mut tv, mut tb, mut to) = (vec![], vec![], vec![], vec![]);
        let (mut cr, mut cv, mut co) = (0.0, 0.0, 0.0);
        for i in 0..frames + 1 {
            let (r, rc) = timed(|| raw.frame(h, i));
            let (a, ac) = timed(|| v.frame(h, i));
            let b = vb.frame(h, i);
            let (o, oc) = timed(|| vo.frame(h, i));
            if i > 0 {
                tr.push(r);
                tv.push(a);
                tb.push(b);
                to.push(o);
                cr += rc;
                cv += ac;
                co += oc;
            }
        }
        let best = |t: &[f64]| t.iter().copied().fold(f64::INFINITY, f64::min);
        let min_ratio = best(&tv) / best(&tr);
        let cpu_ratio = cv / cr;
        let (raw, view, blend, upload) = (median(tr), median(tv), median(tb), v.upload);
        let open = median(to);
        drop((v, vb, vo));
        println!(
            "| {} | {raw:.1} | {view:.1} | {:.2} | {min_ratio:.2} | {cpu_ratio:.2} | {:.1} | {upload:.0} | {blend:.1} | {open:.1} | {:.2} | {:.2} |",
            m.faces.len(),
            view / raw,
            1000.0 / view,
            open / raw,
            co / cr
        );
    }
}

/// image3d's points: the grid points of nmix3 on an n³ grid (x = 1..n) with the `keep` largest
/// values, coloured by bin like misc3d's defaults (heat colours, alpha (bin / nc)²), round
/// sprites of radius 1 (the grid step).
fn image3d_points(n: usize, keep: usize) -> misc3d_view::scene::Points {
    let vol = nmix3(n);
    let mut sorted = vol.data.clone();
    let k = sorted.len() - keep.min(sorted.len());
    let (_, lo, _) = sorted.select_nth_unstable_by(k, f32::total_cmp);
    let lo = *lo;
    let hi = vol.data.iter().copied().fold(f32::MIN, f32::max);
    let nc = 256usize;
    let (mut positions, mut colors) = (Vec::new(), Vec::new());
    for i in 0..n {
        for j in 0..n {
            for l in 0..n {
                let v = vol.data[(i * n + j) * n + l];
                if v < lo {
                    continue;
                }
                let b = (((v - lo) / (hi - lo) * nc as f32) as usize).min(nc - 1);
                let t = (b + 1) as f32 / nc as f32;
                positions.push([(i + 1) as f32, (j + 1) as f32, (l + 1) as f32]);
                colors.push([
                    1.0,
                    t,
                    0.5 * t,
                    if std::env::var("MISC3D_BENCH_OPAQUE").is_ok() {
                        1.0
                    } else {
                        t * t
                    },
                ]);
            }
        }
    }
    misc3d_view::scene::Points {
        positions,
        colors,
        alphas: vec![1.0],
        radius: std::env::var("MISC3D_BENCH_RADIUS")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(1.0),
        sprites: true,
    }
}

/// Frame time of image3d's sprites (blended, depth tested, re-sorted back to front every
/// frame since every frame turns the view), drawn instanced and by the compute splat; the two
/// alternate frame by frame so that both see the same machine load.
fn image3d(h: &Headless) {
    use misc3d_view::renderer::SpritePath;
    println!("\nimage3d sprites (nmix3, blended, depth-sorted each frame), 1024x1024:");
    println!("median frame ms (and the process CPU ms per frame, all threads), the two paths alternating frame by frame:");
    println!("| grid | points | samples | upload ms | instanced frame ms | fps | compute splat frame ms | fps | ratio | instanced CPU ms | compute CPU ms |");
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let cases: Vec<(usize, usize)> = match std::env::var("MISC3D_BENCH_POINTS") {
        Ok(s) if s == "small" => vec![(50, 12_501)],
        Ok(s) if s == "large" => vec![(256, 1_000_000)],
        _ => vec![(50, 12_501), (256, 1_000_000)],
    };
    for (n, keep) in cases {
        let p = image3d_points(n, keep);
        let np = p.positions.len();
        let scene = Scene {
            meshes: vec![],
            points: vec![p],
        };
        let cam = Camera::default_for(scene.ranges());
        let make = |path| {
            let t0 = Instant::now();
            let mut gpu = GpuScene::new(&h.device, &h.renderer, &scene, &cam);
            wait(h);
            let upload = t0.elapsed().as_secs_f64() * 1e3;
            gpu.set_sprite_path(path);
            let samples = gpu.samples();
            Viewer {
                gpu,
                target: Target::new(&h.device, [1024, 1024], samples),
                cam: cam.clone(),
                upload,
            }
        };
        let mut vi = make(SpritePath::Instanced);
        let mut vc = make(SpritePath::Compute);
        let samples = vi.gpu.samples();
        let frames = if np > 100_000 { 5 } else { 15 };
        let (mut ti, mut tc) = (vec![], vec![]);
        let (mut ci, mut cc) = (0.0, 0.0);
        let only = std::env::var("MISC3D_BENCH_PATH").unwrap_or_default();
        for i in 0..frames + 1 {
            let (a, ac) = if only == "compute" {
                (0.0, 0.0)
            } else {
                timed(|| vi.frame(h, i))
            };
            let (b, bc) = if only == "instanced" {
                (0.0, 0.0)
            } else {
                timed(|| vc.frame(h, i))
            };
            if i > 0 {
                ci += ac;
                cc += bc;
            }
            if std::env::var("MISC3D_SPLAT_DEBUG").is_ok() {
                eprintln!("frame {i}: instanced {a:.1} ms, compute {b:.1} ms");
                let (e, g) = vc.split_frame(h, i);
                eprintln!("  compute again: encode (sort + bin) {:.1} ms / {:.1} CPU ms, submit + wait {:.1} ms / {:.1} CPU ms", e.0, e.1, g.0, g.1);
            }
            if i > 0 {
                ti.push(a);
                tc.push(b);
            }
        }
        let (a, b) = (median(ti), median(tc));
        println!(
            "| {n}³ | {np} | {samples} | {:.0} | {a:.1} | {:.1} | {b:.1} | {:.1} | {:.2} | {:.0} | {:.0} |",
            vi.upload,
            1000.0 / a,
            1000.0 / b,
            a / b,
            ci / frames as f64,
            cc / frames as f64,
        );
    }
}

/// The slices panel drawn by egui-wgpu into a 1024x800 texture: one frame = the egui pass,
/// tessellation, uploading the changed plane textures and drawing; timed after moving one
/// slider (one plane changes) or the fourth index (all three change).
fn slices(h: &Headless) {
    use misc3d_view::slices::{SlicesOptions, SlicesPanel, VolumeData};
    println!("\nslices3d panel redraw after a slider move (egui-wgpu, 1024x800, texture upload included):");
    println!("| volume | slider | planes re-uploaded | redraw ms (median) | slice extraction + colouring ms |");
    println!("|---|---|---:|---:|---:|");
    let size = [1024u32, 800];
    // the panel draws into a single-sampled target, as the window's
    let target = Target::new(&h.device, size, 1);
    let view = &target.resolved_view;
    let cases: [(&str, [usize; 3], usize); 2] = [
        ("512³ float32", [512, 512, 512], 1),
        ("256×256×128×100", [256, 256, 128], 100),
    ];
    for (name, dims, frames) in cases {
        let n = dims.iter().product::<usize>() * frames;
        let data: Vec<f32> = (0..n)
            .map(|i| ((i % 9973) as f32 * 0.37).sin() + (i / 65536) as f32 * 1e-3)
            .collect();
        let vol = VolumeData::new(data, dims, frames, frames > 1).expect("volume");
        let opts = SlicesOptions::defaults(&vol, name).expect("options");
        let mut panel = SlicesPanel::new(vol, None, opts).expect("panel");
        let ctx = egui::Context::default();
        let mut er = egui_wgpu::Renderer::new(
            &h.device,
            misc3d_view::renderer::COLOR_FORMAT,
            egui_wgpu::RendererOptions {
                dithering: std::env::var("MISC3D_BENCH_NODITHER").is_err(),
                ..Default::default()
            },
        );
        let screen = egui_wgpu::ScreenDescriptor {
            size_in_pixels: size,
            pixels_per_point: 1.0,
        };
        let mut frame = |panel: &mut SlicesPanel| {
            let t0 = Instant::now();
            let input = egui::RawInput {
                screen_rect: Some(egui::Rect::from_min_size(
                    egui::Pos2::ZERO,
                    egui::vec2(size[0] as f32, size[1] as f32),
                )),
                ..Default::default()
            };
            let out = ctx.run_ui(input, |ui| panel.ui(ui));
            let jobs = ctx.tessellate(out.shapes, 1.0);
            let cpu = t0.elapsed().as_secs_f64() * 1e3;
            if std::env::var("MISC3D_BENCH_DEBUG").is_ok() {
                eprintln!("ui + tessellate {cpu:.1} ms, {} jobs", jobs.len());
                for j in &jobs {
                    if let egui::epaint::Primitive::Mesh(m) = &j.primitive {
                        let r = m.calc_bounds();
                        eprintln!(
                            "  {:?} {} idx, {:?} clip {:?}",
                            m.texture_id,
                            m.indices.len(),
                            r,
                            j.clip_rect
                        );
                    }
                }
            }
            for (id, deltas) in &out.textures_delta.set {
                for delta in deltas {
                    er.update_texture(&h.device, &h.queue, *id, delta);
                }
            }
            let mut enc = h.device.create_command_encoder(&Default::default());
            let extra = er.update_buffers(&h.device, &h.queue, &mut enc, &jobs, &screen);
            {
                let mut pass = enc
                    .begin_render_pass(&wgpu::RenderPassDescriptor {
                        label: None,
                        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                            view,
                            depth_slice: None,
                            resolve_target: None,
                            ops: wgpu::Operations {
                                load: wgpu::LoadOp::Clear(wgpu::Color::WHITE),
                                store: wgpu::StoreOp::Store,
                            },
                        })],
                        depth_stencil_attachment: None,
                        timestamp_writes: None,
                        occlusion_query_set: None,
                        multiview_mask: None,
                    })
                    .forget_lifetime();
                if std::env::var("MISC3D_BENCH_EMPTY").is_err() {
                    er.render(&mut pass, &jobs, &screen);
                }
            }
            h.queue
                .submit(extra.into_iter().chain(std::iter::once(enc.finish())));
            wait(h);
            for id in &out.textures_delta.free {
                er.free_texture(id);
            }
            t0.elapsed().as_secs_f64() * 1e3
        };
        frame(&mut panel);
        frame(&mut panel);
        let idle = median((0..5).map(|_| frame(&mut panel)).collect());
        println!("| {name} | none (idle frame) | 0 | {idle:.1} | 0 |");
        let sliders: &[(&str, usize)] = if frames > 1 {
            &[("x", 0), ("t", 3)]
        } else {
            &[("x", 0), ("z", 2)]
        };
        for &(sname, axis) in sliders {
            let mut t = Vec::new();
            let mut prep = Vec::new();
            let before = panel.uploads();
            for _ in 0..7 {
                let mut idx = panel.index();
                idx[axis] = (idx[axis] + 1) % [dims[0], dims[1], dims[2], frames][axis];
                panel.set_index(idx);
                t.push(frame(&mut panel));
                prep.push(panel.last_update().as_secs_f64() * 1e3);
            }
            let per = (panel.uploads() - before) / 7;
            println!(
                "| {name} | {sname} | {per} | {:.1} | {:.1} |",
                median(t),
                median(prep)
            );
        }
    }
}
