// The published tables of publish.wgsl stored as rgba32float (bake.*_precision = "f32"). Its twin
// published_f16.wgsl stores rgba16float.

@group(0) @binding(5) var published_2d: texture_storage_2d<rgba32float, write>;
@group(0) @binding(6) var published_3d: texture_storage_3d<rgba32float, write>;

// The largest finite f32, written as a decimal at or below it: WGSL refuses a literal that
// only rounds down to it (Tint: "cannot be represented as 'f32'").
const LARGEST_PUBLISHED: f32 = 3.4028234e38;

// A texel as the published table stores it: as it is.
fn published_texel(texel: vec4<f32>) -> vec4<f32> {
    return texel;
}
