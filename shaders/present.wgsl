// The viewer's present pass: a full-screen triangle whose fragments show the tone-mapped frame
// (RGBA8 packed in a u32 per pixel, sRGB-encoded), scaled to the window with nearest sampling.
// On an sRGB surface the bytes are decoded to linear first, so the hardware's encoding gives
// them back unchanged.

struct PresentParams {
    frame_size: vec2<u32>,
    target_size: vec2<u32>,
    // 1: the surface encodes to sRGB itself.
    decode_srgb: u32,
    _padding0: u32,
    _padding1: u32,
    _padding2: u32,
}

@group(0) @binding(0) var<uniform> params: PresentParams;
@group(0) @binding(1) var<storage, read> ldr: array<u32>;

@vertex
fn vertex(@builtin(vertex_index) index: u32) -> @builtin(position) vec4<f32> {
    let corner = vec2<f32>(f32((index << 1u) & 2u), f32(index & 2u));
    return vec4<f32>(corner * 2.0 - vec2<f32>(1.0), 0.0, 1.0);
}

fn srgb_decode(encoded: vec3<f32>) -> vec3<f32> {
    return select(pow((encoded + vec3<f32>(0.055)) / 1.055, vec3<f32>(2.4)), encoded / 12.92, encoded <= vec3<f32>(0.04045));
}

@fragment
fn fragment(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let scale = vec2<f32>(params.frame_size) / vec2<f32>(max(params.target_size, vec2<u32>(1u)));
    let pixel = min(vec2<u32>(position.xy * scale), params.frame_size - vec2<u32>(1u));
    let colour = unpack4x8unorm(ldr[pixel.x + params.frame_size.x * pixel.y]);
    if (params.decode_srgb == 1u) {
        return vec4<f32>(srgb_decode(colour.rgb), 1.0);
    }
    return vec4<f32>(colour.rgb, 1.0);
}
