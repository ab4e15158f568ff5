//! The layer stack in the project file: a painted stack (paint layers on several channels, a
//! masked fill layer, a group, every setting changed) comes back with every layer's settings
//! and values, the file written again is byte-identical, opening it composites to the same
//! colors, a document without layers stays version 1, and damage is refused with a reason.

use std::sync::Arc;

use meshcolors::layers::{Channel, ChannelSet, LayerBlend, LayerStack, Mask, Material};
use meshcolors::paint::{Brush, Canvas, Ray};
use meshcolors::{ColorStorage, DVec3, LinearRgba, MeshColors, Resolution, Rgba16, procedural};
use meshcolors_io::{ExportOptions, Project, read_glb, read_project, write_project};

fn stroke(c: &mut Canvas, from: DVec3, brush: Brush) {
    c.begin_stroke(brush, 0.0).unwrap();
    for i in 0..8 {
        let p = (from + DVec3::new(0.06 * f64::from(i), 0.03 * f64::from(i), 0.0)).normalize() * 3.0;
        if let Some(h) = c.pick(&Ray { origin: p, direction: -p }) {
            c.stroke_to(h.position, c.surface_normal(h.face, h.bary), 1.0).unwrap();
        }
    }
    c.end_stroke().unwrap();
}

/// A canvas with layers of every kind.
fn layered() -> Canvas {
    let mesh = Arc::new(procedural::icosphere(3));
    let colors =
        MeshColors::<Rgba16>::new(mesh, Resolution::from_log2(2).unwrap(), LinearRgba::new(0.3, 0.5, 0.7, 1.0))
            .unwrap();
    let mut c = Canvas::new(colors).unwrap();
    c.settings.adaptive_cap = Some(Resolution::from_log2(4).unwrap());
    c.enable_layers().unwrap();
    let (_, paint) = c.add_paint_layer("paint").unwrap();
    c.settings.paint_channels =
        ChannelSet::only(Channel::BaseColor).with(Channel::Roughness, true).with(Channel::Height, true);
    c.settings.paint_material.roughness = 0.9;
    c.settings.paint_material.height = 0.8;
    stroke(
        &mut c,
        DVec3::new(0.2, 0.1, 1.0),
        Brush { radius: 0.3, color: LinearRgba::new(0.9, 0.1, 0.1, 1.0), ..Brush::default() },
    );
    c.change_layer(paint, "settings", |l, _| {
        l.blend = LayerBlend::Overlay;
        l.set_channel_opacity(Channel::Height, 0.5)?;
        l.set_opacity(0.75)
    })
    .unwrap();
    let fill = Material { base_color: LinearRgba::new(0.1, 0.8, 0.2, 1.0), metallic: 1.0, ..Material::default() };
    let (_, fill) = c.add_fill_layer("fill", fill, true).unwrap();
    c.change_layer(fill, "mask", |l, doc| {
        let mask = l.mask.as_mut().expect("a masked fill");
        mask.fill_faces(doc, &[0, 1, 2, 3, 40, 41], 0.7)?;
        mask.inverted = false;
        l.channels = l.channels.with(Channel::Emissive, false);
        Ok(())
    })
    .unwrap();
    let (_, group) = c.add_paint_layer("will be a group member").unwrap();
    stroke(
        &mut c,
        DVec3::new(-0.4, 0.3, 1.0),
        Brush { radius: 0.25, color: LinearRgba::new(0.1, 0.1, 0.9, 0.8), ..Brush::default() },
    );
    let (_, folder) = c.add_group_layer("folder").unwrap();
    c.move_layer(group, Some(folder), 0).unwrap();
    c.change_layer(folder, "folder", |l, _| {
        l.blend = LayerBlend::Multiply;
        l.mask = Some(Mask::white());
        Ok(())
    })
    .unwrap();
    c
}

fn project_of(c: &Canvas) -> Project {
    Project {
        colors: c.colors().clone(),
        name: "layers".into(),
        base_color: c.settings.base_color,
        adaptive_cap: c.settings.adaptive_cap,
        layers: c.layers().cloned().zip(c.active_layer()),
    }
}

/// Every layer's settings and its values on every channel at every sample.
fn describe(stack: &LayerStack, colors: &MeshColors<Rgba16>) -> Vec<String> {
    let mut keys = Vec::new();
    colors.for_each_key(|k| keys.push(k));
    stack
        .all_layers()
        .into_iter()
        .map(|l| {
            let mut s = format!(
                "{:?} {} {} {} {:?} {:?} {:?} mask {:?}",
                l.id(),
                l.name,
                l.visible,
                l.opacity(),
                l.blend,
                l.channels,
                l.channel_opacities(),
                l.mask.as_ref().map(|m| (m.inverted, m.enabled, m.samples.to_bytes()))
            );
            if let Some(p) = l.paint() {
                for ch in Channel::ALL {
                    if let Some(store) = p.get(ch) {
                        let values: Vec<[u16; 4]> =
                            keys.iter().map(|&k| Rgba16::from_linear(store.get(colors, k)).0).collect();
                        s.push_str(&format!(" {ch:?}:{}", values.len()));
                        s.push_str(&format!(
                            "{:?}",
                            meshcolors_io::fnv1a64(
                                &values.concat().iter().flat_map(|q| q.to_le_bytes()).collect::<Vec<u8>>()
                            )
                        ));
                    }
                }
            }
            s
        })
        .collect()
}

#[test]
fn the_layer_stack_comes_back_bit_for_bit() {
    let c = layered();
    let project = project_of(&c);
    let bytes = write_project(&project, &ExportOptions::default()).unwrap();
    let glb = read_glb(&bytes).unwrap();
    assert_eq!(glb.json["extensions"]["MESHCOLOR_document"]["version"], 2);
    let back = read_project(&bytes).unwrap();
    let (stack, active) = back.layers.clone().expect("layers");
    let (orig, orig_active) = project.layers.as_ref().unwrap();
    assert_eq!(active, *orig_active);
    assert_eq!(stack.base(), orig.base());
    assert_eq!(stack.next_layer_id(), orig.next_layer_id());
    assert_eq!(stack.all_layers().len(), 5, "background, paint, fill, the folder and its member");
    assert_eq!(describe(&stack, &back.colors), describe(orig, &project.colors));
    let mut keys = Vec::new();
    project.colors.for_each_key(|k| keys.push(k));
    for k in &keys {
        assert_eq!(back.colors.get(*k).unwrap(), project.colors.get(*k).unwrap());
        for ch in Channel::ALL {
            assert_eq!(stack.value_at(&back.colors, ch, *k), orig.value_at(&project.colors, ch, *k), "{ch:?} {k:?}");
        }
    }
    // Written again, the file is the same, byte for byte.
    assert!(write_project(&back, &ExportOptions::default()).unwrap() == bytes);
    // Opened, the canvas composites to exactly the colors saved.
    let mut opened = Canvas::new(back.colors.clone()).unwrap();
    opened.install_layers(stack, active).unwrap();
    for k in &keys {
        assert_eq!(opened.colors().get(*k).unwrap(), project.colors.get(*k).unwrap());
    }
    assert_eq!(opened.active_layer(), Some(active));
}

#[test]
fn a_document_without_layers_stays_version_one() {
    let mut c = layered();
    c.flatten_layers().unwrap();
    let plain = Project { layers: None, ..project_of(&c) };
    let bytes = write_project(&plain, &ExportOptions::default()).unwrap();
    let glb = read_glb(&bytes).unwrap();
    assert_eq!(glb.json["extensions"]["MESHCOLOR_document"]["version"], 1);
    assert!(glb.json["extensions"]["MESHCOLOR_document"]["layers"].is_null());
    assert!(read_project(&bytes).unwrap().layers.is_none());
}

#[test]
fn damaged_layers_are_refused_with_a_reason() {
    let c = layered();
    let bytes = write_project(&project_of(&c), &ExportOptions::default()).unwrap();
    let glb = read_glb(&bytes).unwrap();
    let view = glb.json["extensions"]["MESHCOLOR_document"]["layers"]["samples"].as_u64().unwrap() as usize;
    let v = &glb.json["bufferViews"][view];
    let offset = v["byteOffset"].as_u64().unwrap_or(0) as usize;
    // The binary chunk starts after the 12-byte header, the JSON chunk and the 8-byte chunk header.
    let json_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let bin_start = 12 + 8 + json_len + 8;
    let mut damaged = bytes.clone();
    damaged[bin_start + offset + 20] ^= 0x40;
    let e = read_project(&damaged).unwrap_err().to_string();
    assert!(e.contains("layers' checksum"), "{e}");
}

/// The recovery journal of a layered document: its base restores the stack, and the records
/// after each step (a stroke on a layer, a new layer, a setting, a removal, a merge) restore
/// the stack as it is then, and the colors bit for bit.
#[test]
fn the_recovery_journal_restores_the_stack_after_every_step() {
    use meshcolors_io::{JournalWriter, ProjectRef, read_journal};
    let mut c = layered();
    let mut writer = JournalWriter::new();
    writer.record_bytes = 4096;
    fn project(c: &Canvas) -> ProjectRef<'_> {
        ProjectRef {
            colors: c.colors(),
            chain: None,
            name: "layers",
            base_color: c.settings.base_color,
            adaptive_cap: c.settings.adaptive_cap,
            layers: c.layers().zip(c.active_layer()),
        }
    }
    let mut journal = Vec::new();
    let mut check = |c: &Canvas, writer: &mut JournalWriter, what: &str| {
        for r in writer.drain(project(c)).unwrap() {
            journal.extend_from_slice(&r.bytes);
        }
        let back = read_journal(&journal).unwrap();
        let (stack, active) = back.layers.expect("layers");
        assert_eq!(Some(active), c.active_layer(), "{what}");
        assert_eq!(describe(&stack, &back.colors), describe(c.layers().unwrap(), c.colors()), "{what}");
        let mut keys = Vec::new();
        c.colors().for_each_key(|k| keys.push(k));
        assert!(keys.iter().all(|&k| back.colors.get(k).unwrap() == c.colors().get(k).unwrap()), "{what}");
    };
    check(&c, &mut writer, "the base");
    let top = c.active_layer().unwrap();
    let edit = {
        c.begin_stroke(Brush { radius: 0.3, color: LinearRgba::new(0.2, 0.9, 0.9, 1.0), ..Brush::default() }, 0.0)
            .unwrap();
        let p = DVec3::new(0.5, -0.2, 1.0).normalize() * 3.0;
        let h = c.pick(&Ray { origin: p, direction: -p }).unwrap();
        let e = c.stroke_to(h.position, c.surface_normal(h.face, h.bary), 1.0).unwrap();
        c.end_stroke().unwrap();
        e
    };
    writer.mark_dirty(&edit.faces);
    check(&c, &mut writer, "a stroke");
    let (edit, _) = c.add_paint_layer("new").unwrap();
    writer.mark_dirty(&edit.faces);
    check(&c, &mut writer, "an empty layer");
    let edit = c
        .change_layer(top, "rename", |l, _| {
            l.name = "renamed".into();
            l.visible = false;
            Ok(())
        })
        .unwrap();
    writer.mark_dirty(&edit.faces);
    check(&c, &mut writer, "settings");
    let edit = c.remove_layer(top).unwrap();
    writer.mark_dirty(&edit.faces);
    check(&c, &mut writer, "a removal");
    let below = c.layers().unwrap().layers()[1].id();
    let (edit, _) = c.merge_layer_down(below).unwrap();
    writer.mark_dirty(&edit.faces);
    check(&c, &mut writer, "a merge");
}

/// The browser's hand-over between its import worker and its page carries the stack too.
#[test]
fn the_hand_over_carries_the_stack() {
    let c = layered();
    let project = project_of(&c);
    let back = meshcolors_io::ProjectParts::of(&project).into_project().unwrap();
    let (stack, active) = back.layers.expect("layers");
    assert_eq!(Some(active), c.active_layer());
    assert_eq!(describe(&stack, &back.colors), describe(c.layers().unwrap(), c.colors()));
    let mut parts = meshcolors_io::ProjectParts::of(&project);
    if let Some((_, bytes)) = &mut parts.layers {
        bytes[30] ^= 1;
    }
    assert!(parts.into_project().unwrap_err().to_string().contains("checksum"));
}
