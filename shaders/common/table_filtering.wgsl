// Table filtering by the sampler (`table_sampler`, declared with the tables' bindings:
// common/published_table_bindings.wgsl or common/bake_table_bindings.wgsl): bilinear in a 2D table,
// trilinear in a 3D one, clamp to edge, at normalised coordinates whose texel centres are at
// (i + 0.5) / n. Its twin table_filtering_by_hand.wgsl computes the same with textureLoad, for
// adapters that cannot filter rgba32float (`gpu::shader::TableFiltering`).

// #import common/published_table_bindings.wgsl

fn filtered_2d(table: texture_2d<f32>, uv: vec2<f32>) -> vec4<f32> {
    return textureSampleLevel(table, table_sampler, uv, 0.0);
}

fn filtered_3d(table: texture_3d<f32>, uvw: vec3<f32>) -> vec4<f32> {
    return textureSampleLevel(table, table_sampler, uvw, 0.0);
}
