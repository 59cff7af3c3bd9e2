// The published tables of publish.wgsl stored as rgba16float (bake.*_precision = "f16"). Its twin
// published_f32.wgsl stores rgba32float.

@group(0) @binding(5) var published_2d: texture_storage_2d<rgba16float, write>;
@group(0) @binding(6) var published_3d: texture_storage_3d<rgba16float, write>;

// The largest finite half.
const LARGEST_PUBLISHED: f32 = 65504.0;
// The smallest normal half, 2⁻¹⁴, and the step of the subnormal halves below it, 2⁻²⁴.
const SMALLEST_NORMAL_HALF: f32 = 6.103515625e-5;
const SUBNORMAL_HALF_STEP: f32 = 5.9604644775390625e-8;

// A value in [0, 65504] rounded to the nearest half, ties to even, as an f32 that the store then
// converts exactly. A store's own f32 → f16 rounding is the driver's choice (Vulkan allows
// rounding toward zero); rounded here, the published halves are the CPU's (gpu::half::pack_texel)
// bit for bit. Normal halves keep 10 of the f32's 23 mantissa bits; below 2⁻¹⁴ halves are
// multiples of 2⁻²⁴ (the scaling by a power of two is exact, and round() ties to even).
fn nearest_half(value: f32) -> f32 {
    if (value < SMALLEST_NORMAL_HALF) {
        return round(value / SUBNORMAL_HALF_STEP) * SUBNORMAL_HALF_STEP;
    }
    let bits = bitcast<u32>(value);
    let rounded = (bits + 0xfffu + ((bits >> 13u) & 1u)) & ~0x1fffu;
    return bitcast<f32>(rounded);
}

// A texel as the published table stores it.
fn published_texel(texel: vec4<f32>) -> vec4<f32> {
    return vec4<f32>(nearest_half(texel.x), nearest_half(texel.y), nearest_half(texel.z), nearest_half(texel.w));
}
