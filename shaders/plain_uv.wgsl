// The physical-limit baseline: the atlas's level 0 used as an ordinary texture with a
// standard mip chain, sampled with one hardware-trilinear lookup at the level-0 coordinate.
// Same texel count as the atlas's finest level; not seam-free at coarse mips (blocks bleed),
// it exists to be timed against. Prepended: common.wgsl.

@group(0) @binding(1) var plain_sampler: sampler;
@group(0) @binding(2) var plain: texture_2d_array<f32>;

fn filter_color(in: VertexOut, dcoord_dx: vec2<f32>, dcoord_dy: vec2<f32>, dworld: f32, plane: u32) -> Filtered {
    // One plane only: the comparison paths read the base color (`plane` is ignored).
    var out: Filtered;
    let uv = (in.coord.xy + in.coord.zw + vec2<f32>(0.5)) * frame.level0_size.zw;
    out.color = textureSample(plain, plain_sampler, uv, face_page(in.info));
    out.level = 0.0;
    return out;
}

// No material planes on the comparison paths: a flat height.
fn height_derivatives(in: VertexOut, dcoord_dx: vec2<f32>, dcoord_dy: vec2<f32>, dworld: f32) -> vec2<f32> {
    return vec2<f32>(0.0);
}
