//! # meshcolors-render — the wgpu renderer of mesh color atlases
//!
//! Uploads the atlas that `meshcolors` builds (every mip level packed into one 2D array
//! texture, one layer per page and level group: [`pack_levels`]) and draws a mesh with it: nearest, bilinear, trilinear (two explicit-level
//! lookups with a level of detail that neighbouring faces agree on) and anisotropic (taps
//! clamped to the face). Views: resolution heat map, mip level, wireframe, headlight.
//! Renders offscreen for tests, tools and benchmarks. Knows nothing of egui: the app owns
//! the bridge.
//!
//! ## Conventions
//!
//! * **Render space**: the mesh's world space (right-handed, Y up) minus its bounding-box
//!   centre, in f32; cameras live in render space.
//! * **Atlas coordinates**: texel-centre units (texel `i`'s centre at `i`); the shader
//!   adds the level's origin in the packed texture and normalises as
//!   `(x + origin_l + 0.5) / packed_width`.
//! * **Colors**: the atlas holds linear values; display targets are sRGB formats, so the
//!   hardware encodes; capture targets are RGBA32F with the raw linear values.
//! * **Depth**: 0 near, 1 far, `Less`.

mod atlas_gpu;
mod camera;
mod context;
mod error;
mod mesh_gpu;
mod offscreen;
mod packing;
mod pipeline;
mod plain;
mod present;
mod probe;
mod scene_update;
pub mod shaders;
mod software;

pub use atlas_gpu::{AtlasGpu, AtlasUpload, LEVEL_SLOTS, array_layers, packed_bytes, plan_packing, texture_format};
pub use camera::Camera;
pub use context::{GpuContext, wanted_features};
pub use error::RenderError;
pub use mesh_gpu::{AtlasVertex, MeshGpu, atlas_vertices, bounds};
pub use meshcolors::atlas::vertex_spacing;
pub use offscreen::{Capture, IMAGE_FORMAT, Image, offscreen_target, read_texture};
pub use packing::{LevelPacking, LevelPlacement, pack_levels, pack_levels_in};
pub use pipeline::{
    ChannelView, ConstantMaterial, DEPTH_FORMAT, FilterMode, GpuScene, LodMode, MeshRenderer, RenderSettings, Shading,
    Target, ViewMode,
};
pub use plain::plain_mips;
pub use present::{Blitter, ViewTarget};
pub use probe::{SubTexelPrecision, measure_subtexel_precision};
pub use scene_update::{SceneBuild, SceneSource};
pub use software::{SoftwareData, software_data};
