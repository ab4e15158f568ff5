//! Procedural materials over a whole paint layer: from one value per vertex, every sample is
//! the barycentric mix of its face's corners (checked against an affine field evaluated at
//! the sample's own position, which barycentric mixing reproduces exactly), from a field
//! every sample is the field at its position, and bad input changes nothing.

use std::sync::Arc;

use meshcolors::layers::{
    Channel, ChannelSet, ChannelValues, LayerStack, Material, paint_layer_from_field, paint_layer_from_vertices,
    random_vertex_values,
};
use meshcolors::{DVec3, LayerError, LinearRgba, MeshColors, Resolution, Rgba16, procedural};

/// An icosphere whose faces cycle through R = 1, 2, 4 and 8: shared edges between faces of
/// different resolutions.
fn mixed_sphere() -> MeshColors<Rgba16> {
    let mesh = Arc::new(procedural::icosphere(2));
    let res = (0..mesh.face_count()).map(|f| Resolution::from_log2(u8::try_from(f % 4).unwrap()).unwrap()).collect();
    MeshColors::<Rgba16>::with_resolutions(mesh, res, LinearRgba::ZERO).unwrap()
}

/// Affine fields of the position, one per channel, inside [0.1, 0.9] on the unit sphere.
fn affine(channel: Channel, p: DVec3) -> LinearRgba {
    let k = f64::from(u32::try_from(channel.index()).unwrap());
    let f = |a: DVec3| 0.5 + 0.13 * a.dot(p);
    LinearRgba::new(
        f(DVec3::new(1.0, 0.5 * k, -1.0)),
        f(DVec3::new(-k, 1.0, 0.5)),
        f(DVec3::new(0.3, -1.0, k - 2.0)),
        1.0,
    )
}

fn keys(colors: &MeshColors<Rgba16>) -> Vec<meshcolors::SampleKey> {
    let mut keys = Vec::new();
    colors.for_each_key(|k| keys.push(k));
    keys
}

#[test]
fn vertex_values_mix_barycentrically_over_every_face() {
    let colors = mixed_sphere();
    let values: Vec<ChannelValues> =
        colors.mesh().positions().iter().map(|&p| std::array::from_fn(|c| affine(Channel::ALL[c], p))).collect();
    let mut stack = LayerStack::new(Material::default()).unwrap();
    let id = stack.add_paint("material", None).unwrap();
    paint_layer_from_vertices(&mut stack, id, &colors, &values).unwrap();
    assert_eq!(stack.layer(id).unwrap().channels, ChannelSet::ALL);
    let mut worst = 0.0f64;
    for channel in Channel::ALL {
        // The reference: the affine field at each sample's position, rounded as stored.
        let mut expected = colors.clone();
        expected.fill_with(|p| affine(channel, p)).unwrap();
        for key in keys(&colors) {
            let got = stack.value_at(&colors, channel, key);
            let want = expected.get(key).unwrap();
            for c in 0..4 {
                worst = worst.max((got.0[c] - want.0[c]).abs());
            }
        }
    }
    // Both sides are rounded to 16 bits once: at most one step apart.
    assert!(worst <= 1.0 / 65535.0 + 1e-12, "worst {worst}");
}

#[test]
fn a_field_sets_every_sample_to_its_value_at_the_samples_position() {
    let colors = mixed_sphere();
    let mut stack = LayerStack::new(Material::default()).unwrap();
    let id = stack.add_paint("material", None).unwrap();
    let wave = |channel: Channel, p: DVec3| {
        let k = f64::from(u32::try_from(channel.index()).unwrap()) + 1.0;
        let v = 0.5 + 0.4 * (7.0 * k * p.x + 3.0 * p.y).sin() * (5.0 * p.z).cos();
        LinearRgba::new(v, 1.0 - v, 0.25, 1.0)
    };
    paint_layer_from_field(&mut stack, id, &colors, wave).unwrap();
    for channel in Channel::ALL {
        let mut expected = colors.clone();
        expected.fill_with(|p| wave(channel, p)).unwrap();
        for key in keys(&colors) {
            assert_eq!(stack.value_at(&colors, channel, key), expected.get(key).unwrap(), "{channel:?} {key:?}");
        }
    }
}

#[test]
fn bad_input_is_an_error_and_leaves_the_layer_unchanged() {
    let colors = mixed_sphere();
    let mut stack = LayerStack::new(Material::default()).unwrap();
    let paint = stack.add_paint("paint", None).unwrap();
    let fill = stack.add_fill("fill", Material::default(), None).unwrap();
    let before = stack.clone();
    let n = colors.mesh().vertex_count();
    let values = random_vertex_values(n, 5);
    assert!(matches!(
        paint_layer_from_vertices(&mut stack, fill, &colors, &values),
        Err(LayerError::NotAPaintLayer { .. })
    ));
    assert!(matches!(
        paint_layer_from_field(&mut stack, fill, &colors, |_, _| LinearRgba::ZERO),
        Err(LayerError::NotAPaintLayer { .. })
    ));
    let short = random_vertex_values(n - 1, 5);
    let err = paint_layer_from_vertices(&mut stack, paint, &colors, &short).unwrap_err();
    assert!(err.to_string().contains(&format!("{} vertex values for a mesh of {n} vertices", n - 1)), "{err}");
    let mut nan = values.clone();
    nan[n / 2][Channel::Height.index()].0[0] = f64::NAN;
    assert!(paint_layer_from_vertices(&mut stack, paint, &colors, &nan).is_err());
    assert!(
        paint_layer_from_field(&mut stack, paint, &colors, |_, p| LinearRgba::new(p.x / 0.0, 0.0, 0.0, 1.0)).is_err()
    );
    assert_eq!(stack, before);
}

#[test]
fn random_vertex_values_are_repeatable_in_range_and_half_metal() {
    let a = random_vertex_values(4000, 9);
    assert_eq!(a, random_vertex_values(4000, 9));
    assert_ne!(a, random_vertex_values(4000, 10));
    let metal = a.iter().filter(|v| v[Channel::Metallic.index()].0[0] == 1.0).count();
    for v in &a {
        assert!(v.iter().all(|c| c.0.iter().all(|x| (0.0..=1.0).contains(x)) && c.0[3] == 1.0), "{v:?}");
        assert!([0.0, 1.0].contains(&v[Channel::Metallic.index()].0[0]));
        assert!(v[Channel::Emissive.index()].0[..3].iter().all(|&e| e <= 0.5));
    }
    // Half metal: 2000 ± 4 standard deviations (about 32 each) of the binomial.
    assert!((2000 - 130..=2000 + 130).contains(&metal), "{metal} of 4000 metal");
}
