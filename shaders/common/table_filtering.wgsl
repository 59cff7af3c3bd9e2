// Table filtering by the sampler (bindings in lut_tables.wgsl): bilinear in a 2D table,
// trilinear in a 3D one, clamp to edge, at normalised coordinates whose texel centres are at
// (i + 0.5) / n. Its twin table_filtering_by_hand.wgsl computes the same with textureLoad, for
// adapters that cannot filter rgba32float (`gpu::shader::TableFiltering`).

// Binding 6 of the tables' group (lut_tables.wgsl): linear, clamp to edge on every axis.
@group(2) @binding(6) var table_sampler: sampler;

fn filtered_2d(table: texture_2d<f32>, uv: vec2<f32>) -> vec4<f32> {
    return textureSampleLevel(table, table_sampler, uv, 0.0);
}

fn filtered_3d(table: texture_3d<f32>, uvw: vec3<f32>) -> vec4<f32> {
    return textureSampleLevel(table, table_sampler, uvw, 0.0);
}
