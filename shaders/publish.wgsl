// Pass: a table published for the frame passes, the host and export, in the precision the scene
// asks for (bake.transmittance_precision, bake.scattering_precision): every texel of the bake's
// f32 source (a texture one of its passes wrote, or the buffer its orders accumulate in) stored
// in the published texture, rgba32float or rgba16float as composed (common/published_f32.wgsl
// or common/published_f16.wgsl). The bake itself works in f32 throughout: halves would lose the
// small late orders to rounding. Texels are clamped to [0, LARGEST_PUBLISHED] first: a value
// past the largest half is no f16 (an optical depth above 65504 is a transmittance of exactly 0
// in f32 anyway); tables are non-negative (tested), so the lower bound only guards the sign.
// An f16 table is rounded to the nearest half by the shader itself, so that its halves are the
// CPU's (common/published_f16.wgsl). With second_alpha = 1 the 3D entry point makes the final scattering table: table A's rgb and,
// in alpha, table B's first channel (Mie in alpha); else the source's own alpha.

struct PublishParams {
    // Texels to publish: (x, y) of the texture, and z slices from first_slice on (1 for a 2D
    // table).
    size: vec3<u32>,
    // 1: the source is `source_buffer` (x fastest), else the source texture.
    from_buffer: u32,
    // 1: alpha from the first channel of `second_3d`.
    second_alpha: u32,
    first_slice: u32,
    _padding0: u32,
    _padding1: u32,
}

@group(0) @binding(0) var<uniform> publish: PublishParams;
@group(0) @binding(1) var source_2d: texture_2d<f32>;
@group(0) @binding(2) var source_3d: texture_3d<f32>;
@group(0) @binding(3) var second_3d: texture_3d<f32>;
@group(0) @binding(4) var<storage, read> source_buffer: array<vec4<f32>>;
// #import common/published_f32.wgsl

fn storable(texel: vec4<f32>) -> vec4<f32> {
    return published_texel(clamp(texel, vec4<f32>(0.0), vec4<f32>(LARGEST_PUBLISHED)));
}

@compute @workgroup_size(8, 8, 1)
fn publish_2d(@builtin(global_invocation_id) id: vec3<u32>) {
    if (any(id.xy >= publish.size.xy)) {
        return;
    }
    var texel = vec4<f32>();
    if (publish.from_buffer == 1u) {
        texel = source_buffer[id.x + publish.size.x * id.y];
    } else {
        texel = textureLoad(source_2d, id.xy, 0);
    }
    textureStore(published_2d, id.xy, storable(texel));
}

@compute @workgroup_size(8, 8, 1)
fn publish_3d(@builtin(global_invocation_id) invocation: vec3<u32>) {
    if (any(invocation >= publish.size)) {
        return;
    }
    let id = invocation + vec3<u32>(0u, 0u, publish.first_slice);
    var texel = vec4<f32>();
    if (publish.from_buffer == 1u) {
        texel = source_buffer[id.x + publish.size.x * (id.y + publish.size.y * id.z)];
    } else {
        texel = textureLoad(source_3d, id, 0);
    }
    if (publish.second_alpha == 1u) {
        texel.w = textureLoad(second_3d, id, 0).x;
    }
    textureStore(published_3d, id, storable(texel));
}
