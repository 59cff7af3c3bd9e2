// Binding 0 of group 2, the transmittance table (optical depth to the top, μ × r), stored as
// f16: the four channels of a texel as IEEE binary16 halves packed in two u32 (channels 0 and
// 1 in the first, low half first, as pack2x16float writes them; 2 and 3 in the second). Read by
// the frame passes where bake.transmittance_precision is f16, in place of
// transmittance_storage.wgsl. Halves keep 11 significant bits: optical depth to 0.05 %, so a
// transmittance exp(−τ) to 0.05 % of τ (DESIGN.md: f16 transmittance is known to band).
// #import common/half_precision.wgsl

@group(2) @binding(0) var<storage, read> transmittance_table: array<vec2<u32>>;

// Texel `index` of the transmittance table, widened to f32.
fn transmittance_texel(index: u32) -> vec4<f32> {
    return unpack_half4(transmittance_table[index]);
}
