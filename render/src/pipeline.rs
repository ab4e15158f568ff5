//! The atlas pipelines: one per filter mode and target, sharing one shader module and
//! bind group layout.

use std::collections::HashMap;
use std::sync::Mutex;

use bytemuck::{Pod, Zeroable};
use meshcolors::Mesh;
use meshcolors::atlas::Atlas;

use crate::atlas_gpu::{AtlasGpu, LEVEL_SLOTS};
use crate::camera::Camera;
use crate::error::RenderError;
use crate::mesh_gpu::{AtlasVertex, MeshGpu};
use crate::scene_update::SceneSource;
use crate::shaders;

/// How the atlas is filtered.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FilterMode {
    /// The nearest texel of level 0 (for inspection).
    Nearest,
    /// One bilinear lookup at level 0.
    Bilinear,
    /// Level of detail interpolated from the corners, two explicit-level bilinear lookups in
    /// the packed level texture, blended (one lookup where magnified).
    Trilinear,
    /// Taps along the footprint's major axis, each clamped to its face, each trilinear.
    Anisotropic,
    /// Comparison path: the linear mesh color filter evaluated in the shader from raw
    /// samples in data textures, trilinear over levels (needs [`MeshRenderer::enable_software`]).
    Software,
    /// Baseline: level 0 as an ordinary mipmapped texture, one hardware-trilinear lookup
    /// (needs [`MeshRenderer::enable_plain_texture`]).
    PlainTexture,
}

impl FilterMode {
    /// The atlas's own filter modes.
    pub const ALL: [Self; 4] = [Self::Nearest, Self::Bilinear, Self::Trilinear, Self::Anisotropic];

    /// The pipeline constant `FILTER` of the atlas shader, for the atlas modes.
    const fn constant(self) -> Option<f64> {
        match self {
            Self::Nearest => Some(0.0),
            Self::Bilinear => Some(1.0),
            Self::Trilinear => Some(2.0),
            Self::Anisotropic => Some(3.0),
            Self::Software | Self::PlainTexture => None,
        }
    }

    /// A lower-case name.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Nearest => "nearest",
            Self::Bilinear => "bilinear",
            Self::Trilinear => "trilinear",
            Self::Anisotropic => "anisotropic",
            Self::Software => "software",
            Self::PlainTexture => "plain-texture",
        }
    }
}

/// What the fragment shader shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum ViewMode {
    /// The filtered mesh colors.
    #[default]
    Color,
    /// Each face's resolution class as a heat map.
    ResolutionHeatMap,
    /// The mip level chosen per pixel as a heat map.
    MipLevel,
    /// One material channel, unlit, its value as the displayed gray (or color).
    Channel(ChannelView),
}

/// The material channel a [`ViewMode::Channel`] view shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ChannelView {
    /// Perceptual roughness, as a gray.
    Roughness,
    /// Metalness, as a gray.
    Metallic,
    /// The emitted color.
    Emissive,
    /// Height (0.5 the surface), as a gray.
    Height,
    /// The shading normal (world space, `0.5 + 0.5 n`), with the height's bumps.
    Normal,
    /// The weight of the mask the material planes carry (`MaterialPlanes::shown_mask`), as a
    /// gray: white shows the layer, black hides it; white without one.
    Mask,
}

impl ChannelView {
    /// Every channel view.
    pub const ALL: [Self; 6] =
        [Self::Roughness, Self::Metallic, Self::Emissive, Self::Height, Self::Normal, Self::Mask];

    /// A lower-case name.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Roughness => "roughness",
            Self::Metallic => "metallic",
            Self::Emissive => "emissive",
            Self::Height => "height",
            Self::Normal => "normal",
            Self::Mask => "mask",
        }
    }

    const fn code(self) -> u32 {
        match self {
            Self::Roughness => 1,
            Self::Metallic => 2,
            Self::Emissive => 3,
            Self::Height => 4,
            Self::Normal => 5,
            Self::Mask => 6,
        }
    }
}

/// How a lit view shades.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Shading {
    /// The colors under a soft headlight (diffuse only): what painting needs.
    #[default]
    Headlight,
    /// The glTF metallic-roughness model ([`meshcolors::brdf::shade_viewport`]) under the
    /// headlight and environment of [`meshcolors::brdf::ViewportLighting::DEFAULT`], with the
    /// material planes (or [`RenderSettings::material`] where the scene has none) and the
    /// height's bumps.
    Pbr,
}

/// The material of a scene without material planes (and the height's scale).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConstantMaterial {
    /// Perceptual roughness.
    pub roughness: f32,
    /// Metalness.
    pub metallic: f32,
    /// Height (0.5 the surface).
    pub height: f32,
    /// Emitted color (linear).
    pub emissive: [f32; 3],
}

impl Default for ConstantMaterial {
    /// The base of a new layer stack ([`meshcolors::layers::Material::default`]).
    fn default() -> Self {
        let m = meshcolors::layers::Material::default();
        #[expect(clippy::cast_possible_truncation, reason = "shader values")]
        let f = |x: f64| x as f32;
        Self { roughness: f(m.roughness), metallic: f(m.metallic), height: f(m.height), emissive: m.emissive.map(f) }
    }
}

/// How the level of detail is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum LodMode {
    /// From quantities shared along edges (interpolated per-vertex sample spacing, eye
    /// distance, smooth normal): neighbouring faces agree at their edge. Inside a face the
    /// spacing moves to the face's own (`shaders/common.wgsl`, `level_of_detail`).
    #[default]
    Consistent,
    /// From screen-space derivatives of the world position (differs across edges).
    Derivatives,
    /// [`LodMode::Consistent`] with the vertices' spacing alone, also inside faces (what the
    /// renderer did before: a coarse face beside finer ones is drawn up to
    /// `log2(R_fine / R_coarse)` levels too blurred). Kept for the rendering benchmark's
    /// comparison.
    VertexSpacing,
}

/// Per-draw settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RenderSettings {
    /// The filter.
    pub filter: FilterMode,
    /// What to show.
    pub view: ViewMode,
    /// Overlay the triangle edges.
    pub wireframe: bool,
    /// Lit (off: the raw colors).
    pub lighting: bool,
    /// How a lit view shades.
    pub shading: Shading,
    /// The material where the scene has no material planes.
    pub material: ConstantMaterial,
    /// World units a height of 1 stands above a height of 0 (the bumps' depth).
    pub bump_height: f32,
    /// The PBR shading's sky/ground environment (off: the headlight alone, as a viewer with
    /// one light at the eye shows it).
    pub environment: bool,
    /// Level-of-detail rule.
    pub lod_mode: LodMode,
    /// A fixed level instead of the automatic one.
    pub forced_level: Option<f32>,
    /// Added to the automatic level.
    pub lod_bias: f32,
    /// Most taps of the anisotropic filter.
    pub max_anisotropy: u32,
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            filter: FilterMode::Trilinear,
            view: ViewMode::Color,
            wireframe: false,
            lighting: true,
            shading: Shading::Headlight,
            material: ConstantMaterial::default(),
            bump_height: 0.0,
            environment: true,
            lod_mode: LodMode::Consistent,
            forced_level: None,
            lod_bias: 0.0,
            max_anisotropy: 8,
        }
    }
}

impl RenderSettings {
    /// Whether the settings show the material channels (lit with the material, or one
    /// channel): what the `fs_material` pipeline draws and the material planes feed.
    pub fn shows_material(&self) -> bool {
        (self.lighting && self.shading == Shading::Pbr) || matches!(self.view, ViewMode::Channel(_))
    }
}

/// The uniform block `Frame` of the shader.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
struct FrameUniform {
    view_proj: [[f32; 4]; 4],
    camera: [f32; 4],
    lod: [f32; 4],
    view: [u32; 4],
    mesh: [u32; 4],
    level0_size: [f32; 4],
    level_place: [[u32; 4]; LEVEL_SLOTS],
    atlas_size: [f32; 4],
    planes: [u32; 4],
    material: [f32; 4],
    emissive: [f32; 4],
    sky: [f32; 4],
    ground: [f32; 4],
}

/// The render targets a pipeline draws into.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Target {
    /// One color attachment of `color`, and optionally a depth attachment of `depth`.
    Display {
        /// Color format.
        color: wgpu::TextureFormat,
        /// Depth format, if the pass has depth.
        depth: Option<wgpu::TextureFormat>,
    },
    /// The test capture: RGBA32F color, RGBA32F coordinate, RGBA32U ids, RGBA32F
    /// derivatives, Depth32Float.
    Capture,
}

/// Depth format of offscreen targets.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// A mesh with its atlas on the GPU, ready to draw.
#[derive(Debug)]
pub struct GpuScene {
    /// The atlas textures.
    pub atlas: AtlasGpu,
    /// The vertices.
    pub mesh: MeshGpu,
    pub(crate) uniform: wgpu::Buffer,
    pub(crate) bind_group: wgpu::BindGroup,
    software: Option<wgpu::BindGroup>,
    plain: Option<wgpu::BindGroup>,
    face_count: u32,
    /// Whether the last [`MeshRenderer::prepare`] asked for a material view (then
    /// [`MeshRenderer::draw`] uses the `fs_material` pipeline).
    material_view: std::sync::atomic::AtomicBool,
}

impl GpuScene {
    /// Frees the scene's atlas texture and vertex buffer now (a replaced scene).
    pub fn destroy(&self) {
        self.atlas.destroy();
        self.mesh.vertices.destroy();
    }

    /// Number of mip levels of the atlas.
    pub fn level_count(&self) -> u32 {
        #[expect(clippy::cast_possible_truncation, reason = "at most 11 levels")]
        let count = self.atlas.packing().levels.len() as u32;
        count
    }
}

/// A shader module with its bind group and pipeline layouts.
#[derive(Debug)]
struct PathObjects {
    module: wgpu::ShaderModule,
    bind_layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
}

fn uniform_entry() -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding: 0,
        visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

fn texture_entry(
    binding: u32,
    sample_type: wgpu::TextureSampleType,
    view_dimension: wgpu::TextureViewDimension,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Texture { sample_type, view_dimension, multisampled: false },
        count: None,
    }
}

fn sampler_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
        count: None,
    }
}

impl PathObjects {
    fn new(device: &wgpu::Device, label: &str, source: &'static str, entries: &[wgpu::BindGroupLayoutEntry]) -> Self {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(label),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        });
        let bind_layout =
            device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some(label), entries });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some(label),
            bind_group_layouts: &[Some(&bind_layout)],
            immediate_size: 0,
        });
        Self { module, bind_layout, pipeline_layout }
    }
}

/// Owns the shaders, bind group layouts, samplers and pipelines.
#[derive(Debug)]
pub struct MeshRenderer {
    atlas: PathObjects,
    software: PathObjects,
    plain: PathObjects,
    linear: wgpu::Sampler,
    trilinear: wgpu::Sampler,
    pipelines: Mutex<HashMap<(FilterMode, Target, bool), wgpu::RenderPipeline>>,
}

impl MeshRenderer {
    /// Compiles the shaders and creates the shared objects.
    pub fn new(device: &wgpu::Device) -> Self {
        let float = wgpu::TextureSampleType::Float { filterable: true };
        let atlas = PathObjects::new(
            device,
            "mesh_atlas",
            shaders::MESH_ATLAS,
            &[uniform_entry(), sampler_entry(1), texture_entry(2, float, wgpu::TextureViewDimension::D2Array)],
        );
        let uint = wgpu::TextureSampleType::Uint;
        let software = PathObjects::new(
            device,
            "mesh_software",
            shaders::MESH_SOFTWARE,
            &[
                uniform_entry(),
                texture_entry(1, uint, wgpu::TextureViewDimension::D2),
                texture_entry(2, uint, wgpu::TextureViewDimension::D2),
            ],
        );
        let plain = PathObjects::new(
            device,
            "plain_uv",
            shaders::PLAIN_UV,
            &[uniform_entry(), sampler_entry(1), texture_entry(2, float, wgpu::TextureViewDimension::D2Array)],
        );
        let sampler = |label, mipmap_filter| {
            device.create_sampler(&wgpu::SamplerDescriptor {
                label: Some(label),
                address_mode_u: wgpu::AddressMode::ClampToEdge,
                address_mode_v: wgpu::AddressMode::ClampToEdge,
                address_mode_w: wgpu::AddressMode::ClampToEdge,
                mag_filter: wgpu::FilterMode::Linear,
                min_filter: wgpu::FilterMode::Linear,
                mipmap_filter,
                ..Default::default()
            })
        };
        Self {
            atlas,
            software,
            plain,
            linear: sampler("atlas linear", wgpu::MipmapFilterMode::Nearest),
            trilinear: sampler("plain trilinear", wgpu::MipmapFilterMode::Linear),
            pipelines: Mutex::new(HashMap::new()),
        }
    }

    /// Uploads the software filter's data textures for `scene` from `chain`.
    pub fn enable_software<S: meshcolors::ColorStorage>(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        scene: &mut GpuScene,
        chain: &meshcolors::MipChain<S>,
    ) -> Result<(), RenderError> {
        let data = crate::software::software_data(chain)?;
        let samples = crate::software::data_texture(
            device,
            queue,
            &data.samples,
            wgpu::TextureFormat::Rg32Uint,
            "software samples",
        )?;
        let records = crate::software::data_texture(
            device,
            queue,
            &data.records,
            wgpu::TextureFormat::Rgba32Uint,
            "software records",
        )?;
        let (sv, rv) = (samples.create_view(&Default::default()), records.create_view(&Default::default()));
        scene.software = Some(device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("mesh_software"),
            layout: &self.software.bind_layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: scene.uniform.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(&sv) },
                wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::TextureView(&rv) },
            ],
        }));
        Ok(())
    }

    /// Uploads the plain mipmapped baseline texture for `scene` from `atlas`'s level 0.
    pub fn enable_plain_texture(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        scene: &mut GpuScene,
        atlas: &Atlas,
    ) {
        let texture = crate::plain::plain_texture(device, queue, atlas);
        let view = texture.create_view(&wgpu::TextureViewDescriptor {
            dimension: Some(wgpu::TextureViewDimension::D2Array),
            ..Default::default()
        });
        scene.plain = Some(device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("plain_uv"),
            layout: &self.plain.bind_layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: scene.uniform.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::Sampler(&self.trilinear) },
                wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::TextureView(&view) },
            ],
        }));
    }

    /// Puts `atlas` (which keeps its texels) and the vertices of `mesh` on the GPU.
    pub fn create_scene(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        atlas: &Atlas,
        mesh: &Mesh,
        res: &[meshcolors::Resolution],
    ) -> Result<GpuScene, RenderError> {
        self.create_scene_from(device, queue, &SceneSource { mesh, resolutions: res, atlas, chain: None, planes: None })
    }

    /// Puts `source`'s atlas (kept, or streamed: then its levels are made from the source's
    /// mip chain) and vertices on the GPU.
    pub fn create_scene_from(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        source: &SceneSource<'_>,
    ) -> Result<GpuScene, RenderError> {
        let SceneSource { atlas, chain, planes, .. } = *source;
        let atlas_gpu = AtlasGpu::new(device, queue, atlas, chain, planes)?;
        self.scene_with_atlas(device, source, atlas_gpu)
    }

    /// The scene of `source` around its atlas's texture, complete (its vertices, uniform
    /// and bind group made here).
    pub(crate) fn scene_with_atlas(
        &self,
        device: &wgpu::Device,
        source: &SceneSource<'_>,
        atlas_gpu: AtlasGpu,
    ) -> Result<GpuScene, RenderError> {
        let SceneSource { mesh, resolutions, atlas, .. } = *source;
        let mesh_gpu = MeshGpu::new(device, mesh, atlas.layout(), resolutions)?;
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("mesh colors frame"),
            size: size_of::<FrameUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind_group = self.atlas_bind_group(device, &uniform, &atlas_gpu);
        let face_count = u32::try_from(mesh.face_count()).map_err(|_| RenderError::Empty("too many faces"))?;
        Ok(GpuScene {
            atlas: atlas_gpu,
            mesh: mesh_gpu,
            uniform,
            bind_group,
            software: None,
            plain: None,
            face_count,
            material_view: std::sync::atomic::AtomicBool::new(false),
        })
    }

    pub(crate) fn atlas_bind_group(
        &self,
        device: &wgpu::Device,
        uniform: &wgpu::Buffer,
        atlas: &AtlasGpu,
    ) -> wgpu::BindGroup {
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("mesh colors atlas"),
            layout: &self.atlas.bind_layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: uniform.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::Sampler(&self.linear) },
                wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::TextureView(atlas.view()) },
            ],
        })
    }

    /// Writes the frame uniforms of `scene` for `camera` and `settings` at `size` pixels.
    pub fn prepare(
        &self,
        queue: &wgpu::Queue,
        scene: &GpuScene,
        camera: &Camera,
        settings: &RenderSettings,
        size: [u32; 2],
    ) {
        #[expect(clippy::cast_precision_loss, reason = "pixel counts")]
        let (w, h) = (size[0].max(1) as f32, size[1].max(1) as f32);
        #[expect(clippy::cast_precision_loss, reason = "texture sizes are exact in f32")]
        let inverse = |s: [u32; 2]| {
            let (sw, sh) = (s[0] as f32, s[1] as f32);
            [sw, sh, 1.0 / sw, 1.0 / sh]
        };
        let packing = scene.atlas.packing();
        let m = settings.material;
        let mut lighting = meshcolors::brdf::ViewportLighting::DEFAULT;
        if !settings.environment {
            (lighting.sky, lighting.ground) = ([0.0; 3], [0.0; 3]);
        }
        #[expect(clippy::cast_possible_truncation, reason = "shader values")]
        let (light, sky, ground) =
            (lighting.light.map(|x| x as f32), lighting.sky.map(|x| x as f32), lighting.ground.map(|x| x as f32));
        let mut level_place = [[0u32; 4]; LEVEL_SLOTS];
        for (slot, place) in level_place.iter_mut().zip(&packing.levels) {
            *slot = [place.origin[0], place.origin[1], place.first_layer, 0];
        }
        #[expect(clippy::cast_precision_loss, reason = "small counts")]
        let uniform = FrameUniform {
            view_proj: camera.view_proj(w / h).to_cols_array_2d(),
            camera: [camera.eye.x, camera.eye.y, camera.eye.z, camera.fov_y / h],
            lod: [
                settings.forced_level.unwrap_or(-1.0),
                settings.lod_bias,
                settings.max_anisotropy as f32,
                scene.level_count() as f32,
            ],
            view: [
                match settings.view {
                    ViewMode::Color => 0,
                    ViewMode::ResolutionHeatMap => 1,
                    ViewMode::MipLevel => 2,
                    ViewMode::Channel(_) => 3,
                },
                u32::from(settings.wireframe),
                match (settings.lighting, settings.shading) {
                    (false, _) => 0,
                    (true, Shading::Headlight) => 1,
                    (true, Shading::Pbr) => 2,
                },
                match settings.lod_mode {
                    LodMode::Consistent => 0,
                    LodMode::Derivatives => 1,
                    LodMode::VertexSpacing => 2,
                },
            ],
            mesh: [scene.face_count, 0, 0, 0],
            level0_size: packing.levels.first().map_or([1.0; 4], |l| inverse(l.size)),
            level_place,
            atlas_size: inverse(packing.size),
            planes: [
                // Only the atlas's own filters read the planes.
                if settings.filter.constant().is_some() { scene.atlas.plane_count() } else { 1 },
                scene.atlas.plane_layers(),
                0,
                match settings.view {
                    ViewMode::Channel(c) => c.code(),
                    _ => 0,
                },
            ],
            material: [m.roughness, m.metallic, m.height, settings.bump_height],
            emissive: [m.emissive[0], m.emissive[1], m.emissive[2], light[0]],
            sky: [sky[0], sky[1], sky[2], 0.0],
            ground: [ground[0], ground[1], ground[2], 0.0],
        };
        scene.material_view.store(settings.shows_material(), std::sync::atomic::Ordering::Relaxed);
        queue.write_buffer(&scene.uniform, 0, bytemuck::bytes_of(&uniform));
    }

    /// The pipeline of a filter and target (created once and cached); `material`: the
    /// material views' fragment stage (`fs_material`) rather than the colors' (`fs_main`).
    pub fn pipeline(
        &self,
        device: &wgpu::Device,
        filter: FilterMode,
        target: Target,
        material: bool,
    ) -> wgpu::RenderPipeline {
        let mut cache = self.pipelines.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        cache
            .entry((filter, target, material))
            .or_insert_with(|| self.create_pipeline(device, filter, target, material))
            .clone()
    }

    fn create_pipeline(
        &self,
        device: &wgpu::Device,
        filter: FilterMode,
        target: Target,
        material: bool,
    ) -> wgpu::RenderPipeline {
        let path = match filter {
            FilterMode::Software => &self.software,
            FilterMode::PlainTexture => &self.plain,
            _ => &self.atlas,
        };
        let filter_constant = filter.constant().map(|c| [("FILTER", c)]);
        let constants: &[(&str, f64)] = filter_constant.as_ref().map_or(&[], |c| c.as_slice());
        let (entry, targets, depth): (&str, Vec<Option<wgpu::ColorTargetState>>, Option<wgpu::TextureFormat>) =
            match target {
                Target::Display { color, depth } => {
                    (if material { "fs_material" } else { "fs_main" }, vec![Some(color.into())], depth)
                }
                Target::Capture => (
                    "fs_capture",
                    vec![
                        Some(wgpu::TextureFormat::Rgba32Float.into()),
                        Some(wgpu::TextureFormat::Rgba32Float.into()),
                        Some(wgpu::TextureFormat::Rgba32Uint.into()),
                        Some(wgpu::TextureFormat::Rgba32Float.into()),
                    ],
                    Some(DEPTH_FORMAT),
                ),
            };
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some(&format!("mesh colors {}", filter.name())),
            layout: Some(&path.pipeline_layout),
            vertex: wgpu::VertexState {
                module: &path.module,
                entry_point: Some("vs_main"),
                compilation_options: wgpu::PipelineCompilationOptions { constants, ..Default::default() },
                buffers: &[Some(AtlasVertex::LAYOUT)],
            },
            primitive: wgpu::PrimitiveState { cull_mode: None, ..Default::default() },
            depth_stencil: depth.map(|format| wgpu::DepthStencilState {
                format,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Less),
                stencil: wgpu::StencilState::default(),
                bias: wgpu::DepthBiasState::default(),
            }),
            multisample: wgpu::MultisampleState::default(),
            fragment: Some(wgpu::FragmentState {
                module: &path.module,
                entry_point: Some(entry),
                compilation_options: wgpu::PipelineCompilationOptions { constants, ..Default::default() },
                targets: &targets,
            }),
            multiview_mask: None,
            cache: None,
        })
    }

    /// Records the draw of `scene` into `pass` (after [`MeshRenderer::prepare`]). The
    /// comparison modes need their data enabled first.
    pub fn draw(
        &self,
        device: &wgpu::Device,
        pass: &mut wgpu::RenderPass<'_>,
        scene: &GpuScene,
        filter: FilterMode,
        target: Target,
    ) -> Result<(), RenderError> {
        let bind_group = match filter {
            FilterMode::Software => {
                scene.software.as_ref().ok_or(RenderError::NotEnabled("the software filter's data"))?
            }
            FilterMode::PlainTexture => {
                scene.plain.as_ref().ok_or(RenderError::NotEnabled("the plain baseline texture"))?
            }
            _ => &scene.bind_group,
        };
        let material = scene.material_view.load(std::sync::atomic::Ordering::Relaxed) && filter.constant().is_some();
        pass.set_pipeline(&self.pipeline(device, filter, target, material));
        pass.set_bind_group(0, bind_group, &[]);
        pass.set_vertex_buffer(0, scene.mesh.vertices.slice(..));
        pass.draw(0..scene.mesh.vertex_count, 0..1);
        Ok(())
    }
}
