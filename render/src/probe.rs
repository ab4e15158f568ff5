//! Measures how precisely the device's sampler computes bilinear weights.

use meshcolors::atlas::TexelFormat;

use crate::atlas_gpu::texture_format;
use crate::context::GpuContext;
use crate::error::RenderError;
use crate::shaders;

/// Samples along the ramp.
const SAMPLES: u32 = 4096;

/// The measured sub-texel precision of bilinear filtering.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SubTexelPrecision {
    /// Fractional bits of the filtered result, or `None` when it is exact (more than 11 bits
    /// over 4096 samples, the most this probe resolves). Quantised weights and quantised
    /// results both show here.
    pub bits: Option<u32>,
    /// True when the fraction is rounded to nearest; false when truncated.
    pub rounds_to_nearest: bool,
    /// The step the filtered result itself is rounded to, when it is (lavapipe's 8-bit
    /// path returns unorm8 results: 1/255).
    pub result_step: Option<f64>,
    /// Largest |returned weight - exact weight| over the samples.
    pub max_error: f64,
    /// Distinct weights returned.
    pub distinct: usize,
}

impl SubTexelPrecision {
    /// Bound on |device - CPU bilinear with the same weight quantisation| at a point whose
    /// neighbouring texels differ by at most `gx` horizontally and `gy` vertically: half a
    /// weight step per axis times the difference (a coordinate on a rounding boundary may
    /// round the other way), plus half a result step after each of the two lerps (the
    /// probe's 1D ramp shows one rounding; bilinear lerps twice).
    pub fn error_bound(&self, gx: f64, gy: f64) -> f64 {
        let weights = self.bits.map_or(0.0, |b| 2f64.powi(-i32::try_from(b).unwrap_or(30) - 1) * (gx + gy));
        weights + self.result_step.unwrap_or(0.0)
    }

    /// The precision as the core's CPU sampler takes it.
    pub fn weight_precision(&self) -> meshcolors::atlas::WeightPrecision {
        self.bits.map_or(meshcolors::atlas::WeightPrecision::Exact, meshcolors::atlas::WeightPrecision::Bits)
    }
}

/// Renders the probe with a ramp texture of `format` (samplers may take different paths for
/// different formats) and analyses the weights.
pub fn measure_subtexel_precision(ctx: &GpuContext, format: TexelFormat) -> Result<SubTexelPrecision, RenderError> {
    let device = &ctx.device;
    if format == TexelFormat::Rgba32Float && !device.features().contains(wgpu::Features::FLOAT32_FILTERABLE) {
        return Err(RenderError::MissingFeature("filtering of rgba32float textures (FLOAT32_FILTERABLE)"));
    }
    let ramp = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("precision ramp"),
        size: wgpu::Extent3d { width: 2, height: 1, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: texture_format(format),
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    let bpp = format.bytes_per_texel();
    let mut texels = vec![0u8; 2 * bpp];
    format.encode(meshcolors::LinearRgba::new(0.0, 0.0, 0.0, 1.0), &mut texels[..bpp]);
    format.encode(meshcolors::LinearRgba::new(1.0, 1.0, 1.0, 1.0), &mut texels[bpp..]);
    #[expect(clippy::cast_possible_truncation, reason = "at most 32 bytes")]
    let row = (2 * bpp) as u32;
    ctx.queue.write_texture(
        ramp.as_image_copy(),
        &texels,
        wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(row), rows_per_image: Some(1) },
        wgpu::Extent3d { width: 2, height: 1, depth_or_array_layers: 1 },
    );
    let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("precision probe"),
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        ..Default::default()
    });
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("precision_probe.wgsl"),
        source: wgpu::ShaderSource::Wgsl(shaders::PRECISION_PROBE.into()),
    });
    let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("precision probe"),
        layout: None,
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs_main"),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: None,
        multisample: wgpu::MultisampleState::default(),
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs_main"),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::TextureFormat::Rgba32Float.into())],
        }),
        multiview_mask: None,
        cache: None,
    });
    let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("precision probe"),
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(&ramp.create_view(&Default::default())),
            },
            wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::Sampler(&sampler) },
        ],
    });
    let target = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("precision probe target"),
        size: wgpu::Extent3d { width: SAMPLES, height: 1, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba32Float,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    let view = target.create_view(&Default::default());
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("precision probe"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::BLACK), store: wgpu::StoreOp::Store },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bind, &[]);
        pass.draw(0..3, 0..1);
    }
    ctx.queue.submit([encoder.finish()]);
    let image = crate::offscreen::read_back::<[f32; 4]>(ctx, &target, 16)?;
    Ok(analyse(&image.pixels))
}

/// Analyses (returned weight, exact weight) pairs.
fn analyse(pixels: &[[f32; 4]]) -> SubTexelPrecision {
    let mut values: Vec<f64> = pixels.iter().map(|p| f64::from(p[0])).collect();
    let max_error = pixels.iter().map(|p| (f64::from(p[0]) - f64::from(p[1])).abs()).fold(0.0, f64::max);
    let floor = pixels.iter().all(|p| f64::from(p[0]) <= f64::from(p[1]) + 1e-6);
    values.sort_by(f64::total_cmp);
    values.dedup_by(|a, b| (*a - *b).abs() < 1e-7);
    let distinct = values.len();
    let step = values.windows(2).map(|w| w[1] - w[0]).fold(f64::MAX, f64::min);
    #[expect(clippy::cast_possible_truncation, clippy::cast_sign_loss, reason = "a small bit count")]
    let bits = if distinct >= 2048 || !step.is_finite() { None } else { Some((-step.log2()).round() as u32) };
    let on_unorm8 = pixels.iter().all(|p| {
        let x = f64::from(p[0]) * 255.0;
        (x - x.round()).abs() < 1e-3
    });
    let result_step = (bits.is_some() && on_unorm8).then_some(1.0 / 255.0);
    SubTexelPrecision { bits, rounds_to_nearest: !floor, result_step, max_error, distinct }
}
