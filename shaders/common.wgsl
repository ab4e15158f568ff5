// Shared by every mesh pipeline (prepended to mesh_atlas.wgsl, mesh_software.wgsl and
// plain_uv.wgsl): the frame uniforms, the vertex stage, the level of detail, views and the
// fragment entry points. Each pipeline file defines `filter_color`.
//
// Every face corner carries its 4D atlas coordinate (scaled.xy, offset.xy) in texel-centre
// units: at level l the coordinate is scaled / 2^min(l, k) + offset, k the face's class.

const MAX_LEVELS: u32 = 11u;

struct Frame {
    view_proj: mat4x4<f32>,
    // xyz: camera position in render space; w: radians per pixel (vertical field of view / height).
    camera: vec4<f32>,
    // x: forced level (< 0: automatic), y: lod bias, z: max anisotropic taps, w: level count.
    lod: vec4<f32>,
    // x: view (0 color, 1 resolution heat map, 2 mip level), y: wireframe (0/1),
    // z: lighting (0/1), w: lod mode (0 consistent along edges, 1 screen derivatives, 2
    // consistent from the vertices' spacing alone).
    view: vec4<u32>,
    // x: face count.
    mesh: vec4<u32>,
    // Level 0's pages: width, height, 1/width, 1/height.
    level0_size: vec4<f32>,
    // Per level: x, y of its origin in the packed atlas texture, z: the layer of its page 0.
    level_place: array<vec4<u32>, MAX_LEVELS>,
    // The packed atlas texture: width, height, 1/width, 1/height.
    atlas_size: vec4<f32>,
}

@group(0) @binding(0) var<uniform> frame: Frame;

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
    // the face's own world-space sample spacing at level 0 (the same at its three corners)
    @location(6) face_spacing: f32,
}

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) coord: vec4<f32>,
    @location(3) @interpolate(flat, either) block: vec4<u32>,
    @location(4) @interpolate(flat, either) info: vec2<u32>,
    // Level-of-detail modes 0 and 2: the consistent level of detail at this corner (before
    // the bias, see `corner_level`); mode 1: minus the log2 of the sample spacing. Interpolated.
    @location(5) corner_lod: f32,
    @location(6) bary: vec3<f32>,
    // x: log2 of the corners' sample spacing, interpolated; y: log2 of the face's own (the
    // same at every corner). See `level_of_detail`.
    @location(7) log_spacing: vec2<f32>,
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
    let log_spacing = log2(max(v.spacing, 1e-30));
    if frame.view.w != 1u {
        out.corner_lod = corner_level(v.position, v.normal.xyz, log_spacing);
    } else {
        out.corner_lod = -log_spacing;
    }
    out.log_spacing = vec2<f32>(log_spacing, log2(max(v.face_spacing, 1e-30)));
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

// The consistent level of detail at a mesh vertex: log2 of the pixel footprint on the surface
// (eye distance times radians per pixel, over the cosine of the view angle of the smooth
// normal, clamped at 1/8) over the sample spacing. It depends only on the vertex (position,
// smooth normal, spacing), which the faces around it share, so interpolating it along an
// edge gives both faces the same level there. Interpolated linearly in the logarithm: across
// a face whose corners' eye distances differ by 2x, the level is off the per-pixel formula by
// at most log2(1.5) - 0.5 = 0.085.
fn corner_level(position: vec3<f32>, normal: vec3<f32>, log_spacing: f32) -> f32 {
    let to_eye = frame.camera.xyz - position;
    let dist = length(to_eye);
    let n = normalize(normal);
    let cos_view = max(abs(dot(n, to_eye)) / max(dist, 1e-30), 0.125);
    return log2(max(dist * frame.camera.w / cos_view, 1e-30)) - log_spacing;
}

// How far inside a face its own sample spacing replaces its corners': 0 on its edges (where
// the level must be the one its neighbour computes there), 1 where every barycentric weight is
// at least 1/12 (the middle 56 % of the face's area).
fn own_spacing_weight(bary: vec3<f32>) -> f32 {
    return clamp(12.0 * min(bary.x, min(bary.y, bary.z)), 0.0, 1.0);
}

// The level of detail. Mode 0 (consistent along edges) interpolates the corners' levels;
// mode 1 takes the footprint from screen derivatives of the world position. Both divide the
// footprint by a sample spacing that is the corners' (the smallest of the faces around each
// vertex, shared along edges) on a face's edges and the face's own inside it
// (`own_spacing_weight`): a coarse face beside finer ones would otherwise be drawn up to
// log2(R_fine / R_coarse) levels too blurred.
fn level_of_detail(in: VertexOut, dworld: f32) -> f32 {
    if frame.lod.x >= 0.0 {
        return frame.lod.x;
    }
    let own = own_spacing_weight(in.bary) * (in.log_spacing.y - in.log_spacing.x);
    if frame.view.w == 2u {
        // Mode 2: the vertices' spacing alone (the benchmark's comparison).
        return in.corner_lod + frame.lod.y;
    }
    if frame.view.w == 0u {
        return in.corner_lod - own + frame.lod.y;
    }
    return log2(max(dworld, 1e-30)) + in.corner_lod - own + frame.lod.y;
}

struct Filtered {
    color: vec4<f32>,
    level: f32,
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
