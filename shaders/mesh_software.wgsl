// Software mesh color filtering (the comparison path the atlas replaces): the linear filter
// of mesh colors 2010 evaluated in the shader from the raw samples, trilinear over the mip
// levels. Samples and per-face records live in data textures (read with textureLoad), so the
// path also works where fragment shaders have no storage buffers (WebGL2). Prepended:
// common.wgsl.
//
// `samples`: every level's samples, one per texel, packed as two unorm16x2 words (rg, ba).
// `records`: per level and face, three texels:
//   0: the three vertex sample indices, and log2 of the face's resolution at that level;
//   1: the three edges' first sample indices, and per local edge j in bits 8j..8j+7:
//      log2 of the edge's resolution (bits 0-3) and whether it runs forward (bit 4);
//   2: the first interior sample index.

@group(0) @binding(1) var samples: texture_2d<u32>;
@group(0) @binding(2) var records: texture_2d<u32>;

struct FaceRecord {
    vertices: vec3<u32>,
    log2_r: u32,
    edges: vec3<u32>,
    edge_info: u32,
    interior: u32,
}

fn load_texel(t: texture_2d<u32>, i: u32) -> vec4<u32> {
    let w = textureDimensions(t).x;
    return textureLoad(t, vec2<u32>(i % w, i / w), 0);
}

fn sample_color(i: u32) -> vec4<f32> {
    let p = load_texel(samples, i).xy;
    return vec4<f32>(unpack2x16unorm(p.x), unpack2x16unorm(p.y));
}

fn face_record(level: u32, face: u32) -> FaceRecord {
    let base = (level * frame.mesh.x + face) * 3u;
    let t0 = load_texel(records, base);
    let t1 = load_texel(records, base + 1u);
    let t2 = load_texel(records, base + 2u);
    return FaceRecord(t0.xyz, t0.w, t1.xyz, t1.w, t2.x);
}

// The sample index of edge point i (0 ..= R_e, from the edge's lower vertex) of local edge j.
fn edge_point(rec: FaceRecord, j: u32, i: u32, re: u32, forward: bool) -> u32 {
    let start = rec.vertices[j];
    let end = rec.vertices[(j + 1u) % 3u];
    if i == 0u {
        return select(end, start, forward);
    }
    if i == re {
        return select(start, end, forward);
    }
    return rec.edges[j] + i - 1u;
}

// The color face `rec` sees at its lattice point (a, b), resolution r.
fn lattice_value(rec: FaceRecord, r: u32, a: u32, b: u32) -> vec4<f32> {
    if a == 0u && b == 0u { return sample_color(rec.vertices.x); }
    if a == r { return sample_color(rec.vertices.y); }
    if b == r { return sample_color(rec.vertices.z); }
    var j = 3u;
    var step = 0u;
    if b == 0u { j = 0u; step = a; }
    else if a == 0u { j = 2u; step = r - b; }
    else if a + b == r { j = 1u; step = b; }
    if j == 3u {
        let row = b - 1u;
        return sample_color(rec.interior + row * (r - 1u) - row * (row + 1u) / 2u + (a - 1u));
    }
    let info = (rec.edge_info >> (8u * j)) & 0xffu;
    let re = 1u << (info & 15u);
    let forward = ((info >> 4u) & 1u) == 1u;
    let canonical = select(r - step, step, forward);
    let m = r / re;
    let idx = canonical / m;
    let rem = canonical % m;
    let lo = sample_color(edge_point(rec, j, idx, re, forward));
    if rem == 0u {
        return lo;
    }
    let hi = sample_color(edge_point(rec, j, idx + 1u, re, forward));
    return mix(lo, hi, f32(rem) / f32(m));
}

// Linear (barycentric) filtering on the face's lattice at `level`.
fn eval_linear(level: u32, face: u32, bary: vec3<f32>) -> vec4<f32> {
    let rec = face_record(level, face);
    let r = 1u << rec.log2_r;
    let w = max(bary, vec3<f32>(0.0));
    let wn = w / max(w.x + w.y + w.z, 1e-30);
    let x = f32(r) * wn.y;
    let y = f32(r) * wn.z;
    let a = min(u32(floor(x)), r - 1u);
    let b = min(u32(floor(y)), r - 1u - a);
    let s = clamp(x - f32(a), 0.0, 1.0);
    let t = clamp(y - f32(b), 0.0, 1.0);
    // In the diagonal cell (a + b = R - 1) s + t <= 1 up to rounding, since the weights
    // sum to one: the lower triangle is the only one.
    let diagonal = a + b == r - 1u;
    if !diagonal && s + t > 1.0 {
        return lattice_value(rec, r, a + 1u, b + 1u) * (s + t - 1.0) + lattice_value(rec, r, a + 1u, b) * (1.0 - t)
            + lattice_value(rec, r, a, b + 1u) * (1.0 - s);
    }
    return lattice_value(rec, r, a, b) * (1.0 - s - t) + lattice_value(rec, r, a + 1u, b) * s + lattice_value(rec, r, a, b + 1u) * t;
}

fn filter_color(in: VertexOut, dcoord_dx: vec2<f32>, dcoord_dy: vec2<f32>, dworld: f32, plane: u32) -> Filtered {
    let top = frame.lod.w - 1.0;
    // One plane only: the comparison paths read the base color (`plane` is ignored).
    var out: Filtered;
    let lod = clamp(level_of_detail(in, dworld), 0.0, top);
    out.level = lod;
    let l0 = u32(floor(lod));
    let f = lod - floor(lod);
    let face = in.info.x;
    let c0 = eval_linear(l0, face, in.bary);
    if f > 0.0 {
        out.color = mix(c0, eval_linear(l0 + 1u, face, in.bary), f);
    } else {
        out.color = c0;
    }
    return out;
}

// No material planes on the comparison paths: a flat height.
fn height_derivatives(in: VertexOut, dcoord_dx: vec2<f32>, dcoord_dy: vec2<f32>, dworld: f32) -> vec2<f32> {
    return vec2<f32>(0.0);
}
