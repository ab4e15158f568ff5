//! A device and queue to render with, created headless for tests, tools and benchmarks.

use crate::error::RenderError;

/// A wgpu device with its queue and the adapter's description.
#[derive(Debug, Clone)]
pub struct GpuContext {
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// What the adapter says of itself (name, backend, driver).
    pub adapter_info: wgpu::AdapterInfo,
}

/// Features the renderer uses when the adapter has them: filtering of RGBA32F atlases.
pub fn wanted_features(available: wgpu::Features) -> wgpu::Features {
    available & wgpu::Features::FLOAT32_FILTERABLE
}

impl GpuContext {
    /// Wraps an existing device (the app's, through egui-wgpu).
    pub fn from_parts(device: wgpu::Device, queue: wgpu::Queue, adapter_info: wgpu::AdapterInfo) -> Self {
        Self { device, queue, adapter_info }
    }

    /// A headless device on `backends`. With `prefer_cpu`, a CPU adapter (lavapipe,
    /// SwiftShader, WARP) is taken when there is one, so tests are deterministic.
    pub async fn headless(backends: wgpu::Backends, prefer_cpu: bool) -> Result<Self, RenderError> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = backends;
        let instance = wgpu::Instance::new(desc);
        let adapters = instance.enumerate_adapters(backends).await;
        let mut chosen = None;
        for adapter in adapters {
            let is_cpu = adapter.get_info().device_type == wgpu::DeviceType::Cpu;
            match &chosen {
                None => chosen = Some(adapter),
                Some(_) if prefer_cpu == is_cpu => chosen = Some(adapter),
                Some(_) => {}
            }
        }
        let adapter = chosen.ok_or_else(|| RenderError::NoAdapter(format!("no adapter on {backends:?}")))?;
        let features = wanted_features(adapter.features());
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("meshcolors headless"),
                required_features: features,
                required_limits: adapter.limits(),
                ..Default::default()
            })
            .await
            .map_err(|e| RenderError::RequestDevice(e.to_string()))?;
        Ok(Self { device, queue, adapter_info: adapter.get_info() })
    }

    /// One line describing the adapter, for logs and benchmark reports.
    pub fn describe(&self) -> String {
        let i = &self.adapter_info;
        format!("{} ({:?}, {:?}, driver {} {})", i.name, i.backend, i.device_type, i.driver, i.driver_info)
    }
}
