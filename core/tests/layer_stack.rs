//! The layer stack: sparse storage against dense mesh colors (what was written reads back,
//! nothing else is stored, a later refinement reads like the raised mesh colors), the
//! composite against a fold written here from the compositing formula, and the stack's
//! invariants: a hidden, opacity-0 or disabled layer is the identity, merge down and
//! flatten keep the composite, an isolated group of Normal layers equals its layers,
//! applying a mask keeps the composite, and a layer changes no face outside its
//! `affected_faces`. Tolerances come from the storage: one `Rgba16` rounding is
//! `0.5 / 65535`.

use std::sync::Arc;

use meshcolors::layers::{
    Channel, ChannelSet, LayerBlend, LayerContent, LayerId, LayerStack, Mask, Material, SparseSamples, element_keys,
};
use meshcolors::procedural::icosphere;
use meshcolors::rng::SplitMix64;
use meshcolors::{ColorStorage, LayerError, LinearRgba, Mesh, MeshColors, Resolution, Rgba16, Rgba64F, SampleKey};

/// One `Rgba16` rounding.
const STEP: f64 = 0.5 / 65535.0;

fn mesh(subdivisions: u32) -> Arc<Mesh> {
    Arc::new(icosphere(subdivisions))
}

fn document(mesh: &Arc<Mesh>, log2: u8) -> MeshColors<Rgba16> {
    let r = Resolution::from_log2(log2).expect("resolution");
    MeshColors::new(mesh.clone(), r, LinearRgba::new(1.0, 1.0, 1.0, 1.0)).expect("colors")
}

fn random_color(rng: &mut SplitMix64) -> LinearRgba {
    LinearRgba::new(rng.unit(), rng.unit(), rng.unit(), rng.unit())
}

fn all_keys<S: ColorStorage>(colors: &MeshColors<S>) -> Vec<SampleKey> {
    let mut keys = Vec::new();
    colors.for_each_key(|k| keys.push(k));
    keys
}

/// The faces nearest to a point, `count` of them: a patch like a brush's.
fn patch(mesh: &Mesh, count: usize) -> Vec<u32> {
    let target = meshcolors::DVec3::new(0.3, 0.5, 0.81).normalize();
    let mut faces: Vec<(f64, u32)> = (0..mesh.face_count())
        .map(|f| {
            let [a, b, c] = mesh.face_positions(f);
            (((a + b + c) / 3.0).distance(target), u32::try_from(f).expect("face"))
        })
        .collect();
    faces.sort_by(|x, y| x.0.total_cmp(&y.0));
    let mut out: Vec<u32> = faces.into_iter().take(count).map(|x| x.1).collect();
    out.sort_unstable();
    out
}

/// Paints random colors on every sample of `faces` in `channel` of paint layer `id`.
fn paint_random(
    stack: &mut LayerStack,
    id: LayerId,
    doc: &MeshColors<Rgba16>,
    faces: &[u32],
    channel: Channel,
    opaque: bool,
    seed: u64,
) {
    let mut rng = SplitMix64(seed);
    let store = stack.layer_mut(id).expect("layer").paint_mut().expect("paint layer").get_mut(channel);
    for key in element_keys(doc, faces).expect("keys") {
        let mut c = random_color(&mut rng);
        if channel.is_scalar() {
            c = LinearRgba::new(c.0[0], c.0[0], c.0[0], c.0[3]);
        }
        if opaque {
            c.0[3] = 1.0;
        }
        store.set(doc, key, c).expect("set");
    }
}

fn max_difference(doc: &MeshColors<Rgba16>, a: &LayerStack, b: &LayerStack) -> f64 {
    let keys = all_keys(doc);
    Channel::ALL
        .iter()
        .flat_map(|&c| keys.iter().map(move |&k| (c, k)))
        .map(|(c, k)| a.value_at(doc, c, k).max_abs_diff(b.value_at(doc, c, k)))
        .fold(0.0, f64::max)
}

#[test]
fn sparse_samples_read_back_what_was_written_and_store_nothing_else() {
    let mesh = mesh(3);
    let doc = document(&mesh, 3);
    let faces = patch(&mesh, 12);
    let mut store = SparseSamples::transparent();
    let mut rng = SplitMix64(7);
    let keys = element_keys(&doc, &faces).expect("keys");
    let mut written = std::collections::HashMap::new();
    for &k in &keys {
        let c = random_color(&mut rng);
        store.set(&doc, k, c).expect("set");
        written.insert(k, Rgba16::from_linear(c).to_linear());
    }
    for k in all_keys(&doc) {
        let expected = written.get(&k).copied().unwrap_or(LinearRgba::ZERO);
        assert_eq!(store.get(&doc, k), expected, "{k:?}");
    }
    // Written elements hold every sample of theirs, once: exactly the keys of the patch.
    assert_eq!(store.sample_count(), keys.len() as u64);
    // The faces that see a written element: those sharing a vertex with the patch.
    assert_eq!(store.touched_faces(&mesh), neighbours(&mesh, &faces));
}

/// Faces sharing a vertex with `faces`.
fn neighbours(mesh: &Mesh, faces: &[u32]) -> Vec<u32> {
    let vs: Vec<u32> = faces.iter().flat_map(|&f| mesh.faces()[f as usize]).collect();
    meshcolors::faces_seeing(mesh, &vs, &[], &[])
}

#[test]
fn sparse_samples_refuse_bad_input() {
    let mesh = mesh(1);
    let doc = document(&mesh, 2);
    let mut store = SparseSamples::transparent();
    let nan = LinearRgba::new(f64::NAN, 0.0, 0.0, 1.0);
    assert!(store.set(&doc, SampleKey::Vertex(0), nan).is_err());
    assert!(store.set(&doc, SampleKey::Vertex(10_000), LinearRgba::ZERO).is_err());
    assert!(store.set(&doc, SampleKey::Face { face: 0, index: 99 }, LinearRgba::ZERO).is_err());
    assert!(store.is_empty());
}

/// A layer written at one resolution, read after the document refined some faces, reads
/// what dense `Rgba64F` mesh colors holding the same samples read after the same raise
/// (a raise is exact there); a write after the raise brings the element to the new
/// resolution and keeps what the others read.
#[test]
fn a_layer_follows_the_document_resolution_like_raised_mesh_colors() {
    let mesh = mesh(2);
    let mut doc = document(&mesh, 2);
    let mut reference =
        MeshColors::<Rgba64F>::new(mesh.clone(), Resolution::from_log2(2).expect("r"), LinearRgba::ZERO)
            .expect("colors");
    let faces = patch(&mesh, 40);
    let mut store = SparseSamples::transparent();
    let mut rng = SplitMix64(11);
    for key in element_keys(&doc, &faces).expect("keys") {
        let c = random_color(&mut rng);
        store.set(&doc, key, c).expect("set");
        reference.set(key, Rgba16::from_linear(c).to_linear()).expect("set");
    }
    let raised: Vec<(usize, Resolution)> =
        faces.iter().step_by(2).map(|&f| (f as usize, Resolution::from_log2(4).expect("r"))).collect();
    doc.set_resolutions(&raised).expect("raise");
    reference.set_resolutions(&raised).expect("raise");
    for k in all_keys(&doc) {
        let (got, want) = (store.get(&doc, k), reference.get(k).expect("key"));
        assert!(got.max_abs_diff(want) < 1e-12, "{k:?}: {got:?} vs {want:?}");
    }
    // Writing one sample of a raised face resamples its element (one rounding each).
    let face = raised[0].0 as u32;
    let key = SampleKey::Face { face, index: 5 };
    let c = LinearRgba::new(0.25, 0.5, 0.75, 1.0);
    store.set(&doc, key, c).expect("set");
    reference.set(key, c).expect("set");
    for k in all_keys(&doc) {
        let (got, want) = (store.get(&doc, k), reference.get(k).expect("key"));
        assert!(got.max_abs_diff(want) <= STEP + 1e-12, "{k:?}: {got:?} vs {want:?}");
    }
}

/// The composite of Normal layers against source-over written out here.
#[test]
fn normal_layers_composite_by_source_over() {
    let mesh = mesh(2);
    let doc = document(&mesh, 3);
    let mut stack = LayerStack::default();
    let a = stack.add_paint("a", None).expect("add");
    let b = stack.add_paint("b", None).expect("add");
    paint_random(&mut stack, a, &doc, &patch(&mesh, 60), Channel::BaseColor, false, 1);
    paint_random(&mut stack, b, &doc, &patch(&mesh, 30), Channel::BaseColor, false, 2);
    paint_random(&mut stack, a, &doc, &patch(&mesh, 60), Channel::Roughness, false, 3);
    stack.layer_mut(b).expect("b").set_opacity(0.7).expect("opacity");
    stack.layer_mut(a).expect("a").set_channel_opacity(Channel::Roughness, 0.4).expect("opacity");
    let over = |below: [f64; 4], above: [f64; 4], w: f64| {
        let a_s = above[3] * w;
        let a_o = a_s + (1.0 - a_s) * below[3];
        let mut out = [0.0, 0.0, 0.0, a_o];
        if a_o > 0.0 {
            for i in 0..3 {
                out[i] = (a_s * above[i] + (1.0 - a_s) * below[3] * below[i]) / a_o;
            }
        }
        out
    };
    let layer_value = |id: LayerId, channel: Channel, k: SampleKey| {
        stack
            .layer(id)
            .expect("layer")
            .paint()
            .expect("paint")
            .get(channel)
            .map_or(LinearRgba::ZERO, |s| s.get(&doc, k))
    };
    for k in all_keys(&doc) {
        let want = over(
            over([1.0; 4], layer_value(a, Channel::BaseColor, k).0, 1.0),
            layer_value(b, Channel::BaseColor, k).0,
            0.7,
        );
        let got = stack.value_at(&doc, Channel::BaseColor, k);
        assert!(got.max_abs_diff(LinearRgba(want)) < 1e-12, "{k:?}");
        // A scalar over an opaque backdrop mixes linearly by its coverage.
        let r = layer_value(a, Channel::Roughness, k);
        let want = 0.5 + 0.4 * r.0[3] * (r.0[0] - 0.5);
        assert!((stack.value_at(&doc, Channel::Roughness, k).0[0] - want).abs() < 1e-12, "{k:?}");
    }
}

/// A stack with every kind of layer: an opaque background, a translucent paint layer of
/// `mode`, a masked fill layer, a group of two paint layers.
fn busy_stack(mesh: &Arc<Mesh>, doc: &MeshColors<Rgba16>, mode: LayerBlend) -> (LayerStack, [LayerId; 4]) {
    let mut stack = LayerStack::default();
    let background = stack.add_paint("background", None).expect("add");
    for c in Channel::ALL {
        paint_random(&mut stack, background, doc, &patch(mesh, mesh.face_count()), c, true, 10 + c.index() as u64);
    }
    let paint = stack.add_paint("paint", None).expect("add");
    for c in [Channel::BaseColor, Channel::Metallic, Channel::Height] {
        paint_random(&mut stack, paint, doc, &patch(mesh, mesh.face_count() / 3), c, false, 20 + c.index() as u64);
    }
    stack.layer_mut(paint).expect("paint").blend = mode;
    stack.layer_mut(paint).expect("paint").set_opacity(0.8).expect("opacity");
    let fill = stack
        .add_fill(
            "fill",
            Material {
                base_color: LinearRgba::new(0.9, 0.2, 0.1, 1.0),
                roughness: 0.1,
                metallic: 1.0,
                emissive: [0.3, 0.6, 0.0],
                height: 0.7,
            },
            None,
        )
        .expect("add");
    let mut mask = Mask::black();
    mask.fill_faces(doc, &patch(mesh, mesh.face_count() / 5), 0.6).expect("mask");
    stack.layer_mut(fill).expect("fill").mask = Some(mask);
    stack.layer_mut(fill).expect("fill").blend = LayerBlend::Overlay;
    let group = stack.add_group("group", None).expect("add");
    let g1 = stack.add_paint("g1", None).expect("add");
    let g2 = stack.add_paint("g2", None).expect("add");
    paint_random(&mut stack, g1, doc, &patch(mesh, mesh.face_count() / 4), Channel::BaseColor, false, 31);
    paint_random(&mut stack, g2, doc, &patch(mesh, mesh.face_count() / 8), Channel::BaseColor, false, 32);
    stack.layer_mut(g2).expect("g2").blend = LayerBlend::Multiply;
    stack.move_to(g1, Some(group), 0).expect("move");
    stack.move_to(g2, Some(group), 1).expect("move");
    stack.layer_mut(group).expect("group").blend = LayerBlend::Screen;
    (stack, [background, paint, fill, group])
}

#[test]
fn hidden_opacity_zero_and_disabled_layers_change_nothing() {
    let mesh = mesh(2);
    let doc = document(&mesh, 2);
    for mode in [LayerBlend::Normal, LayerBlend::Multiply, LayerBlend::Hue, LayerBlend::Difference] {
        let (stack, ids) = busy_stack(&mesh, &doc, mode);
        for &id in &ids[1..] {
            let mut without = stack.clone();
            without.remove(id).expect("remove");
            let mut hidden = stack.clone();
            hidden.layer_mut(id).expect("layer").visible = false;
            assert_eq!(max_difference(&doc, &hidden, &without), 0.0, "{mode:?} {id:?} hidden");
            let mut clear = stack.clone();
            clear.layer_mut(id).expect("layer").set_opacity(0.0).expect("opacity");
            assert_eq!(max_difference(&doc, &clear, &without), 0.0, "{mode:?} {id:?} opacity 0");
            let mut disabled = stack.clone();
            disabled.layer_mut(id).expect("layer").channels = ChannelSet::NONE;
            assert_eq!(max_difference(&doc, &disabled, &without), 0.0, "{mode:?} {id:?} no channel");
            // And each of them did change something, so the comparison means something.
            assert!(max_difference(&doc, &stack, &without) > 0.01, "{mode:?} {id:?} changes nothing");
        }
    }
}

#[test]
fn a_layer_changes_no_face_outside_its_affected_faces() {
    let mesh = mesh(2);
    let doc = document(&mesh, 2);
    let (stack, ids) = busy_stack(&mesh, &doc, LayerBlend::Screen);
    for &id in &ids[1..] {
        let affected = stack.affected_faces(id, &mesh).expect("faces");
        assert!(affected.len() < mesh.face_count(), "{id:?} affects every face");
        let mut without = stack.clone();
        without.remove(id).expect("remove");
        let outside: Vec<u32> = (0..mesh.face_count() as u32).filter(|f| affected.binary_search(f).is_err()).collect();
        for k in element_keys(&doc, &outside).expect("keys") {
            for c in Channel::ALL {
                assert_eq!(stack.value_at(&doc, c, k), without.value_at(&doc, c, k), "{id:?} {k:?} {c:?}");
            }
        }
    }
}

#[test]
fn merge_down_keeps_the_composite_where_the_rules_say() {
    let mesh = mesh(2);
    let doc = document(&mesh, 2);
    // A Normal layer onto a translucent Normal layer: source-over is associative.
    let (stack, [_, paint, fill, _]) = busy_stack(&mesh, &doc, LayerBlend::Normal);
    let mut normal_fill = stack.clone();
    normal_fill.layer_mut(fill).expect("fill").blend = LayerBlend::Normal;
    let mut merged_fill = normal_fill.clone();
    merged_fill.merge_down(fill, &doc).expect("merge");
    assert_eq!(merged_fill.layers().len(), normal_fill.layers().len() - 1);
    let error = max_difference(&doc, &normal_fill, &merged_fill);
    // The merged samples are rounded once, then composited over an opaque backdrop.
    assert!(error <= 2.0 * STEP + 1e-12, "normal onto normal: {error}");
    // Any mode onto the opaque background.
    for mode in LayerBlend::ALL {
        let (stack, [_, paint, _, _]) = busy_stack(&mesh, &doc, mode);
        let mut merged = stack.clone();
        let id = merged.merge_down(paint, &doc).expect("merge");
        assert_eq!(merged.layer(id).expect("merged").blend, LayerBlend::Normal);
        let error = max_difference(&doc, &stack, &merged);
        assert!(error <= 2.0 * STEP + 1e-12, "{mode:?} onto the opaque background: {error}");
    }
    let mut bottom = stack.clone();
    assert!(matches!(bottom.merge_down(bottom.layers()[0].id(), &doc), Err(LayerError::NothingBelow { .. })));
    bottom.layer_mut(paint).expect("paint").visible = false;
    assert!(matches!(bottom.merge_down(paint, &doc), Err(LayerError::Hidden { .. })));
}

#[test]
fn flatten_keeps_the_composite() {
    let mesh = mesh(2);
    let doc = document(&mesh, 2);
    for mode in [LayerBlend::Normal, LayerBlend::ColorBurn, LayerBlend::Luminosity] {
        let (stack, _) = busy_stack(&mesh, &doc, mode);
        let mut flat = stack.clone();
        flat.flatten(&doc).expect("flatten");
        assert_eq!(flat.layers().len(), 1);
        let error = max_difference(&doc, &stack, &flat);
        assert!(error <= STEP + 1e-12, "{mode:?}: {error}");
    }
}

#[test]
fn a_group_of_normal_layers_equals_its_layers() {
    let mesh = mesh(2);
    let doc = document(&mesh, 2);
    let (mut stack, [_, _, _, group]) = busy_stack(&mesh, &doc, LayerBlend::Normal);
    stack.layer_mut(group).expect("group").blend = LayerBlend::Normal;
    let LayerContent::Group(children) = &stack.layer(group).expect("group").content else { panic!("a group") };
    let children: Vec<LayerId> = children.iter().map(meshcolors::layers::Layer::id).collect();
    for &c in &children {
        stack.layer_mut(c).expect("child").blend = LayerBlend::Normal;
    }
    let mut flat = stack.clone();
    for (i, &c) in children.iter().enumerate() {
        flat.move_to(c, None, 3 + i).expect("move out");
    }
    flat.remove(group).expect("remove");
    let error = max_difference(&doc, &stack, &flat);
    assert!(error < 1e-12, "{error}");
    // With a group blend mode that is not Normal, isolation matters: the two differ.
    stack.layer_mut(group).expect("group").blend = LayerBlend::Multiply;
    assert!(max_difference(&doc, &stack, &flat) > 0.01);
    // A group cannot go into itself or its own layers.
    assert!(matches!(stack.move_to(group, Some(group), 0), Err(LayerError::NotAGroup { .. })));
    assert!(matches!(stack.move_to(group, Some(children[0]), 0), Err(LayerError::NotAGroup { .. })));
}

#[test]
fn duplicate_reorder_and_remove() {
    let mesh = mesh(2);
    let doc = document(&mesh, 2);
    let (stack, [background, paint, fill, _]) = busy_stack(&mesh, &doc, LayerBlend::Multiply);
    let mut dup = stack.clone();
    let copy = dup.duplicate(paint).expect("duplicate");
    assert_ne!(copy, paint);
    assert_eq!(dup.layers()[2].id(), copy);
    assert_eq!(dup.layer(copy).expect("copy").paint(), dup.layer(paint).expect("paint").paint());
    assert!(max_difference(&doc, &stack, &dup) > 0.01, "a multiplied copy darkens");
    dup.remove(copy).expect("remove");
    assert_eq!(max_difference(&doc, &stack, &dup), 0.0);
    // Moving the multiply layer above the fill changes the composite; moving it back restores it.
    let mut moved = stack.clone();
    moved.move_to(paint, None, 2).expect("move");
    assert_eq!(moved.layers()[1].id(), fill);
    assert!(max_difference(&doc, &stack, &moved) > 0.001);
    moved.move_to(paint, None, 1).expect("move back");
    assert_eq!(moved, stack);
    assert!(matches!(moved.remove(LayerId(999)), Err(LayerError::UnknownLayer { id: 999 })));
    assert!(moved.layer_mut(background).expect("b").set_opacity(f64::NAN).is_err());
    assert!(moved.layer_mut(background).expect("b").set_opacity(1.5).is_err());
    let bad = Material { roughness: 2.0, ..Material::default() };
    assert!(matches!(moved.add_fill("bad", bad, None), Err(LayerError::InvalidMaterial)));
    assert_eq!(moved, stack, "refused operations change nothing");
}

#[test]
fn applying_a_mask_keeps_the_composite() {
    let mesh = mesh(2);
    let doc = document(&mesh, 2);
    let (mut stack, [_, paint, fill, _]) = busy_stack(&mesh, &doc, LayerBlend::SoftLight);
    let mut mask = Mask::white();
    mask.fill_faces(&doc, &patch(&mesh, 50), 0.25).expect("mask");
    mask.inverted = true;
    stack.layer_mut(paint).expect("paint").mask = Some(mask);
    for id in [paint, fill] {
        let mut applied = stack.clone();
        applied.layer_mut(id).expect("layer").apply_mask(&doc).expect("apply");
        assert!(applied.layer(id).expect("layer").mask.is_none());
        let error = max_difference(&doc, &stack, &applied);
        assert!(error <= 2.0 * STEP + 1e-12, "{id:?}: {error}");
    }
    assert!(Mask::white().fill_faces(&doc, &[0], f64::NAN).is_err());
}

#[test]
fn composite_faces_writes_what_value_at_computes() {
    let mesh = mesh(2);
    let mut display = document(&mesh, 3);
    let (stack, _) = busy_stack(&mesh, &display, LayerBlend::Exclusion);
    let faces = patch(&mesh, 25);
    for channel in Channel::ALL {
        stack.composite_faces(channel, &mut display, &faces).expect("composite");
        for k in element_keys(&display, &faces).expect("keys") {
            let mut want = stack.value_at(&display, channel, k);
            if channel.is_scalar() {
                want.0[3] = 1.0;
            }
            assert_eq!(display.get(k).expect("key"), Rgba16::from_linear(want).to_linear(), "{channel:?} {k:?}");
        }
    }
}

/// A layer painted on 1 % of the faces (a patch, as a brush paints) against the same layer
/// painted everywhere: the issue's target is 2 %.
#[test]
fn a_layer_on_one_percent_of_the_faces_costs_under_two_percent() {
    let mesh = mesh(6);
    let doc = document(&mesh, 3);
    let mut rng = SplitMix64(5);
    let mut fill = |faces: &[u32]| {
        let mut store = SparseSamples::transparent();
        for k in element_keys(&doc, faces).expect("keys") {
            store.set(&doc, k, random_color(&mut rng)).expect("set");
        }
        store
    };
    let full = fill(&patch(&mesh, mesh.face_count()));
    let one_percent = fill(&patch(&mesh, mesh.face_count() / 100));
    let ratio = one_percent.heap_bytes() as f64 / full.heap_bytes() as f64;
    assert!(ratio <= 0.02, "{ratio}");
    assert!(full.sample_count() == doc.sample_count());
}
