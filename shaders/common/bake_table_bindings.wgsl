// Group 2 as the bake's passes bind it: the intermediate tables of the orders, composed in place
// of common/published_table_bindings.wgsl (`gpu::shader::TableBindings::Bake`). A pass gets a
// one-texel placeholder in the slot of a table it writes (a texture cannot be read and written
// in one pass); bake::pipelines binds each by its name.
//   binding 0: transmittance to the top (μ, r), as optical depth
//   binding 1: delta irradiance (μs, r): the indirect irradiance of the last order, from
//              order 3 (order 2's ground light is the direct sunlight, which
//              incident_radiance.wgsl computes from the transmittance)
//   binding 2: single scattering, table A (Rayleigh phase applied at lookup)
//   binding 3: single scattering, table B (phase B applied at lookup)
//   binding 4: delta multiple scattering (radiance of the last order, phase included)
//   binding 5: scattering density of the current order
//   binding 6: the tables' sampler (linear, clamp to edge)
// #import common/lut_tables.wgsl

@group(2) @binding(0) var transmittance_table: texture_2d<f32>;
@group(2) @binding(1) var delta_irradiance_table: texture_2d<f32>;
@group(2) @binding(2) var single_a_table: texture_3d<f32>;
@group(2) @binding(3) var single_b_table: texture_3d<f32>;
@group(2) @binding(4) var delta_multiple_table: texture_3d<f32>;
@group(2) @binding(5) var density_table: texture_3d<f32>;
@group(2) @binding(6) var table_sampler: sampler;

// The delta irradiance at table coordinates uv, bilinear.
fn irradiance_table_at(uv: vec2<f32>) -> vec4<f32> {
    return filtered_2d(delta_irradiance_table, uv);
}

// One ν slice of a 4D table at (u_ν·μs, u_μ, u_r), trilinear.
fn scattering_table_at(table: u32, uvw: vec3<f32>) -> vec4<f32> {
    switch table {
        case TABLE_SINGLE_A: { return filtered_3d(single_a_table, uvw); }
        case TABLE_SINGLE_B: { return filtered_3d(single_b_table, uvw); }
        case TABLE_DELTA_MULTIPLE: { return filtered_3d(delta_multiple_table, uvw); }
        default: { return filtered_3d(density_table, uvw); }
    }
}
