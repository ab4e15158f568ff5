//! The glTF 2.0 metallic-roughness BRDF in f64: the CPU reference of the lit viewport and of
//! a glTF viewer's `MeshStandardMaterial`-style shading (glTF 2.0 specification, Appendix B).
//!
//! With perceptual roughness `r`, `α = r²` (clamped below at [`MIN_ROUGHNESS`]²), base color
//! `b` and metalness `m` (all linear):
//!
//! * `F0 = mix(0.04, b, m)`, `c_diff = mix(b, 0, m)`;
//! * Fresnel (Schlick): `F = F0 + (1 - F0) (1 - |V·H|)^5`;
//! * distribution (Trowbridge-Reitz / GGX): `D = α² χ(N·H) / (π ((N·H)² (α² - 1) + 1)²)`;
//! * visibility (Smith, the separable form of the spec):
//!   `V = χ(H·L) χ(H·V) / ((|N·L| + sqrt(α² + (1 - α²)(N·L)²)) (|N·V| + sqrt(α² + (1 - α²)(N·V)²)))`;
//! * `f = (1 - F) c_diff / π + F D V`.
//!
//! Radiance leaving towards `V` under a directional light of radiance `E` from `L` is
//! `f · E · max(N·L, 0)`. All vectors are unit length and point away from the surface.

use glam::DVec3;

/// The smallest perceptual roughness shaded (`α = 9·10⁻⁴`): below it the GGX peak is narrower
/// than any pixel and f32 shaders lose it. The viewport's shader uses the same bound.
pub const MIN_ROUGHNESS: f64 = 0.03;

/// Fresnel reflectance at normal incidence of a dielectric (glTF: 4 %).
pub const DIELECTRIC_F0: f64 = 0.04;

/// A metallic-roughness material at one point, linear light.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PbrMaterial {
    /// Base color (RGB, linear, [0, 1]).
    pub base_color: [f64; 3],
    /// Metalness, 0 (dielectric) to 1 (metal).
    pub metallic: f64,
    /// Perceptual roughness, 0 (mirror) to 1.
    pub roughness: f64,
}

/// `α` of a perceptual roughness (clamped to [`MIN_ROUGHNESS`] ..= 1, squared).
pub fn alpha(roughness: f64) -> f64 {
    let r = roughness.clamp(MIN_ROUGHNESS, 1.0);
    r * r
}

/// The GGX normal distribution at `n_dot_h` for `alpha` (0 below the horizon).
pub fn ggx_distribution(n_dot_h: f64, alpha: f64) -> f64 {
    if n_dot_h <= 0.0 {
        return 0.0;
    }
    let a2 = alpha * alpha;
    let d = n_dot_h * n_dot_h * (a2 - 1.0) + 1.0;
    a2 / (std::f64::consts::PI * d * d)
}

/// The Smith visibility term `G / (4 |N·L| |N·V|)` for `alpha`, `G` the product of the two
/// directions' masking (the separable form of glTF Appendix B).
pub fn smith_visibility(n_dot_l: f64, n_dot_v: f64, alpha: f64) -> f64 {
    let a2 = alpha * alpha;
    let (l, v) = (n_dot_l.abs(), n_dot_v.abs());
    let gl = l + (a2 + (1.0 - a2) * l * l).sqrt();
    let gv = v + (a2 + (1.0 - a2) * v * v).sqrt();
    1.0 / (gl * gv)
}

/// Schlick's Fresnel of reflectance `f0` at `v_dot_h`.
pub fn schlick_fresnel(f0: f64, v_dot_h: f64) -> f64 {
    f0 + (1.0 - f0) * (1.0 - v_dot_h.abs()).clamp(0.0, 1.0).powi(5)
}

/// The BRDF `f(L, V)` per RGB channel at a point of normal `n`, seen from `v`, lit from `l`
/// (unit vectors away from the surface); zero where either is below the surface.
pub fn evaluate(n: DVec3, v: DVec3, l: DVec3, m: &PbrMaterial) -> [f64; 3] {
    let (n_dot_l, n_dot_v) = (n.dot(l), n.dot(v));
    if n_dot_l <= 0.0 || n_dot_v <= 0.0 {
        return [0.0; 3];
    }
    let h = (l + v).normalize_or_zero();
    let (n_dot_h, v_dot_h, l_dot_h) = (n.dot(h), v.dot(h), l.dot(h));
    let a = alpha(m.roughness);
    let metallic = m.metallic.clamp(0.0, 1.0);
    let visible = if v_dot_h > 0.0 && l_dot_h > 0.0 { 1.0 } else { 0.0 };
    let specular = ggx_distribution(n_dot_h, a) * smith_visibility(n_dot_l, n_dot_v, a) * visible;
    std::array::from_fn(|i| {
        let b = m.base_color[i];
        let f0 = DIELECTRIC_F0 + (b - DIELECTRIC_F0) * metallic;
        let c_diff = b * (1.0 - metallic);
        let f = schlick_fresnel(f0, v_dot_h);
        (1.0 - f) * c_diff / std::f64::consts::PI + f * specular
    })
}

/// Radiance towards `v` from a directional light of radiance `light` arriving from `l`:
/// `f(L, V) · light · max(N·L, 0)`.
pub fn shade_directional(n: DVec3, v: DVec3, l: DVec3, m: &PbrMaterial, light: [f64; 3]) -> [f64; 3] {
    let f = evaluate(n, v, l, m);
    let cos = n.dot(l).max(0.0);
    std::array::from_fn(|i| f[i] * light[i] * cos)
}

/// The viewport's light: a headlight (a directional light from the eye) of radiance `light`
/// and a hemisphere environment, `sky` straight up (+y) and `ground` straight down,
/// interpolated linearly in `0.5 + 0.5 y` of the direction looked up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewportLighting {
    /// Radiance of the headlight (linear RGB).
    pub light: [f64; 3],
    /// Environment radiance straight up.
    pub sky: [f64; 3],
    /// Environment radiance straight down.
    pub ground: [f64; 3],
}

impl ViewportLighting {
    /// The lighting the viewport and the tests use: a white diffuse surface facing the eye
    /// comes out near 1.
    pub const DEFAULT: Self = Self { light: [2.4; 3], sky: [0.22, 0.24, 0.27], ground: [0.10, 0.09, 0.08] };

    /// The environment's radiance towards direction `d` (unit length).
    pub fn environment(&self, d: DVec3) -> [f64; 3] {
        let t = (0.5 + 0.5 * d.y).clamp(0.0, 1.0);
        std::array::from_fn(|i| self.ground[i] + (self.sky[i] - self.ground[i]) * t)
    }
}

/// Karis's analytic fit of the split-sum environment BRDF (Unreal Engine 4 mobile,
/// "Physically Based Shading on Mobile", 2014): the scale and bias of `F0` at perceptual
/// roughness `roughness` and `n_dot_v`.
pub fn environment_brdf(roughness: f64, n_dot_v: f64) -> (f64, f64) {
    let c0 = [-1.0, -0.0275, -0.572, 0.022];
    let c1 = [1.0, 0.0425, 1.04, -0.04];
    let r: [f64; 4] = std::array::from_fn(|i| roughness * c0[i] + c1[i]);
    let a004 = (r[0] * r[0]).min((-9.28 * n_dot_v.max(0.0)).exp2()) * r[0] + r[1];
    (-1.04 * a004 + r[2], 1.04 * a004 + r[3])
}

/// What the lit viewport shows at a point of shading normal `n` seen from `v` (unit, away
/// from the surface; the normal is turned towards `v` first): the headlight through the BRDF
/// ([`shade_directional`] with `L = V`), the environment's diffuse (`c_diff` times the
/// environment along `n`) and specular (`F0 · A + B` of [`environment_brdf`] times the
/// environment along the reflection of `v`), plus `emissive`.
pub fn shade_viewport(
    n: DVec3,
    v: DVec3,
    m: &PbrMaterial,
    emissive: [f64; 3],
    lighting: &ViewportLighting,
) -> [f64; 3] {
    let n = if n.dot(v) < 0.0 { -n } else { n };
    let direct = shade_directional(n, v, v, m, lighting.light);
    let metallic = m.metallic.clamp(0.0, 1.0);
    let (a, b) = environment_brdf(m.roughness.clamp(0.0, 1.0), n.dot(v));
    let diffuse_env = lighting.environment(n);
    let reflected = (2.0 * n.dot(v) * n - v).normalize_or_zero();
    let specular_env = lighting.environment(reflected);
    std::array::from_fn(|i| {
        let base = m.base_color[i];
        let f0 = DIELECTRIC_F0 + (base - DIELECTRIC_F0) * metallic;
        let c_diff = base * (1.0 - metallic);
        direct[i] + c_diff * diffuse_env[i] + (f0 * a + b) * specular_env[i] + emissive[i]
    })
}
