// Binding 0 of group 2, the transmittance table (optical depth to the top, μ × r), stored as
// f32: one vec4<f32> per texel, x fastest. The bake writes and reads this form; a frame reads
// it where bake.transmittance_precision is f32. Its f16 twin is transmittance_storage_f16.wgsl.

@group(2) @binding(0) var<storage, read> transmittance_table: array<vec4<f32>>;

// Texel `index` of the transmittance table, four channels of optical depth (dimensionless).
fn transmittance_texel(index: u32) -> vec4<f32> {
    return transmittance_table[index];
}
