//! The offscreen target of one view: MSAA colour and depth textures, resolved into a texture
//! that egui composites (window) or that is read back (screenshots).

use egui_wgpu::wgpu;

/// Colour format of the offscreen target (sRGB-encoded values blended as R blends them).
pub const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
/// Depth format.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// The MSAA colour, depth and resolve textures of one view.
pub struct Target {
    /// Size in pixels.
    pub size: [u32; 2],
    /// Samples per pixel.
    pub samples: u32,
    pub(super) msaa: Option<wgpu::TextureView>,
    pub(super) depth: wgpu::TextureView,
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
