//! Layer blend modes against a reference written separately from the W3C Compositing and
//! Blending Level 1 text (section 10 "Blending", 5.1 "Simple alpha compositing", 9.1.4
//! "Source Over"), plus the four painter modes from their usual definitions, in f64; and
//! the invariants the layer stack relies on (a transparent or opacity-0 layer changes
//! nothing, results stay in [0, 1], an opaque normal layer replaces what is below).

use meshcolors::LinearRgba;
use meshcolors::layers::{LUMINANCE, LayerBlend};
use meshcolors::rng::SplitMix64;

/// The reference: `B(Cb, Cs)` per mode, one function each, as the spec writes them.
mod reference {
    pub fn normal(_cb: f64, cs: f64) -> f64 {
        cs
    }
    pub fn multiply(cb: f64, cs: f64) -> f64 {
        cb * cs
    }
    pub fn screen(cb: f64, cs: f64) -> f64 {
        cb + cs - (cb * cs)
    }
    pub fn overlay(cb: f64, cs: f64) -> f64 {
        hard_light(cs, cb)
    }
    pub fn darken(cb: f64, cs: f64) -> f64 {
        if cb < cs { cb } else { cs }
    }
    pub fn lighten(cb: f64, cs: f64) -> f64 {
        if cb > cs { cb } else { cs }
    }
    pub fn color_dodge(cb: f64, cs: f64) -> f64 {
        if cb == 0.0 {
            0.0
        } else if cs == 1.0 {
            1.0
        } else {
            f64::min(1.0, cb / (1.0 - cs))
        }
    }
    pub fn color_burn(cb: f64, cs: f64) -> f64 {
        if cb == 1.0 {
            1.0
        } else if cs == 0.0 {
            0.0
        } else {
            1.0 - f64::min(1.0, (1.0 - cb) / cs)
        }
    }
    pub fn hard_light(cb: f64, cs: f64) -> f64 {
        if cs <= 0.5 { multiply(cb, 2.0 * cs) } else { screen(cb, 2.0 * cs - 1.0) }
    }
    pub fn soft_light(cb: f64, cs: f64) -> f64 {
        if cs <= 0.5 {
            cb - (1.0 - 2.0 * cs) * cb * (1.0 - cb)
        } else {
            let d = if cb <= 0.25 { ((16.0 * cb - 12.0) * cb + 4.0) * cb } else { cb.sqrt() };
            cb + (2.0 * cs - 1.0) * (d - cb)
        }
    }
    pub fn difference(cb: f64, cs: f64) -> f64 {
        (cb - cs).abs()
    }
    pub fn exclusion(cb: f64, cs: f64) -> f64 {
        cb + cs - 2.0 * cb * cs
    }
    // The painter modes (not in the W3C text): linear dodge, subtract, divide, linear light.
    pub fn add(cb: f64, cs: f64) -> f64 {
        f64::min(1.0, cb + cs)
    }
    pub fn subtract(cb: f64, cs: f64) -> f64 {
        f64::max(0.0, cb - cs)
    }
    pub fn divide(cb: f64, cs: f64) -> f64 {
        if cs == 0.0 { 1.0 } else { f64::min(1.0, cb / cs) }
    }
    pub fn linear_light(cb: f64, cs: f64) -> f64 {
        // Linear burn below half, linear dodge above.
        if cs <= 0.5 { f64::max(0.0, cb + 2.0 * cs - 1.0) } else { f64::min(1.0, cb + 2.0 * (cs - 0.5)) }
    }

    pub type Rgb = (f64, f64, f64);

    pub fn lum(c: Rgb, w: [f64; 3]) -> f64 {
        w[0] * c.0 + w[1] * c.1 + w[2] * c.2
    }
    pub fn clip_color(c: Rgb, w: [f64; 3]) -> Rgb {
        let l = lum(c, w);
        let n = c.0.min(c.1).min(c.2);
        let x = c.0.max(c.1).max(c.2);
        let mut c = c;
        if n < 0.0 {
            c = (l + (c.0 - l) * l / (l - n), l + (c.1 - l) * l / (l - n), l + (c.2 - l) * l / (l - n));
        }
        if x > 1.0 {
            c = (
                l + (c.0 - l) * (1.0 - l) / (x - l),
                l + (c.1 - l) * (1.0 - l) / (x - l),
                l + (c.2 - l) * (1.0 - l) / (x - l),
            );
        }
        c
    }
    pub fn set_lum(c: Rgb, l: f64, w: [f64; 3]) -> Rgb {
        let d = l - lum(c, w);
        clip_color((c.0 + d, c.1 + d, c.2 + d), w)
    }
    pub fn sat(c: Rgb) -> f64 {
        c.0.max(c.1).max(c.2) - c.0.min(c.1).min(c.2)
    }
    pub fn set_sat(c: Rgb, s: f64) -> Rgb {
        // Name the channels by rank, then write them back in place.
        let mut v = [(c.0, 0usize), (c.1, 1), (c.2, 2)];
        v.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (cmin, cmid, cmax) = (v[0].0, v[1].0, v[2].0);
        let (new_mid, new_max) = if cmax > cmin { ((cmid - cmin) * s / (cmax - cmin), s) } else { (0.0, 0.0) };
        let mut out = [0.0; 3];
        out[v[1].1] = new_mid;
        out[v[2].1] = new_max;
        out[v[0].1] = 0.0;
        (out[0], out[1], out[2])
    }
    pub fn hue(cb: Rgb, cs: Rgb, w: [f64; 3]) -> Rgb {
        set_lum(set_sat(cs, sat(cb)), lum(cb, w), w)
    }
    pub fn saturation(cb: Rgb, cs: Rgb, w: [f64; 3]) -> Rgb {
        set_lum(set_sat(cb, sat(cs)), lum(cb, w), w)
    }
    pub fn color(cb: Rgb, cs: Rgb, w: [f64; 3]) -> Rgb {
        set_lum(cs, lum(cb, w), w)
    }
    pub fn luminosity(cb: Rgb, cs: Rgb, w: [f64; 3]) -> Rgb {
        set_lum(cb, lum(cs, w), w)
    }

    /// 5.1 and 9.1.4: `Cs' = (1 - αb) Cs + αb B(Cb, Cs)`, then `co = αs Cs' + αb Cb (1 - αs)`,
    /// `αo = αs + αb (1 - αs)`, `Co = co / αo`.
    pub fn composite(blended: Rgb, cb: Rgb, ab: f64, cs: Rgb, a_s: f64) -> (Rgb, f64) {
        let ao = a_s + ab * (1.0 - a_s);
        if ao == 0.0 {
            return ((0.0, 0.0, 0.0), 0.0);
        }
        let one = |cb: f64, cs: f64, b: f64| {
            let cs2 = (1.0 - ab) * cs + ab * b;
            (a_s * cs2 + ab * cb * (1.0 - a_s)) / ao
        };
        ((one(cb.0, cs.0, blended.0), one(cb.1, cs.1, blended.1), one(cb.2, cs.2, blended.2)), ao)
    }
}

/// The reference's `B` of `mode`.
fn reference_blend(mode: LayerBlend, cb: reference::Rgb, cs: reference::Rgb) -> reference::Rgb {
    use reference as r;
    let w = LUMINANCE;
    let sep = |f: fn(f64, f64) -> f64| (f(cb.0, cs.0), f(cb.1, cs.1), f(cb.2, cs.2));
    match mode {
        LayerBlend::Normal => sep(r::normal),
        LayerBlend::Darken => sep(r::darken),
        LayerBlend::Multiply => sep(r::multiply),
        LayerBlend::ColorBurn => sep(r::color_burn),
        LayerBlend::Lighten => sep(r::lighten),
        LayerBlend::Screen => sep(r::screen),
        LayerBlend::ColorDodge => sep(r::color_dodge),
        LayerBlend::Add => sep(r::add),
        LayerBlend::Overlay => sep(r::overlay),
        LayerBlend::SoftLight => sep(r::soft_light),
        LayerBlend::HardLight => sep(r::hard_light),
        LayerBlend::LinearLight => sep(r::linear_light),
        LayerBlend::Difference => sep(r::difference),
        LayerBlend::Exclusion => sep(r::exclusion),
        LayerBlend::Subtract => sep(r::subtract),
        LayerBlend::Divide => sep(r::divide),
        LayerBlend::Hue => r::hue(cb, cs, w),
        LayerBlend::Saturation => r::saturation(cb, cs, w),
        LayerBlend::Color => r::color(cb, cs, w),
        LayerBlend::Luminosity => r::luminosity(cb, cs, w),
    }
}

/// Channel values that hit every branch: the ends, the halves and quarters where the
/// formulas switch, and random values.
fn samples(rng: &mut SplitMix64) -> f64 {
    const SPECIAL: [f64; 7] = [0.0, 1.0, 0.5, 0.25, 0.75, 1e-9, 1.0 - 1e-9];
    if rng.below(4) == 0 { SPECIAL[rng.below(SPECIAL.len() as u64) as usize] } else { rng.unit() }
}

fn color(rng: &mut SplitMix64) -> LinearRgba {
    LinearRgba::new(samples(rng), samples(rng), samples(rng), samples(rng))
}

#[test]
fn every_mode_matches_the_reference_written_from_the_spec() {
    let mut rng = SplitMix64(0x5eed_b1e4d);
    let mut worst = 0.0f64;
    for mode in LayerBlend::ALL {
        for _ in 0..20_000 {
            let (b, s, opacity) = (color(&mut rng), color(&mut rng), samples(&mut rng));
            let cb = (b.0[0], b.0[1], b.0[2]);
            let cs = (s.0[0], s.0[1], s.0[2]);
            let want_b = reference_blend(mode, cb, cs);
            let got_b = mode.blend_rgb([cb.0, cb.1, cb.2], [cs.0, cs.1, cs.2]);
            for (g, w) in got_b.iter().zip([want_b.0, want_b.1, want_b.2]) {
                worst = worst.max((g - w).abs());
                assert!((g - w).abs() <= 1e-12, "{mode:?} B({cb:?}, {cs:?}) = {got_b:?}, reference {want_b:?}");
            }
            let (want_c, want_a) = reference::composite(want_b, cb, b.0[3], cs, s.0[3] * opacity);
            let got = mode.composite(b, s, opacity);
            let want = [want_c.0, want_c.1, want_c.2, want_a];
            for (g, w) in got.0.iter().zip(want) {
                worst = worst.max((g - w).abs());
                assert!(
                    (g - w).abs() <= 1e-12,
                    "{mode:?} composite({b:?}, {s:?}, {opacity}) = {got:?}, reference {want:?}"
                );
            }
        }
    }
    // Every operation is a handful of f64 steps: agreement to a few ulps of 1.
    assert!(worst <= 1e-12, "{worst:e}");
}

#[test]
fn results_stay_in_the_unit_range() {
    let mut rng = SplitMix64(7);
    for mode in LayerBlend::ALL {
        for _ in 0..20_000 {
            let (b, s, opacity) = (color(&mut rng), color(&mut rng), samples(&mut rng));
            let c = mode.composite(b, s, opacity);
            for v in c.0 {
                assert!((-1e-12..=1.0 + 1e-12).contains(&v), "{mode:?}: {b:?} + {s:?} at {opacity} gives {c:?}");
            }
            let x = mode.composite_scalar(b.0[0], s.0[0], opacity);
            assert!((-1e-12..=1.0 + 1e-12).contains(&x), "{mode:?} scalar {x}");
        }
    }
}

#[test]
fn a_transparent_or_opacity_zero_layer_changes_nothing() {
    let mut rng = SplitMix64(11);
    for mode in LayerBlend::ALL {
        for _ in 0..2_000 {
            let b = color(&mut rng);
            let mut s = color(&mut rng);
            for (source, opacity) in [
                (s, 0.0),
                (
                    {
                        s.0[3] = 0.0;
                        s
                    },
                    1.0,
                ),
            ] {
                let c = mode.composite(b, source, opacity);
                if b.0[3] == 0.0 {
                    assert_eq!(c, LinearRgba::ZERO, "{mode:?}");
                    continue;
                }
                for (x, y) in c.0.iter().zip(b.0) {
                    assert!((x - y).abs() <= 1e-15, "{mode:?}: {b:?} became {c:?}");
                }
            }
            assert_eq!(mode.composite_scalar(b.0[0], s.0[0], 0.0), b.0[0], "{mode:?}");
        }
    }
}

#[test]
fn an_opaque_normal_layer_replaces_and_blends_see_an_opaque_backdrop() {
    let mut rng = SplitMix64(13);
    for _ in 0..2_000 {
        let mut b = color(&mut rng);
        let mut s = color(&mut rng);
        s.0[3] = 1.0;
        // Normal at full opacity: the layer's color, whatever is below.
        let c = LayerBlend::Normal.composite(b, s, 1.0);
        for (x, y) in c.0.iter().zip(s.0) {
            assert!((x - y).abs() <= 1e-15);
        }
        // Over an opaque backdrop an opaque source gives exactly B(Cb, Cs).
        b.0[3] = 1.0;
        for mode in LayerBlend::ALL {
            let c = mode.composite(b, s, 1.0);
            let want = mode.blend_rgb([b.0[0], b.0[1], b.0[2]], [s.0[0], s.0[1], s.0[2]]);
            for (x, y) in c.0.iter().take(3).zip(want) {
                assert!((x - y).abs() <= 1e-15, "{mode:?}");
            }
            assert_eq!(c.0[3], 1.0);
        }
    }
}

#[test]
fn the_non_separable_modes_keep_what_they_say() {
    // Luminosity takes the source's luminance and keeps the backdrop's hue: a gray source
    // over a red backdrop gives a red of the gray's luminance (where that fits in the cube).
    let lum = |c: [f64; 3]| LUMINANCE[0] * c[0] + LUMINANCE[1] * c[1] + LUMINANCE[2] * c[2];
    let red = [0.5, 0.1, 0.1];
    let gray = [0.2, 0.2, 0.2];
    let c = LayerBlend::Luminosity.blend_rgb(red, gray);
    assert!((lum(c) - 0.2).abs() < 1e-12, "{c:?}");
    assert!(c[0] > c[1] && (c[1] - c[2]).abs() < 1e-12, "{c:?}");
    // Color keeps the backdrop's luminance.
    let c = LayerBlend::Color.blend_rgb(gray, [0.9, 0.2, 0.1]);
    assert!((lum(c) - 0.2).abs() < 1e-12, "{c:?}");
    // Saturation from a gray source desaturates to the backdrop's luminance.
    let c = LayerBlend::Saturation.blend_rgb(red, gray);
    assert!(c.iter().all(|&v| (v - lum(red)).abs() < 1e-12), "{c:?}");
    // On a scalar channel they are Normal (a scalar has no hue).
    for mode in [LayerBlend::Hue, LayerBlend::Saturation, LayerBlend::Color, LayerBlend::Luminosity] {
        assert!(!mode.is_separable());
        assert_eq!(mode.blend_channel(0.3, 0.8), 0.8);
    }
    assert_eq!(LayerBlend::ALL.iter().filter(|m| m.is_separable()).count(), 16);
}
