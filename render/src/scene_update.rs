//! Keeping a [`GpuScene`] up to date with its atlas: the one place that decides between an
//! incremental upload and a rebuild.

use meshcolors::atlas::{Atlas, AtlasChange};
use meshcolors::layers::MaterialPlanes;
use meshcolors::{Mesh, MipChain, Resolution, Rgba16};

use crate::atlas_gpu::{AtlasGpu, AtlasUpload};
use crate::error::RenderError;
use crate::mesh_gpu::AtlasVertex;
use crate::pipeline::{GpuScene, MeshRenderer};

/// What a scene is drawn from: the mesh, its faces' resolutions, the atlas and, for an atlas
/// that streams its texels, the mip chain its new levels are made from.
#[derive(Debug, Clone, Copy)]
pub struct SceneSource<'a> {
    /// The mesh.
    pub mesh: &'a Mesh,
    /// Each face's resolution (what its vertices' spacing attribute is made from).
    pub resolutions: &'a [Resolution],
    /// The atlas as it is now.
    pub atlas: &'a Atlas,
    /// The mip chain of a streamed atlas (`None` for one that keeps its texels).
    pub chain: Option<&'a MipChain<Rgba16>>,
    /// The material planes, laid out in the atlas's blocks, when the scene shows them (lit
    /// with the material, or one of its channels); `None`: the renderer's constant material.
    pub planes: Option<&'a MaterialPlanes>,
}

impl MeshRenderer {
    /// Brings `scene` up to date with `changes` of `source`'s atlas, applied in order: builds it
    /// when there is none yet, a change is a relayout or the planes came or went, and otherwise
    /// uploads the dirty
    /// rectangles and rewrites moved faces' vertices ([`MeshRenderer::apply_change`]).
    /// Returns the bytes sent from the CPU.
    pub fn sync(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        scene: &mut Option<GpuScene>,
        source: &SceneSource<'_>,
        changes: &[AtlasChange],
    ) -> Result<u64, RenderError> {
        match scene {
            Some(s) if !changes.iter().any(|c| c.relayout) && s.atlas.plane_count() == plane_count(source) => {
                let mut bytes = 0;
                for change in changes {
                    bytes += self.apply_change(device, queue, s, source, change)?;
                }
                Ok(bytes)
            }
            _ => {
                let fresh = self.create_scene_from(device, queue, source)?;
                let bytes = whole_bytes(&fresh);
                if let Some(old) = scene.replace(fresh) {
                    old.destroy();
                }
                Ok(bytes)
            }
        }
    }

    /// Brings `scene` up to date with one `change` of `source`'s atlas: uploads the dirty
    /// rectangles and rewrites moved faces' vertices. When the atlas outgrew the texture (more
    /// rows, pages or levels) a larger one takes its texels by a GPU copy first; when it shrank
    /// (fewer levels), everything is uploaded again; after a relayout the scene is built again.
    /// Returns the bytes sent from the CPU.
    pub fn apply_change(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        scene: &mut GpuScene,
        source: &SceneSource<'_>,
        change: &AtlasChange,
    ) -> Result<u64, RenderError> {
        let SceneSource { mesh, resolutions, atlas, chain, planes } = *source;
        if change.relayout || scene.atlas.plane_count() != plane_count(source) {
            let fresh = self.create_scene_from(device, queue, source)?;
            let bytes = whole_bytes(&fresh);
            scene.destroy();
            *scene = fresh;
            return Ok(bytes);
        }
        let mut bytes = 0;
        if !scene.atlas.fits(atlas, planes.is_some()) {
            let replacement = if scene.atlas.can_grow_into(atlas) {
                scene.atlas.grown(device, queue, atlas)?
            } else {
                let whole = AtlasGpu::new(device, queue, atlas, chain, planes)?;
                bytes += whole.byte_size();
                whole
            };
            scene.atlas.destroy();
            scene.atlas = replacement;
            scene.bind_group = self.atlas_bind_group(device, &scene.uniform, &scene.atlas);
        }
        if let Some(u) = &change.update {
            bytes += scene.atlas.apply(queue, atlas, chain, planes, u)?;
        }
        bytes += scene.atlas.apply_planes(queue, &change.planes);
        if !change.moved.is_empty() {
            bytes += scene.mesh.update_faces(queue, mesh, atlas.layout(), resolutions, &change.moved)?;
        }
        Ok(bytes)
    }
}

/// A scene built over several frames ([`MeshRenderer::begin_scene`]): its atlas uploaded a
/// budget at a time ([`SceneBuild::advance`]), its vertices made when it is finished
/// ([`MeshRenderer::finish_scene`]). The scene drawn meanwhile is the one it replaces; the
/// source must not change until it is finished (build again, or at once, after a change).
#[derive(Debug)]
pub struct SceneBuild {
    upload: AtlasUpload,
}

impl SceneBuild {
    /// Makes and uploads about `texels` texels more of `source`'s atlas (at least one step);
    /// returns whether the atlas is complete (then [`MeshRenderer::finish_scene`] costs only
    /// the vertices). An error when the source changed since it began.
    pub fn advance(&mut self, queue: &wgpu::Queue, source: &SceneSource<'_>, texels: u64) -> Result<bool, RenderError> {
        self.upload.advance(queue, source.atlas, source.chain, source.planes, texels)
    }
}

impl MeshRenderer {
    /// Starts a scene of `source` (an empty atlas texture; nothing uploaded yet): what a
    /// relayout needs without a frame that waits for the whole upload.
    pub fn begin_scene(&self, device: &wgpu::Device, source: &SceneSource<'_>) -> Result<SceneBuild, RenderError> {
        Ok(SceneBuild { upload: AtlasGpu::begin_upload(device, source.atlas, source.planes.is_some())? })
    }

    /// Finishes `build`: uploads what is left of the atlas and makes the vertices.
    pub fn finish_scene(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        mut build: SceneBuild,
        source: &SceneSource<'_>,
    ) -> Result<GpuScene, RenderError> {
        build.advance(queue, source, u64::MAX)?;
        self.scene_with_atlas(device, source, build.upload.into_gpu())
    }
}

/// Planes a scene of `source` holds.
fn plane_count(source: &SceneSource<'_>) -> u32 {
    crate::atlas_gpu::planes_for(source.planes.is_some())
}

/// Bytes a scene built from scratch sent: its atlas and its vertices.
fn whole_bytes(scene: &GpuScene) -> u64 {
    scene.atlas.byte_size() + u64::from(scene.mesh.vertex_count) * size_of::<AtlasVertex>() as u64
}
