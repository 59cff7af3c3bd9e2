// The terrain's parameters and its fractal noise, shared by the heightmap pass and the render
// pass. The CPU twin is src/terrain/noise.rs: same hash, same lattice, same operation order, so
// the GPU heightmap matches it to f32 rounding. Lengths in kilometres.
// #import common/hash.wgsl

// Mirrors src/terrain/mod.rs `TerrainParamsGpu`.
struct TerrainParams {
    // Translation of the noise field (km): the seed's landscape animation.
    noise_offset_km: vec2<f32>,
    // Side of the square terrain centred under the camera, km.
    extent_km: f32,
    // Height of the first octave's full swing, km.
    amplitude_km: f32,
    frequency_per_km: f32,
    lacunarity: f32,
    gain: f32,
    // Highest height the sum of octaves can reach, km (the ray march's bounding shell).
    max_height_km: f32,
    octaves: u32,
    seed: u32,
    // 0: simplex (Perlin 2001, Gustavson's formulation), 1: value noise with quintic fade,
    // 2: ridged simplex (Musgrave's ridged multifractal), 3: simplex over a warped domain.
    noise_kind: u32,
    // Texels per side of the heightmap.
    heightmap_size: u32,
}

const NOISE_SIMPLEX: u32 = 0u;
const NOISE_VALUE: u32 = 1u;
const NOISE_RIDGED: u32 = 2u;
const NOISE_WARPED: u32 = 3u;
// How far the warped domain moves a point, in wavelengths of the first octave.
const TERRAIN_WARP_WAVELENGTHS: f32 = 0.6;
// Fraction of the half extent, at the terrain's edge, over which heights fade to zero so the
// terrain meets the planet's ground sphere without a cliff.
const TERRAIN_EDGE_FADE: f32 = 0.15;


// Hash of an integer lattice point and a seed.
fn lattice_hash(cell: vec2<i32>, seed: u32) -> u32 {
    return hash_u32(bitcast<u32>(cell.x) ^ hash_u32(bitcast<u32>(cell.y) ^ hash_u32(seed)));
}

// One of eight unit gradients, chosen by the hash: the axes and the diagonals.
fn lattice_gradient(cell: vec2<i32>, seed: u32) -> vec2<f32> {
    let diagonal = 0.70710678;
    switch lattice_hash(cell, seed) & 7u {
        case 0u: { return vec2<f32>(1.0, 0.0); }
        case 1u: { return vec2<f32>(-1.0, 0.0); }
        case 2u: { return vec2<f32>(0.0, 1.0); }
        case 3u: { return vec2<f32>(0.0, -1.0); }
        case 4u: { return vec2<f32>(diagonal, diagonal); }
        case 5u: { return vec2<f32>(-diagonal, diagonal); }
        case 6u: { return vec2<f32>(diagonal, -diagonal); }
        default: { return vec2<f32>(-diagonal, -diagonal); }
    }
}

// Contribution of one simplex corner at offset (x, y) from the sample: (0.5 − x² − y²)⁴ (g·d).
fn simplex_corner(offset: vec2<f32>, cell: vec2<i32>, seed: u32) -> f32 {
    let falloff = max(0.5 - offset.x * offset.x - offset.y * offset.y, 0.0);
    let falloff2 = falloff * falloff;
    return falloff2 * falloff2 * dot(lattice_gradient(cell, seed), offset);
}

// 2D simplex noise (Perlin 2001; Gustavson 2005's skewing), about [−1, 1].
fn simplex_noise(p: vec2<f32>, seed: u32) -> f32 {
    let skew = 0.36602540378;   // (√3 − 1) / 2
    let unskew = 0.21132486540; // (3 − √3) / 6
    let s = (p.x + p.y) * skew;
    let cell = vec2<i32>(i32(floor(p.x + s)), i32(floor(p.y + s)));
    let t = f32(cell.x + cell.y) * unskew;
    let offset0 = p - (vec2<f32>(cell) - vec2<f32>(t));
    var step = vec2<i32>(0, 1);
    if (offset0.x > offset0.y) {
        step = vec2<i32>(1, 0);
    }
    let offset1 = offset0 - vec2<f32>(step) + vec2<f32>(unskew);
    let offset2 = offset0 - vec2<f32>(1.0) + vec2<f32>(2.0 * unskew);
    let sum = simplex_corner(offset0, cell, seed) + simplex_corner(offset1, cell + step, seed) + simplex_corner(offset2, cell + vec2<i32>(1, 1), seed);
    return 70.0 * sum;
}

// Value of the lattice point in [−1, 1].
fn lattice_value(cell: vec2<i32>, seed: u32) -> f32 {
    return f32(lattice_hash(cell, seed) >> 8u) * (2.0 / 16777215.0) - 1.0;
}

// 2D value noise: lattice values blended with the quintic fade 6t⁵ − 15t⁴ + 10t³, in [−1, 1].
fn value_noise(p: vec2<f32>, seed: u32) -> f32 {
    let floor_p = floor(p);
    let cell = vec2<i32>(i32(floor_p.x), i32(floor_p.y));
    let f = p - floor_p;
    let fade = f * f * f * (f * (f * 6.0 - vec2<f32>(15.0)) + vec2<f32>(10.0));
    let bottom = mix(lattice_value(cell, seed), lattice_value(cell + vec2<i32>(1, 0), seed), fade.x);
    let top = mix(lattice_value(cell + vec2<i32>(0, 1), seed), lattice_value(cell + vec2<i32>(1, 1), seed), fade.x);
    return mix(bottom, top, fade.y);
}

// The point (first-octave noise coordinates apart) that the warped domain samples instead of q,
// km: q moved by two more simplex fields of the first octave's frequency (Quilez 2002's domain
// warping), by at most about TERRAIN_WARP_WAVELENGTHS wavelengths.
fn warped_point_km(q: vec2<f32>, terrain: TerrainParams) -> vec2<f32> {
    let frequency = terrain.frequency_per_km;
    if (frequency <= 0.0) {
        return q;
    }
    let p = q * frequency;
    let warp = vec2<f32>(simplex_noise(p + vec2<f32>(5.2, 1.3), terrain.seed ^ 0x68bc21ebu), simplex_noise(p + vec2<f32>(1.7, 9.2), terrain.seed ^ 0x02e5be93u));
    return q + warp * (TERRAIN_WARP_WAVELENGTHS / frequency);
}

// Terrain height (km) at horizontal position p_km from the terrain's centre: a fractal sum
// amplitude·Σ gainᵒ·termₒ over the octaves o (each with its own seed), faded to zero at the edge
// of the square extent and zero outside it. termₒ is (noise + 1)/2 of simplex or value noise
// (fractal Brownian motion; the warped kind samples simplex at warped_point_km), or for the
// ridged kind (1 − |simplex|)² times the weight the octave before left, clamp(2·term, 0, 1)
// (Musgrave's ridged multifractal: crests sharpen where the coarser octave is high). Each term
// is at most 1, so no height passes Σ amplitudes (TerrainParamsGpu::max_height_km).
fn terrain_height_km(p_km: vec2<f32>, terrain: TerrainParams) -> f32 {
    let half_extent = 0.5 * terrain.extent_km;
    let edge_distance = max(abs(p_km.x), abs(p_km.y));
    if (edge_distance >= half_extent) {
        return 0.0;
    }
    var q = p_km + terrain.noise_offset_km;
    if (terrain.noise_kind == NOISE_WARPED) {
        q = warped_point_km(q, terrain);
    }
    var frequency = terrain.frequency_per_km;
    var amplitude = terrain.amplitude_km;
    var height = 0.0;
    var weight = 1.0;
    for (var octave = 0u; octave < terrain.octaves; octave++) {
        let point = q * frequency;
        let seed = terrain.seed + octave * 0x9e3779b9u;
        var term = f32();
        if (terrain.noise_kind == NOISE_RIDGED) {
            let ridge = 1.0 - abs(simplex_noise(point, seed));
            term = ridge * ridge * weight;
            weight = clamp(2.0 * term, 0.0, 1.0);
        } else if (terrain.noise_kind == NOISE_VALUE) {
            term = 0.5 * value_noise(point, seed) + 0.5;
        } else {
            term = 0.5 * simplex_noise(point, seed) + 0.5;
        }
        height += amplitude * term;
        frequency *= terrain.lacunarity;
        amplitude *= terrain.gain;
    }
    let fade = 1.0 - smoothstep((1.0 - TERRAIN_EDGE_FADE) * half_extent, half_extent, edge_distance);
    return height * fade;
}

// Horizontal position (km from the centre) of heightmap texel (i, j): texel centres.
fn heightmap_texel_position(texel: vec2<u32>, terrain: TerrainParams) -> vec2<f32> {
    let spacing = terrain.extent_km / f32(terrain.heightmap_size);
    return (vec2<f32>(texel) + vec2<f32>(0.5)) * spacing - vec2<f32>(0.5 * terrain.extent_km);
}
