// Bindings 1–5 of group 2 (see lut_tables.wgsl): the irradiance and the 4D scattering tables,
// stored as f32, one vec4<f32> per texel, x fastest. The bake writes and reads this form; a
// frame reads it where bake.scattering_precision is f32. Its f16 twin is
// scattering_storage_f16.wgsl.
// #import common/scattering_tables.wgsl

@group(2) @binding(1) var<storage, read> delta_irradiance_table: array<vec4<f32>>;
@group(2) @binding(2) var<storage, read> single_a_table: array<vec4<f32>>;
@group(2) @binding(3) var<storage, read> single_b_table: array<vec4<f32>>;
@group(2) @binding(4) var<storage, read> delta_multiple_table: array<vec4<f32>>;
@group(2) @binding(5) var<storage, read> density_table: array<vec4<f32>>;

// Texel `index` of the irradiance table in binding 1 (per unit solar irradiance).
fn delta_irradiance_texel(index: u32) -> vec4<f32> {
    return delta_irradiance_table[index];
}

// Texel `index` of scattering table `table` (TABLE_SINGLE_A, TABLE_SINGLE_B,
// TABLE_DELTA_MULTIPLE or TABLE_DENSITY), per unit solar irradiance and per steradian.
fn scattering_texel(table: u32, index: u32) -> vec4<f32> {
    switch table {
        case TABLE_SINGLE_A: { return single_a_table[index]; }
        case TABLE_SINGLE_B: { return single_b_table[index]; }
        case TABLE_DELTA_MULTIPLE: { return delta_multiple_table[index]; }
        default: { return density_table[index]; }
    }
}
