//! Checks of a painting canvas against its own samples, for long painting runs: the atlas's
//! texels at every lattice point of chosen faces and levels equal the mip chain's f64 values
//! (to the texel format's rounding), the incrementally updated mip chain equals one built
//! from scratch, and opaque stamps left exactly their color within their hard core.

use meshcolors::atlas::{Atlas, TexelFormat, WeightPrecision};
use meshcolors::lattice::lattice_points;
use meshcolors::paint::{Brush, Canvas, StampRecord};
use meshcolors::{Barycentric, LatticeRef, MipChain};

/// The most a texel of `format` differs from the value `x` it stores.
pub fn rounding_bound(format: TexelFormat, x: f64) -> f64 {
    match format {
        TexelFormat::Rgba32Float => x.abs() * f64::from(f32::EPSILON) + 1e-30,
        TexelFormat::Rgba16Float => x.abs() / 2048.0 + 1.0 / f64::from(1u32 << 24),
        TexelFormat::Rgba8Unorm => 0.5 / 255.0 + 1e-9,
    }
}

/// Checks that `atlas`, sampled exactly at every lattice point of `faces` on every level, gives
/// `chain`'s values there. Returns the points checked, or the first mismatch.
pub fn atlas_matches_chain<S: meshcolors::ColorStorage>(
    atlas: &Atlas,
    chain: &MipChain<S>,
    faces: impl IntoIterator<Item = u32>,
) -> Result<usize, String> {
    if atlas.levels().len() != chain.level_count() {
        return Err(format!("the atlas has {} levels, the chain {}", atlas.levels().len(), chain.level_count()));
    }
    let format = atlas.format();
    let mut checked = 0;
    for f in faces {
        let f = f as usize;
        for (l, colors) in chain.levels().iter().enumerate() {
            let r = colors.face_resolution(f).segments();
            for (a, b) in lattice_points(r) {
                let expected = colors.lattice_value(f, a, b);
                let actual = atlas.sample_face(f, Barycentric::from_lattice(r, a, b), l, WeightPrecision::Exact);
                for c in 0..4 {
                    let d = (expected.0[c] - actual.0[c]).abs();
                    if d.is_nan() || d > rounding_bound(format, expected.0[c]) {
                        return Err(format!(
                            "face {f} level {l} lattice ({a}, {b}) of R = {r}: the atlas shows {:?}, the samples hold {:?}",
                            actual.0, expected.0
                        ));
                    }
                }
                checked += 1;
            }
        }
    }
    Ok(checked)
}

/// Checks that the canvas's incrementally updated mip chain equals one built from its base.
pub fn chain_matches_rebuild(canvas: &Canvas) -> Result<(), String> {
    let chain = canvas.chain();
    let fresh = MipChain::new(chain.base().clone()).map_err(|e| e.to_string())?;
    if chain.level_count() != fresh.level_count() {
        return Err(format!("{} levels, a fresh chain has {}", chain.level_count(), fresh.level_count()));
    }
    let mesh = chain.base().mesh();
    for (l, (a, b)) in chain.levels().iter().zip(fresh.levels()).enumerate().skip(1) {
        if a.face_resolutions() != b.face_resolutions() || a.edge_resolutions() != b.edge_resolutions() {
            return Err(format!("level {l}: resolutions differ from a fresh chain"));
        }
        if a.vertex_samples() != b.vertex_samples() {
            return Err(format!("level {l}: vertex samples differ from a fresh chain"));
        }
        if let Some(e) = (0..mesh.edge_count()).find(|&e| a.edge_samples(e) != b.edge_samples(e)) {
            return Err(format!("level {l}: edge {e}'s samples differ from a fresh chain"));
        }
        if let Some(f) = (0..mesh.face_count()).find(|&f| a.face_samples(f) != b.face_samples(f)) {
            return Err(format!("level {l}: face {f}'s samples differ from a fresh chain"));
        }
    }
    Ok(())
}

/// True for a brush whose stamps set their hard core to exactly their color.
pub fn is_opaque(brush: &Brush) -> bool {
    brush.mode == meshcolors::paint::BlendMode::Normal && brush.opacity == 1.0 && brush.flow == 1.0
}

/// Checks that every stored sample of the base within 95 % of the hard core of each of
/// `stamps` (and facing the stamp's normal) holds `brush`'s color, to the 16-bit storage's
/// rounding. Returns (stamps with a sample in their core, samples checked).
pub fn opaque_stamps_landed(canvas: &Canvas, brush: &Brush, stamps: &[StampRecord]) -> Result<(usize, usize), String> {
    let colors = canvas.colors();
    let mesh = canvas.mesh();
    let (mut stamps_seen, mut samples) = (0, 0);
    for s in stamps {
        let core = 0.95 * brush.hardness * s.radius;
        let mut seen = false;
        for f in canvas.faces_within(s.center, core) {
            let fu = f as usize;
            let r = colors.face_resolution(fu).segments();
            let [p0, p1, p2] = mesh.face_positions(fu);
            for (a, b) in lattice_points(r) {
                let Ok(LatticeRef::Stored(_)) = colors.lattice_ref(fu, a, b) else { continue };
                let bary = Barycentric::from_lattice(r, a, b);
                let w = bary.weights();
                let p = p0 * w[0] + p1 * w[1] + p2 * w[2];
                if p.distance(s.center) > core || canvas.surface_normal(f, bary).dot(s.normal) < 0.05 {
                    continue;
                }
                let v = colors.lattice_value(fu, a, b);
                let d = v.max_abs_diff(brush.color);
                if d > 1.0 / 131_070.0 + 1e-12 {
                    return Err(format!(
                        "a stamp at {:?} (radius {:.3e}) left {:?} at face {f} lattice ({a}, {b}) of R = {r}, {:.3e} from its core, not its color {:?}",
                        s.center,
                        s.radius,
                        v.0,
                        p.distance(s.center),
                        brush.color.0
                    ));
                }
                seen = true;
                samples += 1;
            }
        }
        stamps_seen += usize::from(seen);
    }
    Ok((stamps_seen, samples))
}
