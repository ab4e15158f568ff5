//! The material planes: the composite of the channels other than base color, as mesh colors
//! with the document's resolutions, so that the atlas that shows the base color lays them
//! out with the same blocks and the same 4D coordinates (`core/docs/layers.md`, "Material
//! planes").
//!
//! * [`Plane::Material`]: red roughness, green metallic, blue height; alpha the weight of the
//!   mask the mask view shows ([`MaterialPlanes::shown_mask`]), 1 when none is shown;
//! * [`Plane::Emissive`]: the emitted color (linear), alpha 1.
//!
//! Each plane is a [`MipChain`] with the document chain's minimum number of levels, so that
//! both chains have the same levels and a stamp's dirty faces are the same in all of them.

use crate::color::{LinearRgba, Rgba16};
use crate::error::ColorsError;
use crate::mesh_colors::{MeshColors, SampleKey};
use crate::mip::MipChain;

use super::channel::Channel;
use super::layer::{LayerId, Mask};
use super::sparse::element_keys;
use super::stack::LayerStack;

/// The world displacement one unit of height stands for, as a fraction of the scene's radius
/// (half its bounding box's diagonal): what the viewport bumps by and what an exported normal
/// texture is baked with.
pub const BUMP_DEPTH_OF_RADIUS: f64 = 0.02;

/// The world displacement per unit of height on `mesh`: [`BUMP_DEPTH_OF_RADIUS`] of half its
/// bounding box's diagonal.
pub fn bump_depth(mesh: &crate::mesh::Mesh) -> f64 {
    let (lo, hi) = mesh.bounding_box();
    BUMP_DEPTH_OF_RADIUS * (hi - lo).length() * 0.5
}

/// One material plane.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Plane {
    /// Roughness (red), metallic (green), height (blue), alpha the shown mask's weight (1
    /// without one).
    Material,
    /// Emissive color, alpha 1.
    Emissive,
}

impl Plane {
    /// Both planes, in the order the renderer stacks them after the base color.
    pub const ALL: [Self; 2] = [Self::Material, Self::Emissive];

    /// The plane's texel at a stored sample of `document`, from the stack's composite; the
    /// material plane's alpha is `shown`'s weight there ([`Mask::value`]: 1 where disabled),
    /// 1 without a mask.
    pub fn value(
        self,
        stack: &LayerStack,
        document: &MeshColors<Rgba16>,
        key: SampleKey,
        shown: Option<&Mask>,
    ) -> LinearRgba {
        let v = |channel| stack.value_at(document, channel, key).0;
        match self {
            Self::Material => {
                let mask = shown.map_or(1.0, |m| m.value(document, key));
                LinearRgba::new(v(Channel::Roughness)[0], v(Channel::Metallic)[0], v(Channel::Height)[0], mask)
            }
            Self::Emissive => {
                let [r, g, b, _] = v(Channel::Emissive);
                LinearRgba::new(r, g, b, 1.0)
            }
        }
    }

    /// The same texel of a constant material (the base of an empty stack).
    pub fn constant(self, material: &super::Material) -> LinearRgba {
        match self {
            Self::Material => LinearRgba::new(material.roughness, material.metallic, material.height, 1.0),
            Self::Emissive => {
                let [r, g, b] = material.emissive;
                LinearRgba::new(r, g, b, 1.0)
            }
        }
    }
}

/// The material planes of a layer stack over a document chain.
#[derive(Debug, Clone)]
pub struct MaterialPlanes {
    chains: [MipChain<Rgba16>; 2],
    /// The layer whose mask the material plane's alpha holds.
    shown_mask: Option<LayerId>,
}

/// The mask of layer `id` in `stack`, if both exist.
fn mask_of(stack: &LayerStack, id: Option<LayerId>) -> Option<&Mask> {
    id.and_then(|id| stack.layer(id).ok()).and_then(|l| l.mask.as_ref())
}

/// Composites every face of `plane` from `stack` over `document`'s lattice.
fn build_plane(
    plane: Plane,
    stack: &LayerStack,
    document: &MipChain<Rgba16>,
    shown: Option<&Mask>,
) -> Result<MipChain<Rgba16>, ColorsError> {
    let base = document.base();
    let mut colors = MeshColors::<Rgba16>::with_resolutions(
        base.mesh().clone(),
        base.face_resolutions().to_vec(),
        plane.constant(stack.base()),
    )?;
    let mut keys = Vec::new();
    base.for_each_key(|k| keys.push(k));
    for key in keys {
        colors.set(key, plane.value(stack, base, key, shown))?;
    }
    MipChain::with_min_levels(colors, document.min_levels())
}

impl MaterialPlanes {
    /// Composites every face of both planes from `stack` over `document`'s lattice, no mask
    /// shown.
    pub fn build(stack: &LayerStack, document: &MipChain<Rgba16>) -> Result<Self, ColorsError> {
        Self::build_showing(stack, document, None)
    }

    /// [`MaterialPlanes::build`] with the mask of layer `shown_mask` in the material plane's
    /// alpha (1 where that layer or its mask does not exist).
    pub fn build_showing(
        stack: &LayerStack,
        document: &MipChain<Rgba16>,
        shown_mask: Option<LayerId>,
    ) -> Result<Self, ColorsError> {
        let shown = mask_of(stack, shown_mask);
        Ok(Self {
            chains: [
                build_plane(Plane::Material, stack, document, shown)?,
                build_plane(Plane::Emissive, stack, document, shown)?,
            ],
            shown_mask,
        })
    }

    /// The layer whose mask the material plane's alpha holds (the mask view's).
    pub fn shown_mask(&self) -> Option<LayerId> {
        self.shown_mask
    }

    /// Puts the mask of layer `shown_mask` (or none) in the material plane's alpha: the
    /// material plane is composited again, the emissive plane is kept.
    pub fn show_mask(
        &mut self,
        stack: &LayerStack,
        document: &MipChain<Rgba16>,
        shown_mask: Option<LayerId>,
    ) -> Result<(), ColorsError> {
        self.chains[0] = build_plane(Plane::Material, stack, document, mask_of(stack, shown_mask))?;
        self.shown_mask = shown_mask;
        Ok(())
    }

    /// The chain of one plane.
    pub fn chain(&self, plane: Plane) -> &MipChain<Rgba16> {
        &self.chains[plane as usize]
    }

    /// Brings both planes up to date on `faces` (every face that sees a changed sample or a
    /// changed resolution, as for [`MipChain::update`]): follows the document's resolutions
    /// there, composites their samples and updates the coarser levels. Returns, per level,
    /// the faces whose texels changed (those of the document chain for the same `faces`).
    pub fn refresh(
        &mut self,
        stack: &LayerStack,
        document: &MeshColors<Rgba16>,
        faces: &[u32],
    ) -> Result<Vec<Vec<u32>>, ColorsError> {
        let targets: Vec<(usize, crate::resolution::Resolution)> =
            faces.iter().map(|&f| (f as usize, document.face_resolution(f as usize))).collect();
        let keys = element_keys(document, faces)?;
        let shown = mask_of(stack, self.shown_mask);
        let mut per_level = Vec::new();
        for (plane, chain) in Plane::ALL.into_iter().zip(&mut self.chains) {
            let base = chain.base_mut();
            base.set_resolutions(&targets)?;
            for &key in &keys {
                base.set(key, plane.value(stack, document, key, shown))?;
            }
            per_level = chain.update(faces)?;
        }
        Ok(per_level)
    }

    /// Heap bytes of both planes' chains (all levels).
    pub fn heap_bytes(&self) -> u64 {
        self.chains.iter().map(|c| c.base().heap_bytes() + c.coarse_heap_bytes()).sum()
    }
}
