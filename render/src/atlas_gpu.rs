//! The atlas on the GPU: every mip level packed into one 2D array texture
//! ([`crate::packing`]), uploaded whole once and then rectangle by rectangle after edits.

use meshcolors::atlas::{Atlas, AtlasUpdate, TexelFormat};

use crate::error::RenderError;
use crate::packing::{LevelPacking, pack_levels};

/// Most levels an atlas has (`MAX_LOG2_RESOLUTION + 1`): the size of the shader's per-level
/// uniform arrays.
pub const LEVEL_SLOTS: usize = meshcolors::MAX_LOG2_RESOLUTION as usize + 1;

/// Layers to allocate for `pages` pages. wgpu's GL backend makes a one-layer texture a
/// `TEXTURE_2D`, which cannot be sampled as a 2D array: there, allocate at least two.
pub fn array_layers(device: &wgpu::Device, pages: u32) -> u32 {
    if device.adapter_info().backend == wgpu::Backend::Gl { pages.max(2) } else { pages }
}

/// The wgpu format of an atlas texel format.
pub fn texture_format(format: TexelFormat) -> wgpu::TextureFormat {
    match format {
        TexelFormat::Rgba32Float => wgpu::TextureFormat::Rgba32Float,
        TexelFormat::Rgba16Float => wgpu::TextureFormat::Rgba16Float,
        TexelFormat::Rgba8Unorm => wgpu::TextureFormat::Rgba8Unorm,
    }
}

/// The atlas's packed level texture on the GPU.
#[derive(Debug)]
pub struct AtlasGpu {
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    packing: LevelPacking,
    format: TexelFormat,
}

impl AtlasGpu {
    /// Packs the levels into one texture and uploads every texel.
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, atlas: &Atlas) -> Result<Self, RenderError> {
        let format = atlas.format();
        if format == TexelFormat::Rgba32Float && !device.features().contains(wgpu::Features::FLOAT32_FILTERABLE) {
            return Err(RenderError::MissingFeature("filtering of rgba32float textures (FLOAT32_FILTERABLE)"));
        }
        let limits = device.limits();
        let pages = atlas.layout().page_count();
        let sizes: Vec<[u32; 2]> = atlas.levels().iter().map(|l| [l.width, l.height]).collect();
        let packing = pack_levels(&sizes, pages, limits.max_texture_dimension_2d, limits.max_texture_array_layers)?;
        let layers = array_layers(device, packing.layers);
        if layers > limits.max_texture_array_layers {
            return Err(RenderError::DeviceLimit {
                what: "array layers",
                needed: layers,
                allowed: limits.max_texture_array_layers,
            });
        }
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("mesh color atlas (all levels)"),
            size: wgpu::Extent3d { width: packing.size[0], height: packing.size[1], depth_or_array_layers: layers },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: texture_format(format),
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        #[expect(clippy::cast_possible_truncation, reason = "bytes per texel")]
        let bpp = format.bytes_per_texel() as u32;
        for (level, place) in atlas.levels().iter().zip(&packing.levels) {
            queue.write_texture(
                wgpu::TexelCopyTextureInfo {
                    texture: &texture,
                    mip_level: 0,
                    origin: wgpu::Origin3d { x: place.origin[0], y: place.origin[1], z: place.first_layer },
                    aspect: wgpu::TextureAspect::All,
                },
                &level.data,
                wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(level.width * bpp),
                    rows_per_image: Some(level.height),
                },
                wgpu::Extent3d { width: level.width, height: level.height, depth_or_array_layers: level.layers },
            );
        }
        let view = texture.create_view(&wgpu::TextureViewDescriptor {
            dimension: Some(wgpu::TextureViewDimension::D2Array),
            ..Default::default()
        });
        Ok(Self { texture, view, packing, format })
    }

    /// Uploads the rectangles an incremental update rewrote; returns the bytes sent.
    pub fn update(&self, queue: &wgpu::Queue, atlas: &Atlas, update: &AtlasUpdate) -> u64 {
        let bpp = self.format.bytes_per_texel();
        let mut bytes = 0u64;
        for r in &update.rects {
            let level = atlas.level(r.level as usize);
            let place = &self.packing.levels[r.level as usize];
            let offset = level.offset(r.page, r.x, r.y, bpp) as u64;
            queue.write_texture(
                wgpu::TexelCopyTextureInfo {
                    texture: &self.texture,
                    mip_level: 0,
                    origin: wgpu::Origin3d {
                        x: place.origin[0] + r.x,
                        y: place.origin[1] + r.y,
                        z: place.first_layer + r.page,
                    },
                    aspect: wgpu::TextureAspect::All,
                },
                &level.data,
                wgpu::TexelCopyBufferLayout {
                    offset,
                    #[expect(clippy::cast_possible_truncation, reason = "bytes per texel")]
                    bytes_per_row: Some(level.width * bpp as u32),
                    rows_per_image: Some(level.height),
                },
                wgpu::Extent3d { width: r.width, height: r.height, depth_or_array_layers: 1 },
            );
            bytes += u64::from(r.width) * u64::from(r.height) * bpp as u64;
        }
        bytes
    }

    /// The view of the packed texture (a 2D array).
    pub fn view(&self) -> &wgpu::TextureView {
        &self.view
    }

    /// Where each level sits in the packed texture.
    pub fn packing(&self) -> &LevelPacking {
        &self.packing
    }

    /// Bytes of the packed texture (all layers).
    pub fn byte_size(&self) -> u64 {
        self.packing.texel_count() * self.format.bytes_per_texel() as u64
    }

    /// The texel format.
    pub fn format(&self) -> TexelFormat {
        self.format
    }
}
