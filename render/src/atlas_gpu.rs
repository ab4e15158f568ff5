//! The atlas on the GPU: one 2D array texture per mip level (one layer per page), uploaded
//! whole once and then rectangle by rectangle after edits.

use meshcolors::atlas::{Atlas, AtlasUpdate, TexelFormat};

use crate::error::RenderError;

/// Number of level slots the shader binds (`MAX_LOG2_RESOLUTION + 1`); unused slots get a
/// 1×1 placeholder.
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

/// The atlas's level textures on the GPU.
#[derive(Debug)]
pub struct AtlasGpu {
    textures: Vec<wgpu::Texture>,
    views: Vec<wgpu::TextureView>,
    level_sizes: Vec<[u32; 2]>,
    format: TexelFormat,
}

impl AtlasGpu {
    /// Creates the level textures and uploads every texel.
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, atlas: &Atlas) -> Result<Self, RenderError> {
        let format = atlas.format();
        if format == TexelFormat::Rgba32Float && !device.features().contains(wgpu::Features::FLOAT32_FILTERABLE) {
            return Err(RenderError::MissingFeature("filtering of rgba32float textures (FLOAT32_FILTERABLE)"));
        }
        let limits = device.limits();
        let pages = atlas.layout().page_count();
        let layers = array_layers(device, pages);
        if layers > limits.max_texture_array_layers {
            return Err(RenderError::DeviceLimit {
                what: "array layers",
                needed: layers,
                allowed: limits.max_texture_array_layers,
            });
        }
        let mut textures = Vec::new();
        let mut level_sizes = Vec::new();
        for (l, level) in atlas.levels().iter().enumerate() {
            let size = level.width.max(level.height);
            if size > limits.max_texture_dimension_2d {
                return Err(RenderError::DeviceLimit {
                    what: "texture size",
                    needed: size,
                    allowed: limits.max_texture_dimension_2d,
                });
            }
            let texture = device.create_texture(&wgpu::TextureDescriptor {
                label: Some(&format!("mesh color atlas level {l}")),
                size: wgpu::Extent3d { width: level.width, height: level.height, depth_or_array_layers: layers },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: texture_format(format),
                usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
                view_formats: &[],
            });
            let bpp = format.bytes_per_texel() as u32;
            queue.write_texture(
                wgpu::TexelCopyTextureInfo {
                    texture: &texture,
                    mip_level: 0,
                    origin: wgpu::Origin3d::ZERO,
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
            level_sizes.push([level.width, level.height]);
            textures.push(texture);
        }
        while textures.len() < LEVEL_SLOTS {
            textures.push(device.create_texture(&wgpu::TextureDescriptor {
                label: Some("unused atlas level"),
                size: wgpu::Extent3d { width: 1, height: 1, depth_or_array_layers: array_layers(device, 1) },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: texture_format(format),
                usage: wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[],
            }));
        }
        let views = textures
            .iter()
            .map(|t| {
                t.create_view(&wgpu::TextureViewDescriptor {
                    dimension: Some(wgpu::TextureViewDimension::D2Array),
                    ..Default::default()
                })
            })
            .collect();
        Ok(Self { textures, views, level_sizes, format })
    }

    /// Uploads the rectangles an incremental update rewrote; returns the bytes sent.
    pub fn update(&self, queue: &wgpu::Queue, atlas: &Atlas, update: &AtlasUpdate) -> u64 {
        let bpp = self.format.bytes_per_texel();
        let mut bytes = 0u64;
        for r in &update.rects {
            let level = atlas.level(r.level as usize);
            let offset = level.offset(r.page, r.x, r.y, bpp) as u64;
            queue.write_texture(
                wgpu::TexelCopyTextureInfo {
                    texture: &self.textures[r.level as usize],
                    mip_level: 0,
                    origin: wgpu::Origin3d { x: r.x, y: r.y, z: r.page },
                    aspect: wgpu::TextureAspect::All,
                },
                &level.data,
                wgpu::TexelCopyBufferLayout {
                    offset,
                    bytes_per_row: Some(level.width * bpp as u32),
                    rows_per_image: Some(level.height),
                },
                wgpu::Extent3d { width: r.width, height: r.height, depth_or_array_layers: 1 },
            );
            bytes += u64::from(r.width) * u64::from(r.height) * bpp as u64;
        }
        bytes
    }

    /// Views of the level slots (placeholders beyond the atlas's levels).
    pub fn views(&self) -> &[wgpu::TextureView] {
        &self.views
    }

    /// `[width, height]` of each real level.
    pub fn level_sizes(&self) -> &[[u32; 2]] {
        &self.level_sizes
    }

    /// The texel format.
    pub fn format(&self) -> TexelFormat {
        self.format
    }
}
