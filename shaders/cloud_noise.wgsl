// Cloud pass 1: the cloud layer's noise volume, one texel per invocation: cloud_noise_texel at
// each texel's centre of the unit cube, into an rgba8unorm 3D texture the march samples with a
// repeating trilinear sampler. Made once per resolution, not per frame.
// #import common/cloud_noise.wgsl

@group(0) @binding(0) var cloud_noise_volume: texture_storage_3d<rgba8unorm, write>;

@compute @workgroup_size(4, 4, 4)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = textureDimensions(cloud_noise_volume).x;
    if (any(id >= vec3<u32>(size))) {
        return;
    }
    let u = (vec3<f32>(id) + vec3<f32>(0.5)) / f32(size);
    textureStore(cloud_noise_volume, id, cloud_noise_texel(u));
}
