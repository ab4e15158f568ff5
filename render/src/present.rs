//! An on-screen viewport: the scene rendered into an offscreen color and depth target of the
//! viewport's size, then copied into the caller's render pass (a UI's, for example).

use std::collections::HashMap;
use std::sync::Mutex;

use crate::context::GpuContext;
use crate::error::RenderError;
use crate::offscreen::{IMAGE_FORMAT, Image, offscreen_target, read_back};
use crate::pipeline::{DEPTH_FORMAT, GpuScene, MeshRenderer, RenderSettings};
use crate::shaders;

/// The offscreen target of a viewport.
#[derive(Debug)]
pub struct ViewTarget {
    color: wgpu::TextureView,
    depth: wgpu::TextureView,
    size: [u32; 2],
    bind_group: wgpu::BindGroup,
}

impl ViewTarget {
    /// The size in pixels.
    pub fn size(&self) -> [u32; 2] {
        self.size
    }
}

/// Copies a [`ViewTarget`] into render passes of any color format.
#[derive(Debug)]
pub struct Blitter {
    module: wgpu::ShaderModule,
    layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
    sampler: wgpu::Sampler,
    pipelines: Mutex<HashMap<wgpu::TextureFormat, wgpu::RenderPipeline>>,
}

impl Blitter {
    /// Creates the shader and layouts.
    pub fn new(device: &wgpu::Device) -> Self {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("blit.wgsl"),
            source: wgpu::ShaderSource::Wgsl(shaders::BLIT.into()),
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("blit"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: true },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("blit"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("blit"),
            mag_filter: wgpu::FilterMode::Nearest,
            min_filter: wgpu::FilterMode::Nearest,
            ..Default::default()
        });
        Self { module, layout, pipeline_layout, sampler, pipelines: Mutex::new(HashMap::new()) }
    }

    /// A target of `size` pixels (at least 1×1).
    pub fn create_target(&self, device: &wgpu::Device, size: [u32; 2]) -> ViewTarget {
        let size = [size[0].max(1), size[1].max(1)];
        let texture = |format, usage, label| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let color = texture(
            IMAGE_FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            "viewport color",
        )
        .create_view(&Default::default());
        let depth = texture(DEPTH_FORMAT, wgpu::TextureUsages::RENDER_ATTACHMENT, "viewport depth")
            .create_view(&Default::default());
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("blit"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(&color) },
                wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::Sampler(&self.sampler) },
            ],
        });
        ViewTarget { color, depth, size, bind_group }
    }

    /// Creates (once) the pipeline for passes of color `format`.
    pub fn prepare_pipeline(&self, device: &wgpu::Device, format: wgpu::TextureFormat) {
        let mut cache = self.pipelines.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        cache.entry(format).or_insert_with(|| {
            let encode = [("SRGB_ENCODE", if format.is_srgb() { 0.0 } else { 1.0 })];
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("blit"),
                layout: Some(&self.pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &self.module,
                    entry_point: Some("vs_main"),
                    compilation_options: wgpu::PipelineCompilationOptions { constants: &encode, ..Default::default() },
                    buffers: &[],
                },
                primitive: wgpu::PrimitiveState::default(),
                depth_stencil: None,
                multisample: wgpu::MultisampleState::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &self.module,
                    entry_point: Some("fs_main"),
                    compilation_options: wgpu::PipelineCompilationOptions { constants: &encode, ..Default::default() },
                    targets: &[Some(format.into())],
                }),
                multiview_mask: None,
                cache: None,
            })
        });
    }

    /// Draws `target` over the pass's viewport, with the pipeline [`Blitter::prepare_pipeline`]
    /// made for the pass's color `format` (nothing is drawn before that).
    pub fn draw_cached(&self, pass: &mut wgpu::RenderPass<'_>, target: &ViewTarget, format: wgpu::TextureFormat) {
        let cache = self.pipelines.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        if let Some(pipeline) = cache.get(&format) {
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, &target.bind_group, &[]);
            pass.draw(0..3, 0..1);
        }
    }

    /// Draws `target` over the pass's viewport; `format` is the pass's color format.
    pub fn draw(
        &self,
        device: &wgpu::Device,
        pass: &mut wgpu::RenderPass<'_>,
        target: &ViewTarget,
        format: wgpu::TextureFormat,
    ) {
        self.prepare_pipeline(device, format);
        self.draw_cached(pass, target, format);
    }
}

impl Blitter {
    /// Copies `target` into a new texture of color `format` (as a window's surface would
    /// receive it) and reads it back: the viewport's image without a window.
    pub fn read_image(
        &self,
        ctx: &GpuContext,
        target: &ViewTarget,
        format: wgpu::TextureFormat,
    ) -> Result<Image<[u8; 4]>, RenderError> {
        let output = offscreen_target(ctx, format, target.size, "viewport image");
        let view = output.create_view(&Default::default());
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("viewport image"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            self.draw(&ctx.device, &mut pass, target, format);
        }
        ctx.queue.submit([encoder.finish()]);
        read_back(ctx, &output, 4)
    }
}

impl MeshRenderer {
    /// Records the draw of `scene` into `target` on `encoder` (after [`MeshRenderer::prepare`]):
    /// the display pass ([`MeshRenderer::record_display`]) into the target's views.
    pub fn record(
        &self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        scene: &GpuScene,
        target: &ViewTarget,
        settings: &RenderSettings,
        background: [f64; 4],
    ) -> Result<(), RenderError> {
        self.record_display(device, encoder, scene, settings.filter, (&target.color, &target.depth), background)
    }
}
