// Table filtering written out over textureLoad: bilinear in a 2D table, trilinear in a 3D one,
// clamp to edge (linear_taps in lut_layout.wgsl), exactly as the CPU sampler does
// (src/lut/mod.rs). Composed in place of table_filtering.wgsl where the adapter cannot filter
// rgba32float textures, and by the bench to measure the sampler against it. It reads no
// sampler: the tables' group declares one, which no lookup then uses.
// #import common/lut_layout.wgsl

fn filtered_2d(table: texture_2d<f32>, uv: vec2<f32>) -> vec4<f32> {
    let size = textureDimensions(table);
    let x = linear_taps(uv.x, size.x);
    let y = linear_taps(uv.y, size.y);
    let bottom_row = mix(textureLoad(table, vec2<u32>(x.first, y.first), 0), textureLoad(table, vec2<u32>(x.second, y.first), 0), x.weight);
    let top_row = mix(textureLoad(table, vec2<u32>(x.first, y.second), 0), textureLoad(table, vec2<u32>(x.second, y.second), 0), x.weight);
    return mix(bottom_row, top_row, y.weight);
}

fn filtered_3d(table: texture_3d<f32>, uvw: vec3<f32>) -> vec4<f32> {
    let size = textureDimensions(table);
    let x = linear_taps(uvw.x, size.x);
    let y = linear_taps(uvw.y, size.y);
    let z = linear_taps(uvw.z, size.z);
    let c000 = textureLoad(table, vec3<u32>(x.first, y.first, z.first), 0);
    let c100 = textureLoad(table, vec3<u32>(x.second, y.first, z.first), 0);
    let c010 = textureLoad(table, vec3<u32>(x.first, y.second, z.first), 0);
    let c110 = textureLoad(table, vec3<u32>(x.second, y.second, z.first), 0);
    let c001 = textureLoad(table, vec3<u32>(x.first, y.first, z.second), 0);
    let c101 = textureLoad(table, vec3<u32>(x.second, y.first, z.second), 0);
    let c011 = textureLoad(table, vec3<u32>(x.first, y.second, z.second), 0);
    let c111 = textureLoad(table, vec3<u32>(x.second, y.second, z.second), 0);
    let near = mix(mix(c000, c100, x.weight), mix(c010, c110, x.weight), y.weight);
    let far = mix(mix(c001, c101, x.weight), mix(c011, c111, x.weight), y.weight);
    return mix(near, far, z.weight);
}
