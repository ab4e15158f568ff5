//! The layer stack in the project file (`MESHCOLOR_document` version 2): the stack's shape and
//! settings as JSON, every sparse store's bytes ([`SparseSamples::to_bytes`]) in one buffer
//! view with its FNV-1a checksum. Read back, the stack is the one written, bit for bit.
//!
//! ```text
//! "layers": {
//!   "base": { "baseColor": [r, g, b, a], "roughness", "metallic", "emissive": [r, g, b], "height" },
//!   "nextId": 7, "active": 3,
//!   "samples": <buffer view>, "samplesFnv1a": "…",
//!   "stack": [ {                       // bottom to top
//!     "id", "name", "visible", "opacity", "blend": "multiply", "channels": <bits, base color = 1>,
//!     "channelOpacity": [5 numbers],
//!     "kind": "paint" | "fill" | "group",
//!     "stores": { "baseColor": [offset, length], … }    // paint: byte ranges in `samples`
//!     "material": { … }                                  // fill
//!     "layers": [ … ]                                    // group
//!     "mask": { "inverted", "enabled", "store": [offset, length] }   // optional
//!   } ]
//! }
//! ```

use meshcolors::Mesh;
use meshcolors::layers::{
    Channel, ChannelSet, Layer, LayerBlend, LayerContent, LayerId, LayerStack, Mask, Material, PaintChannels,
    SparseSamples,
};
use meshcolors::{ColorStorage, Rgba16};
use serde_json::{Value, json};

use crate::error::IoError;
use crate::glb::{GltfBuilder, Target};
use crate::project::fnv1a64;

fn malformed(detail: impl Into<String>) -> IoError {
    IoError::Malformed { format: "project", detail: detail.into() }
}

/// The key of a channel in `stores`.
fn channel_key(channel: Channel) -> &'static str {
    match channel {
        Channel::BaseColor => "baseColor",
        Channel::Roughness => "roughness",
        Channel::Metallic => "metallic",
        Channel::Emissive => "emissive",
        Channel::Height => "height",
    }
}

fn material_json(m: &Material) -> Value {
    json!({
        "baseColor": m.base_color.0,
        "roughness": m.roughness,
        "metallic": m.metallic,
        "emissive": m.emissive,
        "height": m.height,
    })
}

fn read_material(v: &Value) -> Result<Material, IoError> {
    let num = |x: &Value| x.as_f64().ok_or_else(|| malformed("a material value is not a number"));
    let arr = |x: &Value, n: usize| -> Result<Vec<f64>, IoError> {
        let a =
            x.as_array().filter(|a| a.len() == n).ok_or_else(|| malformed("a material color has the wrong length"))?;
        a.iter().map(num).collect()
    };
    let b = arr(&v["baseColor"], 4)?;
    let e = arr(&v["emissive"], 3)?;
    let m = Material {
        base_color: meshcolors::LinearRgba::new(b[0], b[1], b[2], b[3]),
        roughness: num(&v["roughness"])?,
        metallic: num(&v["metallic"])?,
        emissive: [e[0], e[1], e[2]],
        height: num(&v["height"])?,
    };
    if m.is_valid() { Ok(m) } else { Err(malformed("a material value is outside [0, 1]")) }
}

/// The tag of a layer's store: its channel's index, or [`MASK_TAG`] for its mask.
pub const MASK_TAG: u8 = 5;

/// How a layer's store is written: as a reference into a buffer, or by its clear value.
type StoreOut<'a> = dyn FnMut(LayerId, u8, &SparseSamples) -> Value + 'a;
/// How a layer's store is read from what [`StoreOut`] wrote.
type StoreIn<'a> = dyn FnMut(LayerId, u8, &Value) -> Result<SparseSamples, IoError> + 'a;

/// The stack as JSON (see the module docs), each store as `store` writes it.
fn stack_json(stack: &LayerStack, active: LayerId, store: &mut StoreOut<'_>) -> Value {
    fn layer_json(l: &Layer, store: &mut StoreOut<'_>) -> Value {
        let mut v = json!({
            "id": l.id().0,
            "name": l.name,
            "visible": l.visible,
            "opacity": l.opacity(),
            "blend": l.blend.name(),
            "channels": Channel::ALL.iter().filter(|&&c| l.channels.contains(c)).map(|&c| 1u32 << c.index()).sum::<u32>(),
            "channelOpacity": l.channel_opacities(),
        });
        match &l.content {
            LayerContent::Paint(p) => {
                v["kind"] = json!("paint");
                let mut stores = serde_json::Map::new();
                for c in Channel::ALL {
                    if let Some(s) = p.get(c) {
                        #[expect(clippy::cast_possible_truncation, reason = "a channel index below 5")]
                        stores.insert(channel_key(c).to_owned(), store(l.id(), c.index() as u8, s));
                    }
                }
                v["stores"] = Value::Object(stores);
            }
            LayerContent::Fill(m) => {
                v["kind"] = json!("fill");
                v["material"] = material_json(m);
            }
            LayerContent::Group(children) => {
                v["kind"] = json!("group");
                v["layers"] = Value::Array(children.iter().map(|c| layer_json(c, store)).collect());
            }
        }
        if let Some(m) = &l.mask {
            v["mask"] =
                json!({ "inverted": m.inverted, "enabled": m.enabled, "store": store(l.id(), MASK_TAG, &m.samples) });
        }
        v
    }
    json!({
        "base": material_json(stack.base()),
        "nextId": stack.next_layer_id(),
        "active": active.0,
        "stack": stack.layers().iter().map(|l| layer_json(l, store)).collect::<Vec<_>>(),
    })
}

/// The stack from [`stack_json`]'s JSON, each store as `store` reads it.
fn stack_from_json(v: &Value, store: &mut StoreIn<'_>) -> Result<(LayerStack, LayerId), IoError> {
    fn read_list(list: &Value, store: &mut StoreIn<'_>, depth: usize) -> Result<Vec<Layer>, IoError> {
        if depth > 64 {
            return Err(malformed("layer groups nest deeper than 64"));
        }
        let list = list.as_array().ok_or_else(|| malformed("a layer list is not an array"))?;
        list.iter().map(|l| read_layer(l, store, depth)).collect()
    }
    fn read_layer(l: &Value, store: &mut StoreIn<'_>, depth: usize) -> Result<Layer, IoError> {
        let id = LayerId(
            l["id"].as_u64().and_then(|x| u32::try_from(x).ok()).ok_or_else(|| malformed("a layer has no id"))?,
        );
        let name = l["name"].as_str().unwrap_or("layer").to_owned();
        let content = match l["kind"].as_str() {
            Some("paint") => {
                let mut paint = PaintChannels::default();
                let stores = l["stores"].as_object().ok_or_else(|| malformed("a paint layer has no stores"))?;
                for c in Channel::ALL {
                    if let Some(r) = stores.get(channel_key(c)) {
                        #[expect(clippy::cast_possible_truncation, reason = "a channel index below 5")]
                        let s = store(id, c.index() as u8, r)?;
                        *paint.get_mut(c) = s;
                    }
                }
                LayerContent::Paint(paint)
            }
            Some("fill") => LayerContent::Fill(read_material(&l["material"])?),
            Some("group") => LayerContent::Group(read_list(&l["layers"], store, depth + 1)?),
            other => return Err(malformed(format!("a layer of kind {other:?}"))),
        };
        let mut layer = Layer::from_parts(id, name, content);
        layer.visible = l["visible"].as_bool().unwrap_or(true);
        let bad = |e: meshcolors::LayerError| malformed(e.to_string());
        layer.set_opacity(l["opacity"].as_f64().unwrap_or(f64::NAN)).map_err(bad)?;
        let blend = l["blend"].as_str().unwrap_or("");
        layer.blend =
            LayerBlend::from_name(blend).ok_or_else(|| malformed(format!("an unknown blend mode {blend:?}")))?;
        let bits = l["channels"].as_u64().ok_or_else(|| malformed("a layer has no channels"))?;
        layer.channels =
            Channel::ALL.iter().fold(ChannelSet::NONE, |set, &c| set.with(c, bits & (1 << c.index()) != 0));
        let opacities = l["channelOpacity"]
            .as_array()
            .filter(|a| a.len() == Channel::COUNT)
            .ok_or_else(|| malformed("a layer's channel opacities are missing"))?;
        for (c, o) in Channel::ALL.iter().zip(opacities) {
            layer.set_channel_opacity(*c, o.as_f64().unwrap_or(f64::NAN)).map_err(bad)?;
        }
        if !l["mask"].is_null() {
            let m = &l["mask"];
            layer.mask = Some(Mask {
                samples: store(id, MASK_TAG, &m["store"])?,
                inverted: m["inverted"].as_bool().unwrap_or(false),
                enabled: m["enabled"].as_bool().unwrap_or(true),
            });
        }
        Ok(layer)
    }
    let layers = read_list(&v["stack"], store, 0)?;
    let next_id = v["nextId"]
        .as_u64()
        .and_then(|x| u32::try_from(x).ok())
        .ok_or_else(|| malformed("the layers have no nextId"))?;
    let stack = LayerStack::from_parts(read_material(&v["base"])?, layers, next_id)
        .map_err(|e| malformed(format!("the layer ids: {e}")))?;
    let active = v["active"]
        .as_u64()
        .and_then(|x| u32::try_from(x).ok())
        .ok_or_else(|| malformed("the layers have no active layer"))?;
    Ok((stack, LayerId(active)))
}

/// The `layers` object without its `samples` view, and the stores' bytes it refers to.
pub fn layers_with_bytes(stack: &LayerStack, active: LayerId) -> (Value, Vec<u8>) {
    let mut bytes = Vec::new();
    let mut v = stack_json(stack, active, &mut |_, _, s| {
        let b = s.to_bytes();
        let r = json!([bytes.len(), b.len()]);
        bytes.extend_from_slice(&b);
        r
    });
    v["samplesFnv1a"] = json!(format!("{:016x}", fnv1a64(&bytes)));
    (v, bytes)
}

/// Writes `stack` (strokes painting on `active`) into `builder`; returns the `layers` object.
pub fn write_layers(stack: &LayerStack, active: LayerId, builder: &mut GltfBuilder) -> Value {
    let (mut v, bytes) = layers_with_bytes(stack, active);
    v["samples"] = json!(builder.view(&bytes, Target::None));
    v
}

/// Reads the `layers` object written by [`write_layers`], its samples being `samples`.
pub fn read_layers(v: &Value, samples: &[u8], mesh: &Mesh) -> Result<(LayerStack, LayerId), IoError> {
    let hash = format!("{:016x}", fnv1a64(samples));
    if v["samplesFnv1a"].as_str() != Some(hash.as_str()) {
        return Err(malformed(format!(
            "the layers' checksum is {hash}, the file says {} (the file is damaged)",
            v["samplesFnv1a"]
        )));
    }
    stack_from_json(v, &mut |_, _, r| {
        let a = r
            .as_array()
            .filter(|a| a.len() == 2)
            .ok_or_else(|| malformed("a layer store reference is not [offset, length]"))?;
        let at = |i: usize| {
            a[i].as_u64()
                .and_then(|x| usize::try_from(x).ok())
                .ok_or_else(|| malformed("a layer store offset is not a number"))
        };
        let (offset, len) = (at(0)?, at(1)?);
        let bytes = offset
            .checked_add(len)
            .and_then(|end| samples.get(offset..end))
            .ok_or_else(|| malformed("a layer store lies outside its buffer"))?;
        SparseSamples::from_bytes(bytes, mesh).map_err(malformed)
    })
}

/// The stack's shape for the recovery journal: everything but the stores' samples (each
/// store by its clear value).
pub fn shape_json(stack: &LayerStack, active: LayerId) -> Value {
    stack_json(stack, active, &mut |_, _, s| json!(Rgba16::from_linear(s.clear_value()).0))
}

/// The stack a journal's shape describes, keeping the stores of `previous` that it still has
/// (same layer, same store); the others start empty.
pub fn apply_shape(v: &Value, mut previous: Option<&mut LayerStack>) -> Result<(LayerStack, LayerId), IoError> {
    stack_from_json(v, &mut |id, tag, clear| {
        let kept = previous.as_deref_mut().and_then(|p| take_store(p, id, tag));
        if let Some(s) = kept {
            return Ok(s);
        }
        let c = clear.as_array().filter(|a| a.len() == 4).ok_or_else(|| malformed("a layer store's clear value"))?;
        let q: Vec<u16> = c.iter().map(|x| x.as_u64().and_then(|x| u16::try_from(x).ok()).unwrap_or(0)).collect();
        Ok(SparseSamples::new(Rgba16([q[0], q[1], q[2], q[3]]).to_linear()))
    })
}

/// Takes store `tag` of layer `id` out of `stack`, if it has one.
fn take_store(stack: &mut LayerStack, id: LayerId, tag: u8) -> Option<SparseSamples> {
    store_mut(stack, id, tag).map(|s| std::mem::replace(s, SparseSamples::transparent()))
}

/// The store `tag` of layer `id` in `stack`.
pub fn store_mut(stack: &mut LayerStack, id: LayerId, tag: u8) -> Option<&mut SparseSamples> {
    let layer = stack.layer_mut(id).ok()?;
    if tag == MASK_TAG {
        return layer.mask.as_mut().map(|m| &mut m.samples);
    }
    let channel = *Channel::ALL.get(tag as usize)?;
    let paint = layer.paint_mut()?;
    paint.get(channel)?;
    Some(paint.get_mut(channel))
}

/// Every store of `stack`: layer, tag, store.
pub fn stores(stack: &LayerStack) -> Vec<(LayerId, u8, &SparseSamples)> {
    let mut out = Vec::new();
    for l in stack.all_layers() {
        if let Some(p) = l.paint() {
            for c in Channel::ALL {
                if let Some(s) = p.get(c) {
                    #[expect(clippy::cast_possible_truncation, reason = "a channel index below 5")]
                    out.push((l.id(), c.index() as u8, s));
                }
            }
        }
        if let Some(m) = &l.mask {
            out.push((l.id(), MASK_TAG, &m.samples));
        }
    }
    out
}
