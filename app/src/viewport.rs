//! The one bridge between egui and the renderer: a paint callback that renders the scene
//! into the viewport's offscreen target before egui's pass, then copies it in.

use egui_wgpu::{CallbackResources, CallbackTrait, ScreenDescriptor};
use meshcolors_render::{Blitter, Camera, GpuScene, MeshRenderer, RenderSettings, ViewTarget};

use crate::studio::{GpuWork, Studio};

/// Background color of the viewport (linear).
pub const BACKGROUND: [f64; 4] = [0.015, 0.017, 0.021, 1.0];

/// The renderer's objects, kept in egui-wgpu's callback resources.
pub struct ViewportResources {
    /// Pipelines and shaders.
    pub renderer: MeshRenderer,
    /// The document on the GPU.
    pub scene: Option<GpuScene>,
    target: Option<ViewTarget>,
    blitter: Blitter,
    target_format: wgpu::TextureFormat,
}

impl ViewportResources {
    /// Creates the renderer for a surface of `target_format`.
    pub fn new(device: &wgpu::Device, target_format: wgpu::TextureFormat) -> Self {
        Self {
            renderer: MeshRenderer::new(device),
            scene: None,
            target: None,
            blitter: Blitter::new(device),
            target_format,
        }
    }

    /// Applies the GPU work the studio's edits left: rebuilds the scene or uploads changes.
    pub fn apply(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        studio: &Studio,
        work: &GpuWork,
    ) -> anyhow::Result<u64> {
        let canvas = &studio.canvas;
        canvas.atlas().ok_or_else(|| anyhow::anyhow!("the canvas has no atlas"))?;
        if work.rebuild || self.scene.is_none() {
            let scene = self.renderer.create_canvas_scene(device, queue, canvas)?;
            let bytes = scene.atlas.byte_size();
            self.scene = Some(scene);
            return Ok(bytes);
        }
        let mut bytes = 0;
        if let Some(scene) = &mut self.scene {
            for edit in &work.edits {
                bytes += self.renderer.apply_edit(device, queue, scene, canvas, edit)?;
            }
        }
        Ok(bytes)
    }
}

impl ViewportResources {
    /// Renders the viewport as the app does (offscreen target, then the copy into a target
    /// of the surface format) into an image: for tests and screenshots without a window.
    pub fn render_to_image(
        &mut self,
        ctx: &meshcolors_render::GpuContext,
        camera: &Camera,
        settings: &RenderSettings,
        size: [u32; 2],
    ) -> anyhow::Result<meshcolors_render::Image<[u8; 4]>> {
        let scene = self.scene.as_ref().ok_or_else(|| anyhow::anyhow!("no scene"))?;
        let target = self.blitter.create_target(&ctx.device, size);
        self.renderer.prepare(&ctx.queue, scene, camera, settings, size);
        let output = ctx.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("viewport image"),
            size: wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: self.target_format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let view = output.create_view(&Default::default());
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        self.renderer.record(&ctx.device, &mut encoder, scene, &target, settings, BACKGROUND)?;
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
            self.blitter.draw(&ctx.device, &mut pass, &target, self.target_format);
        }
        ctx.queue.submit([encoder.finish()]);
        Ok(meshcolors_render::read_texture(ctx, &output, 4)?)
    }
}

/// One frame's draw of the viewport.
pub struct ViewportCallback {
    /// Camera.
    pub camera: Camera,
    /// Settings.
    pub settings: RenderSettings,
    /// Size in physical pixels.
    pub size: [u32; 2],
}

impl CallbackTrait for ViewportCallback {
    fn prepare(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        _screen: &ScreenDescriptor,
        encoder: &mut wgpu::CommandEncoder,
        resources: &mut CallbackResources,
    ) -> Vec<wgpu::CommandBuffer> {
        let Some(res) = resources.get_mut::<ViewportResources>() else { return Vec::new() };
        if res.target.as_ref().is_none_or(|t| t.size() != self.size) {
            res.target = Some(res.blitter.create_target(device, self.size));
        }
        if let (Some(scene), Some(target)) = (&res.scene, &res.target) {
            res.renderer.prepare(queue, scene, &self.camera, &self.settings, self.size);
            if let Err(e) = res.renderer.record(device, encoder, scene, target, &self.settings, BACKGROUND) {
                log::error!("viewport: {e}");
            }
        }
        Vec::new()
    }

    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        pass: &mut wgpu::RenderPass<'static>,
        resources: &CallbackResources,
    ) {
        if let Some(res) = resources.get::<ViewportResources>()
            && let Some(target) = &res.target
        {
            // No device here: the pipeline was made in `finish_prepare`.
            res.blitter.draw_cached(pass, target, res.target_format);
        }
    }

    fn finish_prepare(
        &self,
        device: &wgpu::Device,
        _queue: &wgpu::Queue,
        _encoder: &mut wgpu::CommandEncoder,
        resources: &mut CallbackResources,
    ) -> Vec<wgpu::CommandBuffer> {
        if let Some(res) = resources.get_mut::<ViewportResources>() {
            res.blitter.prepare_pipeline(device, res.target_format);
        }
        Vec::new()
    }
}
