// The hardware-filtered atlas (core/docs/atlas.md): each mip level is its own 2D array texture
// (one layer per page), so trilinear is two explicit-level lookups. Prepended: common.wgsl.
//
// Pipeline constants FILTER: 0 nearest, 1 bilinear, 2 trilinear, 3 anisotropic; LEVELS: the
// atlas's level count.

override FILTER: u32 = 2u;
// The atlas's level count (1 ..= 11): lookups of higher levels are compiled out.
override LEVELS: u32 = 11u;

@group(0) @binding(1) var s_linear: sampler;
@group(0) @binding(2) var t0: texture_2d_array<f32>;
@group(0) @binding(3) var t1: texture_2d_array<f32>;
@group(0) @binding(4) var t2: texture_2d_array<f32>;
@group(0) @binding(5) var t3: texture_2d_array<f32>;
@group(0) @binding(6) var t4: texture_2d_array<f32>;
@group(0) @binding(7) var t5: texture_2d_array<f32>;
@group(0) @binding(8) var t6: texture_2d_array<f32>;
@group(0) @binding(9) var t7: texture_2d_array<f32>;
@group(0) @binding(10) var t8: texture_2d_array<f32>;
@group(0) @binding(11) var t9: texture_2d_array<f32>;
@group(0) @binding(12) var t10: texture_2d_array<f32>;

// Bilinear lookup of level l at normalised uv on page `page`. An if-chain that ends at the
// scene's level count (pipeline constant LEVELS): the lookups of levels the atlas does not
// have are not compiled, which matters where a renderer runs every branch under a mask
// (llvmpipe).
fn sample_level(l: u32, uv: vec2<f32>, page: u32) -> vec4<f32> {
    if LEVELS <= 1u || l == 0u { return textureSampleLevel(t0, s_linear, uv, page, 0.0); }
    if LEVELS <= 2u || l == 1u { return textureSampleLevel(t1, s_linear, uv, page, 0.0); }
    if LEVELS <= 3u || l == 2u { return textureSampleLevel(t2, s_linear, uv, page, 0.0); }
    if LEVELS <= 4u || l == 3u { return textureSampleLevel(t3, s_linear, uv, page, 0.0); }
    if LEVELS <= 5u || l == 4u { return textureSampleLevel(t4, s_linear, uv, page, 0.0); }
    if LEVELS <= 6u || l == 5u { return textureSampleLevel(t5, s_linear, uv, page, 0.0); }
    if LEVELS <= 7u || l == 6u { return textureSampleLevel(t6, s_linear, uv, page, 0.0); }
    if LEVELS <= 8u || l == 7u { return textureSampleLevel(t7, s_linear, uv, page, 0.0); }
    if LEVELS <= 9u || l == 8u { return textureSampleLevel(t8, s_linear, uv, page, 0.0); }
    if LEVELS <= 10u || l == 9u { return textureSampleLevel(t9, s_linear, uv, page, 0.0); }
    return textureSampleLevel(t10, s_linear, uv, page, 0.0);
}

// The texel-centre coordinate of a 4D coordinate at level l (clamped to the face's class k).
fn level_position(coord: vec4<f32>, l: u32, k: u32) -> vec2<f32> {
    let le = min(l, k);
    return coord.xy * exp2(-f32(le)) + coord.zw;
}

fn position_to_uv(p: vec2<f32>, l: u32) -> vec2<f32> {
    return (p + vec2<f32>(0.5)) * frame.level_size[l].zw;
}

// Clamps a texel-centre position at level l into the face's triangle in its block.
fn clamp_to_face(p: vec2<f32>, block: vec4<u32>, info: vec2<u32>, l: u32) -> vec2<f32> {
    let k = face_class(info);
    let le = min(l, k);
    let origin = vec2<f32>(block.xy) * exp2(-f32(le)) + vec2<f32>(block.zw);
    let r = exp2(f32(k - le));
    var q = clamp(p - origin, vec2<f32>(0.0), vec2<f32>(r));
    let s = q.x + q.y;
    if face_side(info) == 0u {
        if s > r { q = q - vec2<f32>(0.5 * (s - r)); }
    } else {
        if s < r { q = q + vec2<f32>(0.5 * (r - s)); }
    }
    return origin + q;
}

fn bilinear_at(coord: vec4<f32>, info: vec2<u32>, l: u32) -> vec4<f32> {
    let p = level_position(coord, l, face_class(info));
    return sample_level(l, position_to_uv(p, l), face_page(info));
}

fn filter_color(in: VertexOut, dcoord_dx: vec2<f32>, dcoord_dy: vec2<f32>, dworld: f32) -> Filtered {
    let top = frame.lod.w - 1.0;
    var out: Filtered;
    let lod = clamp(level_of_detail(in.world, in.normal, in.log_spacing, dworld), 0.0, top);
    out.level = lod;
    if FILTER == 0u {
        // The texel whose centre is nearest (what a nearest sampler returns: floor(u * w)).
        // A texel fetch, since GLSL (WebGL2) cannot pair one texture with two samplers.
        let p = level_position(in.coord, 0u, face_class(in.info));
        let texel = vec2<i32>(floor(position_to_uv(p, 0u) * frame.level_size[0].xy));
        out.color = textureLoad(t0, texel, face_page(in.info), 0);
        out.level = 0.0;
        return out;
    }
    if FILTER == 1u {
        out.color = bilinear_at(in.coord, in.info, 0u);
        out.level = 0.0;
        return out;
    }
    if FILTER == 2u {
        if lod <= 0.0 {
            // Magnified: one lookup at a constant level.
            out.color = bilinear_at(in.coord, in.info, 0u);
            return out;
        }
        let l0 = u32(floor(lod));
        let f = lod - floor(lod);
        let c0 = bilinear_at(in.coord, in.info, l0);
        if f > 0.0 {
            out.color = mix(c0, bilinear_at(in.coord, in.info, l0 + 1u), f);
        } else {
            out.color = c0;
        }
        return out;
    }
    // Anisotropic: taps along the footprint's major axis, each clamped to the face.
    let lx = length(dcoord_dx);
    let ly = length(dcoord_dy);
    var major = dcoord_dx;
    if ly > lx { major = dcoord_dy; }
    let ratio = max(lx, ly) / max(min(lx, ly), 1e-30);
    let taps = u32(clamp(ceil(ratio), 1.0, max(frame.lod.z, 1.0)));
    let level = clamp(lod - log2(f32(taps)), 0.0, top);
    out.level = level;
    let l0 = u32(floor(level));
    let f = level - floor(level);
    let l1 = min(l0 + 1u, u32(top));
    let k = face_class(in.info);
    let page = face_page(in.info);
    var sum = vec4<f32>(0.0);
    for (var i = 0u; i < taps; i++) {
        let t = (f32(i) + 0.5) / f32(taps) - 0.5;
        let c = in.coord + vec4<f32>(t * major, 0.0, 0.0);
        let p0 = clamp_to_face(level_position(c, l0, k), in.block, in.info, l0);
        var tap = sample_level(l0, position_to_uv(p0, l0), page);
        if f > 0.0 {
            let p1 = clamp_to_face(level_position(c, l1, k), in.block, in.info, l1);
            tap = mix(tap, sample_level(l1, position_to_uv(p1, l1), page), f);
        }
        sum += tap;
    }
    out.color = sum / f32(taps);
    return out;
}

