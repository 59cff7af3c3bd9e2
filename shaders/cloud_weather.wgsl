// Cloud pass 2: the weather map, one texel per invocation: cloud_weather_texel at each texel's
// centre of the unit square, into the red channel of an rgba8unorm 2D texture the march samples
// with the noise's repeating sampler. Made once with the noise volume, not per frame.
// #import common/cloud_noise.wgsl

@group(0) @binding(0) var cloud_weather_texture: texture_storage_2d<rgba8unorm, write>;

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = textureDimensions(cloud_weather_texture).x;
    if (any(id.xy >= vec2<u32>(size))) {
        return;
    }
    let u = (vec2<f32>(id.xy) + vec2<f32>(0.5)) / f32(size);
    textureStore(cloud_weather_texture, id.xy, vec4<f32>(cloud_weather_texel(u), 0.0, 0.0, 1.0));
}
