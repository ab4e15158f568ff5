//! The glTF PBR export of a layered document: the material channels come out as
//! `metallicRoughnessTexture` (G roughness, B metallic), `emissiveTexture` (sRGB) and a
//! `normalTexture` with a `TANGENT` per face corner, in the base color's layout; each texel at
//! a face corner holds the channel's value at that vertex, computed here from the position
//! (not from the exporter); constant channels become factors; bad combinations are refused.

use std::sync::Arc;

use meshcolors::layers::{Channel, ChannelSet, LayerStack, MaterialPlanes, bump_depth};
use meshcolors::{DVec3, LinearRgba, MeshColors, MipChain, Resolution, Rgba16, procedural, srgb_to_linear};
use meshcolors_io::{ExportLayout, ExportOptions, MaterialSource, export_gltf_of_chain_with, read_glb};
use serde_json::Value;

/// The painted material at a position (scalars as gray).
fn material_at(channel: Channel, p: DVec3) -> LinearRgba {
    let gray = |x: f64| LinearRgba::new(x, x, x, 1.0);
    match channel {
        Channel::BaseColor => LinearRgba::new(0.5 + 0.4 * p.x, 0.5 + 0.4 * p.y, 0.5, 1.0),
        Channel::Roughness => gray(0.5 + 0.45 * (3.0 * p.x).sin()),
        Channel::Metallic => gray(if p.y > 0.2 { 1.0 } else { 0.0 }),
        Channel::Emissive => LinearRgba::new(0.5 + 0.5 * p.z, 0.2, 0.3 * (1.0 + p.x), 1.0),
        Channel::Height => gray(0.5 + 0.3 * (4.0 * p.y).sin()),
    }
}

/// An icosphere whose paint layer holds every channel of [`material_at`], or (`painted`
/// false) an empty stack.
fn layered(painted: bool) -> (MipChain<Rgba16>, MaterialPlanes) {
    let (chain, stack) = layered_stack(if painted { ChannelSet::ALL } else { ChannelSet::NONE });
    let planes = MaterialPlanes::build(&stack, &chain).unwrap();
    (chain, planes)
}

/// The document chain and stack of an icosphere whose paint layer holds `channels` of
/// [`material_at`] (none: an empty stack).
fn layered_stack(channels: ChannelSet) -> (MipChain<Rgba16>, LayerStack) {
    let mesh = Arc::new(procedural::icosphere(3));
    let mut colors = MeshColors::<Rgba16>::new(mesh, Resolution::from_log2(2).unwrap(), LinearRgba::ZERO).unwrap();
    let mut stack = LayerStack::new(meshcolors::layers::Material::default()).unwrap();
    if channels != ChannelSet::NONE {
        let id = stack.add_paint("all", None).unwrap();
        let layer = stack.layer_mut(id).unwrap();
        layer.channels = channels;
        let paint = layer.paint_mut().unwrap();
        let mut keys = Vec::new();
        colors.for_each_key(|k| keys.push(k));
        let mut values = colors.clone();
        for channel in Channel::ALL.into_iter().filter(|&c| channels.contains(c)) {
            values.fill_with(|p| material_at(channel, p)).unwrap();
            for &k in &keys {
                paint.get_mut(channel).set(&colors, k, values.get(k).unwrap()).unwrap();
            }
        }
    }
    stack.composite_all(Channel::BaseColor, &mut colors).unwrap();
    (MipChain::new(colors).unwrap(), stack)
}

fn export(chain: &MipChain<Rgba16>, planes: &MaterialPlanes, options: &ExportOptions) -> Vec<u8> {
    let source = MaterialSource { planes, bump_depth: bump_depth(chain.base().mesh()) };
    let export =
        export_gltf_of_chain_with(chain, Some(&source), "m", options, &mut meshcolors_io::Progress::none()).unwrap();
    export.files[0].bytes.clone()
}

/// An accessor's floats, `n` per element.
fn floats(json: &Value, bin: &[u8], accessor: u64, n: usize) -> Vec<Vec<f32>> {
    let a = &json["accessors"][accessor as usize];
    let view = &json["bufferViews"][a["bufferView"].as_u64().unwrap() as usize];
    let start = (view["byteOffset"].as_u64().unwrap_or(0) + a["byteOffset"].as_u64().unwrap_or(0)) as usize;
    (0..a["count"].as_u64().unwrap() as usize)
        .map(|i| {
            (0..n)
                .map(|k| {
                    let at = start + (i * n + k) * 4;
                    f32::from_le_bytes(bin[at..at + 4].try_into().unwrap())
                })
                .collect()
        })
        .collect()
}

/// The RGBA8 image of texture `texture`.
fn image(json: &Value, bin: &[u8], texture: &Value) -> image::RgbaImage {
    let source = json["textures"][texture["index"].as_u64().unwrap() as usize]["source"].as_u64().unwrap();
    let view = &json["bufferViews"][json["images"][source as usize]["bufferView"].as_u64().unwrap() as usize];
    let start = view["byteOffset"].as_u64().unwrap_or(0) as usize;
    let len = view["byteLength"].as_u64().unwrap() as usize;
    image::load_from_memory(&bin[start..start + len]).unwrap().to_rgba8()
}

#[test]
fn every_channel_is_at_its_corner_texels_in_the_base_colors_layout() {
    let (chain, planes) = layered(true);
    let bytes = export(&chain, &planes, &ExportOptions::default());
    let glb = read_glb(&bytes).unwrap();
    let (json, bin) = (&glb.json, glb.bin);
    let material = &json["materials"][0];
    let pbr = &material["pbrMetallicRoughness"];
    assert_eq!((pbr["roughnessFactor"].as_f64(), pbr["metallicFactor"].as_f64()), (Some(1.0), Some(1.0)));
    assert_eq!(material["emissiveFactor"], serde_json::json!([1.0, 1.0, 1.0]));
    let base = image(json, bin, &pbr["baseColorTexture"]);
    let mr = image(json, bin, &pbr["metallicRoughnessTexture"]);
    let emissive = image(json, bin, &material["emissiveTexture"]);
    let normal = image(json, bin, &material["normalTexture"]);
    for other in [&mr, &emissive, &normal] {
        assert_eq!(other.dimensions(), base.dimensions(), "one layout for every texture");
    }
    // Half an 8-bit step (sRGB: times the decode's steepest slope, 2.4 / 1.055 < 2.3), plus
    // the 16-bit store's half step.
    let data_bound = 0.5 / 255.0 + 0.5 / 65535.0;
    let color_bound = 0.5 / 255.0 * 2.3 + 0.5 / 65535.0;
    let (mut worst_data, mut worst_color, mut corners) = (0.0f64, 0.0f64, 0usize);
    let [w, h] = [base.width(), base.height()];
    for prim in json["meshes"][0]["primitives"].as_array().unwrap() {
        let at = |name: &str| prim["attributes"][name].as_u64().unwrap();
        let positions = floats(json, bin, at("POSITION"), 3);
        let normals = floats(json, bin, at("NORMAL"), 3);
        let uvs = floats(json, bin, at("TEXCOORD_0"), 2);
        let tangents = floats(json, bin, at("TANGENT"), 4);
        let indices = json["accessors"][prim["indices"].as_u64().unwrap() as usize]["count"].as_u64().unwrap();
        assert_eq!(positions.len() as u64, indices, "a vertex per face corner");
        for i in 0..positions.len() {
            let p = DVec3::new(positions[i][0].into(), positions[i][1].into(), positions[i][2].into());
            let (n, t) = (&normals[i], &tangents[i]);
            let t3 = DVec3::new(t[0].into(), t[1].into(), t[2].into());
            let n3 = DVec3::new(n[0].into(), n[1].into(), n[2].into());
            assert!((t3.length() - 1.0).abs() < 1e-5 && t3.dot(n3).abs() < 1e-5 && t[3].abs() == 1.0, "{t:?}");
            // The corner's texel (its centre is the coordinate).
            let (x, y) = ((uvs[i][0] * w as f32 - 0.5).round() as u32, (uvs[i][1] * h as f32 - 0.5).round() as u32);
            let [_, rough, metal, _] = mr.get_pixel(x, y).0.map(|b| f64::from(b) / 255.0);
            worst_data = worst_data.max((rough - material_at(Channel::Roughness, p).0[0]).abs());
            worst_data = worst_data.max((metal - material_at(Channel::Metallic, p).0[0]).abs());
            let e = emissive.get_pixel(x, y).0;
            let want = material_at(Channel::Emissive, p);
            for (byte, want) in e.iter().zip(want.0) {
                worst_color = worst_color.max((srgb_to_linear(f64::from(*byte) / 255.0) - want).abs());
            }
            // A unit normal facing out of the surface.
            let m = normal.get_pixel(x, y).0.map(|b| f64::from(b) / 127.5 - 1.0);
            assert!(((m[0] * m[0] + m[1] * m[1] + m[2] * m[2]).sqrt() - 1.0).abs() < 0.02 && m[2] > 0.0, "{m:?}");
            corners += 1;
        }
    }
    assert_eq!(corners, 3 * chain.base().mesh().face_count());
    assert!(worst_data <= data_bound, "metallic-roughness: {worst_data} > {data_bound}");
    assert!(worst_color <= color_bound, "emissive: {worst_color} > {color_bound}");
}

#[test]
fn constant_channels_become_factors_and_bad_combinations_are_refused() {
    let (chain, planes) = layered(false);
    let bytes = export(&chain, &planes, &ExportOptions::default());
    let glb = read_glb(&bytes).unwrap();
    let material = &glb.json["materials"][0];
    let pbr = &material["pbrMetallicRoughness"];
    // The base material: half rough, no metal, no emission, a flat surface.
    // (Within the 16-bit store's step.)
    assert!((pbr["roughnessFactor"].as_f64().unwrap() - 0.5).abs() < 1e-4, "{pbr}");
    assert_eq!(pbr["metallicFactor"].as_f64(), Some(0.0));
    assert!(pbr["metallicRoughnessTexture"].is_null() && material["emissiveTexture"].is_null());
    assert!(material["emissiveFactor"].is_null() && material["normalTexture"].is_null());
    assert!(glb.json["meshes"][0]["primitives"][0]["attributes"]["TANGENT"].is_null());
    assert_eq!(glb.json["textures"].as_array().unwrap().len(), 1 + chain.level_count(), "base color and exact levels");
    // Unlit: no PBR textures.
    let (chain, planes) = layered(true);
    let unlit = export(&chain, &planes, &ExportOptions { unlit: true, ..ExportOptions::default() });
    let glb = read_glb(&unlit).unwrap();
    assert!(glb.json["materials"][0]["normalTexture"].is_null());
    // The runtime layout has no viewer atlas to lay the planes out in.
    let source = MaterialSource { planes: &planes, bump_depth: 0.1 };
    let runtime = ExportOptions { layout: ExportLayout::Runtime, ..ExportOptions::default() };
    let err = export_gltf_of_chain_with(&chain, Some(&source), "m", &runtime, &mut meshcolors_io::Progress::none())
        .unwrap_err();
    assert!(err.to_string().contains("viewer layout"), "{err}");

    // Only the height painted: roughness and metallic stay factors, the height gives a normal
    // texture (and tangents).
    let (chain, stack) = layered_stack(ChannelSet::only(Channel::Height));
    let planes = MaterialPlanes::build(&stack, &chain).unwrap();
    let height_only = export(&chain, &planes, &ExportOptions::default());
    let glb = read_glb(&height_only).unwrap();
    let material = &glb.json["materials"][0];
    let pbr = &material["pbrMetallicRoughness"];
    assert!((pbr["roughnessFactor"].as_f64().unwrap() - 0.5).abs() < 1e-4, "{pbr}");
    assert!(pbr["metallicRoughnessTexture"].is_null(), "constant roughness and metallic: {pbr}");
    assert!(!material["normalTexture"].is_null(), "{material}");
    assert!(!glb.json["meshes"][0]["primitives"][0]["attributes"]["TANGENT"].is_null());
}

#[test]
fn the_mask_views_alpha_never_reaches_the_export() {
    // The material plane's alpha holds the mask the viewport's mask view shows; a hidden
    // layer's mask (which changes no channel) painted on a third of the faces must leave the
    // export byte for byte as it is, factors included.
    use meshcolors::layers::Mask;
    for channels in [ChannelSet::NONE, ChannelSet::ALL] {
        let (chain, mut stack) = layered_stack(channels);
        let plain = export(&chain, &MaterialPlanes::build(&stack, &chain).unwrap(), &ExportOptions::default());
        let hidden = stack.add_paint("hidden", None).unwrap();
        let layer = stack.layer_mut(hidden).unwrap();
        layer.visible = false;
        let mut mask = Mask::white();
        let third: Vec<u32> = (0..chain.base().mesh().face_count() as u32).step_by(3).collect();
        mask.fill_faces(chain.base(), &third, 0.3).unwrap();
        layer.mask = Some(mask);
        let planes = MaterialPlanes::build_showing(&stack, &chain, Some(hidden)).unwrap();
        let alphas: std::collections::BTreeSet<u16> =
            planes.chain(meshcolors::layers::Plane::Material).base().vertex_samples().iter().map(|s| s.0[3]).collect();
        assert!(alphas.len() == 2, "the mask is in the alpha: {alphas:?}");
        assert!(export(&chain, &planes, &ExportOptions::default()) == plain, "{channels:?}: the export changed");
    }
}

#[test]
fn importing_the_export_bakes_roughness_metallic_and_emission_into_the_channels() {
    // Our export read back as a file from elsewhere: every vertex's baked channels are the
    // painted values (from the position), within the 8-bit textures and the 16-bit store.
    // (The automatic resolution follows the textures' texel density, so the bake takes one
    // lookup per sample and no box filter blurs the metal's sharp edge.)
    // (Without the height: its normal texture's solve is the next test's.)
    use meshcolors::SampleKey;
    let (chain, stack) = layered_stack(ChannelSet::ALL.with(Channel::Height, false));
    let planes = MaterialPlanes::build(&stack, &chain).unwrap();
    let bytes = export(&chain, &planes, &ExportOptions::default());
    let options = meshcolors_io::ImportOptions::default();
    let (colors, channels, report) = meshcolors_io::import_document("m.glb", &bytes, &|_| None, &options).unwrap();
    let channels = channels.expect("the export's materials have more than a base color");
    assert!(report.warnings.is_empty(), "{:?}", report.warnings);
    assert!(channels.height.is_none(), "no normal texture, no height");
    let data_bound = 0.5 / 255.0 + 1e-4;
    let color_bound = 0.5 / 255.0 * 2.3 + 1e-4;
    let (mut worst_data, mut worst_color) = (0.0f64, 0.0f64);
    for (v, p) in colors.mesh().positions().iter().enumerate() {
        let key = SampleKey::Vertex(v as u32);
        let [_, rough, metal, _] = channels.metallic_roughness.get(key).unwrap().0;
        worst_data = worst_data.max((rough - material_at(Channel::Roughness, *p).0[0]).abs());
        worst_data = worst_data.max((metal - material_at(Channel::Metallic, *p).0[0]).abs());
        let e = channels.emissive.get(key).unwrap();
        worst_color = worst_color.max(e.max_abs_diff(material_at(Channel::Emissive, *p)));
    }
    assert!(worst_data <= data_bound, "metallic-roughness: {worst_data} > {data_bound}");
    assert!(worst_color <= color_bound, "emissive: {worst_color} > {color_bound}");
    // Without anything beyond a base color (our plain export: no PBR textures), no channels.
    let plain = meshcolors_io::export_gltf(chain.base(), "p", &ExportOptions::default()).unwrap();
    let (_, channels, _) = meshcolors_io::import_document("p.glb", &plain.files[0].bytes, &|_| None, &options).unwrap();
    assert!(channels.is_none());
}

#[test]
fn factors_without_textures_bake_as_constants() {
    // A one-triangle GLB as another tool writes it: only factors.
    let positions: Vec<u8> =
        [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0].iter().flat_map(|x| x.to_le_bytes()).collect();
    let json = serde_json::json!({
        "asset": { "version": "2.0", "generator": "a hand-written test" },
        "scene": 0, "scenes": [{ "nodes": [0] }], "nodes": [{ "mesh": 0 }],
        "meshes": [{ "primitives": [{ "attributes": { "POSITION": 0 }, "material": 0 }] }],
        "materials": [{ "pbrMetallicRoughness": { "metallicFactor": 0.25, "roughnessFactor": 0.75 }, "emissiveFactor": [0.5, 0.25, 0.0] }],
        "buffers": [{ "byteLength": positions.len() }],
        "bufferViews": [{ "buffer": 0, "byteLength": positions.len() }],
        "accessors": [{ "bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 0.0] }]
    });
    let mut text = serde_json::to_vec(&json).unwrap();
    while !text.len().is_multiple_of(4) {
        text.push(b' ');
    }
    let mut glb = Vec::new();
    glb.extend_from_slice(b"glTF");
    glb.extend_from_slice(&2u32.to_le_bytes());
    glb.extend_from_slice(&((12 + 8 + text.len() + 8 + positions.len()) as u32).to_le_bytes());
    glb.extend_from_slice(&(text.len() as u32).to_le_bytes());
    glb.extend_from_slice(b"JSON");
    glb.extend_from_slice(&text);
    glb.extend_from_slice(&(positions.len() as u32).to_le_bytes());
    glb.extend_from_slice(b"BIN\0");
    glb.extend_from_slice(&positions);
    let options = meshcolors_io::ImportOptions {
        resolution: meshcolors_io::ResolutionChoice::Fixed(Resolution::from_log2(1).unwrap()),
        ..meshcolors_io::ImportOptions::default()
    };
    let (colors, channels, _) = meshcolors_io::import_document("t.glb", &glb, &|_| None, &options).unwrap();
    let channels = channels.expect("an emission is more than a base color");
    let mut keys = Vec::new();
    colors.for_each_key(|k| keys.push(k));
    for k in keys {
        let [_, rough, metal, _] = channels.metallic_roughness.get(k).unwrap().0;
        assert!((rough - 0.75).abs() < 1e-4 && (metal - 0.25).abs() < 1e-4, "{rough} {metal}");
        let e = channels.emissive.get(k).unwrap();
        assert!(e.max_abs_diff(LinearRgba::new(0.5, 0.25, 0.0, 1.0)) < 1e-4, "{e:?}");
    }
}

#[test]
fn the_exports_normal_texture_comes_back_as_the_height() {
    // Our normal texture (baked from the painted height, with tangents) read back as a file
    // from elsewhere: the screened Poisson solve gives the painted height again, up to a
    // constant (a normal does not say how high the surface is), so both are compared about
    // their means. At R = 8 per face (the test's size; the automatic resolution gives 655k
    // samples here). The bound is measured, not derived: the 8-bit normals' rounding,
    // integrated over the sphere, and the screening (`SCREEN_LENGTH_OF_RADIUS`: under 0.2 %
    // of this height's amplitude) gave a worst 0.011 at the automatic resolution.
    use meshcolors::SampleKey;
    let (chain, planes) = layered(true);
    let bytes = export(&chain, &planes, &ExportOptions::default());
    let options = meshcolors_io::ImportOptions {
        resolution: meshcolors_io::ResolutionChoice::Fixed(Resolution::from_segments(8).unwrap()),
        ..meshcolors_io::ImportOptions::default()
    };
    let (colors, channels, report) = meshcolors_io::import_document("m.glb", &bytes, &|_| None, &options).unwrap();
    assert!(report.warnings.is_empty(), "{:?}", report.warnings);
    let channels = channels.expect("the export's materials have more than a base color");
    let (height, solve) = channels.height.as_ref().expect("the export's normal texture");
    let n = colors.mesh().vertex_count() as f64;
    let painted: Vec<f64> = colors.mesh().positions().iter().map(|p| material_at(Channel::Height, *p).0[0]).collect();
    let got: Vec<f64> =
        (0..colors.mesh().vertex_count()).map(|v| height.get(SampleKey::Vertex(v as u32)).unwrap().0[0]).collect();
    let (pm, gm) = (painted.iter().sum::<f64>() / n, got.iter().sum::<f64>() / n);
    let worst_height = painted.iter().zip(&got).map(|(p, g)| ((p - pm) - (g - gm)).abs()).fold(0.0, f64::max);
    eprintln!(
        "height from the normal texture: worst {worst_height:.4} at the vertices; {} samples, {} iterations, residual {:.1e}",
        solve.samples, solve.iterations, solve.relative_residual
    );
    assert!(solve.clamped == 0 && solve.relative_residual <= 1e-6, "{solve:?}");
    assert!(worst_height <= 0.02, "height: worst {worst_height} from the painted one (about the means)");

    // Without TANGENT (as many files come), the tangents are made from the texture
    // coordinates: the same height comes back.
    let glb = read_glb(&bytes).unwrap();
    let mut json = glb.json.clone();
    for prim in json["meshes"][0]["primitives"].as_array_mut().unwrap() {
        prim["attributes"].as_object_mut().unwrap().remove("TANGENT");
    }
    let untangented = meshcolors_io::write_glb(&json, glb.bin).unwrap();
    let (_, channels, _) = meshcolors_io::import_document("m.glb", &untangented, &|_| None, &options).unwrap();
    let (height, _) = channels.unwrap().height.expect("a height");
    let got: Vec<f64> =
        (0..colors.mesh().vertex_count()).map(|v| height.get(SampleKey::Vertex(v as u32)).unwrap().0[0]).collect();
    let gm = got.iter().sum::<f64>() / n;
    let worst = painted.iter().zip(&got).map(|(p, g)| ((p - pm) - (g - gm)).abs()).fold(0.0, f64::max);
    eprintln!("without TANGENT: worst {worst:.4}");
    assert!(worst <= 0.02, "height without TANGENT: worst {worst}");
}
