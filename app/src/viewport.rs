//! The one bridge between egui and the renderer, the only module that names `egui_wgpu`:
//! it installs the renderer in egui-wgpu's callback resources ([`install`]), brings the GPU
//! scene up to date with the frame's atlas changes ([`sync`]; a relayout is uploaded over
//! several frames while the scene before it is drawn) and adds the paint callback
//! that renders the scene into the viewport's offscreen target before egui's pass, then
//! copies it in ([`paint`]). [`choose_backends`] restricts the backends a new device may use.

use egui_wgpu::{CallbackResources, CallbackTrait, ScreenDescriptor};
use meshcolors::atlas::{AtlasChange, AtlasLimits};
use meshcolors_render::{Blitter, Camera, GpuScene, MeshRenderer, RenderSettings, SceneBuild, SceneSource, ViewTarget};

use crate::studio::{GpuWork, Studio};

/// Background color of the viewport (linear).
pub const BACKGROUND: [f64; 4] = [0.015, 0.017, 0.021, 1.0];

/// Texels of a relayout's atlas made and uploaded per frame ([`ViewportResources::apply`]).
/// Measured in Chromium's wasm (WebGPU on SwiftShader) after optimising the 590 778-sample
/// bunny: its new atlas went up in 7 frames of 7-58 ms each.
pub const BUILD_TEXELS_PER_FRAME: u64 = 1 << 19;

/// The renderer's objects, kept in egui-wgpu's callback resources.
pub struct ViewportResources {
    /// Pipelines and shaders.
    pub renderer: MeshRenderer,
    /// The document on the GPU (what is drawn).
    pub scene: Option<GpuScene>,
    /// The scene of a relayout being uploaded, which replaces `scene` once complete.
    building: Option<SceneBuild>,
    target: Option<ViewTarget>,
    blitter: Blitter,
    target_format: wgpu::TextureFormat,
}

/// The device the app was installed on.
#[derive(Debug, Clone)]
pub struct InstalledDevice {
    /// Atlas limits from the device's texture limits.
    pub atlas_limits: AtlasLimits,
    /// The backend's name (`Vulkan`, `Gl`, `BrowserWebGpu`, …).
    pub backend: String,
}

/// Puts the renderer into `cc`'s egui-wgpu callback resources; `None` when eframe runs
/// without wgpu.
pub fn install(cc: &eframe::CreationContext<'_>) -> Option<InstalledDevice> {
    let rs = cc.wgpu_render_state.as_ref()?;
    let limits = rs.device.limits();
    let atlas_limits = AtlasLimits {
        max_page_size: limits.max_texture_dimension_2d.min(8192),
        max_pages: limits.max_texture_array_layers.min(256),
        max_bytes: 1 << 30,
    };
    rs.renderer.write().callback_resources.insert(ViewportResources::new(&rs.device, rs.target_format));
    let info = rs.adapter.get_info();
    log::info!("Meshcolor Studio on {} ({:?})", info.name, info.backend);
    Some(InstalledDevice { atlas_limits, backend: format!("{:?}", info.backend) })
}

/// Restricts a new device to `backends` (eframe's default: every one the build has).
pub fn choose_backends(config: &mut egui_wgpu::WgpuConfiguration, backends: wgpu::Backends) {
    if let egui_wgpu::WgpuSetup::CreateNew(create) = &mut config.wgpu_setup {
        create.instance_descriptor.backends = backends;
    }
}

/// Whether a relayout's scene is still being uploaded (the frame should come again).
pub fn is_building(frame: &eframe::Frame) -> bool {
    frame.wgpu_render_state().is_some_and(|rs| {
        rs.renderer.read().callback_resources.get::<ViewportResources>().is_some_and(ViewportResources::is_building)
    })
}

/// Applies the GPU work `studio`'s edits left this frame, and the next part of a relayout's
/// upload (nothing when there is neither).
/// Returns the atlas's bytes on the GPU when the scene was touched, or the error.
pub fn sync(frame: &eframe::Frame, studio: &mut Studio) -> Option<anyhow::Result<u64>> {
    let rs = frame.wgpu_render_state()?;
    let mut renderer = rs.renderer.write();
    let res = renderer.callback_resources.get_mut::<ViewportResources>()?;
    if !studio.has_gpu_work() && !res.is_building() {
        return None;
    }
    let work = studio.take_gpu_work();
    Some(res.apply(&rs.device, &rs.queue, studio, &work).map(|_| res.atlas_bytes()))
}

/// Adds the draw of the scene with `camera` and `settings` at `size` physical pixels into
/// `rect` of `ui`.
pub fn paint(ui: &egui::Ui, rect: egui::Rect, camera: Camera, settings: RenderSettings, size: [u32; 2]) {
    ui.painter().add(egui_wgpu::Callback::new_paint_callback(rect, ViewportCallback { camera, settings, size }));
}

impl ViewportResources {
    /// Creates the renderer for a surface of `target_format`.
    pub fn new(device: &wgpu::Device, target_format: wgpu::TextureFormat) -> Self {
        Self {
            renderer: MeshRenderer::new(device),
            scene: None,
            building: None,
            target: None,
            blitter: Blitter::new(device),
            target_format,
        }
    }

    /// Applies the GPU work the studio's edits left ([`MeshRenderer::sync`]), except a
    /// relayout of the document drawn: that scene is built over the next calls,
    /// [`BUILD_TEXELS_PER_FRAME`] at a time, while the one before it is drawn (its colors are
    /// those before the relayout, which for optimise or compaction differ within their bound);
    /// a change that comes meanwhile builds it at once. A new document is built at once.
    /// Returns the bytes sent.
    pub fn apply(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        studio: &Studio,
        work: &GpuWork,
    ) -> anyhow::Result<u64> {
        let canvas = &studio.canvas;
        let atlas = canvas.atlas().ok_or_else(|| anyhow::anyhow!("the canvas has no atlas"))?;
        let source = SceneSource {
            mesh: canvas.mesh(),
            resolutions: canvas.colors().face_resolutions(),
            atlas,
            chain: Some(canvas.chain()),
            planes: canvas.material_planes(),
        };
        if let Some(mut build) = self.building.take() {
            // A change during the upload (or a failed step) builds all of it now.
            if work.changes.is_empty() {
                match build.advance(queue, &source, BUILD_TEXELS_PER_FRAME) {
                    Ok(false) => {
                        self.building = Some(build);
                        return Ok(0);
                    }
                    Ok(true) => {
                        let fresh = self.renderer.finish_scene(device, queue, build, &source)?;
                        let bytes = fresh.atlas.byte_size();
                        self.install(fresh);
                        return Ok(bytes);
                    }
                    Err(e) => log::warn!("the progressive upload stopped ({e}): uploading the whole atlas"),
                }
            }
            return Ok(self.renderer.sync(device, queue, &mut self.scene, &source, &[AtlasChange::whole()])?);
        }
        if self.scene.is_some() && !work.new_document && work.changes.iter().any(|c| c.relayout) {
            self.building = Some(self.renderer.begin_scene(device, &source)?);
            return Ok(0);
        }
        Ok(self.renderer.sync(device, queue, &mut self.scene, &source, &work.changes)?)
    }

    /// Whether a relayout's scene is being uploaded ([`ViewportResources::apply`]).
    pub fn is_building(&self) -> bool {
        self.building.is_some()
    }

    /// Draws `fresh` from now on, and frees the scene it replaces.
    fn install(&mut self, fresh: GpuScene) {
        if let Some(old) = self.scene.replace(fresh) {
            old.destroy();
        }
    }

    /// Bytes of the atlas on the GPU (0 before the first scene).
    pub fn atlas_bytes(&self) -> u64 {
        self.scene.as_ref().map_or(0, |s| s.atlas.byte_size())
    }

    /// Renders the viewport as the app does (the display pass into an offscreen target, then
    /// the copy into a texture of the surface format) into an image: for tests and
    /// screenshots without a window.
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
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        self.renderer.record(&ctx.device, &mut encoder, scene, &target, settings, BACKGROUND)?;
        ctx.queue.submit([encoder.finish()]);
        Ok(self.blitter.read_image(ctx, &target, self.target_format)?)
    }
}

/// One frame's draw of the viewport.
struct ViewportCallback {
    camera: Camera,
    settings: RenderSettings,
    /// Size in physical pixels.
    size: [u32; 2],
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
