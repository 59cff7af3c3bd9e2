//! The f16 form of a table on the CPU: an rgba16float texel's four channels as IEEE binary16
//! halves, channels 0 and 1 in the first u32 (low half first), 2 and 3 in the second, as the
//! texture holds them in memory; `shaders/publish.wgsl` stores them (clamped as below).

/// The largest finite half; `publish.wgsl` clamps to [0, this] before storing a half.
pub const LARGEST_HALF: f32 = 65504.0;

/// One f16 texel as the GPU stores it: four halves in two u32.
pub type PackedTexel = [u32; 2];

/// Widens a packed texel to f32 (exact).
pub fn unpack_texel(packed: PackedTexel) -> [f32; 4] {
    let half = |word: u32, high: bool| {
        half::f16::from_bits(if high {
            (word >> 16) as u16
        } else {
            word as u16
        })
        .to_f32()
    };
    [
        half(packed[0], false),
        half(packed[0], true),
        half(packed[1], false),
        half(packed[1], true),
    ]
}

/// Packs an f32 texel as `publish.wgsl` stores it: clamped to [0, 65504], rounded to the nearest
/// half, ties to even (the shader rounds so itself, `nearest_half` in
/// `shaders/common/published_f16.wgsl`, so the GPU's halves are these bit for bit).
pub fn pack_texel(texel: [f32; 4]) -> PackedTexel {
    let bits = |value: f32| half::f16::from_f32(value.clamp(0.0, LARGEST_HALF)).to_bits() as u32;
    [
        bits(texel[0]) | bits(texel[1]) << 16,
        bits(texel[2]) | bits(texel[3]) << 16,
    ]
}

/// A table's texels as stored in f16 and read back: each value rounded to a half and widened.
pub fn round_table(table: &[[f32; 4]]) -> Vec<[f32; 4]> {
    table
        .iter()
        .map(|&texel| unpack_texel(pack_texel(texel)))
        .collect()
}
