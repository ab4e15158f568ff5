//! The atlas on the GPU: every mip level packed into one 2D array texture
//! ([`crate::packing`]), uploaded whole once and then rectangle by rectangle after edits.
//!
//! Each level gets the room its page needs now (a fresh atlas) or an eighth more rows (after
//! the atlas grew), so that a layout that grows while painting fits the same texture for a
//! while; when it outgrows it, a larger texture takes the old texels by a GPU copy (nothing
//! already placed moves in a growing layout) and only the edit's rectangles are uploaded.
//! A streamed atlas ([`TexelStore::Streamed`]) keeps no texels on the CPU: its updates carry
//! their rectangles' texels, and a whole upload makes each level from the mip chain.
//!
//! With material planes ([`MaterialPlanes`]) the texture holds three planes of the same
//! layers: plane 0 the base color, 1 the material (roughness, metallic, height), 2 emissive;
//! plane `p`'s copy of layer `z` is layer `p * plane_layers + z`, so every plane is read with
//! the same 4D coordinates.

use meshcolors::atlas::{Atlas, AtlasUpdate, LevelFill, LevelTexture, TexelFormat, TexelStore};
use meshcolors::layers::{MaterialPlanes, Plane};
use meshcolors::{MipChain, Rgba16};

use crate::error::RenderError;
use crate::packing::{LevelPacking, pack_levels_in};

/// Most bytes one whole-level upload writes at once.
const UPLOAD_BYTES: u32 = 4 << 20;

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

/// The room each level gets: its page size now, or with an eighth more rows (`headroom`,
/// after growth) up to `max_dimension`.
fn level_room(atlas: &Atlas, headroom: bool, max_dimension: u32) -> Vec<[u32; 2]> {
    let layout = atlas.layout();
    (0..layout.level_count())
        .map(|l| {
            let [w, h] = layout.level_size(l);
            if headroom { [w, (h + h / 8).min(max_dimension.max(h))] } else { [w, h] }
        })
        .collect()
}

/// The packing of `atlas`'s levels that [`AtlasGpu::new`] allocates (with `headroom`: the
/// room it gives after growth) on a device whose 2D textures are at most `max_dimension`
/// texels a side with `max_layers` layers, and at least `min_layers` ([`array_layers`] of 1).
/// Pure, so that benchmarks size the GPU texture without a device.
pub fn plan_packing(
    atlas: &Atlas,
    [max_dimension, max_layers, min_layers]: [u32; 3],
    headroom: bool,
) -> Result<LevelPacking, RenderError> {
    let pages = atlas.layout().page_count();
    let pack = |room: &[[u32; 2]]| pack_levels_in(room, pages, max_dimension, max_layers, min_layers);
    match pack(&level_room(atlas, headroom, max_dimension)) {
        Err(_) if headroom => pack(&level_room(atlas, false, max_dimension)),
        result => result,
    }
}

/// Bytes of a packed texture of `format` as allocated with at least `min_layers` layers
/// (wgpu's GL backend needs 2 for an array texture: [`array_layers`]).
pub fn packed_bytes(packing: &LevelPacking, format: TexelFormat, min_layers: u32) -> u64 {
    u64::from(packing.size[0])
        * u64::from(packing.size[1])
        * u64::from(packing.layers.max(min_layers))
        * format.bytes_per_texel() as u64
}

/// A whole atlas's upload in steps ([`AtlasGpu::begin_upload`]): level after level, each
/// plane's texels made from its chain a few blocks at a time ([`LevelFill`]) and written
/// once the level is complete, so that a frame does a bounded part of the work. The atlas
/// must not change until it is done (an [`AtlasUpload::advance`] on a changed one is an
/// error).
#[derive(Debug)]
pub struct AtlasUpload {
    gpu: AtlasGpu,
    /// The level and plane written next.
    level: usize,
    plane: u32,
    /// That level's texels made so far (a streamed atlas, or a material plane).
    fill: Option<LevelFill>,
    /// The layout's level sizes and blocks when it began.
    sizes: Vec<[u32; 2]>,
    blocks: usize,
}

impl AtlasUpload {
    /// Makes and uploads texels of `atlas` (the atlas it began with; `chain` for a streamed
    /// one, `planes` when it holds them) until about `texels` texels were made or written, at
    /// least one step. Returns whether every level of every plane is on the GPU now.
    pub fn advance(
        &mut self,
        queue: &wgpu::Queue,
        atlas: &Atlas,
        chain: Option<&MipChain<Rgba16>>,
        planes: Option<&MaterialPlanes>,
        texels: u64,
    ) -> Result<bool, RenderError> {
        let layout = atlas.layout();
        let same = layout.level_count() == self.sizes.len()
            && layout.blocks().len() == self.blocks
            && (0..self.sizes.len()).all(|l| layout.level_size(l) == self.sizes[l])
            && planes.is_some() == (self.gpu.planes > 1);
        if !same {
            return Err(RenderError::Atlas("the atlas changed during its upload".into()));
        }
        let atlas_error = |e: meshcolors::AtlasError| RenderError::Atlas(e.to_string());
        let mut spent = 0u64;
        while !self.is_done() && (spent == 0 || spent < texels) {
            let l = self.level;
            match level_source(atlas, chain, planes, self.plane)? {
                None => self.gpu.write_level(queue, atlas.level(l), l, 0),
                Some(chain) => {
                    let fill = match &mut self.fill {
                        Some(fill) => fill,
                        empty => empty.insert(LevelFill::new(layout, atlas.format(), l).map_err(atlas_error)?),
                    };
                    spent += fill.fill(chain, layout, texels.saturating_sub(spent)).map_err(atlas_error)?;
                    if !fill.is_done() {
                        continue;
                    }
                    if let Some(level) = self.fill.take().map(LevelFill::into_texture) {
                        self.gpu.write_level(queue, &level, l, self.plane);
                    }
                }
            }
            let [w, h] = self.sizes[l];
            spent += u64::from(w) * u64::from(h) * u64::from(layout.page_count());
            self.plane += 1;
            if self.plane == self.gpu.planes {
                (self.plane, self.level) = (0, l + 1);
            }
        }
        Ok(self.is_done())
    }

    /// Whether every level of every plane is uploaded.
    pub fn is_done(&self) -> bool {
        self.level == self.sizes.len()
    }

    /// The texture, complete once [`AtlasUpload::is_done`].
    pub fn into_gpu(self) -> AtlasGpu {
        self.gpu
    }
}

/// Where plane `plane`'s texels of `atlas` come from: `None` for the base color of an atlas
/// that keeps them (its own levels), else the mip chain to make them from (`chain` for a
/// streamed base color, a material plane's chain from `planes`).
fn level_source<'a>(
    atlas: &Atlas,
    chain: Option<&'a MipChain<Rgba16>>,
    planes: Option<&'a MaterialPlanes>,
    plane: u32,
) -> Result<Option<&'a MipChain<Rgba16>>, RenderError> {
    match (plane, atlas.store()) {
        (0, TexelStore::Kept) => Ok(None),
        (0, TexelStore::Streamed) => {
            chain.map(Some).ok_or(RenderError::NotEnabled("the mip chain of a streamed atlas"))
        }
        (p, _) => {
            let planes = planes.ok_or(RenderError::NotEnabled("the material planes of a scene that shows them"))?;
            Ok(Some(planes.chain(Plane::ALL[p as usize - 1])))
        }
    }
}

/// The atlas's packed level texture on the GPU.
#[derive(Debug)]
pub struct AtlasGpu {
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    packing: LevelPacking,
    format: TexelFormat,
    /// Layers of one plane.
    layers: u32,
    pages: u32,
    /// Planes held: 1 (base color) or 3 (with the material planes).
    planes: u32,
}

impl AtlasGpu {
    /// Packs the levels into one texture and uploads every texel: from the atlas's own levels,
    /// or, for a streamed atlas, made from `chain` one level at a time; with `planes`, their
    /// levels too, made from their chains.
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        atlas: &Atlas,
        chain: Option<&MipChain<Rgba16>>,
        planes: Option<&MaterialPlanes>,
    ) -> Result<Self, RenderError> {
        let mut upload = Self::begin_upload(device, atlas, planes.is_some())?;
        upload.advance(queue, atlas, chain, planes, u64::MAX)?;
        Ok(upload.gpu)
    }

    /// An empty texture for `atlas` (with the material planes when `material`) whose texels
    /// [`AtlasUpload::advance`] uploads in steps.
    pub fn begin_upload(device: &wgpu::Device, atlas: &Atlas, material: bool) -> Result<AtlasUpload, RenderError> {
        let gpu = Self::allocate(device, atlas, false, planes_for(material))?;
        let sizes = (0..atlas.layout().level_count()).map(|l| atlas.layout().level_size(l)).collect();
        Ok(AtlasUpload { gpu, level: 0, plane: 0, fill: None, sizes, blocks: atlas.layout().blocks().len() })
    }

    /// An empty texture of `planes` planes for `atlas`, with the room growth asks for when
    /// `headroom`.
    fn allocate(device: &wgpu::Device, atlas: &Atlas, headroom: bool, planes: u32) -> Result<Self, RenderError> {
        let format = atlas.format();
        if format == TexelFormat::Rgba32Float && !device.features().contains(wgpu::Features::FLOAT32_FILTERABLE) {
            return Err(RenderError::MissingFeature("filtering of rgba32float textures (FLOAT32_FILTERABLE)"));
        }
        let limits = device.limits();
        let min_layers = array_layers(device, 1);
        let packing = plan_packing(
            atlas,
            [limits.max_texture_dimension_2d, limits.max_texture_array_layers, min_layers],
            headroom,
        )?;
        let layers = array_layers(device, packing.layers);
        if layers * planes > limits.max_texture_array_layers {
            return Err(RenderError::DeviceLimit {
                what: "array layers",
                needed: layers * planes,
                allowed: limits.max_texture_array_layers,
            });
        }
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("mesh color atlas (all levels)"),
            size: wgpu::Extent3d {
                width: packing.size[0],
                height: packing.size[1],
                depth_or_array_layers: layers * planes,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: texture_format(format),
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let view = texture.create_view(&wgpu::TextureViewDescriptor {
            dimension: Some(wgpu::TextureViewDimension::D2Array),
            ..Default::default()
        });
        Ok(Self { texture, view, packing, format, layers, pages: atlas.layout().page_count(), planes })
    }

    /// Uploads level `l` of every plane held whole.
    fn upload_level(
        &self,
        queue: &wgpu::Queue,
        atlas: &Atlas,
        chain: Option<&MipChain<Rgba16>>,
        planes: Option<&MaterialPlanes>,
        l: usize,
    ) -> Result<(), RenderError> {
        for plane in 0..self.planes {
            match level_source(atlas, chain, planes, plane)? {
                None => self.write_level(queue, atlas.level(l), l, 0),
                Some(source) => {
                    let level = Atlas::level_texture(source, atlas.layout(), atlas.format(), l)
                        .map_err(|e| RenderError::Atlas(e.to_string()))?;
                    self.write_level(queue, &level, l, plane);
                }
            }
        }
        Ok(())
    }

    /// Writes a whole level's texels into plane `plane`.
    fn write_level(&self, queue: &wgpu::Queue, level: &LevelTexture, l: usize, plane: u32) {
        #[expect(clippy::cast_possible_truncation, reason = "bytes per texel")]
        let bpp = self.format.bytes_per_texel() as u32;
        let place = &self.packing.levels[l];
        // Bands of rows of at most UPLOAD_BYTES each: a browser stages every write in memory
        // it keeps, so one huge write would keep that much.
        let row_bytes = level.stride * bpp;
        let band = (UPLOAD_BYTES / row_bytes.max(1)).max(1);
        for page in 0..level.layers {
            let mut y = 0;
            while y < level.height {
                let rows = band.min(level.height - y);
                queue.write_texture(
                    wgpu::TexelCopyTextureInfo {
                        texture: &self.texture,
                        mip_level: 0,
                        origin: wgpu::Origin3d {
                            x: place.origin[0],
                            y: place.origin[1] + y,
                            z: plane * self.layers + place.first_layer + page,
                        },
                        aspect: wgpu::TextureAspect::All,
                    },
                    &level.data,
                    wgpu::TexelCopyBufferLayout {
                        offset: level.offset(page, 0, y, bpp as usize) as u64,
                        bytes_per_row: Some(row_bytes),
                        rows_per_image: Some(level.rows),
                    },
                    wgpu::Extent3d { width: level.width, height: rows, depth_or_array_layers: 1 },
                );
                y += rows;
            }
        }
    }

    /// Uploads the new levels an update lists whole ([`AtlasUpdate::whole_levels`], of every
    /// plane held), then its rectangles; returns the bytes sent.
    pub fn apply(
        &self,
        queue: &wgpu::Queue,
        atlas: &Atlas,
        chain: Option<&MipChain<Rgba16>>,
        planes: Option<&MaterialPlanes>,
        update: &AtlasUpdate,
    ) -> Result<u64, RenderError> {
        let mut bytes = 0;
        for &l in &update.whole_levels {
            let l = l as usize;
            if l < self.packing.levels.len() && l < atlas.layout().level_count() {
                self.upload_level(queue, atlas, chain, planes, l)?;
                let [w, h] = atlas.layout().level_size(l);
                bytes += u64::from(w)
                    * u64::from(h)
                    * u64::from(self.pages * self.planes)
                    * self.format.bytes_per_texel() as u64;
            }
        }
        Ok(bytes + self.update(queue, atlas, update))
    }

    /// Uploads the material planes' rectangles (with their texels, in [`Plane::ALL`] order);
    /// nothing when this texture holds no planes. Returns the bytes sent.
    pub fn apply_planes(&self, queue: &wgpu::Queue, updates: &[AtlasUpdate]) -> u64 {
        if self.planes == 1 {
            return 0;
        }
        (1..).zip(updates).map(|(p, u)| self.write_rects(queue, None, u, p)).sum()
    }

    /// Planes held: 1 (base color) or 3 (with the material planes).
    pub fn plane_count(&self) -> u32 {
        self.planes
    }

    /// Layers of one plane: plane `p`'s layer `z` is `p * plane_layers() + z`.
    pub fn plane_layers(&self) -> u32 {
        self.layers
    }

    /// Frees the texture now (a browser would otherwise keep it until garbage collection).
    pub fn destroy(&self) {
        self.texture.destroy();
    }

    /// A larger texture for `atlas` (which grew out of this one: more rows, pages or levels,
    /// nothing moved) holding this one's texels, copied on the GPU; the caller then uploads
    /// the edit's rectangles. Levels the old texture lacked are left empty: a growing
    /// atlas's update lists them to be uploaded whole.
    pub fn grown(&self, device: &wgpu::Device, queue: &wgpu::Queue, atlas: &Atlas) -> Result<Self, RenderError> {
        let fresh = Self::allocate(device, atlas, true, self.planes)?;
        let mut encoder =
            device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("atlas growth") });
        for (old, new) in self.packing.levels.iter().zip(&fresh.packing.levels) {
            let size = [old.size[0].min(new.size[0]), old.size[1].min(new.size[1])];
            // One layer per copy: the GL backend copies through a framebuffer layer.
            let layers = (0..self.planes).flat_map(|p| (0..self.pages.min(fresh.pages)).map(move |page| (p, page)));
            for (plane, page) in layers {
                let (from, to) = (plane * self.layers + page, plane * fresh.layers + page);
                encoder.copy_texture_to_texture(
                    wgpu::TexelCopyTextureInfo {
                        texture: &self.texture,
                        mip_level: 0,
                        origin: wgpu::Origin3d { x: old.origin[0], y: old.origin[1], z: old.first_layer + from },
                        aspect: wgpu::TextureAspect::All,
                    },
                    wgpu::TexelCopyTextureInfo {
                        texture: &fresh.texture,
                        mip_level: 0,
                        origin: wgpu::Origin3d { x: new.origin[0], y: new.origin[1], z: new.first_layer + to },
                        aspect: wgpu::TextureAspect::All,
                    },
                    wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: 1 },
                );
            }
        }
        queue.submit([encoder.finish()]);
        Ok(fresh)
    }

    /// Uploads the rectangles an incremental update rewrote (from the update's texels for a
    /// streamed atlas, else from the atlas's levels); returns the bytes sent.
    pub fn update(&self, queue: &wgpu::Queue, atlas: &Atlas, update: &AtlasUpdate) -> u64 {
        let kept = (atlas.store() == TexelStore::Kept).then_some(atlas);
        self.write_rects(queue, kept, update, 0)
    }

    /// Writes an update's rectangles into plane `plane`: from `kept`'s levels (an atlas that
    /// keeps its texels), else from the texels the update carries.
    fn write_rects(&self, queue: &wgpu::Queue, kept: Option<&Atlas>, update: &AtlasUpdate, plane: u32) -> u64 {
        let bpp = self.format.bytes_per_texel();
        let streamed = kept.is_none();
        let offsets = if streamed { update.offsets(self.format) } else { Vec::new() };
        let mut bytes = 0u64;
        for (i, r) in update.rects.iter().enumerate() {
            let place = &self.packing.levels[r.level as usize];
            // Only the rectangle's own bytes are handed over, at offset 0: WebGPU's
            // `writeTexture` sends everything from the offset to the end of the data it is
            // given (in Chromium through the GPU process's command stream), so handing it the
            // whole update each time made an edit of n rectangles cost n times its bytes.
            let row_bytes = r.width as usize * bpp;
            #[expect(clippy::cast_possible_truncation, reason = "bytes per texel")]
            let (data, layout) = if streamed {
                let start = offsets[i];
                let layout = wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(row_bytes as u32),
                    rows_per_image: Some(r.height),
                };
                (update.data.get(start..start + row_bytes * r.height as usize), layout)
            } else if let Some(atlas) = kept {
                let level = atlas.level(r.level as usize);
                let start = level.offset(r.page, r.x, r.y, bpp);
                let stride = level.stride as usize * bpp;
                let len = (r.height as usize).saturating_sub(1) * stride + row_bytes;
                let layout = wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(stride as u32),
                    rows_per_image: Some(r.height),
                };
                (level.data.get(start..start + len), layout)
            } else {
                continue;
            };
            // An update always holds its rectangles' texels (the core checks it); one that did
            // not would leave its rectangle as it was rather than fail the frame.
            let Some(data) = data else { continue };
            queue.write_texture(
                wgpu::TexelCopyTextureInfo {
                    texture: &self.texture,
                    mip_level: 0,
                    origin: wgpu::Origin3d {
                        x: place.origin[0] + r.x,
                        y: place.origin[1] + r.y,
                        z: plane * self.layers + place.first_layer + r.page,
                    },
                    aspect: wgpu::TextureAspect::All,
                },
                data,
                layout,
                wgpu::Extent3d { width: r.width, height: r.height, depth_or_array_layers: 1 },
            );
            bytes += u64::from(r.width) * u64::from(r.height) * bpp as u64;
        }
        bytes
    }

    /// True when `atlas` still fits this texture: the same levels, pages and format, and every
    /// level within the room it was given (then edits upload only their rectangles).
    /// `planes`: whether the scene shows the material planes.
    pub fn fits(&self, atlas: &Atlas, planes: bool) -> bool {
        let layout = atlas.layout();
        layout.level_count() == self.packing.levels.len()
            && layout.page_count() == self.pages
            && atlas.format() == self.format
            && self.planes == planes_for(planes)
            && self.packing.levels.iter().enumerate().all(|(l, p)| {
                let [w, h] = layout.level_size(l);
                w <= p.size[0] && h <= p.size[1]
            })
    }

    /// True when `atlas` can grow into a larger texture from this one by a copy: its levels
    /// (at least as many), pages (at least as many) and format.
    pub fn can_grow_into(&self, atlas: &Atlas) -> bool {
        let layout = atlas.layout();
        layout.level_count() >= self.packing.levels.len()
            && layout.page_count() >= self.pages
            && atlas.format() == self.format
    }

    /// The view of the packed texture (a 2D array).
    pub fn view(&self) -> &wgpu::TextureView {
        &self.view
    }

    /// Where each level sits in the packed texture.
    pub fn packing(&self) -> &LevelPacking {
        &self.packing
    }

    /// Bytes of the packed texture as allocated (all layers of every plane).
    pub fn byte_size(&self) -> u64 {
        packed_bytes(&self.packing, self.format, self.layers) * u64::from(self.planes)
    }

    /// The texel format.
    pub fn format(&self) -> TexelFormat {
        self.format
    }
}

/// Planes an atlas texture holds: the base color, and the two material planes (roughness,
/// metallic, height; emissive) when the scene shows them.
pub(crate) fn planes_for(material: bool) -> u32 {
    if material { 3 } else { 1 }
}
