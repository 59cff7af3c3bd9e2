// Four f16 values packed in two u32, the storage form of the f16 tables (the bake's
// pack_f16.wgsl writes it; src/gpu/half.rs mirrors it on the CPU).

// The four channels of a packed texel as f32: channels 0 and 1 from the first word (low half
// first), 2 and 3 from the second. Widening a half to f32 is exact.
fn unpack_half4(packed: vec2<u32>) -> vec4<f32> {
    return vec4<f32>(unpack2x16float(packed.x), unpack2x16float(packed.y));
}
