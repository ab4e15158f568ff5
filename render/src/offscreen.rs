//! Rendering into textures and reading them back: images for the CLI, tests and benchmarks.

use crate::camera::Camera;
use crate::context::GpuContext;
use crate::error::RenderError;
use crate::pipeline::{DEPTH_FORMAT, FilterMode, GpuScene, MeshRenderer, RenderSettings, Target};

/// Format of offscreen display images: 8-bit sRGB (the shader writes linear values).
pub const IMAGE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

/// An image read back from the GPU, rows top to bottom.
#[derive(Debug, Clone, PartialEq)]
pub struct Image<T> {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Pixels, row-major.
    pub pixels: Vec<T>,
}

/// What the capture pass wrote per pixel.
#[derive(Debug, Clone)]
pub struct Capture {
    /// The filtered color, linear, as the shader computed it.
    pub color: Image<[f32; 4]>,
    /// The interpolated 4D atlas coordinate (scaled x, y, offset x, y).
    pub coord: Image<[f32; 4]>,
    /// Face id + 1 (0: background), level bits, w1 bits, w2 bits.
    pub ids: Image<[u32; 4]>,
    /// Screen derivatives of the scaled coordinate: d/dx (x, y), d/dy (x, y).
    pub derivatives: Image<[f32; 4]>,
}

/// A 2D render target of `format` and `size` that can also be read back (`COPY_SRC`).
pub fn offscreen_target(ctx: &GpuContext, format: wgpu::TextureFormat, size: [u32; 2], label: &str) -> wgpu::Texture {
    ctx.device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    })
}

/// Copies `texture` (4-channel, `bpp` bytes per pixel, usage `COPY_SRC`) back to the CPU.
pub fn read_texture<T: bytemuck::Pod>(
    ctx: &GpuContext,
    texture: &wgpu::Texture,
    bpp: u32,
) -> Result<Image<T>, RenderError> {
    read_back(ctx, texture, bpp)
}

/// Copies `texture` (4-channel, `bpp` bytes per pixel) back to the CPU.
pub(crate) fn read_back<T: bytemuck::Pod>(
    ctx: &GpuContext,
    texture: &wgpu::Texture,
    bpp: u32,
) -> Result<Image<T>, RenderError> {
    let (width, height) = (texture.width(), texture.height());
    let row = (width * bpp).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let buffer = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("read back"),
        size: u64::from(row) * u64::from(height),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("read back") });
    encoder.copy_texture_to_buffer(
        texture.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(row), rows_per_image: Some(height) },
        },
        wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
    );
    ctx.queue.submit([encoder.finish()]);
    let (tx, rx) = std::sync::mpsc::channel();
    buffer.map_async(wgpu::MapMode::Read, .., move |r| {
        let _ = tx.send(r);
    });
    ctx.device
        .poll(wgpu::PollType::Wait { submission_index: None, timeout: Some(std::time::Duration::from_secs(120)) })
        .map_err(|e| RenderError::Readback(e.to_string()))?;
    rx.recv().map_err(|e| RenderError::Readback(e.to_string()))?.map_err(|e| RenderError::Readback(e.to_string()))?;
    let data = buffer.get_mapped_range(..).map_err(|e| RenderError::Readback(format!("{e:?}")))?;
    let mut pixels = Vec::with_capacity((width * height) as usize);
    for y in 0..height {
        let start = (y * row) as usize;
        pixels.extend_from_slice(bytemuck::cast_slice::<u8, T>(&data[start..start + (width * bpp) as usize]));
    }
    drop(data);
    buffer.unmap();
    Ok(Image { width, height, pixels })
}

impl MeshRenderer {
    /// Renders `scene` to an sRGB RGBA8 image of `size` pixels over a background color (linear).
    pub fn render_image(
        &self,
        ctx: &GpuContext,
        scene: &GpuScene,
        camera: &Camera,
        settings: &RenderSettings,
        size: [u32; 2],
        background: [f64; 4],
    ) -> Result<Image<[u8; 4]>, RenderError> {
        self.prepare(&ctx.queue, scene, camera, settings, size);
        let color = offscreen_target(ctx, IMAGE_FORMAT, size, "offscreen color");
        let depth = offscreen_target(ctx, DEPTH_FORMAT, size, "offscreen depth");
        let (cv, dv) = (color.create_view(&Default::default()), depth.create_view(&Default::default()));
        self.draw_offscreen(ctx, scene, settings.filter, (&cv, &dv), background)?;
        read_back(ctx, &color, 4)
    }

    /// Records and submits one pass drawing `scene` (after [`MeshRenderer::prepare`]) with
    /// `filter` into `views`: a color view of [`IMAGE_FORMAT`] and a depth view of
    /// [`DEPTH_FORMAT`], cleared to `background` (linear). Does not wait for the GPU.
    pub fn draw_offscreen(
        &self,
        ctx: &GpuContext,
        scene: &GpuScene,
        filter: FilterMode,
        views: (&wgpu::TextureView, &wgpu::TextureView),
        background: [f64; 4],
    ) -> Result<(), RenderError> {
        let mut encoder =
            ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("offscreen") });
        self.record_display(&ctx.device, &mut encoder, scene, filter, views, background)?;
        ctx.queue.submit([encoder.finish()]);
        Ok(())
    }

    /// Records the display pass, the one every displayed image is drawn with (the app's
    /// viewport, offscreen images, the benchmarks): `scene` (after [`MeshRenderer::prepare`])
    /// drawn with `filter` into `views`, a color view of [`IMAGE_FORMAT`] and a depth view of
    /// [`DEPTH_FORMAT`], cleared to `background` (linear).
    pub fn record_display(
        &self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        scene: &GpuScene,
        filter: FilterMode,
        views: (&wgpu::TextureView, &wgpu::TextureView),
        background: [f64; 4],
    ) -> Result<(), RenderError> {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("display"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: views.0,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color {
                        r: background[0],
                        g: background[1],
                        b: background[2],
                        a: background[3],
                    }),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: views.1,
                depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Discard }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        let t = Target::Display { color: IMAGE_FORMAT, depth: Some(DEPTH_FORMAT) };
        self.draw(device, &mut pass, scene, filter, t)
    }

    /// Renders the test capture of `scene`: raw filtered colors, coordinates and ids.
    pub fn capture(
        &self,
        ctx: &GpuContext,
        scene: &GpuScene,
        camera: &Camera,
        settings: &RenderSettings,
        size: [u32; 2],
    ) -> Result<Capture, RenderError> {
        self.prepare(&ctx.queue, scene, camera, settings, size);
        let color = offscreen_target(ctx, wgpu::TextureFormat::Rgba32Float, size, "capture color");
        let coord = offscreen_target(ctx, wgpu::TextureFormat::Rgba32Float, size, "capture coord");
        let ids = offscreen_target(ctx, wgpu::TextureFormat::Rgba32Uint, size, "capture ids");
        let derivatives = offscreen_target(ctx, wgpu::TextureFormat::Rgba32Float, size, "capture derivatives");
        let depth = offscreen_target(ctx, DEPTH_FORMAT, size, "capture depth");
        let views: Vec<wgpu::TextureView> =
            [&color, &coord, &ids, &derivatives].iter().map(|t| t.create_view(&Default::default())).collect();
        let dv = depth.create_view(&Default::default());
        let mut encoder = ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("capture") });
        {
            let attachments: Vec<Option<wgpu::RenderPassColorAttachment<'_>>> = views
                .iter()
                .map(|v| {
                    Some(wgpu::RenderPassColorAttachment {
                        view: v,
                        depth_slice: None,
                        resolve_target: None,
                        ops: wgpu::Operations {
                            load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                            store: wgpu::StoreOp::Store,
                        },
                    })
                })
                .collect();
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("capture"),
                color_attachments: &attachments,
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &dv,
                    depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Discard }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            self.draw(&ctx.device, &mut pass, scene, settings.filter, Target::Capture)?;
        }
        ctx.queue.submit([encoder.finish()]);
        Ok(Capture {
            color: read_back(ctx, &color, 16)?,
            coord: read_back(ctx, &coord, 16)?,
            ids: read_back(ctx, &ids, 16)?,
            derivatives: read_back(ctx, &derivatives, 16)?,
        })
    }
}
