//! The painting engine: picking, stamps, strokes, blend modes, symmetry, adaptive
//! resolution, coarsening, and undo/redo.

mod support;

use meshcolors::lattice::lattice_points;
use std::collections::HashMap;
use std::sync::Arc;

use meshcolors::paint::{BlendMode, Brush, Bvh, Canvas, CanvasSettings, FillTarget, History, Ray, Symmetry};
use meshcolors::{
    AtlasFrame, Barycentric, ColorStorage, DVec3, Filter, LinearRgba, Mesh, MeshColors, Resolution, Rgba16, SampleKey,
    procedural,
};
use support::{Rng, bary_position, sample_position};

fn canvas(mesh: Mesh, r: u32, fill: LinearRgba) -> Canvas {
    let colors =
        MeshColors::<Rgba16>::new(Arc::new(mesh), Resolution::from_segments(u64::from(r)).unwrap(), fill).unwrap();
    Canvas::new(colors).unwrap()
}

/// Every stored sample as (key, value), plus every resolution.
fn state(c: &Canvas) -> (Vec<(SampleKey, Rgba16)>, Vec<Resolution>, Vec<Resolution>) {
    let colors = c.colors();
    let mut out = Vec::new();
    colors.for_each_key(|k| out.push((k, Rgba16::from_linear(colors.get(k).unwrap()))));
    (out, colors.face_resolutions().to_vec(), colors.edge_resolutions().to_vec())
}

#[test]
fn picking_agrees_with_brute_force_and_never_loses_hits_at_edges() {
    let mut rng = Rng::new(1);
    for mesh in
        [support::bunny(), procedural::icosphere(3), support::soup(&mut rng, 30, 80), support::holey_grid(&mut rng, 6)]
    {
        let bvh = Bvh::new(&mesh);
        let (lo, hi) = mesh.bounding_box();
        let size = (hi - lo).length();
        let normals = mesh.vertex_normals();
        for i in 0..600 {
            let random_origin = lo
                + (hi - lo) * DVec3::new(rng.f64(), rng.f64(), rng.f64())
                + DVec3::new(rng.f64() - 0.5, rng.f64() - 0.5, rng.f64() - 0.5) * 3.0 * size;
            // Aim at random points, and at vertices and edge points (rays through shared
            // edges) from in front of the surface there, within 45 degrees of its normal.
            let (target, origin) = match i % 3 {
                0 => (lo + (hi - lo) * DVec3::new(rng.f64(), rng.f64(), rng.f64()), random_origin),
                k => {
                    let f = mesh.faces()[rng.below(mesh.face_count() as u64) as usize];
                    let (a, b) = (f[rng.below(3) as usize] as usize, f[rng.below(3) as usize] as usize);
                    let t = if k == 1 || a == b { 0.0 } else { rng.f64() };
                    let target = mesh.positions()[a].lerp(mesh.positions()[b], t);
                    let n = normals[a].lerp(normals[b], t).try_normalize().unwrap_or(DVec3::Z);
                    let wobble = DVec3::new(rng.f64() - 0.5, rng.f64() - 0.5, rng.f64() - 0.5);
                    let dir = (n + (wobble - n * wobble.dot(n)) * 1.4).normalize();
                    (target, target + dir * size * (0.5 + rng.f64()))
                }
            };
            let ray = Ray { origin, direction: target - origin };
            let fast = bvh.intersect(&mesh, &ray);
            let slow = Bvh::intersect_brute_force(&mesh, &ray);
            assert_eq!(fast.map(|h| (h.face, h.t)), slow.map(|h| (h.face, h.t)), "ray {i}");
            if i % 3 != 0 && mesh.edge_kind_counts().2 == 0 && mesh.edge_kind_counts().0 == 0 {
                // The target is on a closed surface, seen from outside: something is hit no later than it.
                let hit = fast.unwrap_or_else(|| panic!("ray {i} through a vertex or an edge found no face"));
                assert!(hit.t <= 1.0 + 1e-9, "ray {i}: first hit at t = {} beyond the surface point", hit.t);
            }
            if let Some(h) = fast {
                // The hit point lies on the face it names.
                let p = bary_position(&mesh, h.face as usize, h.bary);
                assert!(p.distance(h.position) <= 1e-9 * size.max(1.0), "ray {i}: hit point off its face");
            }
        }
        // Degenerate rays are no hit, not a panic.
        assert!(bvh.intersect(&mesh, &Ray { origin: DVec3::ZERO, direction: DVec3::ZERO }).is_none());
        assert!(bvh.intersect(&mesh, &Ray { origin: DVec3::splat(f64::NAN), direction: DVec3::X }).is_none());
    }
}

#[test]
fn picking_handles_slivers_and_zero_area_faces() {
    let positions = vec![DVec3::ZERO, DVec3::X, DVec3::new(0.5, 1e-13, 0.0), DVec3::new(2.0, 0.0, 0.0), DVec3::Y];
    let mesh = Mesh::new(positions, vec![[0, 1, 2], [0, 1, 3], [0, 1, 4]]).unwrap();
    let bvh = Bvh::new(&mesh);
    // Through the sliver's plane from above: only the real triangle can be hit.
    let hit = bvh.intersect(&mesh, &Ray { origin: DVec3::new(0.3, 0.3, 1.0), direction: DVec3::NEG_Z }).unwrap();
    assert_eq!(hit.face, 2);
    // Grazing along the zero-area face's line: no hit on it, no panic.
    let _ = bvh.intersect(&mesh, &Ray { origin: DVec3::new(-1.0, 0.0, 0.0), direction: DVec3::X });
}

#[test]
fn a_stamp_changes_only_samples_within_its_radius() {
    let mesh = support::bunny();
    let (lo, hi) = mesh.bounding_box();
    let mut c = canvas(mesh, 8, LinearRgba::new(1.0, 1.0, 1.0, 1.0));
    c.settings.adaptive_cap = None;
    let before = c.colors().clone();
    let mid = (lo + hi) * 0.5;
    let hit = c.pick(&Ray { origin: DVec3::new(mid.x, mid.y, hi.z + 10.0), direction: DVec3::NEG_Z }).unwrap();
    let brush = Brush { radius: 0.4, hardness: 0.3, flow: 1.0, normal_cutoff: None, ..Brush::default() };
    c.begin_stroke(brush, 0.0).unwrap();
    let edit = c.stamp(hit.position, c.surface_normal(hit.face, hit.bary), 1.0).unwrap();
    c.end_stroke().unwrap();
    let (mut changed, mut inside) = (0, 0);
    before.for_each_key(|k| {
        let p = sample_position(&before, k);
        let d = p.distance(hit.position);
        if before.get(k).unwrap() != c.colors().get(k).unwrap() {
            changed += 1;
            assert!(d <= 0.4 + 1e-12, "{k:?} at distance {d} changed");
        } else if d < 0.4 * 0.3 {
            panic!("{k:?} at distance {d}, inside the hard core, did not change");
        }
        if d <= 0.4 {
            inside += 1;
        }
    });
    assert!(changed > 10 && changed <= inside, "{changed} changed, {inside} inside");
    // The edit names every face that sees a changed sample.
    for f in 0..before.mesh().face_count() {
        let r = before.face_resolution(f).segments();
        let same = lattice_points(r).all(|(a, b)| before.lattice_value(f, a, b) == c.colors().lattice_value(f, a, b));
        assert!(same || edit.faces.binary_search(&(f as u32)).is_ok(), "face {f} changed but is not in the edit");
    }
}

#[test]
fn mirror_symmetry_paints_mirrored_samples_identically() {
    let mesh = procedural::icosphere(3);
    let mut c = canvas(mesh, 4, LinearRgba::new(0.2, 0.2, 0.2, 1.0));
    c.settings.adaptive_cap = None;
    c.settings.symmetry = Symmetry { x: true, ..Symmetry::default() };
    let brush = Brush { radius: 0.3, hardness: 0.2, flow: 0.7, normal_cutoff: None, ..Brush::default() };
    c.begin_stroke(brush, 0.0).unwrap();
    let p = DVec3::new(0.6, 0.5, 0.62).normalize();
    c.stroke_to(p, p, 1.0).unwrap();
    c.stroke_to(DVec3::new(0.7, 0.2, 0.7).normalize(), p, 0.8).unwrap();
    c.end_stroke().unwrap();
    let colors = c.colors();
    let quant = |p: DVec3| ((p.x * 1e9).round() as i64, (p.y * 1e9).round() as i64, (p.z * 1e9).round() as i64);
    let mut by_position: HashMap<(i64, i64, i64), LinearRgba> = HashMap::new();
    colors.for_each_key(|k| {
        by_position.insert(quant(sample_position(colors, k)), colors.get(k).unwrap());
    });
    let mut painted = 0;
    for (&(x, y, z), &value) in &by_position {
        let mirror = by_position.get(&(-x, y, z)).expect("the icosphere is mirror-symmetric in x");
        assert!(value.max_abs_diff(*mirror) <= 1.0 / 65535.0, "({x}, {y}, {z}): {value:?} vs {mirror:?}");
        if value.0[0] > 0.25 {
            painted += 1;
        }
    }
    assert!(painted > 20);
}

#[test]
fn a_hard_stroke_across_many_faces_leaves_no_gaps_and_no_darker_joins() {
    for opacity in [1.0, 0.5] {
        let mesh = procedural::grid(12, 4, 0.25);
        let mut c = canvas(mesh, 1, LinearRgba::new(0.0, 0.0, 1.0, 1.0));
        c.settings.adaptive_cap = Some(Resolution::from_segments(64).unwrap());
        let (r, spacing) = (0.2, 0.5);
        let brush = Brush {
            radius: r,
            hardness: 1.0,
            flow: 1.0,
            opacity,
            spacing,
            normal_cutoff: None,
            color: LinearRgba::new(1.0, 0.0, 0.0, 1.0),
            ..Brush::default()
        };
        c.begin_stroke(brush, 0.0).unwrap();
        let (y, z) = (0.5, 0.0);
        for i in 0..=30 {
            let x = 0.2 + 2.6 * f64::from(i) / 30.0;
            c.stroke_to(DVec3::new(x, y, z), DVec3::Z, 1.0).unwrap();
        }
        c.end_stroke().unwrap();
        let expected = LinearRgba::new(0.0, 0.0, 1.0, 1.0).lerp(LinearRgba::new(1.0, 0.0, 0.0, 1.0), opacity);
        // Discs of radius r every spacing * r along the line cover a band of half-width
        // r * sqrt(1 - (spacing / 2)^2); points one sample spacing inside it interpolate only
        // painted samples.
        let band = r * (1.0 - (spacing / 2.0) * (spacing / 2.0)).sqrt();
        let colors = c.colors();
        let mesh = colors.mesh().clone();
        let bvh = Bvh::new(&mesh);
        let mut checked = 0;
        for i in 0..400 {
            for j in 0..9 {
                let x = 0.4 + 2.2 * f64::from(i) / 399.0;
                let finest = 0.25 / 64.0 * 2.0;
                let offset = (band - 2.0 * finest) * (f64::from(j) / 4.0 - 1.0);
                let hit = bvh
                    .intersect(&mesh, &Ray { origin: DVec3::new(x, y + offset, 1.0), direction: DVec3::NEG_Z })
                    .unwrap();
                let got = colors.eval(hit.face as usize, hit.bary, Filter::Linear).unwrap();
                assert!(
                    got.max_abs_diff(expected) <= 1.0 / 65535.0,
                    "opacity {opacity}: gap or dark join at ({x}, {}): {got:?}",
                    y + offset
                );
                checked += 1;
            }
        }
        assert_eq!(checked, 3600);
    }
}

#[test]
fn flow_accumulates_towards_opacity_and_never_beyond() {
    let mut c = canvas(procedural::grid(4, 4, 0.25), 8, LinearRgba::new(0.0, 0.0, 0.0, 1.0));
    c.settings.adaptive_cap = None;
    let brush = Brush {
        radius: 0.3,
        hardness: 0.0,
        flow: 0.2,
        opacity: 0.6,
        normal_cutoff: None,
        color: LinearRgba::new(1.0, 1.0, 1.0, 1.0),
        ..Brush::default()
    };
    c.begin_stroke(brush, 0.0).unwrap();
    let center = DVec3::new(0.5, 0.5, 0.0);
    let key = SampleKey::Vertex(2 * 5 + 2); // the grid vertex at (0.5, 0.5)
    let mut last = 0.0;
    for _ in 0..60 {
        c.stamp(center, DVec3::Z, 1.0).unwrap();
        let v = c.colors().get(key).unwrap().0[0];
        assert!(v >= last - 1e-9 && v <= 0.6 + 1e-4, "{v} after {last}");
        last = v;
    }
    assert!((last - 0.6).abs() < 1e-3, "{last} should approach the opacity 0.6");
    c.end_stroke().unwrap();
}

#[test]
fn blend_modes_do_what_they_say() {
    let white = LinearRgba::new(1.0, 1.0, 1.0, 1.0);
    let hard = Brush { radius: 0.3, hardness: 1.0, flow: 1.0, opacity: 1.0, normal_cutoff: None, ..Brush::default() };
    let center = DVec3::new(0.5, 0.5, 0.0);
    let key = SampleKey::Vertex(2 * 5 + 2);
    // Multiply by half grey halves the color.
    let mut c = canvas(procedural::grid(4, 4, 0.25), 4, LinearRgba::new(0.8, 0.6, 0.4, 1.0));
    c.settings.adaptive_cap = None;
    c.begin_stroke(Brush { mode: BlendMode::Multiply, color: LinearRgba::new(0.5, 0.5, 0.5, 1.0), ..hard }, 0.0)
        .unwrap();
    c.stamp(center, DVec3::Z, 1.0).unwrap();
    assert!(c.colors().get(key).unwrap().max_abs_diff(LinearRgba::new(0.4, 0.3, 0.2, 1.0)) <= 1e-4);
    // Erase paints back to the base color.
    c.settings.base_color = white;
    c.begin_stroke(Brush { mode: BlendMode::Erase, ..hard }, 0.0).unwrap();
    c.stamp(center, DVec3::Z, 1.0).unwrap();
    assert!(c.colors().get(key).unwrap().max_abs_diff(white) <= 1e-4);
    // Eyedropper at the stamp: the painted color.
    let hit = c.pick(&Ray { origin: DVec3::new(0.5, 0.5, 1.0), direction: DVec3::NEG_Z }).unwrap();
    assert!(c.eyedropper(hit.face, hit.bary).unwrap().max_abs_diff(white) <= 1e-4);
    c.end_stroke().unwrap();

    // Blur lowers the variance of noisy colors under the brush.
    let mut rng = Rng::new(5);
    let mut noisy = canvas(procedural::grid(4, 4, 0.25), 8, LinearRgba::ZERO);
    noisy.settings.adaptive_cap = None;
    let mut keys = Vec::new();
    noisy.colors().for_each_key(|k| keys.push(k));
    let mut base = noisy.colors().clone();
    for &k in &keys {
        base.set(k, rng.color()).unwrap();
    }
    let mut noisy = Canvas::new(base).unwrap();
    noisy.settings.adaptive_cap = None;
    let variance = |c: &Canvas| {
        let vals: Vec<f64> = keys
            .iter()
            .filter(|&&k| sample_position(c.colors(), k).distance(center) < 0.15)
            .map(|&k| c.colors().get(k).unwrap().0[0])
            .collect();
        let mean = vals.iter().sum::<f64>() / vals.len() as f64;
        vals.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / vals.len() as f64
    };
    let v0 = variance(&noisy);
    noisy.begin_stroke(Brush { mode: BlendMode::Blur, hardness: 0.8, ..hard }, 0.0).unwrap();
    for _ in 0..3 {
        noisy.stamp(center, DVec3::Z, 1.0).unwrap();
    }
    noisy.end_stroke().unwrap();
    assert!(variance(&noisy) < 0.5 * v0, "blur: variance {} from {v0}", variance(&noisy));

    // Smudge drags red into blue along the stroke.
    let mut s = canvas(procedural::grid(8, 2, 0.25), 4, LinearRgba::new(0.0, 0.0, 1.0, 1.0));
    s.settings.adaptive_cap = None;
    s.fill(
        FillTarget::Region { face: 0, bary: Barycentric::CENTROID, tolerance: 0.0 },
        LinearRgba::new(1.0, 0.0, 0.0, 1.0),
        1.0,
    )
    .unwrap();
    let red_face_edge = 0.25;
    s.begin_stroke(
        Brush {
            mode: BlendMode::Smudge,
            radius: 0.2,
            hardness: 0.5,
            flow: 0.8,
            spacing: 0.2,
            normal_cutoff: None,
            ..Brush::default()
        },
        0.0,
    )
    .unwrap();
    for i in 0..=20 {
        s.stroke_to(DVec3::new(0.1 + 0.8 * f64::from(i) / 20.0, 0.25, 0.0), DVec3::Z, 1.0).unwrap();
    }
    s.end_stroke().unwrap();
    let hit = s.pick(&Ray { origin: DVec3::new(red_face_edge + 0.3, 0.25, 1.0), direction: DVec3::NEG_Z }).unwrap();
    let c = s.colors().eval(hit.face as usize, hit.bary, Filter::Linear).unwrap();
    assert!(c.0[0] > 0.05, "smudge carried no red to x = {}: {c:?}", red_face_edge + 0.3);
}

#[test]
fn smudge_along_an_edge_keeps_it_and_across_it_drags_one_side_into_the_other() {
    // A 3 x 3 grid at R = 8, red left of x = 1.5 and blue right of it. A painter's smudge
    // drags the surface along the stroke: along the edge the colors behind the brush are the
    // same as under it, so both sides keep their color (it used to move every sample under
    // the brush towards their mean: the edge washed out to purple 0.4 wide); across the edge
    // it carries red into the blue, and the red it carries stays red, not a mix.
    let red = LinearRgba::new(1.0, 0.0, 0.0, 1.0);
    let blue = LinearRgba::new(0.0, 0.0, 1.0, 1.0);
    let setup = || {
        let c = canvas(procedural::grid(12, 12, 0.25), 8, blue);
        let mut colors = c.colors().clone();
        let mut keys = Vec::new();
        colors.for_each_key(|k| keys.push(k));
        for k in keys {
            if sample_position(&colors, k).x < 1.5 - 1e-9 {
                colors.set(k, red).unwrap();
            }
        }
        let mut c = Canvas::new(colors).unwrap();
        c.settings.adaptive_cap = None;
        c
    };
    let brush = Brush {
        mode: BlendMode::Smudge,
        radius: 0.4,
        hardness: 0.6,
        flow: 0.8,
        spacing: 0.2,
        normal_cutoff: None,
        ..Brush::default()
    };
    let stroke = |c: &mut Canvas, from: DVec3, to: DVec3| {
        c.begin_stroke(brush, 0.0).unwrap();
        for i in 0..=40 {
            c.stroke_to(from.lerp(to, f64::from(i) / 40.0), DVec3::Z, 1.0).unwrap();
        }
        c.end_stroke().unwrap();
    };
    let samples = |c: &Canvas| {
        let mut out = Vec::new();
        c.colors().for_each_key(|k| out.push((sample_position(c.colors(), k), c.colors().get(k).unwrap())));
        out
    };
    // Along the edge.
    let mut along = setup();
    stroke(&mut along, DVec3::new(1.5, 0.4, 0.0), DVec3::new(1.5, 2.6, 0.0));
    let mut worst = 0.0f64;
    for (p, v) in samples(&along) {
        if (1.0..=2.0).contains(&p.y) && (p.x - 1.5).abs() >= 0.1 && (p.x - 1.5).abs() <= 0.4 {
            worst = worst.max(v.max_abs_diff(if p.x < 1.5 { red } else { blue }));
        }
    }
    assert!(worst < 0.1, "a smudge along the edge changed a sample 0.1 to 0.4 from it by {worst}");
    // Across it: red reaches into the blue, as red (little blue mixed in where it is most red).
    let mut across = setup();
    stroke(&mut across, DVec3::new(0.9, 1.5, 0.0), DVec3::new(2.1, 1.5, 0.0));
    let ahead: Vec<LinearRgba> = samples(&across)
        .into_iter()
        .filter(|(p, _)| (p.y - 1.5).abs() <= 0.05 && (1.65..=1.9).contains(&p.x))
        .map(|(_, v)| v)
        .collect();
    assert!(!ahead.is_empty());
    let reddest = ahead.iter().map(|v| v.0[0]).fold(0.0, f64::max);
    assert!(reddest > 0.5, "the smudge carried red {reddest} at most 0.15 to 0.4 past the edge");
}

#[test]
fn adaptive_refinement_is_exact_and_coarsening_stays_within_its_bound() {
    let mut rng = Rng::new(7);
    let mesh = support::bunny();
    let mut c = canvas(mesh, 2, LinearRgba::ZERO);
    let mut keys = Vec::new();
    c.colors().for_each_key(|k| keys.push(k));
    let mut base = c.colors().clone();
    for &k in &keys {
        base.set(k, rng.color()).unwrap();
    }
    c = Canvas::new(base).unwrap();
    c.settings.adaptive_cap = Some(Resolution::from_segments(32).unwrap());
    let before = c.colors().clone();
    // A zero-flow stamp refines without painting.
    let (lo, hi) = before.mesh().bounding_box();
    let mid = (lo + hi) * 0.5;
    let hit = c.pick(&Ray { origin: DVec3::new(mid.x, mid.y, hi.z + 10.0), direction: DVec3::NEG_Z }).unwrap();
    c.begin_stroke(Brush { radius: 0.5, hardness: 0.9, flow: 0.0, normal_cutoff: None, ..Brush::default() }, 0.0)
        .unwrap();
    let edit = c.stamp(hit.position, DVec3::Z, 1.0).unwrap();
    c.end_stroke().unwrap();
    let report = edit.resolution.expect("the hard brush needs finer samples");
    assert!(report.faces_changed > 0 && report.samples_after > report.samples_before);
    // The report counts each refined face once.
    let refined =
        (0..before.mesh().face_count()).filter(|&f| before.face_resolution(f) != c.colors().face_resolution(f)).count();
    assert_eq!(report.faces_changed, refined, "{report:?}");
    assert_eq!(report.samples_after, c.colors().sample_count());
    let mut worst = 0.0f64;
    for f in 0..before.mesh().face_count() {
        for _ in 0..6 {
            let b = rng.bary();
            worst = worst.max(before.eval_linear(f, b).max_abs_diff(c.colors().eval_linear(f, b)));
        }
    }
    assert!(worst <= Rgba16::ROUND_TRIP_ERROR + 1e-12, "refinement moved a color by {worst}");

    // Coarsening: smooth colors at a high resolution come down, within the bound.
    let mut smooth =
        MeshColors::<Rgba16>::new(Arc::new(support::bunny()), Resolution::from_segments(16).unwrap(), LinearRgba::ZERO)
            .unwrap();
    smooth
        .fill_with(|p| LinearRgba::new(0.5 + 0.3 * p.x.sin(), 0.5 + 0.3 * p.y.cos(), 0.5, 1.0))
        .expect("a finite field");
    let original = smooth.clone();
    let mut c = Canvas::new(smooth).unwrap();
    let tol = 2e-3;
    let edit = c.optimise(tol).unwrap();
    let report = edit.resolution.expect("smooth colors coarsen");
    assert!(report.samples_after < report.samples_before / 4, "{report:?}");
    let coarsened = (0..original.mesh().face_count())
        .filter(|&f| original.face_resolution(f) != c.colors().face_resolution(f))
        .count();
    assert_eq!(report.faces_changed, coarsened, "{report:?}");
    for f in 0..original.mesh().face_count() {
        let r = original.face_resolution(f).segments();
        for (a, b) in lattice_points(r) {
            let bary = Barycentric::from_lattice(r, a, b);
            let d = original.eval_linear(f, bary).max_abs_diff(c.colors().eval_linear(f, bary));
            assert!(d <= tol, "face {f} ({a}, {b}) moved by {d}");
        }
    }
    // Undo brings back every sample.
    c.undo().unwrap().unwrap();
    assert_eq!(c.colors().face_resolutions(), original.face_resolutions());
    for f in 0..original.mesh().face_count() {
        assert_eq!(c.colors().face_samples(f), original.face_samples(f));
    }
}

#[test]
fn undo_and_redo_restore_every_state_bit_for_bit() {
    let mut rng = Rng::new(9);
    let mesh = support::bunny();
    let (lo, hi) = mesh.bounding_box();
    let mut c = canvas(mesh, 2, LinearRgba::new(0.5, 0.5, 0.5, 1.0));
    c.settings.adaptive_cap = Some(Resolution::from_segments(16).unwrap());
    c.enable_atlas(meshcolors::atlas::LayoutOptions::for_painting(), meshcolors::atlas::TexelFormat::Rgba8Unorm)
        .unwrap();
    let mut states = vec![state(&c)];
    for step in 0..14 {
        match step % 5 {
            0..=2 => {
                let mode = BlendMode::ALL[rng.below(5) as usize];
                let brush = Brush {
                    radius: 0.2 + 0.4 * rng.f64(),
                    hardness: rng.f64(),
                    flow: rng.f64(),
                    opacity: rng.f64(),
                    mode,
                    color: rng.color(),
                    normal_cutoff: None,
                    ..Brush::default()
                };
                c.begin_stroke(brush, 0.05 * rng.f64()).unwrap();
                for _ in 0..6 {
                    let o = lo + (hi - lo) * DVec3::new(rng.f64(), rng.f64(), 0.0) + DVec3::new(0.0, 0.0, 10.0);
                    if let Some(h) = c.pick(&Ray { origin: o, direction: DVec3::NEG_Z }) {
                        c.stroke_to(h.position, c.surface_normal(h.face, h.bary), rng.f64()).unwrap();
                    }
                }
                c.end_stroke().unwrap();
            }
            3 => {
                let n = c.colors().mesh().face_count() as u64;
                let t: Vec<(usize, Resolution)> = (0..40)
                    .map(|_| (rng.below(n) as usize, Resolution::from_log2(rng.below(5) as u8).unwrap()))
                    .collect();
                c.set_resolutions(&t).unwrap();
            }
            _ => {
                c.fill(
                    FillTarget::Region { face: rng.below(100) as u32, bary: rng.bary(), tolerance: 0.1 },
                    rng.color(),
                    rng.f64(),
                )
                .unwrap();
            }
        }
        states.push(state(&c));
    }
    assert_eq!(c.history().undo_len(), 14);
    for i in (0..14).rev() {
        let edit = c.undo().unwrap().expect("an undo step");
        assert!(!edit.faces.is_empty() || edit.atlas.relayout);
        assert!(state(&c) == states[i], "undo to state {i} is not bit-identical");
    }
    assert!(c.undo().unwrap().is_none());
    for (i, expected) in states.iter().enumerate().skip(1) {
        c.redo().unwrap().expect("a redo step");
        assert!(state(&c) == *expected, "redo to state {i} is not bit-identical");
    }
    // A new stroke clears the redo stack.
    c.undo().unwrap();
    c.begin_stroke(Brush::default(), 0.0).unwrap();
    c.end_stroke().unwrap();
    c.fill(FillTarget::Face(0), LinearRgba::ZERO, 1.0).unwrap();
    assert_eq!(c.history().redo_len(), 0);
    // The atlas follows: it equals a fresh build of the same state in the same layout.
    let atlas = c.atlas().unwrap().clone();
    let mut fresh = atlas.clone();
    fresh.rebuild_texels(c.chain()).unwrap();
    for l in 0..atlas.levels().len() {
        assert!(atlas.level(l).data == fresh.level(l).data, "atlas level {l} out of date");
    }
}

#[test]
fn the_history_cap_drops_the_oldest_steps() {
    let mut c = canvas(procedural::grid(8, 8, 0.25), 8, LinearRgba::ZERO);
    c.settings.adaptive_cap = None;
    c.set_history(History::new(5_000));
    for i in 0..20 {
        c.fill(FillTarget::Face(i), LinearRgba::new(1.0, 0.0, 0.0, 1.0), 1.0).unwrap();
    }
    assert!(c.history().dropped() > 0);
    assert!(c.history().bytes() <= 5_000 || c.history().undo_len() == 1);
    assert_eq!(c.history().undo_len() + c.history().dropped(), 20);
}

#[test]
fn bad_brush_input_is_an_error() {
    let mut c = canvas(procedural::grid(2, 2, 1.0), 2, LinearRgba::ZERO);
    assert!(c.begin_stroke(Brush { radius: f64::NAN, ..Brush::default() }, 0.0).is_err());
    assert!(c.stroke_to(DVec3::ZERO, DVec3::Z, 1.0).is_err(), "no stroke in progress");
    c.begin_stroke(Brush::default(), 0.0).unwrap();
    assert!(c.stroke_to(DVec3::splat(f64::NAN), DVec3::Z, 1.0).is_err());
    assert!(c.fill(FillTarget::Face(99), LinearRgba::ZERO, 1.0).is_err());
    assert!(c.fill(FillTarget::Mesh, LinearRgba::ZERO, 2.0).is_err());
    assert!(c.optimise(f64::NAN).is_err());
    let _ = ColorStorage::to_linear(Rgba16::default());
}

#[test]
fn the_lazy_mouse_holds_the_brush_until_the_string_is_taut() {
    let mut c = canvas(procedural::grid(8, 2, 0.25), 4, LinearRgba::ZERO);
    c.settings.adaptive_cap = None;
    let brush = Brush {
        radius: 0.05,
        hardness: 1.0,
        flow: 1.0,
        spacing: 0.5,
        normal_cutoff: None,
        color: LinearRgba::new(1.0, 1.0, 1.0, 1.0),
        ..Brush::default()
    };
    c.begin_stroke(brush, 0.5).unwrap();
    c.stroke_to(DVec3::new(0.2, 0.25, 0.0), DVec3::Z, 1.0).unwrap();
    // Within the string's length of the brush: no stamps.
    let held = c.stroke_to(DVec3::new(0.6, 0.25, 0.0), DVec3::Z, 1.0).unwrap();
    assert!(held.faces.is_empty(), "the brush moved while the string was slack");
    // Further: the brush follows, staying 0.5 behind, and paints on the way.
    let moved = c.stroke_to(DVec3::new(1.2, 0.25, 0.0), DVec3::Z, 1.0).unwrap();
    assert!(!moved.faces.is_empty());
    c.end_stroke().unwrap();
    let probe = |x: f64| {
        let hit = c.pick(&Ray { origin: DVec3::new(x, 0.25, 1.0), direction: DVec3::NEG_Z }).unwrap();
        c.colors().eval(hit.face as usize, hit.bary, Filter::Linear).unwrap().0[0]
    };
    assert!(probe(0.5) > 0.99, "painted up to where the brush went (0.7)");
    assert!(probe(1.0) < 0.01, "not painted beyond the brush, half a unit behind the pointer");
}

/// The bunny at R = 2 in mid grey with an atlas for painting, adaptive refinement capped at
/// `cap`; with its bounding box.
/// A canvas of smooth colors on the bunny at R = 16 with an atlas whose texels it keeps.
fn smooth_bunny_with_atlas() -> Canvas {
    let mut smooth =
        MeshColors::<Rgba16>::new(Arc::new(support::bunny()), Resolution::from_segments(16).unwrap(), LinearRgba::ZERO)
            .unwrap();
    smooth
        .fill_with(|p| LinearRgba::new(0.5 + 0.3 * (3.0 * p.x).sin(), 0.5 + 0.3 * (5.0 * p.y).cos(), 0.5, 1.0))
        .expect("a finite field");
    let mut c = Canvas::new(smooth).unwrap();
    c.enable_atlas(meshcolors::atlas::LayoutOptions::for_painting(), meshcolors::atlas::TexelFormat::Rgba16Float)
        .unwrap();
    c
}

#[test]
fn an_optimisation_in_slices_equals_the_whole_and_cancelling_puts_everything_back() {
    let tol = 2e-3;
    let mut whole = smooth_bunny_with_atlas();
    let whole_edit = whole.optimise(tol).unwrap();
    assert!(whole_edit.resolution.is_some(), "smooth colors coarsen");

    // In slices of about 20 000 lattice points: the same document, atlas and edit.
    let mut sliced = smooth_bunny_with_atlas();
    sliced.begin_optimise(tol).unwrap();
    assert!(sliced.begin_optimise(tol).is_err(), "one optimisation at a time");
    let (mut slices, mut last) = (0, (1, 0.0));
    let sliced_edit = loop {
        if let Some(edit) = sliced.optimise_slice(20_000).unwrap() {
            break edit;
        }
        slices += 1;
        let p = sliced.optimise_progress().unwrap();
        assert!((0.0..=1.0).contains(&p.fraction), "{p:?}");
        assert!((p.pass, p.fraction) >= last, "progress goes forward: {p:?} after {last:?}");
        last = (p.pass, p.fraction);
        // Nothing else edits the canvas meanwhile.
        assert!(sliced.begin_stroke(Brush::default(), 0.0).is_err());
        assert!(sliced.undo().is_err() && sliced.redo().is_err());
        assert!(sliced.set_resolutions(&[(0, Resolution::ONE)]).is_err());
    };
    assert!(slices > 20 && last.0 >= 2, "{slices} slices, {} passes", last.0);
    assert!(sliced.optimise_progress().is_none());
    assert_eq!(state(&sliced), state(&whole));
    assert_eq!(sliced.atlas().unwrap().levels(), whole.atlas().unwrap().levels());
    assert_eq!(atlas_frames(&sliced), atlas_frames(&whole));
    assert_eq!(sliced_edit.faces, whole_edit.faces);
    assert_eq!(sliced_edit.resolution, whole_edit.resolution);
    // One undo step, as the whole one.
    sliced.undo().unwrap().unwrap();
    assert!(sliced.undo().unwrap().is_none());

    // Cancelled midway: every sample, resolution and texel as before, no undo step; the canvas
    // paints and optimises again afterwards.
    let mut cancelled = smooth_bunny_with_atlas();
    let (before, texels) = (state(&cancelled), cancelled.atlas().unwrap().levels().to_vec());
    cancelled.begin_optimise(tol).unwrap();
    for _ in 0..10 {
        assert!(cancelled.optimise_slice(20_000).unwrap().is_none());
    }
    assert!(cancelled.optimise_progress().unwrap().faces_lowered > 0);
    assert_ne!(state(&cancelled).1, before.1, "faces were lowered before the cancel");
    cancelled.cancel_optimise().unwrap();
    assert_eq!(state(&cancelled), before);
    assert_eq!(cancelled.atlas().unwrap().levels(), texels.as_slice());
    assert!(cancelled.undo().unwrap().is_none(), "a cancelled optimisation leaves no undo step");
    assert!(cancelled.optimise_slice(1).is_err(), "nothing is under way");
    assert_eq!(cancelled.optimise(tol).unwrap().faces, whole_edit.faces);
    assert_eq!(state(&cancelled), state(&whole));
}

fn bunny_with_atlas(cap: u64) -> (Canvas, DVec3, DVec3) {
    let mesh = support::bunny();
    let (lo, hi) = mesh.bounding_box();
    let mut c = canvas(mesh, 2, LinearRgba::new(0.5, 0.5, 0.5, 1.0));
    c.settings.adaptive_cap = Some(Resolution::from_segments(cap).unwrap());
    c.enable_atlas(meshcolors::atlas::LayoutOptions::for_painting(), meshcolors::atlas::TexelFormat::Rgba16Float)
        .unwrap();
    (c, lo, hi)
}

/// Every face's frame, side and corners in the canvas's atlas: what the display depends on.
fn atlas_frames(c: &Canvas) -> Vec<(AtlasFrame, u8, [u8; 3])> {
    let layout = c.atlas().unwrap().layout();
    (0..c.colors().mesh().face_count())
        .map(|f| {
            let p = layout.face(f);
            (p.frame, p.side, p.corners)
        })
        .collect()
}

#[test]
fn undoing_a_refining_stroke_restores_the_atlas_pairing() {
    // Compaction thresholds for the stroke and for the undo: the default for the stroke (it
    // leaves the atlas uncompacted) and none for the undo, so nothing is repacked; 1 (compact
    // after every step that leaves a block free: the stroke's growth, the undo's freed
    // blocks); and a compaction after the stroke but none after the undo, so the undo starts
    // from the compacted layout. A compaction repacks the blocks and keeps every face's partner and
    // place in its block, so each way the undo restores the original layout's pairs.
    let default = CanvasSettings::default().max_atlas_waste;
    for (max_waste, undo_waste) in [(default, f64::INFINITY), (1.0, 1.0), (1.0, f64::INFINITY)] {
        let (mut c, lo, hi) = bunny_with_atlas(16);
        c.settings.max_atlas_waste = max_waste;
        let before = atlas_frames(&c);
        let mid = (lo + hi) * 0.5;
        c.begin_stroke(Brush { radius: 0.3, hardness: 0.8, ..Brush::default() }, 0.0).unwrap();
        for i in 0..10 {
            let o = DVec3::new(mid.x - 0.5 + 0.1 * f64::from(i), mid.y, hi.z + 10.0);
            if let Some(h) = c.pick(&Ray { origin: o, direction: DVec3::NEG_Z }) {
                c.stroke_to(h.position, c.surface_normal(h.face, h.bary), 1.0).unwrap();
            }
        }
        let ended = c.end_stroke().unwrap();
        assert_ne!(atlas_frames(&c), before, "the stroke refined faces and moved them");
        if max_waste <= 1.0 {
            assert!(ended.atlas.relayout, "the stroke compacts");
            assert!((c.atlas().unwrap().waste_ratio() - 1.0).abs() < 1e-12, "a compacted atlas holds no free block");
        }
        c.settings.max_atlas_waste = undo_waste;
        let undone = c.undo().unwrap().unwrap();
        assert_eq!(undone.atlas.relayout, undo_waste <= 1.0, "the undo compacts only with a threshold of 1");
        let after = atlas_frames(&c);
        let differing: Vec<_> =
            (0..before.len()).filter(|&f| after[f] != before[f]).map(|f| (f, before[f], after[f])).take(6).collect();
        assert!(
            differing.is_empty(),
            "waste {max_waste}, then {undo_waste}: undo restores every face's partner, side and corners; differing (face, before, after): {differing:?}"
        );
    }
}

#[test]
fn undoing_every_stroke_restores_the_atlas_as_it_was() {
    // Overlapping strokes of different radii refine faces to different resolutions, so a
    // face comes back to a class whose original partner is still elsewhere, and a later undo
    // moves faces whose neighbours were paired in between. Undoing them all must give back
    // every face's partner, side and corners (what the display depends on), whatever the
    // order the faces left and came back in; redoing them all must give the layout the
    // strokes had.
    let (mut c, lo, hi) = bunny_with_atlas(32);
    let before = atlas_frames(&c);
    let mid = (lo + hi) * 0.5;
    let size = (hi - lo).length();
    let mut after_each = Vec::new();
    let mut rng = Rng::new(7);
    for (i, radius) in [0.08, 0.02, 0.05, 0.01, 0.03, 0.015].into_iter().enumerate() {
        c.begin_stroke(Brush { radius: radius * size, hardness: 0.8, ..Brush::default() }, 0.0).unwrap();
        let y = mid.y + (rng.f64() - 0.5) * 0.3 * (hi.y - lo.y);
        for k in 0..24 {
            let x = mid.x + (f64::from(k) / 23.0 - 0.5) * 0.6 * (hi.x - lo.x) + 0.01 * i as f64;
            if let Some(h) = c.pick(&Ray { origin: DVec3::new(x, y, hi.z + 10.0), direction: DVec3::NEG_Z }) {
                c.stroke_to(h.position, c.surface_normal(h.face, h.bary), 1.0).unwrap();
            }
        }
        c.end_stroke().unwrap();
        after_each.push(atlas_frames(&c));
    }
    assert_ne!(after_each[5], before, "the strokes refined faces and moved them");
    let differing = |a: &[_], b: &[_]| (0..a.len()).filter(|&f| a[f] != b[f]).count();
    for step in (0..6).rev() {
        c.undo().unwrap().unwrap();
        let expected = if step == 0 { &before } else { &after_each[step - 1] };
        assert_eq!(
            differing(&atlas_frames(&c), expected),
            0,
            "undoing stroke {} restores the layout before it",
            step + 1
        );
    }
    for (step, after) in after_each.iter().enumerate() {
        c.redo().unwrap().unwrap();
        assert_eq!(differing(&atlas_frames(&c), after), 0, "redoing stroke {} restores the layout after it", step + 1);
    }
}

#[test]
fn fill_floods_the_samples_of_a_region_across_faces_and_stops_at_a_one_sample_line() {
    // A 12 x 12 grid of squares (288 faces) at R = 8, white, with a red disc painted sample
    // by sample (its border crosses faces anywhere) and a one-sample-wide black line through
    // the disc's middle. A fill clicked in the left half of the disc turns exactly the red
    // samples left of the line green: no sample outside the disc (no leak), none right of
    // the line, and every red one on the left (none missed), whatever the triangles.
    let size = 0.25;
    let mut c = canvas(procedural::grid(12, 12, size), 8, LinearRgba::new(1.0, 1.0, 1.0, 1.0));
    c.settings.adaptive_cap = None;
    let centre = DVec3::new(1.5, 1.5, 0.0);
    let radius = 1.1;
    let line_x = 1.5;
    let half_step = size / 8.0 / 2.0;
    let red = LinearRgba::new(1.0, 0.0, 0.0, 1.0);
    let black = LinearRgba::new(0.0, 0.0, 0.0, 1.0);
    let mut keys = Vec::new();
    c.colors().for_each_key(|k| keys.push(k));
    let mut colors = c.colors().clone();
    let mut expected = Vec::new();
    for &k in &keys {
        let p = sample_position(&colors, k);
        if (p.x - line_x).abs() < half_step {
            colors.set(k, black).unwrap();
        } else if (p - centre).length() <= radius {
            colors.set(k, red).unwrap();
            if p.x < line_x {
                expected.push(k);
            }
        }
    }
    let mut c = Canvas::new(colors).unwrap();
    c.settings.adaptive_cap = None;
    // Click at a point left of the line, inside the disc.
    let bvh = Bvh::new(c.mesh());
    let ray = Ray { origin: DVec3::new(1.0, 1.4, 1.0), direction: DVec3::NEG_Z };
    let hit = bvh.intersect(c.mesh(), &ray).unwrap();
    let green = LinearRgba::new(0.0, 1.0, 0.0, 1.0);
    c.fill(FillTarget::Region { face: hit.face, bary: hit.bary, tolerance: 0.1 }, green, 1.0).unwrap();
    expected.sort_unstable();
    let mut got = Vec::new();
    c.colors().for_each_key(|k| {
        if c.colors().get(k).unwrap().max_abs_diff(green) < 1e-3 {
            got.push(k);
        }
    });
    got.sort_unstable();
    assert!(expected.len() > 300, "{} samples in the left half disc", expected.len());
    assert_eq!(got.len(), expected.len(), "filled {} samples, the region has {}", got.len(), expected.len());
    assert_eq!(got, expected);
    // Bad tolerances are errors, and a fill is one undo step.
    assert!(
        c.fill(FillTarget::Region { face: 0, bary: Barycentric::CENTROID, tolerance: f64::NAN }, green, 1.0).is_err()
    );
    c.undo().unwrap();
    assert!(c.colors().get(expected[0]).unwrap().max_abs_diff(red) < 1e-3);
}

/// Whether a point lies in a cell along its face's diagonal whose fourth texel is the partner
/// face's sample (what neither document's own samples decide).
fn in_partner_cell(frame: AtlasFrame, r: u32, bary: Barycentric) -> bool {
    let w = bary.weights();
    let c = usize::from(frame.corner);
    let (x, y) = (f64::from(r) * w[(c + 1) % 3], f64::from(r) * w[(c + 2) % 3]);
    frame.partner.is_some() && x.floor() + y.floor() >= f64::from(r) - 1.0
}

#[test]
fn optimise_bounds_the_change_of_what_the_atlas_displays() {
    use meshcolors::MipChain;
    use meshcolors::atlas::{Atlas, LayoutOptions, TexelFormat};
    // Soft strokes over a smooth base at R = 16: optimise lowers what it can, and at every
    // point the atlas's level-0 bilinear display (in the layout each document gets) moves by
    // at most the bound, apart from the cells a partner face's sample shares.
    let mesh = Arc::new(support::bunny());
    let mut colors =
        MeshColors::<Rgba16>::new(mesh.clone(), Resolution::from_segments(16).unwrap(), LinearRgba::ZERO).unwrap();
    colors
        .fill_with(|p| LinearRgba::new(0.5 + 0.4 * (3.0 * p.x).sin(), 0.5 + 0.4 * (4.0 * p.y).cos(), 0.5, 1.0))
        .expect("a finite field");
    let mut c = Canvas::new(colors).unwrap();
    let (lo, hi) = mesh.bounding_box();
    let diag = lo.distance(hi);
    let mut rng = Rng::new(77);
    for s in 0..6 {
        let brush = Brush {
            radius: diag * 0.08,
            hardness: 0.2,
            flow: 0.5,
            color: [LinearRgba::new(0.9, 0.1, 0.1, 1.0), LinearRgba::new(0.1, 0.2, 0.9, 1.0)][s % 2],
            normal_cutoff: None,
            ..Brush::default()
        };
        c.begin_stroke(brush, 0.0).unwrap();
        let (a, b) = (DVec3::new(rng.f64(), rng.f64(), 0.0), DVec3::new(rng.f64(), rng.f64(), 0.0));
        for i in 0..12 {
            let q = a.lerp(b, f64::from(i) / 11.0);
            let origin = DVec3::new(lo.x + q.x * (hi.x - lo.x), lo.y + q.y * (hi.y - lo.y), hi.z + diag);
            if let Some(hit) = c.pick(&Ray { origin, direction: DVec3::NEG_Z }) {
                c.stroke_to(hit.position, DVec3::Z, 1.0).unwrap();
            }
        }
        c.end_stroke().unwrap();
    }
    let original = c.colors().clone();
    let tol = 0.01;
    c.optimise(tol).unwrap();
    let lowered =
        (0..mesh.face_count()).filter(|&f| original.face_resolution(f) != c.colors().face_resolution(f)).count();
    assert!(lowered > mesh.face_count() / 4, "{lowered} faces lowered");
    let frames = |colors: &MeshColors<Rgba16>| {
        let layout = Atlas::plan_layout(
            &MipChain::new(colors.clone()).unwrap(),
            LayoutOptions::default(),
            TexelFormat::Rgba16Float,
        )
        .unwrap();
        (0..mesh.face_count()).map(|f| layout.face(f).frame).collect::<Vec<AtlasFrame>>()
    };
    let (before, after) = (frames(&original), frames(c.colors()));
    let (mut worst, mut compared) = (0.0f64, 0usize);
    for f in 0..mesh.face_count() {
        let (r0, r1) = (original.face_resolution(f).segments(), c.colors().face_resolution(f).segments());
        for _ in 0..40 {
            let b = rng.bary();
            if in_partner_cell(before[f], r0, b) || in_partner_cell(after[f], r1, b) {
                continue;
            }
            let d0 = original.eval_atlas_bilinear(f, b, before[f]);
            let d1 = c.colors().eval_atlas_bilinear(f, b, after[f]);
            worst = worst.max(d0.max_abs_diff(d1));
            compared += 1;
        }
    }
    eprintln!(
        "optimise to {tol}: {lowered} faces lowered, displayed level 0 moved by at most {worst:.2e} at {compared} points"
    );
    assert!(compared > mesh.face_count() * 20);
    assert!(worst <= tol + 2.0 * Rgba16::ROUND_TRIP_ERROR, "the display moved by {worst:.3e}");
}
