// An avalanche hash of 32 bits (the "lowbias32" constants of Wellons' hash prospector), for
// the terrain's noise lattice and the tone mapper's dither. CPU twin: src/terrain/noise.rs.

fn hash_u32(value: u32) -> u32 {
    var h = value;
    h ^= h >> 16u;
    h *= 0x7feb352du;
    h ^= h >> 15u;
    h *= 0x846ca68bu;
    h ^= h >> 16u;
    return h;
}
