// Bindings 1–5 of group 2 (see lut_tables.wgsl), stored as f16: each texel's four channels as
// halves packed in two u32 (half_precision.wgsl). Read by the frame passes where
// bake.scattering_precision is f16, in place of scattering_storage.wgsl. Halves keep 11
// significant bits (0.05 %) down to 6.1e-5 and fewer below it (subnormals, to 6e-8): deep
// twilight radiance per unit irradiance is where f16 loses most, which `skylut bench` measures.
// #import common/half_precision.wgsl
// #import common/scattering_tables.wgsl

@group(2) @binding(1) var<storage, read> delta_irradiance_table: array<vec2<u32>>;
@group(2) @binding(2) var<storage, read> single_a_table: array<vec2<u32>>;
@group(2) @binding(3) var<storage, read> single_b_table: array<vec2<u32>>;
@group(2) @binding(4) var<storage, read> delta_multiple_table: array<vec2<u32>>;
@group(2) @binding(5) var<storage, read> density_table: array<vec2<u32>>;

// Texel `index` of the irradiance table in binding 1, widened to f32.
fn delta_irradiance_texel(index: u32) -> vec4<f32> {
    return unpack_half4(delta_irradiance_table[index]);
}

// Texel `index` of scattering table `table`, widened to f32.
fn scattering_texel(table: u32, index: u32) -> vec4<f32> {
    switch table {
        case TABLE_SINGLE_A: { return unpack_half4(single_a_table[index]); }
        case TABLE_SINGLE_B: { return unpack_half4(single_b_table[index]); }
        case TABLE_DELTA_MULTIPLE: { return unpack_half4(delta_multiple_table[index]); }
        default: { return unpack_half4(density_table[index]); }
    }
}
