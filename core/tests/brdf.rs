//! The metallic-roughness BRDF against the mathematics it must satisfy: the GGX distribution
//! integrates to 1 over projected microfacet solid angle, the BRDF is reciprocal, its
//! specular lobe conserves energy (white furnace), Schlick's Fresnel has its end values, and one point worked by hand
//! from the glTF 2.0 Appendix B formulas.

use meshcolors::DVec3;
use meshcolors::brdf::{PbrMaterial, alpha, evaluate, ggx_distribution, schlick_fresnel};
use meshcolors::rng::SplitMix64;

/// Composite Simpson's rule of `f` over [a, b] with `n` (even) intervals.
fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
    let h = (b - a) / n as f64;
    let mut s = f(a) + f(b);
    for i in 1..n {
        s += f(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    s * h / 3.0
}

#[test]
fn the_ggx_distribution_is_normalised() {
    // ∫ D(h) (n·h) dω_h = 2π ∫₀¹ D(μ) μ dμ = π ∫₀¹ D(√t) dt with t = μ².
    for a in [0.01, 0.09, 0.25, 0.5, 1.0] {
        let integral = std::f64::consts::PI * simpson(|t| ggx_distribution(t.sqrt(), a), 0.0, 1.0, 2_000_000);
        assert!((integral - 1.0).abs() < 1e-6, "alpha {a}: {integral}");
    }
}

/// A unit vector at polar angle `theta` from +Z, azimuth `phi`.
fn dir(theta: f64, phi: f64) -> DVec3 {
    DVec3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos())
}

/// `∫ f(L, V) (N·L) dω_L` per channel by the midpoint rule in (θ, φ).
fn albedo(v: DVec3, m: &PbrMaterial) -> [f64; 3] {
    let (nt, np) = (1200u32, 240u32);
    let (dt, dp) = (std::f64::consts::FRAC_PI_2 / f64::from(nt), std::f64::consts::TAU / f64::from(np));
    let mut sum = [0.0; 3];
    for i in 0..nt {
        let theta = (f64::from(i) + 0.5) * dt;
        let weight = theta.cos() * theta.sin() * dt * dp;
        for j in 0..np {
            let f = evaluate(DVec3::Z, v, dir(theta, (f64::from(j) + 0.5) * dp), m);
            for c in 0..3 {
                sum[c] += f[c] * weight;
            }
        }
    }
    sum
}

#[test]
fn a_white_metal_reflects_at_most_what_it_receives() {
    // The specular lobe alone (a white metal: F0 = 1, no diffuse) is single-scattering GGX,
    // which loses some energy at high roughness and never gains any.
    for roughness in [0.35, 0.6, 1.0] {
        let m = PbrMaterial { base_color: [1.0, 1.0, 1.0], metallic: 1.0, roughness };
        for view in [0.0f64, 0.6, 1.2] {
            let a = albedo(dir(view, 0.3), &m);
            // The quadrature is good to well below 1e-3 for these lobes.
            assert!(a[0] <= 1.0 + 1e-3, "roughness {roughness}, view {view}: {a:?}");
            assert!(a[0] >= 0.3, "roughness {roughness}, view {view}: {a:?}");
        }
    }
    // At α = 1 seen head-on everything is closed form: D = 1/π, V = 1/(2 (1 + N·L)), F = 1,
    // so the albedo is 2π ∫₀¹ (1/π) μ / (2 (1 + μ)) dμ = 1 - ln 2.
    let m = PbrMaterial { base_color: [1.0, 1.0, 1.0], metallic: 1.0, roughness: 1.0 };
    let a = albedo(DVec3::Z, &m)[0];
    assert!((a - (1.0 - std::f64::consts::LN_2)).abs() < 1e-5, "{a}");
}

#[test]
fn a_white_dielectric_reflects_about_what_it_receives() {
    // glTF's combination, (1 - F(V·H)) c_diff / π + F D V, is not strictly energy conserving:
    // the diffuse part's (1 - F) is per microfacet, not the specular lobe's lost energy, so at
    // grazing views a white dielectric returns a little more than it receives. Measured here:
    // from 0.972 to 1.068 over this grid (the most at roughness 0.35 seen at 69°).
    let mut range = (f64::MAX, 0.0f64);
    for roughness in [0.35, 0.6, 1.0] {
        let m = PbrMaterial { base_color: [1.0, 1.0, 1.0], metallic: 0.0, roughness };
        for view in [0.0f64, 0.6, 1.2] {
            let a = albedo(dir(view, 0.3), &m)[0];
            range = (range.0.min(a), range.1.max(a));
        }
    }
    assert!(range.0 > 0.97 && range.1 < 1.07, "{range:?}");
    // Black dielectric: only the 4 % Fresnel is left, most of it kept.
    let black = PbrMaterial { base_color: [0.0; 3], metallic: 0.0, roughness: 0.5 };
    let a = albedo(DVec3::Z, &black);
    assert!(a[0] > 0.02 && a[0] < 0.08, "{a:?}");
}

#[test]
fn the_brdf_is_reciprocal() {
    let mut rng = SplitMix64(99);
    let hemisphere = |rng: &mut SplitMix64| {
        let d = rng.direction();
        DVec3::new(d.x, d.y, d.z.abs())
    };
    for _ in 0..10_000 {
        let m = PbrMaterial {
            base_color: [rng.unit(), rng.unit(), rng.unit()],
            metallic: rng.unit(),
            roughness: rng.unit(),
        };
        let (v, l) = (hemisphere(&mut rng), hemisphere(&mut rng));
        let (a, b) = (evaluate(DVec3::Z, v, l, &m), evaluate(DVec3::Z, l, v, &m));
        for c in 0..3 {
            assert!((a[c] - b[c]).abs() <= 1e-12 * a[c].abs().max(1.0), "{a:?} {b:?}");
            assert!(a[c] >= 0.0 && a[c].is_finite());
        }
        // Below the surface nothing is reflected.
        assert_eq!(evaluate(DVec3::Z, v, -l, &m), [0.0; 3]);
    }
}

#[test]
fn schlick_has_its_end_values_and_roughness_its_floor() {
    for f0 in [0.0, 0.04, 0.5, 1.0] {
        assert_eq!(schlick_fresnel(f0, 1.0), f0);
        assert!((schlick_fresnel(f0, 0.0) - 1.0).abs() < 1e-15);
    }
    // Halfway: F0 + (1 - F0) / 32.
    assert!((schlick_fresnel(0.04, 0.5) - 0.07).abs() < 1e-15);
    assert_eq!(alpha(1.0), 1.0);
    assert!((alpha(0.5) - 0.25).abs() < 1e-15);
    assert!((alpha(0.0) - 0.03 * 0.03).abs() < 1e-15, "roughness is clamped to 0.03");
}

#[test]
fn a_point_worked_by_hand() {
    // N = V = L: H = N, N·H = V·H = 1. At roughness 1 (α = 1): D = 1/π, V = 1/(2·2),
    // F = F0 = 0.04 for a dielectric, so f = (0.96 b)/π + 0.04/(4π).
    let m = PbrMaterial { base_color: [0.5, 0.25, 1.0], metallic: 0.0, roughness: 1.0 };
    let f = evaluate(DVec3::Z, DVec3::Z, DVec3::Z, &m);
    for (c, b) in f.iter().zip(m.base_color) {
        let want = (0.96 * b + 0.01) / std::f64::consts::PI;
        assert!((c - want).abs() < 1e-15, "{c} vs {want}");
    }
    // A metal of the same color: no diffuse, F0 = b: f = b/(4π).
    let metal = PbrMaterial { metallic: 1.0, ..m };
    let f = evaluate(DVec3::Z, DVec3::Z, DVec3::Z, &metal);
    for (c, b) in f.iter().zip(m.base_color) {
        let want = b / (4.0 * std::f64::consts::PI);
        assert!((c - want).abs() < 1e-15, "{c} vs {want}");
    }
}
