// Mesh colors drawn from the hardware-filtered atlas (core/docs/atlas.md).
//
// Every face corner carries its 4D atlas coordinate (scaled.xy, offset.xy) in texel-centre
// units: at level l the coordinate is scaled / 2^min(l, k) + offset, k the face's class, and
// the normalised texture coordinate is (coordinate + 0.5) / level_size. Each mip level is its
// own 2D array texture (one layer per page), so trilinear is two explicit-level lookups.
//
// Pipeline constant FILTER: 0 nearest, 1 bilinear, 2 trilinear, 3 anisotropic.

override FILTER: u32 = 2u;

const MAX_LEVELS: u32 = 11u;

struct Frame {
    view_proj: mat4x4<f32>,
    // xyz: camera position in render space; w: radians per pixel (vertical field of view / height).
    camera: vec4<f32>,
    // x: forced level (< 0: automatic), y: lod bias, z: max anisotropic taps, w: level count.
    lod: vec4<f32>,
    // x: view (0 color, 1 resolution heat map, 2 mip level), y: wireframe (0/1),
    // z: lighting (0/1), w: lod mode (0 consistent along edges, 1 screen derivatives).
    view: vec4<u32>,
    // Per level: width, height, 1/width, 1/height.
    level_size: array<vec4<f32>, MAX_LEVELS>,
}

@group(0) @binding(0) var<uniform> frame: Frame;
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

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec4<f32>,
    // scaled.xy, offset.xy of this corner
    @location(2) coord: vec4<u32>,
    // scaled.xy, offset.xy of the block's first non-padding texel
    @location(3) block: vec4<u32>,
    // x: face id; y: page (bits 0-15), class k (16-19), side (20), corner (21-22)
    @location(4) info: vec2<u32>,
    // world-space sample spacing at this mesh vertex, at level 0
    @location(5) spacing: f32,
}

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) coord: vec4<f32>,
    @location(3) @interpolate(flat, either) block: vec4<u32>,
    @location(4) @interpolate(flat, either) info: vec2<u32>,
    // log2 of the sample spacing: interpolating the logarithm makes the level of detail
    // linear across a face even where its corners' spacings differ by orders of magnitude.
    @location(5) log_spacing: f32,
    @location(6) bary: vec3<f32>,
}

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    var out: VertexOut;
    out.clip = frame.view_proj * vec4<f32>(v.position, 1.0);
    out.world = v.position;
    out.normal = v.normal.xyz;
    out.coord = vec4<f32>(v.coord);
    out.block = v.block;
    out.info = v.info;
    out.log_spacing = log2(max(v.spacing, 1e-30));
    let corner = (v.info.y >> 21u) & 3u;
    out.bary = vec3<f32>(f32(corner == 0u), f32(corner == 1u), f32(corner == 2u));
    return out;
}

fn face_page(info: vec2<u32>) -> u32 {
    return info.y & 0xffffu;
}

fn face_class(info: vec2<u32>) -> u32 {
    return (info.y >> 16u) & 15u;
}

fn face_side(info: vec2<u32>) -> u32 {
    return (info.y >> 20u) & 1u;
}

// Bilinear lookup of level l at normalised uv on page `page`.
fn sample_level(l: u32, uv: vec2<f32>, page: u32) -> vec4<f32> {
    switch l {
        case 0u: { return textureSampleLevel(t0, s_linear, uv, page, 0.0); }
        case 1u: { return textureSampleLevel(t1, s_linear, uv, page, 0.0); }
        case 2u: { return textureSampleLevel(t2, s_linear, uv, page, 0.0); }
        case 3u: { return textureSampleLevel(t3, s_linear, uv, page, 0.0); }
        case 4u: { return textureSampleLevel(t4, s_linear, uv, page, 0.0); }
        case 5u: { return textureSampleLevel(t5, s_linear, uv, page, 0.0); }
        case 6u: { return textureSampleLevel(t6, s_linear, uv, page, 0.0); }
        case 7u: { return textureSampleLevel(t7, s_linear, uv, page, 0.0); }
        case 8u: { return textureSampleLevel(t8, s_linear, uv, page, 0.0); }
        case 9u: { return textureSampleLevel(t9, s_linear, uv, page, 0.0); }
        default: { return textureSampleLevel(t10, s_linear, uv, page, 0.0); }
    }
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

// The level of detail. Mode 0 uses only quantities that both faces of an edge share (the
// interpolated log of the per-vertex sample spacing, the distance to the eye, the
// interpolated smooth normal), so neighbouring faces pick the same level along their edge.
fn level_of_detail(world: vec3<f32>, normal: vec3<f32>, log_spacing: f32, dworld: f32) -> f32 {
    if frame.lod.x >= 0.0 {
        return frame.lod.x;
    }
    var footprint: f32;
    if frame.view.w == 0u {
        let to_eye = frame.camera.xyz - world;
        let dist = length(to_eye);
        let n = normalize(normal);
        let cos_view = max(abs(dot(n, to_eye)) / max(dist, 1e-30), 0.125);
        footprint = dist * frame.camera.w / cos_view;
    } else {
        footprint = dworld;
    }
    return log2(max(footprint, 1e-30)) - log_spacing + frame.lod.y;
}

struct Filtered {
    color: vec4<f32>,
    level: f32,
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

// A blue-to-red ramp for t in [0, 1].
fn heat(t: f32) -> vec3<f32> {
    let x = clamp(t, 0.0, 1.0);
    return clamp(vec3<f32>(1.5 - abs(4.0 * x - 3.0), 1.5 - abs(4.0 * x - 2.0), 1.5 - abs(4.0 * x - 1.0)), vec3<f32>(0.0), vec3<f32>(1.0));
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    let dcoord_dx = dpdx(in.coord.xy);
    let dcoord_dy = dpdy(in.coord.xy);
    let dworld = max(length(dpdx(in.world)), length(dpdy(in.world)));
    let wire = fwidth(in.bary);
    let filtered = filter_color(in, dcoord_dx, dcoord_dy, dworld);
    var rgb = filtered.color.rgb;
    if frame.view.x == 1u {
        rgb = heat(f32(face_class(in.info)) / 10.0);
    } else if frame.view.x == 2u {
        rgb = heat(filtered.level / max(frame.lod.w - 1.0, 1.0));
    }
    if frame.view.z == 1u {
        let to_eye = normalize(frame.camera.xyz - in.world);
        let diffuse = abs(dot(normalize(in.normal), to_eye));
        rgb = rgb * (0.25 + 0.75 * diffuse);
    }
    if frame.view.y == 1u {
        let d = in.bary / max(wire, vec3<f32>(1e-6));
        let edge = min(min(d.x, d.y), d.z);
        rgb = mix(vec3<f32>(0.05), rgb, clamp(edge - 0.5, 0.0, 1.0));
    }
    return vec4<f32>(rgb, 1.0);
}

struct Capture {
    @location(0) color: vec4<f32>,
    @location(1) coord: vec4<f32>,
    @location(2) ids: vec4<u32>,
    @location(3) derivatives: vec4<f32>,
}

// Test capture: the raw filtered color, the interpolated 4D coordinate, per pixel
// (face + 1, level, w1, w2) as bits, and the screen derivatives of the scaled coordinate,
// so that the CPU sampler can redo every lookup.
@fragment
fn fs_capture(in: VertexOut) -> Capture {
    let dcoord_dx = dpdx(in.coord.xy);
    let dcoord_dy = dpdy(in.coord.xy);
    let dworld = max(length(dpdx(in.world)), length(dpdy(in.world)));
    let filtered = filter_color(in, dcoord_dx, dcoord_dy, dworld);
    var out: Capture;
    out.color = filtered.color;
    out.coord = in.coord;
    out.ids = vec4<u32>(in.info.x + 1u, bitcast<u32>(filtered.level), bitcast<u32>(in.bary.y), bitcast<u32>(in.bary.z));
    out.derivatives = vec4<f32>(dcoord_dx, dcoord_dy);
    return out;
}
