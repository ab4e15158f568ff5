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

/// The packing of `atlas`'s levels that [`AtlasGpu::new`] allocates on a device whose 2D
/// textures are at most `max_dimension` texels a side with `max_layers` layers. Pure, so that
/// benchmarks size the GPU texture without a device.
pub fn plan_packing(atlas: &Atlas, max_dimension: u32, max_layers: u32) -> Result<LevelPacking, RenderError> {
    let pages = atlas.layout().page_count();
    pack_levels(&allocated_sizes(atlas), pages, max_dimension, max_layers)
}

/// Each level's page size as the core allocated it (`stride` by `rows`): the packed texture
/// gives every level that much room, so that the atlas grows within it without a new texture.
fn allocated_sizes(atlas: &Atlas) -> Vec<[u32; 2]> {
    atlas.levels().iter().map(|l| [l.stride, l.rows]).collect()
}

/// Bytes of a packed texture of `format` as allocated with at least `min_layers` layers
/// (wgpu's GL backend needs 2 for an array texture: [`array_layers`]).
pub fn packed_bytes(packing: &LevelPacking, format: TexelFormat, min_layers: u32) -> u64 {
    u64::from(packing.size[0])
        * u64::from(packing.size[1])
        * u64::from(packing.layers.max(min_layers))
        * format.bytes_per_texel() as u64
}

/// The atlas's packed level texture on the GPU.
#[derive(Debug)]
pub struct AtlasGpu {
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    packing: LevelPacking,
    format: TexelFormat,
    layers: u32,
    pages: u32,
}

impl AtlasGpu {
    /// Packs the levels into one texture and uploads every texel.
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, atlas: &Atlas) -> Result<Self, RenderError> {
        let format = atlas.format();
        if format == TexelFormat::Rgba32Float && !device.features().contains(wgpu::Features::FLOAT32_FILTERABLE) {
            return Err(RenderError::MissingFeature("filtering of rgba32float textures (FLOAT32_FILTERABLE)"));
        }
        let limits = device.limits();
        let packing = plan_packing(atlas, limits.max_texture_dimension_2d, limits.max_texture_array_layers)?;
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
                    bytes_per_row: Some(level.stride * bpp),
                    rows_per_image: Some(level.rows),
                },
                wgpu::Extent3d { width: level.width, height: level.height, depth_or_array_layers: level.layers },
            );
        }
        let view = texture.create_view(&wgpu::TextureViewDescriptor {
            dimension: Some(wgpu::TextureViewDimension::D2Array),
            ..Default::default()
        });
        let pages = atlas.layout().page_count();
        Ok(Self { texture, view, packing, format, layers, pages })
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
                    bytes_per_row: Some(level.stride * bpp as u32),
                    rows_per_image: Some(level.rows),
                },
                wgpu::Extent3d { width: r.width, height: r.height, depth_or_array_layers: 1 },
            );
            bytes += u64::from(r.width) * u64::from(r.height) * bpp as u64;
        }
        bytes
    }

    /// True when `atlas` still fits this texture as packed: the same levels, pages and
    /// allocation sizes (then edits upload only their rectangles).
    pub fn fits(&self, atlas: &Atlas) -> bool {
        let sizes = allocated_sizes(atlas);
        sizes.len() == self.packing.levels.len()
            && atlas.layout().page_count() == self.pages
            && atlas.format() == self.format
            && sizes.iter().zip(&self.packing.levels).all(|(s, p)| *s == p.size)
    }

    /// The view of the packed texture (a 2D array).
    pub fn view(&self) -> &wgpu::TextureView {
        &self.view
    }

    /// Where each level sits in the packed texture.
    pub fn packing(&self) -> &LevelPacking {
        &self.packing
    }

    /// Bytes of the packed texture as allocated (all layers).
    pub fn byte_size(&self) -> u64 {
        packed_bytes(&self.packing, self.format, self.layers)
    }

    /// The texel format.
    pub fn format(&self) -> TexelFormat {
        self.format
    }
}
