// Measures the sampler's sub-texel precision: a two-texel ramp (0, 1) sampled bilinearly at
// evenly spaced positions between the two texel centres. Pixel i of a W-pixel row samples
// fraction t = i / W; a sampler with b fractional bits returns t rounded to 2^-b.

@group(0) @binding(0) var ramp: texture_2d<f32>;
@group(0) @binding(1) var ramp_sampler: sampler;

@vertex
fn vs_main(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    // One triangle that covers the viewport.
    let x = f32((i << 1u) & 2u) * 2.0 - 1.0;
    let y = f32(i & 2u) * 2.0 - 1.0;
    return vec4<f32>(x, y, 0.0, 1.0);
}

@fragment
fn fs_main(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    let width = f32(textureDimensions(ramp).x);
    let t = (p.x - 0.5) / 4096.0;
    // Texel centres at u = 0.25 and 0.75 on a 2-texel texture.
    let u = (t + 0.5) / width;
    let v = textureSampleLevel(ramp, ramp_sampler, vec2<f32>(u, 0.5), 0.0);
    return vec4<f32>(v.r, t, 0.0, 1.0);
}
