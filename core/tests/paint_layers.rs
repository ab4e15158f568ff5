//! The canvas with layers on: the mesh colors are the composite of the stack after every
//! step, strokes and fills land on the active layer only, turning layers on changes no
//! sample, hiding the painted layer gives back exactly what was under it, and undo/redo of
//! strokes, fills, resolution changes and every stack operation restore each state (the
//! composite bit for bit, every layer's settings and values); the atlas follows.

mod support;

use std::sync::Arc;

use meshcolors::layers::{Channel, ChannelSet, LayerBlend, LayerId, LayerStack};
use meshcolors::paint::{BlendMode, Brush, Canvas, FillTarget, Ray};
use meshcolors::{ColorStorage, DVec3, LinearRgba, MeshColors, PaintError, Resolution, Rgba16, SampleKey, procedural};
use support::Rng;

fn sphere_canvas() -> Canvas {
    let mesh = Arc::new(procedural::icosphere(3));
    let mut rng = Rng::new(3);
    let mut colors = MeshColors::<Rgba16>::new(mesh, Resolution::from_log2(2).unwrap(), LinearRgba::ZERO).unwrap();
    // High contrast: a random opaque color per sample.
    let mut keys = Vec::new();
    colors.for_each_key(|k| keys.push(k));
    for k in keys {
        let mut c = rng.color();
        c.0[3] = 1.0;
        colors.set(k, c).unwrap();
    }
    let mut canvas = Canvas::new(colors).unwrap();
    canvas.settings.adaptive_cap = Some(Resolution::from_log2(4).unwrap());
    canvas
}

fn display(c: &Canvas) -> (Vec<(SampleKey, Rgba16)>, Vec<Resolution>) {
    let colors = c.colors();
    let mut out = Vec::new();
    colors.for_each_key(|k| out.push((k, Rgba16::from_linear(colors.get(k).unwrap()))));
    (out, colors.face_resolutions().to_vec())
}

/// Every layer's settings, and its values on every channel at every sample of the document.
fn layers_state(c: &Canvas) -> Vec<String> {
    let stack = c.layers().expect("layers on");
    let colors = c.colors();
    let mut keys = Vec::new();
    colors.for_each_key(|k| keys.push(k));
    stack
        .all_layers()
        .into_iter()
        .map(|l| {
            let mut s = format!("{:?} {} {} {} {:?} {:?}", l.id(), l.name, l.visible, l.opacity(), l.blend, l.channels);
            if let Some(p) = l.paint() {
                for ch in Channel::ALL {
                    if let Some(store) = p.get(ch) {
                        // A digest of the values (FNV-1a), so that a failure prints one line per layer.
                        let mut hash = 0xcbf2_9ce4_8422_2325_u64;
                        for &k in &keys {
                            for q in Rgba16::from_linear(store.get(colors, k)).0 {
                                hash = (hash ^ u64::from(q)).wrapping_mul(0x0100_0000_01b3);
                            }
                        }
                        s.push_str(&format!(" {ch:?}:{hash:016x}"));
                    }
                }
            }
            s
        })
        .collect()
}

/// The mesh colors are the composite of the stack, sample by sample.
fn assert_composite(c: &Canvas, stack: &LayerStack, when: &str) {
    let colors = c.colors();
    colors.for_each_key(|k| {
        let want = Rgba16::from_linear(stack.value_at(colors, Channel::BaseColor, k));
        assert_eq!(Rgba16::from_linear(colors.get(k).unwrap()), want, "{when}: {k:?}");
    });
}

fn stroke(c: &mut Canvas, rng: &mut Rng, brush: Brush) {
    c.begin_stroke(brush, 0.0).unwrap();
    let start = DVec3::new(rng.f64() - 0.5, rng.f64() - 0.5, 1.0).normalize();
    for i in 0..6 {
        let p = (start + DVec3::new(0.08 * f64::from(i), 0.05 * f64::from(i), 0.0)).normalize() * 3.0;
        if let Some(h) = c.pick(&Ray { origin: p, direction: -p }) {
            c.stroke_to(h.position, c.surface_normal(h.face, h.bary), 1.0).unwrap();
        }
    }
    c.end_stroke().unwrap();
}

#[test]
fn turning_layers_on_changes_no_sample_and_clears_the_history() {
    let mut c = sphere_canvas();
    let mut rng = Rng::new(1);
    stroke(&mut c, &mut rng, Brush { radius: 0.3, ..Brush::default() });
    assert_eq!(c.history().undo_len(), 1);
    let before = display(&c);
    let background = c.enable_layers().unwrap();
    assert_eq!(display(&c), before);
    assert_eq!(c.active_layer(), Some(background));
    assert_eq!(c.history().undo_len(), 0);
    assert!(matches!(c.enable_layers(), Err(PaintError::Layers(_))));
    assert_composite(&c, c.layers().unwrap(), "on");
}

#[test]
fn painting_on_a_second_layer_leaves_the_first_and_hiding_it_gives_the_first_back() {
    let mut c = sphere_canvas();
    let background = c.enable_layers().unwrap();
    let original = display(&c);
    let original_layers = layers_state(&c);
    let background_paint = c.layers().unwrap().layer(background).unwrap().paint().cloned();
    let (_, top) = c.add_paint_layer("top").unwrap();
    assert_eq!(c.active_layer(), Some(top));
    let mut rng = Rng::new(2);
    for mode in [BlendMode::Normal, BlendMode::Multiply, BlendMode::Normal] {
        let brush = Brush { radius: 0.35, mode, color: LinearRgba::new(0.1, 0.9, 0.2, 1.0), ..Brush::default() };
        stroke(&mut c, &mut rng, brush);
    }
    assert_composite(&c, c.layers().unwrap(), "painted");
    // The canvas counts the stack's memory.
    let memory = c.memory();
    assert!(memory.layers > 0 && memory.layers == c.layers().unwrap().heap_bytes());
    assert!(memory.total() >= memory.samples + memory.layers);
    assert_ne!(display(&c).0, original.0, "the stroke shows");
    // Nothing was written on the background: its store is exactly as it was.
    assert_eq!(c.layers().unwrap().layer(background).unwrap().paint(), background_paint.as_ref());
    // Hidden, the top layer leaves exactly the background (refined faces read it linearly:
    // compare with a composite of the background alone).
    c.change_layer(top, "hide", |l, _| {
        l.visible = false;
        Ok(())
    })
    .unwrap();
    let mut alone = c.layers().unwrap().clone();
    alone.remove(top).unwrap();
    assert_composite(&c, &alone, "hidden");
    // Undo shows it again; undoing the strokes and the new layer gives the original back.
    c.undo().unwrap().unwrap();
    assert!(c.layers().unwrap().layer(top).unwrap().visible);
    assert_composite(&c, c.layers().unwrap(), "shown");
    for _ in 0..3 {
        c.undo().unwrap().unwrap();
    }
    c.undo().unwrap().unwrap();
    assert_eq!(display(&c), original);
    assert_eq!(layers_state(&c), original_layers);
    assert_eq!(c.active_layer(), Some(background), "the active layer falls back when its layer goes");
}

#[test]
fn erasing_a_layer_fully_shows_what_is_below() {
    let mut c = sphere_canvas();
    c.settings.adaptive_cap = None;
    c.enable_layers().unwrap();
    let original = display(&c);
    c.add_paint_layer("top").unwrap();
    let hard = Brush { radius: 0.4, hardness: 1.0, flow: 1.0, opacity: 1.0, ..Brush::default() };
    let mut rng = Rng::new(4);
    stroke(&mut c, &mut rng, hard);
    assert_ne!(display(&c), original);
    let mut rng = Rng::new(4);
    stroke(&mut c, &mut rng, Brush { mode: BlendMode::Erase, ..hard });
    assert_eq!(display(&c), original);
}

#[test]
fn a_stroke_paints_only_the_chosen_channels() {
    let mut c = sphere_canvas();
    c.settings.adaptive_cap = None;
    c.enable_layers().unwrap();
    let (_, top) = c.add_paint_layer("rough").unwrap();
    let original = display(&c);
    c.settings.paint_channels = ChannelSet::only(Channel::Roughness).with(Channel::Metallic, true);
    c.settings.paint_material.roughness = 0.9;
    c.settings.paint_material.metallic = 1.0;
    let mut rng = Rng::new(5);
    stroke(&mut c, &mut rng, Brush { radius: 0.3, hardness: 1.0, flow: 1.0, ..Brush::default() });
    // The base color composite (the mesh colors) is the same; roughness and metallic changed.
    assert_eq!(display(&c), original);
    assert_composite(&c, c.layers().unwrap(), "channels");
    let layer = c.layers().unwrap().layer(top).unwrap();
    let paint = layer.paint().unwrap();
    assert!(paint.get(Channel::BaseColor).is_none());
    let rough = paint.get(Channel::Roughness).unwrap();
    assert!(!rough.is_empty());
    let stack = c.layers().unwrap();
    let colors = c.colors();
    let mut raised = 0;
    colors.for_each_key(|k| {
        let r = stack.value_at(colors, Channel::Roughness, k).0[0];
        // Between the base and the painted value, to one Rgba16 rounding.
        assert!((0.5 - 1e-9..=0.9 + 0.5 / 65535.0 + 1e-9).contains(&r), "{r}");
        if r > 0.89 {
            raised += 1;
        }
    });
    assert!(raised > 10, "{raised} samples painted rough");
}

/// Random strokes (every blend mode), fills, resolution changes and stack operations, then
/// undo to every state and redo to every state: the mesh colors bit for bit, the layers'
/// settings and values as read at every sample; the composite holds after every step.
#[test]
fn undo_and_redo_restore_every_layered_state() {
    let mut c = sphere_canvas();
    c.enable_atlas(meshcolors::atlas::LayoutOptions::for_painting(), meshcolors::atlas::TexelFormat::Rgba8Unorm)
        .unwrap();
    let background = c.enable_layers().unwrap();
    let mut rng = Rng::new(7);
    let mut states = vec![(display(&c), layers_state(&c))];
    let mut ids: Vec<LayerId> = vec![background];
    let steps = 24;
    for step in 0..steps {
        match step % 8 {
            0 | 3 | 6 => {
                let brush = Brush {
                    radius: 0.2 + 0.3 * rng.f64(),
                    hardness: rng.f64(),
                    flow: 0.3 + 0.7 * rng.f64(),
                    opacity: rng.f64(),
                    mode: BlendMode::ALL[rng.below(5) as usize],
                    color: rng.color(),
                    normal_cutoff: None,
                    ..Brush::default()
                };
                stroke(&mut c, &mut rng, brush);
            }
            1 => {
                let (_, id) = c.add_paint_layer(&format!("layer {step}")).unwrap();
                ids.push(id);
            }
            2 => {
                let id = ids[rng.below(ids.len() as u64) as usize];
                let blend = LayerBlend::ALL[rng.below(20) as usize];
                let opacity = rng.f64();
                let visible = rng.below(3) != 0;
                c.change_layer(id, "layer settings", |l, _| {
                    l.blend = blend;
                    l.visible = visible;
                    l.set_opacity(opacity)
                })
                .unwrap();
            }
            4 => {
                c.fill(
                    FillTarget::Region { face: rng.below(300) as u32, bary: rng.bary(), tolerance: 0.2 },
                    rng.color(),
                    rng.f64(),
                )
                .unwrap();
            }
            5 => {
                let n = c.colors().mesh().face_count() as u64;
                let t: Vec<(usize, Resolution)> = (0..30)
                    .map(|_| (rng.below(n) as usize, Resolution::from_log2(rng.below(5) as u8).unwrap()))
                    .collect();
                c.set_resolutions(&t).unwrap();
            }
            _ => {
                let id = ids[rng.below(ids.len() as u64) as usize];
                match step % 3 {
                    0 => {
                        let (_, copy) = c.duplicate_layer(id).unwrap();
                        ids.push(copy);
                    }
                    1 => {
                        c.move_layer(id, None, 0).unwrap();
                    }
                    _ => {
                        // Merge down needs both visible; show them first (its own step).
                        let stack = c.layers().unwrap();
                        if stack.layers().first().is_some_and(|l| l.id() != id) {
                            for l in stack.layers().iter().map(meshcolors::layers::Layer::id).collect::<Vec<_>>() {
                                c.change_layer(l, "show", |l, _| {
                                    l.visible = true;
                                    Ok(())
                                })
                                .unwrap();
                                states.push((display(&c), layers_state(&c)));
                            }
                            let (_, merged) = c.merge_layer_down(id).unwrap();
                            ids.retain(|&i| c.layers().unwrap().layer(i).is_ok());
                            ids.push(merged);
                        } else {
                            c.move_layer(id, None, 1).unwrap();
                        }
                    }
                }
            }
        }
        assert_composite(&c, c.layers().unwrap(), &format!("step {step}"));
        states.push((display(&c), layers_state(&c)));
    }
    let n = states.len() - 1;
    assert_eq!(c.history().undo_len(), n);
    for i in (0..n).rev() {
        c.undo().unwrap().expect("an undo step");
        assert!(display(&c) == states[i].0, "undo to state {i}: the composite differs");
        assert_eq!(layers_state(&c), states[i].1, "undo to state {i}: the layers differ");
    }
    assert!(c.undo().unwrap().is_none());
    for (i, expected) in states.iter().enumerate().skip(1) {
        c.redo().unwrap().expect("a redo step");
        assert!(display(&c) == expected.0, "redo to state {i}: the composite differs");
        assert_eq!(layers_state(&c), expected.1, "redo to state {i}: the layers differ");
    }
    let atlas = c.atlas().unwrap().clone();
    let mut fresh = atlas.clone();
    fresh.rebuild_texels(c.chain()).unwrap();
    for l in 0..atlas.levels().len() {
        assert!(atlas.level(l).data == fresh.level(l).data, "atlas level {l} out of date");
    }
}

#[test]
fn layer_operations_refuse_what_makes_no_sense() {
    let mut c = sphere_canvas();
    assert!(matches!(c.add_paint_layer("x"), Err(PaintError::Layers(_))));
    let background = c.enable_layers().unwrap();
    assert!(matches!(c.remove_layer(background), Err(PaintError::Layers(_))));
    assert!(matches!(c.merge_layer_down(background), Err(PaintError::Layer(_))));
    let before = layers_state(&c);
    let steps = c.history().undo_len();
    assert!(
        c.change_layer(background, "bad", |l, _| {
            l.visible = false;
            l.set_opacity(f64::NAN)
        })
        .is_err()
    );
    assert_eq!(layers_state(&c), before, "a refused change leaves the stack as it was");
    assert_eq!(c.history().undo_len(), steps);
    let (_, fill) = c.add_fill_layer("fill", meshcolors::layers::Material::default(), true).unwrap();
    assert!(matches!(c.set_active_layer(fill), Err(PaintError::Layers(_))));
}

/// A Normal stroke on an empty layer over the colors shows what the same stroke painted on
/// the colors themselves shows (source-over of the brush color at the stroke's coverage is
/// the mix by that coverage), refinements included: to two `Rgba16` roundings (the layer's
/// sample and the composite's).
#[test]
fn a_stroke_on_a_layer_shows_what_the_same_stroke_on_the_colors_shows() {
    for (seed, mode) in [(11, BlendMode::Normal), (12, BlendMode::Normal), (13, BlendMode::Erase)] {
        let mut plain = sphere_canvas();
        let mut layered = sphere_canvas();
        layered.enable_layers().unwrap();
        if mode == BlendMode::Erase {
            // Erase on a layer takes the layer's own paint away: paint it first, the same way
            // on both (the plain canvas erases back to the colors it had with a base of them).
            let brush = Brush { radius: 0.45, hardness: 0.3, flow: 0.6, ..Brush::default() };
            layered.add_paint_layer("top").unwrap();
            stroke(&mut layered, &mut Rng::new(seed), brush);
            layered.set_active_layer(layered.layers().unwrap().layers()[1].id()).unwrap();
            let erase = Brush {
                mode: BlendMode::Erase,
                radius: 0.6,
                hardness: 1.0,
                flow: 1.0,
                opacity: 1.0,
                ..Brush::default()
            };
            stroke(&mut layered, &mut Rng::new(seed), erase);
            // Fully erased where it was painted: the plain, unpainted sphere (at the refined
            // resolutions, which the plain canvas reaches with the same strokes).
            stroke(&mut plain, &mut Rng::new(seed), Brush { flow: 0.0, ..brush });
            stroke(&mut plain, &mut Rng::new(seed), Brush { flow: 0.0, ..erase });
        } else {
            let brush = Brush {
                radius: 0.4,
                hardness: 0.2,
                flow: 0.4,
                opacity: 0.9,
                color: LinearRgba::new(0.9, 0.8, 0.1, 1.0),
                ..Brush::default()
            };
            layered.add_paint_layer("top").unwrap();
            stroke(&mut plain, &mut Rng::new(seed), brush);
            stroke(&mut layered, &mut Rng::new(seed), brush);
        }
        let (a, b) = (display(&plain), display(&layered));
        assert_eq!(a.1, b.1, "{mode:?}: the same refinements");
        let mut worst = 0u16;
        for ((ka, va), (kb, vb)) in a.0.iter().zip(&b.0) {
            assert_eq!(ka, kb);
            for i in 0..4 {
                worst = worst.max(va.0[i].abs_diff(vb.0[i]));
            }
        }
        assert!(worst <= 2, "{mode:?}: {worst} steps apart");
    }
}

/// The texels of every face's block, at every level, of one material plane: from the
/// renderer's point of view, what it holds after applying the canvas's edits.
type PlaneTexels = std::collections::HashMap<(u32, u32, u32, u32), Vec<u8>>;

fn plane_texels(atlas: &meshcolors::atlas::Atlas, chain: &meshcolors::MipChain<Rgba16>) -> PlaneTexels {
    let layout = atlas.layout();
    let bpp = atlas.format().bytes_per_texel();
    let mut out = PlaneTexels::new();
    for l in 0..layout.level_count() {
        let tex = meshcolors::atlas::Atlas::level_texture(chain, layout, atlas.format(), l).unwrap();
        for f in 0..layout.face_count() {
            let b = layout.face(f).block as usize;
            let [x0, y0, s] = layout.block_rect(b, l);
            let page = layout.blocks()[b].page;
            for y in y0..y0 + s {
                for x in x0..x0 + s {
                    let at = tex.offset(page, x, y, bpp);
                    #[expect(clippy::cast_possible_truncation, reason = "few levels")]
                    out.insert((l as u32, page, x, y), tex.data[at..at + bpp].to_vec());
                }
            }
        }
    }
    out
}

fn apply_plane_update(mirror: &mut PlaneTexels, update: &meshcolors::atlas::AtlasUpdate, bpp: usize) {
    let mut at = 0;
    for r in &update.rects {
        for y in 0..r.height {
            for x in 0..r.width {
                mirror.insert((r.level, r.page, r.x + x, r.y + y), update.data[at..at + bpp].to_vec());
                at += bpp;
            }
        }
    }
    assert_eq!(at, update.data.len(), "an update's texels are its rectangles'");
}

#[test]
fn material_planes_follow_every_step_and_their_updates_cover_what_changed() {
    use meshcolors::atlas::{LayoutOptions, TexelFormat, TexelStore};
    use meshcolors::layers::Plane;
    let mut c = sphere_canvas();
    c.enable_atlas_with(LayoutOptions::default(), TexelFormat::Rgba16Float, TexelStore::Streamed).unwrap();
    assert!(c.set_material_planes(true).unwrap().atlas.is_empty(), "no planes with layers off");
    assert!(c.material_planes().is_none());
    c.enable_layers().unwrap();
    let edit = c.set_material_planes(true).unwrap();
    assert!(edit.atlas.relayout, "turning the planes on rebuilds the renderer's scene");
    assert!(c.set_material_planes(true).unwrap().atlas.is_empty(), "already on: nothing");
    let bpp = TexelFormat::Rgba16Float.bytes_per_texel();
    let mirrors = |c: &Canvas| -> Vec<PlaneTexels> {
        let planes = c.material_planes().unwrap();
        Plane::ALL.iter().map(|&p| plane_texels(c.atlas().unwrap(), planes.chain(p))).collect()
    };
    let mut held = mirrors(&c);
    let check = |c: &Canvas, held: &[PlaneTexels], when: &str| {
        let planes = c.material_planes().expect("planes kept");
        let (stack, colors) = (c.layers().unwrap(), c.colors());
        assert_eq!(planes.shown_mask(), c.shown_mask(), "{when}");
        let shown = c.shown_mask().and_then(|id| stack.layer(id).ok()).and_then(|l| l.mask.as_ref());
        colors.for_each_key(|k| {
            for plane in Plane::ALL {
                let want = Rgba16::from_linear(plane.value(stack, colors, k, shown));
                let got = Rgba16::from_linear(planes.chain(plane).base().get(k).unwrap());
                assert_eq!(got, want, "{when}: {plane:?} at {k:?}");
            }
        });
        for (mirror, fresh) in held.iter().zip(mirrors(c)) {
            for (texel, bytes) in &fresh {
                assert_eq!(mirror.get(texel), Some(bytes), "{when}: texel {texel:?} not brought up to date");
            }
        }
    };
    let follow = |held: &mut Vec<PlaneTexels>, c: &Canvas, edit: &meshcolors::paint::Edit| {
        if edit.atlas.relayout {
            *held = mirrors(c);
        } else {
            for (mirror, u) in held.iter_mut().zip(&edit.atlas.planes) {
                apply_plane_update(mirror, u, bpp);
            }
        }
    };
    let (_, top) = c.add_paint_layer("material").unwrap();
    c.settings.paint_channels =
        ChannelSet::only(Channel::Roughness).with(Channel::Emissive, true).with(Channel::Height, true);
    c.settings.paint_material.roughness = 0.1;
    c.settings.paint_material.emissive = [0.8, 0.3, 0.0];
    c.settings.paint_material.height = 0.9;
    let mut rng = Rng::new(9);
    // Strokes refine faces (adaptive cap 16): the atlas grows and faces move.
    c.begin_stroke(Brush { radius: 0.25, hardness: 0.7, flow: 1.0, ..Brush::default() }, 0.0).unwrap();
    let start = DVec3::new(rng.f64() - 0.5, rng.f64() - 0.5, 1.0).normalize();
    let mut moved = 0;
    for i in 0..6 {
        let p = (start + DVec3::new(0.08 * f64::from(i), 0.05 * f64::from(i), 0.0)).normalize() * 3.0;
        if let Some(h) = c.pick(&Ray { origin: p, direction: -p }) {
            let edit = c.stroke_to(h.position, c.surface_normal(h.face, h.bary), 1.0).unwrap();
            moved += edit.atlas.moved.len();
            follow(&mut held, &c, &edit);
        }
    }
    let edit = c.end_stroke().unwrap();
    follow(&mut held, &c, &edit);
    assert!(moved > 0, "the stroke refined faces into new blocks");
    check(&c, &held, "stroke");
    let edit = c
        .change_layer(top, "half", |l, _| {
            l.set_channel_opacity(Channel::Emissive, 0.5)?;
            Ok(())
        })
        .unwrap();
    follow(&mut held, &c, &edit);
    check(&c, &held, "emissive opacity");
    let edit = c.fill(FillTarget::Mesh, LinearRgba::new(0.2, 0.4, 0.6, 1.0), 0.5).unwrap();
    follow(&mut held, &c, &edit);
    check(&c, &held, "fill");
    for step in 0..3 {
        let edit = c.undo().unwrap().unwrap();
        follow(&mut held, &c, &edit);
        check(&c, &held, &format!("undo {step}"));
    }
    let edit = c.redo().unwrap().unwrap();
    follow(&mut held, &c, &edit);
    check(&c, &held, "redo");

    // The mask view: the top layer's mask in the material plane's alpha, kept up to date by
    // mask operations (a new black mask changes the view everywhere, though the layer's
    // composite changes only where it was painted), mask strokes, inversion and undo.
    use meshcolors::layers::Mask;
    let edit = c.show_mask(Some(top)).unwrap();
    assert!(edit.atlas.relayout, "another mask shown: the renderer rebuilds");
    assert!(c.show_mask(Some(top)).unwrap().atlas.is_empty(), "already shown: nothing");
    follow(&mut held, &c, &edit);
    check(&c, &held, "shown, no mask yet (1 everywhere)");
    let edit = c
        .change_layer(top, "mask", |l, _| {
            l.mask = Some(Mask::black());
            Ok(())
        })
        .unwrap();
    follow(&mut held, &c, &edit);
    check(&c, &held, "black mask");
    c.settings.paint_mask = Some(top);
    c.settings.mask_value = 0.8;
    c.begin_stroke(Brush { radius: 0.3, hardness: 0.5, flow: 1.0, ..Brush::default() }, 0.0).unwrap();
    for i in 0..4 {
        let p = (start + DVec3::new(-0.1 * f64::from(i), 0.04 * f64::from(i), 0.0)).normalize() * 3.0;
        if let Some(h) = c.pick(&Ray { origin: p, direction: -p }) {
            let edit = c.stroke_to(h.position, c.surface_normal(h.face, h.bary), 1.0).unwrap();
            follow(&mut held, &c, &edit);
        }
    }
    let edit = c.end_stroke().unwrap();
    follow(&mut held, &c, &edit);
    c.settings.paint_mask = None;
    check(&c, &held, "mask stroke");
    let edit = c
        .change_layer(top, "invert", |l, _| {
            l.mask.as_mut().expect("a mask").inverted = true;
            Ok(())
        })
        .unwrap();
    follow(&mut held, &c, &edit);
    check(&c, &held, "inverted mask");
    for step in 0..3 {
        let edit = c.undo().unwrap().unwrap();
        follow(&mut held, &c, &edit);
        check(&c, &held, &format!("mask undo {step}"));
    }
    let edit = c.show_mask(None).unwrap();
    follow(&mut held, &c, &edit);
    check(&c, &held, "no mask shown");
    // Dropped when no view needs them.
    assert!(c.set_material_planes(false).unwrap().atlas.relayout);
    assert!(c.material_planes().is_none());
}

#[test]
fn painting_a_mask_hides_the_layer_under_the_stroke_and_undo_gives_it_back() {
    use meshcolors::layers::{Mask, Material};
    let mut c = sphere_canvas();
    c.settings.adaptive_cap = None;
    c.enable_layers().unwrap();
    let below = display(&c);
    // A red fill over everything, with a white mask (shows the fill everywhere).
    let red = Material { base_color: LinearRgba::new(1.0, 0.0, 0.0, 1.0), ..Material::default() };
    let (_, fill) = c.add_fill_layer("red", red, false).unwrap();
    c.settings.paint_mask = Some(fill);
    let hard = Brush { radius: 0.4, hardness: 1.0, flow: 1.0, opacity: 1.0, ..Brush::default() };
    // No mask yet: refused with a reason, nothing changes.
    let err = c.begin_stroke(hard, 0.0).unwrap_err();
    assert!(err.to_string().contains("mask"), "{err}");
    c.change_layer(fill, "mask", |l, _| {
        l.mask = Some(Mask::white());
        Ok(())
    })
    .unwrap();
    let red_everywhere = display(&c);
    assert!(red_everywhere.0.iter().all(|(_, v)| *v == Rgba16::from_linear(LinearRgba::new(1.0, 0.0, 0.0, 1.0))));
    // Black on the mask: the colors below come back under the stroke, red stays elsewhere.
    c.settings.mask_value = 0.0;
    let mut rng = Rng::new(9);
    stroke(&mut c, &mut rng, hard);
    let stack = c.layers().unwrap().clone();
    assert_composite(&c, &stack, "after the mask stroke");
    let after = display(&c);
    let (mut shown, mut hidden) = (0, 0);
    for ((k, v), (_, b)) in after.0.iter().zip(&below.0) {
        let m = stack.layer(fill).unwrap().mask.as_ref().unwrap().value(c.colors(), *k);
        if m == 0.0 {
            assert_eq!(v, b, "{k:?}: a hidden fill shows what is below");
            hidden += 1;
        } else if m == 1.0 {
            assert_eq!(*v, Rgba16::from_linear(LinearRgba::new(1.0, 0.0, 0.0, 1.0)), "{k:?}");
            shown += 1;
        }
    }
    assert!(hidden > 10 && shown > 10, "{hidden} hidden, {shown} shown");
    // The channels themselves were not painted: the fill layer has no samples.
    assert!(stack.layer(fill).unwrap().paint().is_none());
    // Undo gives back the red everywhere (and the mask's own samples), redo the stroke.
    c.undo().unwrap();
    assert_eq!(display(&c), red_everywhere);
    c.redo().unwrap();
    assert_eq!(display(&c), after);
    // Erasing on the mask takes it back to its start: white, the fill everywhere again.
    let mut rng = Rng::new(9);
    stroke(&mut c, &mut rng, Brush { mode: BlendMode::Erase, ..hard });
    assert_eq!(display(&c), red_everywhere);
    // A value outside 0..=1 is refused.
    c.settings.mask_value = 1.5;
    assert!(c.begin_stroke(hard, 0.0).is_err());
}
