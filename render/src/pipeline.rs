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
use crate::shaders;

/// How the atlas is filtered.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FilterMode {
    /// The nearest texel of level 0 (for inspection).
    Nearest,
    /// One bilinear lookup at level 0.
    Bilinear,
    /// Level of detail per pixel, two explicit-level bilinear lookups, blended.
    Trilinear,
    /// Taps along the footprint's major axis, each clamped to its face, each trilinear.
    Anisotropic,
}

impl FilterMode {
    /// Every mode.
    pub const ALL: [Self; 4] = [Self::Nearest, Self::Bilinear, Self::Trilinear, Self::Anisotropic];

    const fn constant(self) -> f64 {
        match self {
            Self::Nearest => 0.0,
            Self::Bilinear => 1.0,
            Self::Trilinear => 2.0,
            Self::Anisotropic => 3.0,
        }
    }

    /// A lower-case name.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Nearest => "nearest",
            Self::Bilinear => "bilinear",
            Self::Trilinear => "trilinear",
            Self::Anisotropic => "anisotropic",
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
}

/// How the level of detail is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum LodMode {
    /// From quantities shared along edges (interpolated per-vertex sample spacing, eye
    /// distance, smooth normal): neighbouring faces agree at their edge.
    #[default]
    Consistent,
    /// From screen-space derivatives of the world position (differs across edges).
    Derivatives,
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
    /// Headlight shading (off: the raw colors).
    pub lighting: bool,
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
            lod_mode: LodMode::Consistent,
            forced_level: None,
            lod_bias: 0.0,
            max_anisotropy: 8,
        }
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
    level_size: [[f32; 4]; LEVEL_SLOTS],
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
    uniform: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    level_count: u32,
}

impl GpuScene {
    /// Number of mip levels of the atlas.
    pub fn level_count(&self) -> u32 {
        self.level_count
    }
}

/// Owns the shader, bind group layout, samplers and pipelines.
#[derive(Debug)]
pub struct MeshRenderer {
    module: wgpu::ShaderModule,
    bind_layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
    linear: wgpu::Sampler,
    pipelines: Mutex<HashMap<(FilterMode, Target), wgpu::RenderPipeline>>,
}

impl MeshRenderer {
    /// Compiles the shader and creates the shared objects.
    pub fn new(device: &wgpu::Device) -> Self {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("mesh_atlas.wgsl"),
            source: wgpu::ShaderSource::Wgsl(shaders::MESH_ATLAS.into()),
        });
        let mut entries = vec![
            wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            },
            wgpu::BindGroupLayoutEntry {
                binding: 1,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                count: None,
            },
        ];
        for i in 0..LEVEL_SLOTS {
            #[expect(clippy::cast_possible_truncation, reason = "11 slots")]
            entries.push(wgpu::BindGroupLayoutEntry {
                binding: 2 + i as u32,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: true },
                    view_dimension: wgpu::TextureViewDimension::D2Array,
                    multisampled: false,
                },
                count: None,
            });
        }
        let bind_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("mesh colors atlas"),
            entries: &entries,
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("mesh colors atlas"),
            bind_group_layouts: &[Some(&bind_layout)],
            immediate_size: 0,
        });
        let linear = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("atlas linear"),
            address_mode_u: wgpu::AddressMode::ClampToEdge,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            address_mode_w: wgpu::AddressMode::ClampToEdge,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            mipmap_filter: wgpu::MipmapFilterMode::Nearest,
            ..Default::default()
        });
        Self { linear, module, bind_layout, pipeline_layout, pipelines: Mutex::new(HashMap::new()) }
    }

    /// Puts `atlas` and the vertices of `mesh` on the GPU.
    pub fn create_scene(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        atlas: &Atlas,
        mesh: &Mesh,
        res: &[meshcolors::Resolution],
    ) -> Result<GpuScene, RenderError> {
        let atlas_gpu = AtlasGpu::new(device, queue, atlas)?;
        let mesh_gpu = MeshGpu::new(device, mesh, atlas.layout(), res)?;
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("mesh colors frame"),
            size: size_of::<FrameUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut entries = vec![
            wgpu::BindGroupEntry { binding: 0, resource: uniform.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::Sampler(&self.linear) },
        ];
        for (i, view) in atlas_gpu.views().iter().enumerate() {
            #[expect(clippy::cast_possible_truncation, reason = "11 slots")]
            entries.push(wgpu::BindGroupEntry {
                binding: 2 + i as u32,
                resource: wgpu::BindingResource::TextureView(view),
            });
        }
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("mesh colors atlas"),
            layout: &self.bind_layout,
            entries: &entries,
        });
        #[expect(clippy::cast_possible_truncation, reason = "at most 11 levels")]
        let level_count = atlas.levels().len() as u32;
        Ok(GpuScene { atlas: atlas_gpu, mesh: mesh_gpu, uniform, bind_group, level_count })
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
        let mut level_size = [[1.0f32; 4]; LEVEL_SLOTS];
        for (i, s) in scene.atlas.level_sizes().iter().enumerate() {
            #[expect(clippy::cast_precision_loss, reason = "texture sizes are exact in f32")]
            let (sw, sh) = (s[0] as f32, s[1] as f32);
            level_size[i] = [sw, sh, 1.0 / sw, 1.0 / sh];
        }
        #[expect(clippy::cast_precision_loss, reason = "small counts")]
        let uniform = FrameUniform {
            view_proj: camera.view_proj(w / h).to_cols_array_2d(),
            camera: [camera.eye.x, camera.eye.y, camera.eye.z, camera.fov_y / h],
            lod: [
                settings.forced_level.unwrap_or(-1.0),
                settings.lod_bias,
                settings.max_anisotropy as f32,
                scene.level_count as f32,
            ],
            view: [
                match settings.view {
                    ViewMode::Color => 0,
                    ViewMode::ResolutionHeatMap => 1,
                    ViewMode::MipLevel => 2,
                },
                u32::from(settings.wireframe),
                u32::from(settings.lighting),
                match settings.lod_mode {
                    LodMode::Consistent => 0,
                    LodMode::Derivatives => 1,
                },
            ],
            level_size,
        };
        queue.write_buffer(&scene.uniform, 0, bytemuck::bytes_of(&uniform));
    }

    /// The pipeline for `filter` into `target`, created on first use.
    pub fn pipeline(&self, device: &wgpu::Device, filter: FilterMode, target: Target) -> wgpu::RenderPipeline {
        let mut cache = self.pipelines.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        cache.entry((filter, target)).or_insert_with(|| self.create_pipeline(device, filter, target)).clone()
    }

    fn create_pipeline(&self, device: &wgpu::Device, filter: FilterMode, target: Target) -> wgpu::RenderPipeline {
        let constants = [("FILTER", filter.constant())];
        let (entry, targets, depth): (&str, Vec<Option<wgpu::ColorTargetState>>, Option<wgpu::TextureFormat>) =
            match target {
                Target::Display { color, depth } => ("fs_main", vec![Some(color.into())], depth),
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
            layout: Some(&self.pipeline_layout),
            vertex: wgpu::VertexState {
                module: &self.module,
                entry_point: Some("vs_main"),
                compilation_options: wgpu::PipelineCompilationOptions { constants: &constants, ..Default::default() },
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
                module: &self.module,
                entry_point: Some(entry),
                compilation_options: wgpu::PipelineCompilationOptions { constants: &constants, ..Default::default() },
                targets: &targets,
            }),
            multiview_mask: None,
            cache: None,
        })
    }

    /// Records the draw of `scene` into `pass` (after [`MeshRenderer::prepare`]).
    pub fn draw(
        &self,
        device: &wgpu::Device,
        pass: &mut wgpu::RenderPass<'_>,
        scene: &GpuScene,
        filter: FilterMode,
        target: Target,
    ) {
        pass.set_pipeline(&self.pipeline(device, filter, target));
        pass.set_bind_group(0, &scene.bind_group, &[]);
        pass.set_vertex_buffer(0, scene.mesh.vertices.slice(..));
        pass.draw(0..scene.mesh.vertex_count, 0..1);
    }
}
