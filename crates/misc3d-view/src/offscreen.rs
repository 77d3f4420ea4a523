//! Headless rendering: a wgpu device without a window (lavapipe in CI), screenshots read back
//! from the same offscreen target the window composites.

use crate::camera::Camera;
use crate::renderer::{GpuScene, Renderer, Settings, Target, COLOR_FORMAT};
use crate::scene::Scene;
use egui_wgpu::wgpu;

/// A GPU device without a surface.
pub struct Headless {
    /// The adapter in use.
    pub adapter: wgpu::Adapter,
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// The scene pipelines.
    pub renderer: Renderer,
}

/// Adapter name, backend and device type in one line (for logs and benchmark records).
pub fn describe(info: &wgpu::AdapterInfo) -> String {
    format!(
        "{} ({:?}, {:?}, driver {} {})",
        info.name, info.backend, info.device_type, info.driver, info.driver_info
    )
}

/// Samples per pixel to use: 4 where the format allows it, else 1.
pub fn msaa_samples(adapter: &wgpu::Adapter) -> u32 {
    let f = adapter.get_texture_format_features(COLOR_FORMAT);
    let d = adapter.get_texture_format_features(crate::renderer::DEPTH_FORMAT);
    if f.flags.sample_count_supported(4) && d.flags.sample_count_supported(4) {
        4
    } else {
        1
    }
}

impl Headless {
    /// Opens a device on any adapter (`WGPU_BACKEND` / `WGPU_ADAPTER_NAME` are honoured).
    ///
    /// Without `WGPU_BACKEND` the primary backends (Vulkan, Metal, DX12) are tried first and
    /// OpenGL only where they give no adapter: the GL backend's EGL probes Wayland, which
    /// prints "XDG_RUNTIME_DIR is invalid or not set" on headless machines.
    pub fn new() -> Result<Self, String> {
        let from_env = std::env::var_os("WGPU_BACKEND").is_some();
        let open = |backends: Option<wgpu::Backends>| {
            let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
            if let Some(b) = backends {
                desc.backends = b;
            }
            let instance = wgpu::Instance::new(desc);
            pollster::block_on(wgpu::util::initialize_adapter_from_env_or_default(
                &instance, None,
            ))
        };
        let first = if from_env {
            open(None)
        } else {
            open(Some(wgpu::Backends::PRIMARY))
        };
        let adapter = match first {
            Ok(a) => Ok(a),
            Err(_) if !from_env => open(None),
            Err(e) => Err(e),
        }
        .map_err(|e| {
            format!("no GPU adapter available (install mesa-vulkan-drivers for lavapipe): {e}")
        })?;
        let limits = adapter.limits();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("misc3d headless"),
            required_features: adapter.features() & wgpu::Features::PRIMITIVE_INDEX,
            required_limits: limits,
            ..Default::default()
        }))
        .map_err(|e| format!("could not open the GPU device: {e}"))?;
        let renderer = Renderer::new(&device, msaa_samples(&adapter));
        Ok(Headless {
            adapter,
            device,
            queue,
            renderer,
        })
    }

    /// Renders `scene` at `width` x `height` and returns straight RGBA8 rows.
    pub fn screenshot(
        &self,
        scene: &Scene,
        cam: &Camera,
        settings: &Settings,
        width: u32,
        height: u32,
    ) -> Result<image::RgbaImage, String> {
        let mut gpu = GpuScene::new(&self.device, &self.renderer, scene, cam);
        self.screenshot_gpu(&mut gpu, cam, settings, width, height)
    }

    /// Renders an uploaded scene and reads the picture back.
    pub fn screenshot_gpu(
        &self,
        gpu: &mut GpuScene,
        cam: &Camera,
        settings: &Settings,
        width: u32,
        height: u32,
    ) -> Result<image::RgbaImage, String> {
        let target = Target::new(&self.device, [width, height], gpu.samples());
        let mut enc = self.device.create_command_encoder(&Default::default());
        self.renderer
            .render(&self.queue, &mut enc, &target, gpu, cam, settings);
        read_texture(
            &self.device,
            &self.queue,
            enc,
            &target.resolved,
            target.size,
        )
    }
}

/// Copies `tex` (RGBA8, `size`) into host memory after submitting `enc`.
pub fn read_texture(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    mut enc: wgpu::CommandEncoder,
    tex: &wgpu::Texture,
    size: [u32; 2],
) -> Result<image::RgbaImage, String> {
    let [w, h] = size;
    let row = 4 * w;
    let padded =
        row.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let buf = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("misc3d readback"),
        size: u64::from(padded) * u64::from(h),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    enc.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture: tex,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyBufferInfo {
            buffer: &buf,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded),
                rows_per_image: Some(h),
            },
        },
        wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
    );
    queue.submit([enc.finish()]);
    let slice = buf.slice(..);
    let (tx, rx) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| format!("GPU poll failed: {e}"))?;
    rx.recv()
        .map_err(|_| "GPU readback was dropped".to_string())?
        .map_err(|e| format!("GPU readback failed: {e}"))?;
    let data = slice
        .get_mapped_range()
        .map_err(|e| format!("GPU readback failed: {e:?}"))?;
    let mut out = Vec::with_capacity((row * h) as usize);
    for y in 0..h as usize {
        let start = y * padded as usize;
        out.extend_from_slice(&data[start..start + row as usize]);
    }
    drop(data);
    buf.unmap();
    image::RgbaImage::from_raw(w, h, out).ok_or_else(|| "bad readback size".to_string())
}
