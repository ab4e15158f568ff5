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
    // x: view (0 color, 1 resolution heat map, 2 mip level, 3 a material channel: planes.w),
    // y: wireframe (0/1), z: shading (0 unlit, 1 headlight, 2 metallic-roughness), w: lod mode (0 consistent along edges, 1 screen derivatives, 2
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
    // x: planes in the atlas texture (1, or 3 with material and emissive), y: layers of one
    // plane, w: the channel a channel view shows (1 roughness, 2 metallic, 3 emissive,
    // 4 height, 5 normal, 6 mask).
    planes: vec4<u32>,
    // Without material planes: roughness, metallic, height; w: world units of a height of 1.
    material: vec4<f32>,
    // Without material planes: emissive RGB; w: the headlight's radiance.
    emissive: vec4<f32>,
    // The environment's radiance straight up (+y) and straight down (rgb).
    sky: vec4<f32>,
    ground: vec4<f32>,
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

const PI: f32 = 3.14159265358979;
// The smallest perceptual roughness shaded (meshcolors::brdf::MIN_ROUGHNESS).
const MIN_ROUGHNESS: f32 = 0.03;

// Plane `plane` of the atlas at this pixel, filtered as the base color is (1: roughness,
// metallic, height and the shown mask's weight; 2: emissive), or `constant` when the scene
// holds no material planes.
fn plane_or(in: VertexOut, dcoord_dx: vec2<f32>, dcoord_dy: vec2<f32>, dworld: f32, plane: u32, constant: vec4<f32>) -> vec4<f32> {
    if frame.planes.x == 3u {
        return filter_color(in, dcoord_dx, dcoord_dy, dworld, plane).color;
    }
    return constant;
}

// The shading normal with the height's bumps (Mikkelsen, "Bump Mapping Unparametrized
// Surfaces on the GPU", 2010): the surface gradient of the height from its screen derivatives
// (`dh`, from `height_derivatives` of the pipeline file: lookups inside the face), no tangent
// space. `n` faces the eye. Called in uniform control flow (derivatives of the position).
fn bumped_normal(n: vec3<f32>, world: vec3<f32>, dh: vec2<f32>) -> vec3<f32> {
    let dp_dx = dpdx(world);
    let dp_dy = dpdy(world);
    let r1 = cross(dp_dy, n);
    let r2 = cross(n, dp_dx);
    let det = dot(dp_dx, r1);
    let grad = sign(det) * frame.material.w * (dh.x * r1 + dh.y * r2);
    let bumped = abs(det) * n - grad;
    if dot(bumped, bumped) <= 0.0 || frame.material.w == 0.0 {
        return n;
    }
    return normalize(bumped);
}

// Karis's fit of the split-sum environment BRDF: scale and bias of F0 (meshcolors::brdf::environment_brdf).
fn environment_brdf(roughness: f32, n_dot_v: f32) -> vec2<f32> {
    let r = roughness * vec4<f32>(-1.0, -0.0275, -0.572, 0.022) + vec4<f32>(1.0, 0.0425, 1.04, -0.04);
    let a004 = min(r.x * r.x, exp2(-9.28 * max(n_dot_v, 0.0))) * r.x + r.y;
    return vec2<f32>(-1.04, 1.04) * a004 + r.zw;
}

fn environment(d: vec3<f32>) -> vec3<f32> {
    return mix(frame.ground.rgb, frame.sky.rgb, clamp(0.5 + 0.5 * d.y, 0.0, 1.0));
}

// The glTF metallic-roughness model under the headlight (L = V) and the environment, plus
// emission: meshcolors::brdf::shade_viewport, term for term. `n` faces the eye.
fn shade_pbr(base: vec3<f32>, material: vec3<f32>, emissive: vec3<f32>, n: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
    let roughness = clamp(material.x, 0.0, 1.0);
    let metallic = clamp(material.y, 0.0, 1.0);
    let r = max(roughness, MIN_ROUGHNESS);
    let a = r * r;
    let a2 = a * a;
    let f0 = mix(vec3<f32>(0.04), base, metallic);
    let c_diff = base * (1.0 - metallic);
    let n_dot_v = dot(n, v);
    var out = vec3<f32>(0.0);
    if n_dot_v > 0.0 {
        // L = V: H = V, N·H = N·L = N·V, V·H = 1 (Fresnel is F0).
        let t = n_dot_v * n_dot_v * (a2 - 1.0) + 1.0;
        let d = a2 / (PI * t * t);
        let g = n_dot_v + sqrt(a2 + (1.0 - a2) * n_dot_v * n_dot_v);
        let specular = d / (g * g);
        out = ((vec3<f32>(1.0) - f0) * c_diff / PI + f0 * specular) * frame.emissive.w * n_dot_v;
    }
    let ab = environment_brdf(roughness, n_dot_v);
    let reflected = normalize(2.0 * n_dot_v * n - v);
    out += c_diff * environment(n) + (f0 * ab.x + ab.y) * environment(reflected);
    return out + emissive;
}

// A value in [0, 1] shown as that display value (the target encodes linear to sRGB).
fn display_value(x: vec3<f32>) -> vec3<f32> {
    let c = clamp(x, vec3<f32>(0.0), vec3<f32>(1.0));
    return select(pow((c + 0.055) / 1.055, vec3<f32>(2.4)), c / 12.92, c <= vec3<f32>(0.04045));
}

// The wireframe overlay and the heat-map views, shared by both entry points.
fn overlay(in: VertexOut, rgb_in: vec3<f32>, level: f32) -> vec3<f32> {
    var rgb = rgb_in;
    if frame.view.x == 1u {
        rgb = heat(f32(face_class(in.info)) / 10.0);
    } else if frame.view.x == 2u {
        rgb = heat(level / max(frame.lod.w - 1.0, 1.0));
    }
    return rgb;
}

fn wireframe(in: VertexOut, rgb: vec3<f32>, wire: vec3<f32>) -> vec3<f32> {
    if frame.view.y == 1u {
        let d = in.bary / max(wire, vec3<f32>(1e-6));
        let edge = min(min(d.x, d.y), d.z);
        return mix(vec3<f32>(0.05), rgb, clamp(edge - 0.5, 0.0, 1.0));
    }
    return rgb;
}

// The colors: unlit or under the headlight. Reads the base color plane only (the material
// code lives in `fs_material`, a pipeline of its own, so that a software rasteriser, which
// runs both sides of a branch, pays nothing for it here).
@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    let dcoord_dx = dpdx(in.coord.xy);
    let dcoord_dy = dpdy(in.coord.xy);
    let dworld = max(length(dpdx(in.world)), length(dpdy(in.world)));
    let wire = fwidth(in.bary);
    let filtered = filter_color(in, dcoord_dx, dcoord_dy, dworld, 0u);
    var rgb = overlay(in, filtered.color.rgb, filtered.level);
    if frame.view.z != 0u {
        let to_eye = normalize(frame.camera.xyz - in.world);
        let diffuse = abs(dot(normalize(in.normal), to_eye));
        rgb = rgb * (0.25 + 0.75 * diffuse);
    }
    return vec4<f32>(wireframe(in, rgb, wire), 1.0);
}

// The material views: lit with the glTF metallic-roughness model (frame.view.z == 2), or one
// channel (frame.view.x == 3, frame.planes.w), with the material planes or the constants.
@fragment
fn fs_material(in: VertexOut) -> @location(0) vec4<f32> {
    let dcoord_dx = dpdx(in.coord.xy);
    let dcoord_dy = dpdy(in.coord.xy);
    let dworld = max(length(dpdx(in.world)), length(dpdy(in.world)));
    let wire = fwidth(in.bary);
    let filtered = filter_color(in, dcoord_dx, dcoord_dy, dworld, 0u);
    let to_eye = normalize(frame.camera.xyz - in.world);
    var n = normalize(in.normal);
    if dot(n, to_eye) < 0.0 {
        n = -n;
    }
    let material = plane_or(in, dcoord_dx, dcoord_dy, dworld, 1u, vec4<f32>(frame.material.xyz, 1.0));
    let emissive = plane_or(in, dcoord_dx, dcoord_dy, dworld, 2u, vec4<f32>(frame.emissive.xyz, 1.0)).rgb;
    var dh = vec2<f32>(0.0);
    if frame.planes.x == 3u && frame.material.w != 0.0 {
        dh = height_derivatives(in, dcoord_dx, dcoord_dy, dworld);
    }
    let shading_normal = bumped_normal(n, in.world, dh);
    var rgb = overlay(in, filtered.color.rgb, filtered.level);
    if frame.view.x == 3u {
        let channel = frame.planes.w;
        if channel == 1u {
            rgb = display_value(vec3<f32>(material.x));
        } else if channel == 2u {
            rgb = display_value(vec3<f32>(material.y));
        } else if channel == 3u {
            rgb = emissive;
        } else if channel == 4u {
            rgb = display_value(vec3<f32>(material.z));
        } else if channel == 6u {
            rgb = display_value(vec3<f32>(material.w));
        } else {
            rgb = display_value(0.5 + 0.5 * shading_normal);
        }
    } else if frame.view.z == 2u {
        rgb = shade_pbr(rgb, material.xyz, emissive, shading_normal, to_eye);
    } else if frame.view.z == 1u {
        rgb = rgb * (0.25 + 0.75 * abs(dot(n, to_eye)));
    }
    return vec4<f32>(wireframe(in, rgb, wire), 1.0);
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
    let filtered = filter_color(in, dcoord_dx, dcoord_dy, dworld, 0u);
    var out: Capture;
    out.color = filtered.color;
    out.coord = in.coord;
    out.ids = vec4<u32>(in.info.x + 1u, bitcast<u32>(filtered.level), bitcast<u32>(in.bary.y), bitcast<u32>(in.bary.z));
    out.derivatives = vec4<f32>(dcoord_dx, dcoord_dy);
    return out;
}
