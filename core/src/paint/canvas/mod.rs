//! [`Canvas`]: the painting engine. Owns the mesh colors with their mip chain, the picking
//! hierarchy, the history and (optionally) the atlas, and turns brush input into edits that
//! report exactly what changed.

use std::collections::HashMap;

use glam::DVec3;

use crate::atlas::{Atlas, AtlasChange, LayoutOptions, TexelFormat, TexelStore};
use crate::color::{LinearRgba, Rgba16};
use crate::error::PaintError;
use crate::eval::{Barycentric, Filter};
use crate::layers::{Channel, ChannelSet, LayerId, LayerStack, Material, MaterialPlanes};
use crate::mesh::Mesh;
use crate::mesh_colors::{MeshColors, SampleKey};
use crate::mip::MipChain;
use crate::resample::ResolutionReport;
use crate::resolution::Resolution;

use super::brush::Brush;
use super::bvh::{Bvh, Hit, Ray};
use super::history::{History, Snapshot};

mod fill;
mod layered;
mod optimise;
mod resolution;
mod stamp;
mod stroke;
mod undo;

pub use optimise::OptimiseProgress;
use stamp::SmudgePatch;

/// Mirror planes through a centre point.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Symmetry {
    /// Mirror across the plane `x = center.x`.
    pub x: bool,
    /// Mirror across the plane `y = center.y`.
    pub y: bool,
    /// Mirror across the plane `z = center.z`.
    pub z: bool,
    /// A point on every mirror plane (world units).
    pub center: DVec3,
}

impl Symmetry {
    /// The point and its mirror images (1, 2, 4 or 8 points), with mirrored normals.
    pub fn images(&self, p: DVec3, n: DVec3) -> Vec<(DVec3, DVec3)> {
        let mut out = vec![(p, n)];
        for (axis, on) in [(0, self.x), (1, self.y), (2, self.z)] {
            if on {
                let mirrored: Vec<(DVec3, DVec3)> = out
                    .iter()
                    .map(|&(q, m)| {
                        let (mut q2, mut m2) = (q, m);
                        q2[axis] = 2.0 * self.center[axis] - q[axis];
                        m2[axis] = -m[axis];
                        (q2, m2)
                    })
                    .collect();
                out.extend(mirrored);
            }
        }
        out
    }
}

/// What a fill covers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FillTarget {
    /// One face (with its edges and vertices).
    Face(u32),
    /// The samples connected to the point `bary` of `face` whose colors are within
    /// `tolerance` (largest channel difference, linear) of the color there: a flood over the
    /// samples across faces ([`super::fill_region`]).
    Region {
        /// The seed face.
        face: u32,
        /// The seed point in it.
        bary: Barycentric,
        /// Largest channel difference from the seed's color.
        tolerance: f64,
    },
    /// Every face.
    Mesh,
}

/// One stamp as it was applied.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StampRecord {
    /// Centre (world units).
    pub center: DVec3,
    /// The surface normal the brush compared sample normals with.
    pub normal: DVec3,
    /// Radius (world units), after pen pressure.
    pub radius: f64,
}

/// What an operation changed, for the renderer.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Edit {
    /// Faces whose colors changed (sorted), at level 0.
    pub faces: Vec<u32>,
    /// What the atlas's renderer needs to follow: dirty rectangles, moved faces, a relayout.
    pub atlas: AtlasChange,
    /// The resolution changes made, if any.
    pub resolution: Option<ResolutionReport>,
    /// The stamps applied (every mirror image), in order.
    pub stamps: Vec<StampRecord>,
    /// Something the painter should know, such as a refinement the atlas had no room for
    /// (the stamp then painted at the resolution the faces had).
    pub warning: Option<String>,
}

impl Edit {
    fn merge(&mut self, other: Self) {
        self.stamps.extend(other.stamps);
        if other.warning.is_some() {
            self.warning = other.warning;
        }
        self.faces.extend(other.faces);
        self.faces.sort_unstable();
        self.faces.dedup();
        self.atlas.merge(other.atlas);
        if let Some(r) = other.resolution {
            // The first report is taken as it is (adding it to a copy of itself counted every
            // face twice); later ones add their counts and end at their sample count.
            match &mut self.resolution {
                None => self.resolution = Some(r),
                Some(mine) => {
                    mine.faces_changed += r.faces_changed;
                    mine.edges_changed += r.edges_changed;
                    mine.samples_after = r.samples_after;
                }
            }
        }
    }
}

/// Bytes a canvas holds, by part, as allocated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CanvasMemory {
    /// Level 0: the document's samples, resolutions and offsets.
    pub samples: u64,
    /// Levels 1 and up of the mip chain.
    pub mip_chain: u64,
    /// The CPU atlas's texel data (all levels).
    pub atlas: u64,
    /// Undo and redo steps.
    pub history: u64,
    /// The layer stack's samples and masks, and the material planes while kept (0 with
    /// layers off).
    pub layers: u64,
}

impl CanvasMemory {
    /// The sum of the parts.
    pub fn total(&self) -> u64 {
        self.samples + self.mip_chain + self.atlas + self.history + self.layers
    }
}

/// Options of a canvas.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CanvasSettings {
    /// The color erasing paints back to.
    pub base_color: LinearRgba,
    /// Refine faces under the brush up to this resolution before painting; `None` keeps
    /// resolutions as they are.
    pub adaptive_cap: Option<Resolution>,
    /// Mirror painting.
    pub symmetry: Symmetry,
    /// How many times more texels than its blocks need the atlas may hold before its blocks
    /// are repacked between steps (resolution changes leave blocks free; the memory benchmark
    /// shows the effect).
    pub max_atlas_waste: f64,
    /// The channels a stroke paints on a layer (with layers on); the brush's color is the
    /// base color, `paint_material` gives the other channels' values.
    pub paint_channels: ChannelSet,
    /// The values a stroke paints on the channels other than the base color.
    pub paint_material: Material,
    /// With layers on, strokes paint this layer's mask (any kind of layer: a fill layer's
    /// mask is where its material shows) instead of the active layer's channels: a gray of
    /// `mask_value` (normal), multiplied by it (multiply), or back to the mask's start (erase).
    pub paint_mask: Option<LayerId>,
    /// The gray a stroke paints on a mask: 1 shows the layer there, 0 hides it.
    pub mask_value: f64,
}

impl Default for CanvasSettings {
    fn default() -> Self {
        Self {
            base_color: LinearRgba::new(1.0, 1.0, 1.0, 1.0),
            adaptive_cap: Some(Resolution::ADAPTIVE_CAP),
            symmetry: Symmetry::default(),
            max_atlas_waste: 1.25,
            paint_channels: ChannelSet::only(Channel::BaseColor),
            paint_material: Material::default(),
            paint_mask: None,
            mask_value: 1.0,
        }
    }
}

/// State of the stroke in progress.
#[derive(Debug)]
struct StrokeState {
    brush: Brush,
    /// Per sample touched by this stroke: its value before the stroke and the coverage so far.
    touched: HashMap<SampleKey, (Rgba16, f64)>,
    /// With layers on, per channel and sample: the active layer's value before the stroke.
    layer_before: HashMap<(Channel, SampleKey), Rgba16>,
    /// Painting a mask, per sample: the mask's value before the stroke.
    mask_before: HashMap<SampleKey, f64>,
    before: Snapshot,
    last: Option<DVec3>,
    /// Distance walked since the last stamp.
    carry: f64,
    /// What the smudge brush carries, per symmetry image.
    smudge: Vec<Option<SmudgePatch>>,
    stabilized: Option<DVec3>,
    stabilizer: f64,
}

/// One sample under a stamp.
#[derive(Debug, Clone, Copy)]
struct Under {
    key: SampleKey,
    position: DVec3,
    strength: f64,
}

/// What one refining stamp changed, to take it back when the atlas has no room for it.
#[derive(Debug, Default)]
struct StampUndo {
    /// The base's elements before the stamp.
    before: Snapshot,
    /// The stroke's per-sample state before the stamp, in the order it was changed.
    touched: Vec<(SampleKey, Option<(Rgba16, f64)>)>,
    /// The faces the stamp refined.
    refined: Vec<u32>,
}

/// The layer stack and the layer strokes paint on.
#[derive(Debug, Clone)]
struct Layers {
    stack: LayerStack,
    active: LayerId,
    /// The composite of the other channels, kept while a view shows them
    /// ([`Canvas::set_material_planes`]).
    planes: Option<MaterialPlanes>,
    /// The layer whose mask the planes carry for the mask view ([`Canvas::show_mask`]).
    shown_mask: Option<LayerId>,
}

/// The painting engine.
#[derive(Debug)]
pub struct Canvas {
    chain: MipChain<Rgba16>,
    bvh: Bvh,
    normals: Vec<DVec3>,
    atlas: Option<(Atlas, LayoutOptions, TexelFormat)>,
    history: History,
    stroke: Option<StrokeState>,
    /// An optimisation under way ([`Canvas::begin_optimise`]).
    optimising: Option<Box<optimise::Optimisation>>,
    /// The layer stack, once layers are on ([`Canvas::enable_layers`]): then the mesh colors
    /// are its composite and strokes paint on the active layer.
    layers: Option<Box<Layers>>,
    /// Options (base color, adaptive resolution, symmetry).
    pub settings: CanvasSettings,
}

impl Canvas {
    /// A canvas over `colors`; builds the mip chain and the picking hierarchy.
    pub fn new(colors: MeshColors<Rgba16>) -> Result<Self, PaintError> {
        let mesh = colors.mesh().clone();
        let bvh = Bvh::new(&mesh);
        let normals = mesh.vertex_normals();
        let settings = CanvasSettings::default();
        Ok(Self {
            chain: MipChain::new(colors)?,
            bvh,
            normals,
            atlas: None,
            history: History::default(),
            stroke: None,
            optimising: None,
            layers: None,
            settings,
        })
    }

    /// Builds the atlas, which every later edit keeps up to date, with its texels kept on the
    /// CPU ([`TexelStore::Kept`]).
    pub fn enable_atlas(&mut self, options: LayoutOptions, format: TexelFormat) -> Result<&Atlas, PaintError> {
        self.enable_atlas_with(options, format, TexelStore::Kept)
    }

    /// Builds the atlas with its texels kept as `store` says: a renderer that holds them on
    /// the GPU wants [`TexelStore::Streamed`] (each edit then carries the texels it rewrote).
    pub fn enable_atlas_with(
        &mut self,
        options: LayoutOptions,
        format: TexelFormat,
        store: TexelStore,
    ) -> Result<&Atlas, PaintError> {
        let atlas = match store {
            TexelStore::Kept => Atlas::build(&self.chain, options, format)?,
            TexelStore::Streamed => Atlas::build_streamed(&self.chain, options, format)?,
        };
        self.atlas = Some((atlas, options, format));
        Ok(&self.atlas.as_ref().expect("just set").0)
    }

    /// The atlas, if enabled.
    pub fn atlas(&self) -> Option<&Atlas> {
        self.atlas.as_ref().map(|a| &a.0)
    }

    /// The mesh colors (level 0).
    pub fn colors(&self) -> &MeshColors<Rgba16> {
        self.chain.base()
    }

    /// The mip chain.
    pub fn chain(&self) -> &MipChain<Rgba16> {
        &self.chain
    }

    /// The mesh.
    pub fn mesh(&self) -> &std::sync::Arc<Mesh> {
        self.chain.base().mesh()
    }

    /// What the canvas holds in memory, by part.
    pub fn memory(&self) -> CanvasMemory {
        CanvasMemory {
            samples: self.chain.base().heap_bytes(),
            mip_chain: self.chain.coarse_heap_bytes(),
            atlas: self.atlas.as_ref().map_or(0, |(a, _, _)| a.allocated_bytes()),
            history: self.history.bytes(),
            layers: self
                .layers
                .as_deref()
                .map_or(0, |l| l.stack.heap_bytes() + l.planes.as_ref().map_or(0, MaterialPlanes::heap_bytes)),
        }
    }

    /// The history.
    pub fn history(&self) -> &History {
        &self.history
    }

    /// Replaces the history (to set another memory cap).
    pub fn set_history(&mut self, history: History) {
        self.history = history;
    }

    /// The closest hit of a ray.
    pub fn pick(&self, ray: &Ray) -> Option<Hit> {
        self.bvh.intersect(self.mesh(), ray)
    }

    /// The smooth surface normal at a hit.
    pub fn surface_normal(&self, face: u32, bary: Barycentric) -> DVec3 {
        let w = bary.weights();
        let f = self.mesh().faces()[face as usize];
        let n = self.normals[f[0] as usize] * w[0]
            + self.normals[f[1] as usize] * w[1]
            + self.normals[f[2] as usize] * w[2];
        n.try_normalize().unwrap_or(DVec3::Z)
    }

    /// The color shown at a picked point: atlas bilinear in the atlas's frame when the atlas
    /// is enabled, else linear.
    pub fn eyedropper(&self, face: u32, bary: Barycentric) -> Result<LinearRgba, PaintError> {
        let filter = self
            .atlas
            .as_ref()
            .map_or(Filter::Linear, |(a, _, _)| Filter::AtlasBilinear(a.layout().face(face as usize).frame));
        Ok(self.chain.base().eval(face as usize, bary, filter)?)
    }

    /// The faces with a point within `radius` of `center`, sorted.
    pub fn faces_within(&self, center: DVec3, radius: f64) -> Vec<u32> {
        self.faces_near(center, radius)
    }

    fn faces_near(&self, center: DVec3, radius: f64) -> Vec<u32> {
        let mut faces = Vec::new();
        self.bvh.faces_near(self.mesh(), center, radius, |f| faces.push(f));
        faces.sort_unstable();
        faces
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn merged_edits_count_each_resolution_change_once() {
        let report = |faces, before, after| ResolutionReport {
            faces_changed: faces,
            edges_changed: 1,
            samples_before: before,
            samples_after: after,
        };
        let mut edit = Edit::default();
        edit.merge(Edit { resolution: Some(report(3, 10, 20)), ..Edit::default() });
        assert_eq!(edit.resolution, Some(report(3, 10, 20)));
        edit.merge(Edit { resolution: Some(report(4, 20, 30)), ..Edit::default() });
        let total = edit.resolution.expect("merged");
        assert_eq!((total.faces_changed, total.edges_changed), (7, 2));
        assert_eq!((total.samples_before, total.samples_after), (10, 30));
        edit.merge(Edit::default());
        assert_eq!(edit.resolution, Some(total));
    }
}
