//! The cloud layer's noise and density on the CPU: the twin of `shaders/common/cloud_noise.wgsl`
//! (the noise volume, in f32 with the same hash, lattice and order of operations) and of the
//! density of `shaders/common/cloud_layer.wgsl` (`CloudField`: the volume sampled trilinearly
//! with wrapping, as the GPU's repeating sampler does). The reference and the tests read the
//! cloud through it. Lengths in kilometres, extinction per kilometre.

use super::{CloudLayerGpu, CLOUD_SLAB};
use crate::terrain::noise::hash_u32;

/// Octave weights of the Worley sums (WGSL `WORLEY_OCTAVE_WEIGHTS`).
pub const WORLEY_OCTAVE_WEIGHTS: [f32; 3] = [0.625, 0.25, 0.125];
/// Cells of the first octave along each side of the volume (WGSL `CLOUD_NOISE_BASE_CELLS`).
pub const CLOUD_NOISE_BASE_CELLS: u32 = 4;
/// Cells of the weather map's first octave along its tile (WGSL `WEATHER_BASE_CELLS`).
pub const WEATHER_BASE_CELLS: u32 = 8;
/// Octaves of the weather map (WGSL `WEATHER_OCTAVES`).
pub const WEATHER_OCTAVES: u32 = 4;
/// Texels per side of the weather map.
pub const WEATHER_MAP_SIZE: u32 = 512;
/// How far the weather moves the local coverage (WGSL `WEATHER_CONTRAST`).
pub const WEATHER_CONTRAST: f32 = 2.0;
/// The range of the dilated shape noise stretched to [0, 1] (WGSL `SHAPE_NOISE_RANGE`).
pub const SHAPE_NOISE_RANGE: [f32; 2] = [0.7, 0.95];

/// The lattice cell holding `p` and `p`'s offset inside it.
fn cell_of(p: [f32; 3]) -> ([i32; 3], [f32; 3]) {
    let floor_p = p.map(f32::floor);
    (
        floor_p.map(|v| v as i32),
        [p[0] - floor_p[0], p[1] - floor_p[1], p[2] - floor_p[2]],
    )
}

/// [`cell_hash`] of the cell `offset` away from `cell`.
fn neighbour_hash(cell: [i32; 3], offset: [i32; 3], period: i32, seed: u32) -> u32 {
    cell_hash(
        [
            cell[0] + offset[0],
            cell[1] + offset[1],
            cell[2] + offset[2],
        ],
        period,
        seed,
    )
}

fn cell_hash(cell: [i32; 3], period: i32, seed: u32) -> u32 {
    let wrap = |c: i32| c.rem_euclid(period) as u32;
    hash_u32(wrap(cell[0]) ^ hash_u32(wrap(cell[1]) ^ hash_u32(wrap(cell[2]) ^ hash_u32(seed))))
}

fn unit_of_hash(h: u32) -> f32 {
    (h >> 8) as f32 * (1.0 / 16777216.0)
}

fn edge_gradient_dot(h: u32, d: [f32; 3]) -> f32 {
    let k = h & 15;
    let u = if k < 8 { d[0] } else { d[1] };
    let v = if k < 4 {
        d[1]
    } else if k == 12 || k == 14 {
        d[0]
    } else {
        d[2]
    };
    (if k & 1 == 0 { u } else { -u }) + (if k & 2 == 0 { v } else { -v })
}

fn mix(a: f32, b: f32, t: f32) -> f32 {
    a * (1.0 - t) + b * t
}

/// Periodic 3D gradient noise (Perlin 2002, quintic fade), about [−1, 1].
pub fn periodic_perlin(p: [f32; 3], period: i32, seed: u32) -> f32 {
    let (cell, f) = cell_of(p);
    let fade = f.map(|f| f * f * f * (f * (f * 6.0 - 15.0) + 10.0));
    let mut corners = [0.0f32; 8];
    for (corner, value) in corners.iter_mut().enumerate() {
        let offset = [corner & 1, (corner >> 1) & 1, (corner >> 2) & 1].map(|o| o as i32);
        let h = neighbour_hash(cell, offset, period, seed);
        *value = edge_gradient_dot(
            h,
            [
                f[0] - offset[0] as f32,
                f[1] - offset[1] as f32,
                f[2] - offset[2] as f32,
            ],
        );
    }
    let x00 = mix(corners[0], corners[1], fade[0]);
    let x10 = mix(corners[2], corners[3], fade[0]);
    let x01 = mix(corners[4], corners[5], fade[0]);
    let x11 = mix(corners[6], corners[7], fade[0]);
    mix(mix(x00, x10, fade[1]), mix(x01, x11, fade[1]), fade[2])
}

/// Periodic inverted Worley noise: 1 − the distance (cells) to the nearest feature point, in
/// [0, 1].
pub fn periodic_worley(p: [f32; 3], period: i32, seed: u32) -> f32 {
    let (cell, f) = cell_of(p);
    let mut nearest_squared = 3.0f32;
    for neighbour in 0..27u32 {
        let offset = [
            (neighbour % 3) as i32 - 1,
            ((neighbour / 3) % 3) as i32 - 1,
            (neighbour / 9) as i32 - 1,
        ];
        let h = neighbour_hash(cell, offset, period, seed);
        let feature = [
            offset[0] as f32 + unit_of_hash(h),
            offset[1] as f32 + unit_of_hash(hash_u32(h)),
            offset[2] as f32 + unit_of_hash(hash_u32(h ^ 0x5bd1e995)),
        ];
        let d = [feature[0] - f[0], feature[1] - f[1], feature[2] - f[2]];
        nearest_squared = nearest_squared.min(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    }
    1.0 - nearest_squared.sqrt().min(1.0)
}

fn scaled(u: [f32; 3], by: f32) -> [f32; 3] {
    u.map(|v| v * by)
}

/// Three octaves of periodic Worley noise from `cells` cells per side, in [0, 1].
pub fn worley_sum(u: [f32; 3], cells: u32, seed: u32) -> f32 {
    (0..3u32)
        .map(|octave| {
            let period = (cells << octave) as i32;
            WORLEY_OCTAVE_WEIGHTS[octave as usize]
                * periodic_worley(scaled(u, period as f32), period, seed + octave)
        })
        .fold(0.0, |sum, term| sum + term)
}

/// Three octaves of periodic Perlin noise from `cells` cells per side, mapped to [0, 1].
pub fn perlin_sum(u: [f32; 3], cells: u32, seed: u32) -> f32 {
    let mut sum = 0.0f32;
    let mut amplitude = 1.0f32;
    for octave in 0..3u32 {
        let period = (cells << octave) as i32;
        sum += amplitude * periodic_perlin(scaled(u, period as f32), period, seed + 16 + octave);
        amplitude *= 0.5;
    }
    (0.5 + 0.5 * sum / 1.75).clamp(0.0, 1.0)
}

/// The noise volume's four channels at `u` in the unit cube (`cloud_noise_texel`): red the
/// Perlin–Worley shape noise, green, blue and alpha Worley sums of 4, 8 and 16 cells.
pub fn cloud_noise_texel(u: [f32; 3]) -> [f32; 4] {
    let cells = CLOUD_NOISE_BASE_CELLS;
    let worley = worley_sum(u, cells, 0);
    let perlin = perlin_sum(u, cells, 0);
    [
        worley + perlin * (1.0 - worley),
        worley,
        worley_sum(u, 2 * cells, 4),
        worley_sum(u, 4 * cells, 8),
    ]
}

/// The noise volume of `size`³ texels as the cloud_noise pass stores it (rgba8unorm: each
/// channel rounded to the nearest 1/255), x fastest, then y, then z.
pub fn cpu_noise_volume(size: u32) -> Vec<[u8; 4]> {
    let mut texels = Vec::with_capacity((size as usize).pow(3));
    for z in 0..size {
        for y in 0..size {
            for x in 0..size {
                let u = [x, y, z].map(|i| (i as f32 + 0.5) / size as f32);
                texels
                    .push(cloud_noise_texel(u).map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8));
            }
        }
    }
    texels
}

/// The weather map's value at `u` in the unit square (`cloud_weather_texel`), in [0, 1].
pub fn cloud_weather_texel(u: [f32; 2]) -> f32 {
    let mut sum = 0.0f32;
    let mut amplitude = 1.0f32;
    let mut norm = 0.0f32;
    for octave in 0..WEATHER_OCTAVES {
        let period = (WEATHER_BASE_CELLS << octave) as i32;
        sum += amplitude
            * periodic_perlin(
                [u[0] * period as f32, u[1] * period as f32, 0.5],
                period,
                32 + octave,
            );
        norm += amplitude;
        amplitude *= 0.5;
    }
    (0.5 + sum / norm).clamp(0.0, 1.0)
}

/// The weather map of `size`² texels as the cloud_weather pass stores it (red, rounded to the
/// nearest 1/255), x fastest.
pub fn cpu_weather_map(size: u32) -> Vec<u8> {
    (0..size * size)
        .map(|index| {
            let u = [index % size, index / size].map(|i| (i as f32 + 0.5) / size as f32);
            (cloud_weather_texel(u) * 255.0).round() as u8
        })
        .collect()
}

/// The weight of the corner `offset` (0 or 1 per axis) of a cell in linear interpolation at
/// fractions `weight` across it.
fn corner_weight<const N: usize>(offset: [usize; N], weight: [f32; N]) -> f32 {
    (0..N).fold(1.0, |w, axis| {
        w * if offset[axis] == 1 {
            weight[axis]
        } else {
            1.0 - weight[axis]
        }
    })
}

fn smoothstep(edge0: f32, edge1: f32, x: f32) -> f32 {
    let t = ((x - edge0) / (edge1 - edge0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

fn above_threshold(x: f32, low: f32) -> f32 {
    ((x - low) / (1.0 - low).max(1e-4)).clamp(0.0, 1.0)
}

/// The cloud layer's density field on the CPU: the noise volume and the layer's parameters.
pub struct CloudField {
    /// The layer, as the GPU has it.
    pub layer: CloudLayerGpu,
    /// Radius of the planet's ground sphere, km.
    pub bottom_radius_km: f32,
    size: u32,
    volume: Vec<[f32; 4]>,
    weather_map: Vec<f32>,
}

impl CloudField {
    /// The field of `layer` over a planet of `bottom_radius_km`, with its noise volume of
    /// `layer`'s resolution made on the CPU.
    pub fn new(layer: CloudLayerGpu, bottom_radius_km: f32) -> CloudField {
        let size = layer.noise_resolution;
        let volume = cpu_noise_volume(size)
            .into_iter()
            .map(|texel| texel.map(|v| v as f32 / 255.0))
            .collect();
        CloudField {
            layer,
            bottom_radius_km,
            size,
            volume,
            weather_map: cpu_weather_map(WEATHER_MAP_SIZE)
                .into_iter()
                .map(|v| v as f32 / 255.0)
                .collect(),
        }
    }

    /// The volume trilinear at `u` (in tiles; wraps), as a repeating linear sampler reads it
    /// (texel centres at (i + ½)/size).
    pub fn sample(&self, u: [f32; 3]) -> [f32; 4] {
        let n = self.size as i64;
        let coordinate = u.map(|v| v * self.size as f32 - 0.5);
        let first = coordinate.map(|c| c.floor());
        let weight = [
            coordinate[0] - first[0],
            coordinate[1] - first[1],
            coordinate[2] - first[2],
        ];
        let mut value = [0.0f32; 4];
        for corner in 0..8usize {
            let offset = [corner & 1, (corner >> 1) & 1, (corner >> 2) & 1];
            let index = |axis: usize| (first[axis] as i64 + offset[axis] as i64).rem_euclid(n);
            let w = corner_weight(offset, weight);
            let texel = self.volume[(index(0) + n * (index(1) + n * index(2))) as usize];
            for channel in 0..4 {
                value[channel] += w * texel[channel];
            }
        }
        value
    }

    /// `cloud_field_position`: the azimuthal equidistant map about +z, km.
    pub fn field_position(&self, point: [f32; 3]) -> [f32; 2] {
        let horizontal = (point[0] * point[0] + point[1] * point[1]).sqrt();
        if horizontal < 1e-6 {
            return [point[0], point[1]];
        }
        let arc = self.bottom_radius_km * horizontal.atan2(point[2]);
        [point[0] * (arc / horizontal), point[1] * (arc / horizontal)]
    }

    /// `cloud_weather`: the weather map bilinear at a point of the field (km), its tile moved
    /// by the seed, wrapping, in [0, 1].
    pub fn weather(&self, field: [f32; 2]) -> f32 {
        let tile_km = self.layer.weather_scale_km * WEATHER_BASE_CELLS as f32;
        let n = WEATHER_MAP_SIZE as i64;
        let seed = self.layer.seed;
        let shift = [
            unit_of_hash(hash_u32(seed)),
            unit_of_hash(hash_u32(seed ^ 0x9e3779b9)),
        ];
        let coordinate = [0, 1]
            .map(|axis| (field[axis] / tile_km + shift[axis]) * WEATHER_MAP_SIZE as f32 - 0.5);
        let first = coordinate.map(f32::floor);
        let weight = [coordinate[0] - first[0], coordinate[1] - first[1]];
        let mut value = 0.0f32;
        for corner in 0..4usize {
            let offset = [corner & 1, corner >> 1];
            let index = |axis: usize| (first[axis] as i64 + offset[axis] as i64).rem_euclid(n);
            let w = corner_weight(offset, weight);
            value += w * self.weather_map[(index(0) + n * index(1)) as usize];
        }
        value
    }

    /// `cloud_extinction`: the cloud's extinction coefficient at a point (km from the planet's
    /// centre), per km.
    pub fn extinction(&self, point: [f32; 3]) -> f32 {
        let layer = &self.layer;
        let r = (point[0] * point[0] + point[1] * point[1] + point[2] * point[2]).sqrt();
        let h = (r - layer.bottom_radius_km) / (layer.top_radius_km - layer.bottom_radius_km);
        if !(0.0..=1.0).contains(&h) {
            return 0.0;
        }
        if layer.kind == CLOUD_SLAB {
            return layer.extinction_per_km;
        }
        let position = self.field_position(point);
        let field = [
            position[0] + layer.wind_offset_km[0],
            position[1] + layer.wind_offset_km[1],
        ];
        let local_coverage =
            (layer.coverage + (self.weather(field) - 0.5) * WEATHER_CONTRAST).clamp(0.0, 1.0);
        let altitude = r - self.bottom_radius_km;
        let at = |scale: f32| [field[0] / scale, field[1] / scale, altitude / scale];
        let worley = |texel: [f32; 4]| {
            texel[1] * WORLEY_OCTAVE_WEIGHTS[0]
                + texel[2] * WORLEY_OCTAVE_WEIGHTS[1]
                + texel[3] * WORLEY_OCTAVE_WEIGHTS[2]
        };
        let shape = self.sample(at(layer.shape_scale_km));
        let profile = smoothstep(0.0, 0.08, h) * (1.0 - smoothstep(0.35, 1.0, h));
        let dilated = above_threshold(shape[0], worley(shape) - 1.0);
        let [low, high] = SHAPE_NOISE_RANGE;
        let base = ((dilated - low) / (high - low)).clamp(0.0, 1.0) * profile;
        let mut density = above_threshold(base, 1.0 - local_coverage) * local_coverage;
        if density > 0.0 && layer.detail_strength > 0.0 {
            let detail = self.sample(at(layer.detail_scale_km));
            density = above_threshold(density, layer.detail_strength * worley(detail));
        }
        density * layer.extinction_per_km
    }
}
