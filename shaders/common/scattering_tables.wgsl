// Names of the four 4D scattering tables in group 2, as `scattering_texel` and the lookups of
// lut_tables.wgsl take them (bindings 2, 3, 4 and 5 in that order).

const TABLE_SINGLE_A: u32 = 0u;
const TABLE_SINGLE_B: u32 = 1u;
const TABLE_DELTA_MULTIPLE: u32 = 2u;
const TABLE_DENSITY: u32 = 3u;
