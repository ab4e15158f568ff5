//! Procedural materials painted over a whole paint layer: every channel from a function of
//! the position, or from one value per mesh vertex, linear over each face. Used by the
//! built-in documents, the command line's `--paint-material` and the benchmarks.

use glam::DVec3;

use crate::color::{ColorStorage, LinearRgba};
use crate::error::LayerError;
use crate::lattice::lattice_points;
use crate::mesh_colors::{LatticeRef, MeshColors};
use crate::rng::SplitMix64;

use super::channel::{Channel, ChannelSet};
use super::layer::LayerId;
use super::stack::LayerStack;

/// One value of every channel, indexed by [`Channel::index`].
pub type ChannelValues = [LinearRgba; Channel::COUNT];

/// Turns on every channel of paint layer `id` and sets each of `document`'s samples in it
/// to `value(channel, position)` (world units), rounded to the document's storage as a
/// painted sample is. A layer that is not a paint layer, or a value that is not finite, is
/// an error, and then the layer is unchanged.
pub fn paint_layer_from_field<S: ColorStorage>(
    stack: &mut LayerStack,
    id: LayerId,
    document: &MeshColors<S>,
    mut value: impl FnMut(Channel, DVec3) -> LinearRgba,
) -> Result<(), LayerError> {
    paint_layer(stack, id)?;
    let mut keys = Vec::new();
    document.for_each_key(|k| keys.push(k));
    let mut fields = Vec::with_capacity(Channel::COUNT);
    for channel in Channel::ALL {
        let mut values = document.clone();
        values.fill_with(|p| value(channel, p))?;
        fields.push(values);
    }
    let layer = stack.layer_mut(id)?;
    layer.channels = ChannelSet::ALL;
    let paint = layer.paint_mut().ok_or(LayerError::NotAPaintLayer { id: id.0 })?;
    for (channel, values) in Channel::ALL.into_iter().zip(&fields) {
        let store = paint.get_mut(channel);
        for &key in &keys {
            store.set(document, key, values.get(key)?)?;
        }
    }
    Ok(())
}

/// Turns on every channel of paint layer `id` and sets each of `document`'s samples in it
/// to the barycentric mix of its face's three `vertex_values` (a sample on an edge or a
/// vertex gets the same value from every face around it). Fewer or more values than the
/// mesh has vertices, a layer that is not a paint layer, or a value that is not finite, is
/// an error, and then the layer is unchanged.
pub fn paint_layer_from_vertices<S: ColorStorage>(
    stack: &mut LayerStack,
    id: LayerId,
    document: &MeshColors<S>,
    vertex_values: &[ChannelValues],
) -> Result<(), LayerError> {
    paint_layer(stack, id)?;
    let mesh = document.mesh();
    if vertex_values.len() != mesh.vertex_count() {
        return Err(LayerError::VertexValues { given: vertex_values.len(), vertices: mesh.vertex_count() });
    }
    if vertex_values.iter().flatten().any(|v| !v.is_finite()) {
        return Err(LayerError::InvalidMaterial);
    }
    let layer = stack.layer_mut(id)?;
    layer.channels = ChannelSet::ALL;
    let paint = layer.paint_mut().ok_or(LayerError::NotAPaintLayer { id: id.0 })?;
    for (f, corners) in mesh.faces().iter().enumerate() {
        let r = document.face_resolution(f).segments();
        let rf = f64::from(r);
        for (a, b) in lattice_points(r) {
            let LatticeRef::Stored(key) = document.lattice_ref(f, a, b)? else { continue };
            let w = [1.0 - f64::from(a + b) / rf, f64::from(a) / rf, f64::from(b) / rf];
            for channel in Channel::ALL {
                let v = (0..3)
                    .fold(LinearRgba::ZERO, |s, c| s + vertex_values[corners[c] as usize][channel.index()] * w[c]);
                paint.get_mut(channel).set(document, key, v)?;
            }
        }
    }
    Ok(())
}

/// An independent random material per vertex, the highest contrast a mesh can carry: a
/// random base color, roughness in [0, 1], metal or not (half each), an emission in
/// [0, 0.5] per component and a height in [0, 1]; opaque. The same `seed` gives the same
/// values.
pub fn random_vertex_values(vertex_count: usize, seed: u64) -> Vec<ChannelValues> {
    let mut rng = SplitMix64(seed);
    let gray = |v: f64| LinearRgba::new(v, v, v, 1.0);
    (0..vertex_count)
        .map(|_| {
            let mut u = || rng.unit();
            let mut values = [LinearRgba::ZERO; Channel::COUNT];
            values[Channel::BaseColor.index()] = LinearRgba::new(u(), u(), u(), 1.0);
            values[Channel::Roughness.index()] = gray(u());
            values[Channel::Metallic.index()] = gray(if u() < 0.5 { 0.0 } else { 1.0 });
            values[Channel::Emissive.index()] = LinearRgba::new(u() * 0.5, u() * 0.5, u() * 0.5, 1.0);
            values[Channel::Height.index()] = gray(u());
            values
        })
        .collect()
}

/// `Ok` when layer `id` is a paint layer.
fn paint_layer(stack: &LayerStack, id: LayerId) -> Result<(), LayerError> {
    match stack.layer(id)?.paint() {
        Some(_) => Ok(()),
        None => Err(LayerError::NotAPaintLayer { id: id.0 }),
    }
}
