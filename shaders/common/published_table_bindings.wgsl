// Group 2 as the frame passes and a host bind it: the tables a bake published (`skylut::gpu::
// table_entries` reads this module's bindings for their layout).
//   binding 0: transmittance to the top (μ, r), as optical depth
//   binding 1: ground irradiance (μs, r), orders 2 and up (the indirect light)
//   binding 2: single scattering, table A (Rayleigh phase applied at lookup), with Mie in alpha
//              table B's first channel in alpha
//   binding 3: single scattering, table B (phase B applied at lookup; a one-texel table where
//              the set has none)
//   binding 4: multiple scattering, orders 2 and up, phase included
//   binding 5: the tables' sampler (linear, clamp to edge; unused where the lookups filter by
//              hand)
//   binding 6: the scattering density of orders 2 and up, phase included, per km (a one-texel
//              table where the set has none)
// #import common/lut_tables.wgsl

@group(2) @binding(0) var transmittance_table: texture_2d<f32>;
@group(2) @binding(1) var irradiance_table: texture_2d<f32>;
@group(2) @binding(2) var scattering_table: texture_3d<f32>;
@group(2) @binding(3) var single_mie_table: texture_3d<f32>;
@group(2) @binding(4) var multiple_table: texture_3d<f32>;
@group(2) @binding(5) var table_sampler: sampler;
@group(2) @binding(6) var multiple_density_table: texture_3d<f32>;

// The ground irradiance at table coordinates uv, bilinear.
fn irradiance_table_at(uv: vec2<f32>) -> vec4<f32> {
    return filtered_2d(irradiance_table, uv);
}

// One ν slice of a 4D table at (u_ν·μs, u_μ, u_r), trilinear: single A is the scattering
// table, single B single Mie, the density the orders' density, the delta multiple the multiple
// scattering.
fn scattering_table_at(table: u32, uvw: vec3<f32>) -> vec4<f32> {
    switch table {
        case TABLE_SINGLE_A: { return filtered_3d(scattering_table, uvw); }
        case TABLE_SINGLE_B: { return filtered_3d(single_mie_table, uvw); }
        case TABLE_DENSITY: { return filtered_3d(multiple_density_table, uvw); }
        default: { return filtered_3d(multiple_table, uvw); }
    }
}
