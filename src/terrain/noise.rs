//! The terrain's fractal noise on the CPU: the twin of `shaders/common/terrain.wgsl`, in f32
//! with the same hash, lattice and order of operations, so tests can hold the GPU heightmap
//! against it. Lengths in kilometres.

use super::TerrainParamsGpu;

/// Which noise the fractal sums (`TerrainParams.noise_kind`).
pub const NOISE_SIMPLEX: u32 = 0;
/// See [`NOISE_SIMPLEX`].
pub const NOISE_VALUE: u32 = 1;
/// See [`NOISE_SIMPLEX`]: ridged simplex (Musgrave's ridged multifractal).
pub const NOISE_RIDGED: u32 = 2;
/// See [`NOISE_SIMPLEX`]: simplex over a domain warped by two more simplex fields.
pub const NOISE_WARPED: u32 = 3;
/// How far the warped domain moves a point, in wavelengths of the first octave.
pub const TERRAIN_WARP_WAVELENGTHS: f32 = 0.6;
/// Fraction of the half extent over which heights fade to zero at the terrain's edge.
pub const TERRAIN_EDGE_FADE: f32 = 0.15;

/// Avalanche hash of 32 bits ("lowbias32", Wellons' hash prospector).
pub fn hash_u32(value: u32) -> u32 {
    let mut h = value;
    h ^= h >> 16;
    h = h.wrapping_mul(0x7feb352d);
    h ^= h >> 15;
    h = h.wrapping_mul(0x846ca68b);
    h ^= h >> 16;
    h
}

fn lattice_hash(cell: [i32; 2], seed: u32) -> u32 {
    hash_u32((cell[0] as u32) ^ hash_u32((cell[1] as u32) ^ hash_u32(seed)))
}

fn lattice_gradient(cell: [i32; 2], seed: u32) -> [f32; 2] {
    let diagonal = std::f32::consts::FRAC_1_SQRT_2;
    match lattice_hash(cell, seed) & 7 {
        0 => [1.0, 0.0],
        1 => [-1.0, 0.0],
        2 => [0.0, 1.0],
        3 => [0.0, -1.0],
        4 => [diagonal, diagonal],
        5 => [-diagonal, diagonal],
        6 => [diagonal, -diagonal],
        _ => [-diagonal, -diagonal],
    }
}

fn simplex_corner(offset: [f32; 2], cell: [i32; 2], seed: u32) -> f32 {
    let falloff = (0.5 - offset[0] * offset[0] - offset[1] * offset[1]).max(0.0);
    let falloff2 = falloff * falloff;
    let gradient = lattice_gradient(cell, seed);
    falloff2 * falloff2 * (gradient[0] * offset[0] + gradient[1] * offset[1])
}

/// 2D simplex noise (Perlin 2001, Gustavson 2005's skewing), about [−1, 1].
pub fn simplex_noise(p: [f32; 2], seed: u32) -> f32 {
    let skew = 0.36602540378f32;
    let unskew = 0.21132486540f32;
    let s = (p[0] + p[1]) * skew;
    let cell = [(p[0] + s).floor() as i32, (p[1] + s).floor() as i32];
    let t = (cell[0] + cell[1]) as f32 * unskew;
    let offset0 = [p[0] - (cell[0] as f32 - t), p[1] - (cell[1] as f32 - t)];
    let step = if offset0[0] > offset0[1] {
        [1, 0]
    } else {
        [0, 1]
    };
    let offset1 = [
        offset0[0] - step[0] as f32 + unskew,
        offset0[1] - step[1] as f32 + unskew,
    ];
    let offset2 = [
        offset0[0] - 1.0 + 2.0 * unskew,
        offset0[1] - 1.0 + 2.0 * unskew,
    ];
    let sum = simplex_corner(offset0, cell, seed)
        + simplex_corner(offset1, [cell[0] + step[0], cell[1] + step[1]], seed)
        + simplex_corner(offset2, [cell[0] + 1, cell[1] + 1], seed);
    70.0 * sum
}

fn lattice_value(cell: [i32; 2], seed: u32) -> f32 {
    (lattice_hash(cell, seed) >> 8) as f32 * (2.0 / 16777215.0) - 1.0
}

fn mix(a: f32, b: f32, t: f32) -> f32 {
    a * (1.0 - t) + b * t
}

/// 2D value noise with the quintic fade 6t⁵ − 15t⁴ + 10t³, in [−1, 1].
pub fn value_noise(p: [f32; 2], seed: u32) -> f32 {
    let floor_p = [p[0].floor(), p[1].floor()];
    let cell = [floor_p[0] as i32, floor_p[1] as i32];
    let fade = |f: f32| f * f * f * (f * (f * 6.0 - 15.0) + 10.0);
    let (fx, fy) = (fade(p[0] - floor_p[0]), fade(p[1] - floor_p[1]));
    let bottom = mix(
        lattice_value(cell, seed),
        lattice_value([cell[0] + 1, cell[1]], seed),
        fx,
    );
    let top = mix(
        lattice_value([cell[0], cell[1] + 1], seed),
        lattice_value([cell[0] + 1, cell[1] + 1], seed),
        fx,
    );
    mix(bottom, top, fy)
}

fn smoothstep(edge0: f32, edge1: f32, x: f32) -> f32 {
    let t = ((x - edge0) / (edge1 - edge0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// The point the warped domain samples instead of `q` (km): `q` moved by two more simplex
/// fields of the first octave's frequency (Quilez 2002's domain warping), by at most about
/// [`TERRAIN_WARP_WAVELENGTHS`] wavelengths; `warped_point_km` in the shader.
pub fn warped_point_km(q: [f32; 2], terrain: &TerrainParamsGpu) -> [f32; 2] {
    let frequency = terrain.frequency_per_km;
    if frequency <= 0.0 {
        return q;
    }
    let p = [q[0] * frequency, q[1] * frequency];
    let warp = [
        simplex_noise([p[0] + 5.2, p[1] + 1.3], terrain.seed ^ 0x68bc21eb),
        simplex_noise([p[0] + 1.7, p[1] + 9.2], terrain.seed ^ 0x02e5be93),
    ];
    let reach = TERRAIN_WARP_WAVELENGTHS / frequency;
    [q[0] + warp[0] * reach, q[1] + warp[1] * reach]
}

/// Terrain height (km) at horizontal position `p_km` from the terrain's centre: the fractal
/// sum amplitude·Σ gainᵒ·termₒ, faded to zero at the edge of the extent, zero outside; termₒ
/// as `terrain_height_km` in the shader says ((noise + 1)/2 for simplex, value and the warped
/// domain; the weighted (1 − |simplex|)² of the ridged multifractal), each at most 1.
pub fn terrain_height_km(p_km: [f32; 2], terrain: &TerrainParamsGpu) -> f32 {
    let half_extent = 0.5 * terrain.extent_km;
    let edge_distance = p_km[0].abs().max(p_km[1].abs());
    if edge_distance >= half_extent {
        return 0.0;
    }
    let mut q = [
        p_km[0] + terrain.noise_offset_km[0],
        p_km[1] + terrain.noise_offset_km[1],
    ];
    if terrain.noise_kind == NOISE_WARPED {
        q = warped_point_km(q, terrain);
    }
    let mut frequency = terrain.frequency_per_km;
    let mut amplitude = terrain.amplitude_km;
    let mut height = 0.0;
    let mut weight = 1.0f32;
    for octave in 0..terrain.octaves {
        let seed = terrain.seed.wrapping_add(octave.wrapping_mul(0x9e3779b9));
        let point = [q[0] * frequency, q[1] * frequency];
        let term = match terrain.noise_kind {
            NOISE_RIDGED => {
                let ridge = 1.0 - simplex_noise(point, seed).abs();
                let term = ridge * ridge * weight;
                weight = (2.0 * term).clamp(0.0, 1.0);
                term
            }
            NOISE_VALUE => 0.5 * value_noise(point, seed) + 0.5,
            _ => 0.5 * simplex_noise(point, seed) + 0.5,
        };
        height += amplitude * term;
        frequency *= terrain.lacunarity;
        amplitude *= terrain.gain;
    }
    height
        * (1.0
            - smoothstep(
                (1.0 - TERRAIN_EDGE_FADE) * half_extent,
                half_extent,
                edge_distance,
            ))
}

/// Horizontal position (km from the centre) of heightmap texel (i, j).
pub fn heightmap_texel_position(texel: [u32; 2], terrain: &TerrainParamsGpu) -> [f32; 2] {
    let spacing = terrain.extent_km / terrain.heightmap_size as f32;
    [
        (texel[0] as f32 + 0.5) * spacing - 0.5 * terrain.extent_km,
        (texel[1] as f32 + 0.5) * spacing - 0.5 * terrain.extent_km,
    ]
}
