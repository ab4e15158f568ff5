// The hardware-filtered atlas (core/docs/atlas.md): every mip level packed into one 2D array
// texture (render/src/packing.rs), level l's page p at layer level_place[l].z + p and origin
// level_place[l].xy, so trilinear is two explicit-level lookups in the same texture.
// Prepended: common.wgsl.
//
// Pipeline constant FILTER: 0 nearest, 1 bilinear, 2 trilinear, 3 anisotropic.

override FILTER: u32 = 2u;

@group(0) @binding(1) var s_linear: sampler;
@group(0) @binding(2) var atlas: texture_2d_array<f32>;

// Bilinear lookup of level l at texel-centre position p on page `page` of plane `plane` (0
// base color, 1 material, 2 emissive: the same layers, frame.planes.y apart): one texture for
// every level and plane, so the lookup does not branch on either.
fn sample_level(l: u32, p: vec2<f32>, page: u32, plane: u32) -> vec4<f32> {
    let place = frame.level_place[l];
    let uv = (p + vec2<f32>(place.xy) + vec2<f32>(0.5)) * frame.atlas_size.zw;
    return textureSampleLevel(atlas, s_linear, uv, plane * frame.planes.y + page + place.z, 0.0);
}

// 2^-e for 0 <= e <= 126, exactly, from the exponent bits (no exp2 polynomial).
fn inverse_power_of_two(e: u32) -> f32 {
    return bitcast<f32>((127u - e) << 23u);
}

// The texel-centre coordinate of a 4D coordinate at level l (clamped to the face's class k).
fn level_position(coord: vec4<f32>, l: u32, k: u32) -> vec2<f32> {
    let le = min(l, k);
    return coord.xy * inverse_power_of_two(le) + coord.zw;
}

// Clamps a texel-centre position at level l into the face's triangle in its block.
fn clamp_to_face(p: vec2<f32>, block: vec4<u32>, info: vec2<u32>, l: u32) -> vec2<f32> {
    let k = face_class(info);
    let le = min(l, k);
    let origin = vec2<f32>(block.xy) * inverse_power_of_two(le) + vec2<f32>(block.zw);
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

fn bilinear_at(coord: vec4<f32>, info: vec2<u32>, l: u32, plane: u32) -> vec4<f32> {
    let p = level_position(coord, l, face_class(info));
    return sample_level(l, p, face_page(info), plane);
}

fn filter_color(in: VertexOut, dcoord_dx: vec2<f32>, dcoord_dy: vec2<f32>, dworld: f32, plane: u32) -> Filtered {
    let top = frame.lod.w - 1.0;
    var out: Filtered;
    let lod = clamp(level_of_detail(in, dworld), 0.0, top);
    out.level = lod;
    if FILTER == 0u {
        // The texel whose centre is nearest (what a nearest sampler returns: floor(u * w)).
        // A texel fetch, since GLSL (WebGL2) cannot pair one texture with two samplers.
        let p = level_position(in.coord, 0u, face_class(in.info));
        let texel = vec2<i32>(floor((p + vec2<f32>(0.5)) * frame.level0_size.zw * frame.level0_size.xy));
        out.color = textureLoad(atlas, texel, plane * frame.planes.y + face_page(in.info), 0);
        out.level = 0.0;
        return out;
    }
    if FILTER == 1u {
        out.color = bilinear_at(in.coord, in.info, 0u, plane);
        out.level = 0.0;
        return out;
    }
    if FILTER == 2u {
        // One lookup where the blend factor is 0: magnified, clamped at the coarsest level, or
        // exactly on a level (`lod - floor(lod)` is below 1, never 1); two elsewhere. A GPU
        // skips the second lookup for whole coherent groups of pixels; the render benchmark
        // measures what llvmpipe makes of it (render/docs/trilinear.md).
        let l0 = u32(floor(lod));
        let f = lod - floor(lod);
        let c0 = bilinear_at(in.coord, in.info, l0, plane);
        out.color = c0;
        if f > 0.0 {
            out.color = mix(c0, bilinear_at(in.coord, in.info, min(l0 + 1u, u32(top)), plane), f);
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
        var tap = sample_level(l0, p0, page, plane);
        if f > 0.0 && f < 1.0 {
            let p1 = clamp_to_face(level_position(c, l1, k), in.block, in.info, l1);
            tap = mix(tap, sample_level(l1, p1, page, plane), f);
        }
        sum += tap;
    }
    out.color = sum / f32(taps);
    return out;
}


// The screen-space derivatives (d/dx, d/dy) of the material plane's height, from lookups
// inside the face: the height's gradient in the block (two central differences a texel long
// at the level the filter reads, each end clamped into the face's triangle, solved for the
// gradient) times the screen derivatives of the level position. Screen derivatives of the
// filtered height itself would take their neighbours from helper pixels across the face's
// edge, which read other blocks' texels: a seam in the normal along every edge.
fn height_derivatives(in: VertexOut, dcoord_dx: vec2<f32>, dcoord_dy: vec2<f32>, dworld: f32) -> vec2<f32> {
    var l = 0u;
    if FILTER >= 2u {
        l = u32(floor(clamp(level_of_detail(in, dworld), 0.0, frame.lod.w - 1.0)));
    }
    let k = face_class(in.info);
    let page = face_page(in.info);
    let p = level_position(in.coord, l, k);
    let a0 = clamp_to_face(p - vec2<f32>(0.5, 0.0), in.block, in.info, l);
    let a1 = clamp_to_face(p + vec2<f32>(0.5, 0.0), in.block, in.info, l);
    let b0 = clamp_to_face(p - vec2<f32>(0.0, 0.5), in.block, in.info, l);
    let b1 = clamp_to_face(p + vec2<f32>(0.0, 0.5), in.block, in.info, l);
    let da = a1 - a0;
    let db = b1 - b0;
    let det = da.x * db.y - da.y * db.x;
    // Central differences a texel long; a face too small for two independent ones is flat.
    if abs(det) < 0.05 {
        return vec2<f32>(0.0);
    }
    let ha = sample_level(l, a1, page, 1u).b - sample_level(l, a0, page, 1u).b;
    let hb = sample_level(l, b1, page, 1u).b - sample_level(l, b0, page, 1u).b;
    // grad · da = ha, grad · db = hb.
    let grad = vec2<f32>(ha * db.y - hb * da.y, hb * da.x - ha * db.x) / det;
    let scale = inverse_power_of_two(min(l, k));
    return vec2<f32>(dot(grad, dcoord_dx * scale), dot(grad, dcoord_dy * scale));
}
