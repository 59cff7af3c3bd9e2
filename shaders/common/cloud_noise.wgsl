// The cloud layer's tiling 3D noise, written once into the cloud noise volume by the
// cloud_noise pass and sampled (trilinear, repeating) by the cloud march. Every noise here is
// periodic on the unit cube: its lattice wraps with a period of a whole number of cells, so the
// volume tiles without seams. The CPU twin is src/clouds/noise.rs: the same hash, lattice and
// order of operations in f32. Coordinates are in cells of the lattice.
// #import common/hash.wgsl

// Octave weights of the Worley sums (Schneider 2015's fBm of three Worley octaves).
const WORLEY_OCTAVE_WEIGHTS: vec3<f32> = vec3<f32>(0.625, 0.25, 0.125);
// Cells of the first octave along each side of the volume: the shape's Perlin–Worley (red)
// and the first Worley sum (green); green, blue and alpha double from there.
const CLOUD_NOISE_BASE_CELLS: u32 = 4u;
// Cells of the weather map's first octave along each side of its tile; four octaves, gain 1/2.
const WEATHER_BASE_CELLS: u32 = 8u;
const WEATHER_OCTAVES: u32 = 4u;

// Hash of a lattice cell, wrapped to the period, and a seed.
fn cell_hash(cell: vec3<i32>, period: i32, seed: u32) -> u32 {
    let wrapped = vec3<u32>(((cell % period) + period) % period);
    return hash_u32(wrapped.x ^ hash_u32(wrapped.y ^ hash_u32(wrapped.z ^ hash_u32(seed))));
}

// A number in [0, 1) from the top 24 bits of a hash.
fn unit_of_hash(h: u32) -> f32 {
    return f32(h >> 8u) * (1.0 / 16777216.0);
}

// Perlin's improved gradients (Perlin 2002): the twelve edge midpoints of a cube, the hash's
// low four bits choosing one (four of them twice).
fn edge_gradient_dot(h: u32, d: vec3<f32>) -> f32 {
    let k = h & 15u;
    let u = select(d.y, d.x, k < 8u);
    let v = select(select(d.z, d.x, k == 12u || k == 14u), d.y, k < 4u);
    return select(-u, u, (k & 1u) == 0u) + select(-v, v, (k & 2u) == 0u);
}

// Periodic 3D gradient noise (Perlin 2002, quintic fade), about [−1, 1].
fn periodic_perlin(p: vec3<f32>, period: i32, seed: u32) -> f32 {
    let floor_p = floor(p);
    let cell = vec3<i32>(floor_p);
    let f = p - floor_p;
    let fade = f * f * f * (f * (f * 6.0 - vec3<f32>(15.0)) + vec3<f32>(10.0));
    var corners = array<f32, 8>();
    for (var corner = 0u; corner < 8u; corner++) {
        let offset = vec3<u32>(corner & 1u, (corner >> 1u) & 1u, (corner >> 2u) & 1u);
        corners[corner] = edge_gradient_dot(cell_hash(cell + vec3<i32>(offset), period, seed), f - vec3<f32>(offset));
    }
    let x00 = mix(corners[0], corners[1], fade.x);
    let x10 = mix(corners[2], corners[3], fade.x);
    let x01 = mix(corners[4], corners[5], fade.x);
    let x11 = mix(corners[6], corners[7], fade.x);
    return mix(mix(x00, x10, fade.y), mix(x01, x11, fade.y), fade.z);
}

// Periodic Worley (cellular) noise, inverted: 1 − the distance to the nearest of one random
// feature point per cell (Worley 1996), in cells, clamped to [0, 1]: 1 at a feature point.
fn periodic_worley(p: vec3<f32>, period: i32, seed: u32) -> f32 {
    let floor_p = floor(p);
    let cell = vec3<i32>(floor_p);
    let f = p - floor_p;
    var nearest_squared = 3.0;
    for (var neighbour = 0u; neighbour < 27u; neighbour++) {
        let offset = vec3<i32>(i32(neighbour % 3u) - 1, i32((neighbour / 3u) % 3u) - 1, i32(neighbour / 9u) - 1);
        let h = cell_hash(cell + offset, period, seed);
        let feature = vec3<f32>(offset) + vec3<f32>(unit_of_hash(h), unit_of_hash(hash_u32(h)), unit_of_hash(hash_u32(h ^ 0x5bd1e995u)));
        let d = feature - f;
        nearest_squared = min(nearest_squared, dot(d, d));
    }
    return 1.0 - min(sqrt(nearest_squared), 1.0);
}

// Three octaves of periodic Worley noise from `cells` cells per side, weighted by
// WORLEY_OCTAVE_WEIGHTS: in [0, 1].
fn worley_sum(u: vec3<f32>, cells: u32, seed: u32) -> f32 {
    var sum = 0.0;
    for (var octave = 0u; octave < 3u; octave++) {
        let period = i32(cells << octave);
        sum += WORLEY_OCTAVE_WEIGHTS[octave] * periodic_worley(u * f32(period), period, seed + octave);
    }
    return sum;
}

// Three octaves of periodic Perlin noise from `cells` cells per side (gain 1/2), mapped to
// [0, 1].
fn perlin_sum(u: vec3<f32>, cells: u32, seed: u32) -> f32 {
    var sum = 0.0;
    var amplitude = 1.0;
    for (var octave = 0u; octave < 3u; octave++) {
        let period = i32(cells << octave);
        sum += amplitude * periodic_perlin(u * f32(period), period, seed + 16u + octave);
        amplitude *= 0.5;
    }
    return clamp(0.5 + 0.5 * sum / 1.75, 0.0, 1.0);
}

// The four channels of the noise volume at u in the unit cube: red the Perlin–Worley shape
// noise (Perlin dilated by Worley: w + p·(1 − w), Schneider 2015), green, blue and alpha Worley
// sums from CLOUD_NOISE_BASE_CELLS, twice and four times that many cells.
fn cloud_noise_texel(u: vec3<f32>) -> vec4<f32> {
    let cells = CLOUD_NOISE_BASE_CELLS;
    let worley = worley_sum(u, cells, 0u);
    let perlin = perlin_sum(u, cells, 0u);
    let perlin_worley = worley + perlin * (1.0 - worley);
    return vec4<f32>(perlin_worley, worley, worley_sum(u, 2u * cells, 4u), worley_sum(u, 4u * cells, 8u));
}

// The weather map's value at u in the unit square: WEATHER_OCTAVES octaves of periodic Perlin
// noise (gain 1/2) from WEATHER_BASE_CELLS cells, in the plane z = 0.5 of the lattice, mapped
// to [0, 1]: where the cloud layer is dense and where the sky is clear.
fn cloud_weather_texel(u: vec2<f32>) -> f32 {
    var sum = 0.0;
    var amplitude = 1.0;
    var norm = 0.0;
    for (var octave = 0u; octave < WEATHER_OCTAVES; octave++) {
        let period = i32(WEATHER_BASE_CELLS << octave);
        sum += amplitude * periodic_perlin(vec3<f32>(u * f32(period), 0.5), period, 32u + octave);
        norm += amplitude;
        amplitude *= 0.5;
    }
    return clamp(0.5 + sum / norm, 0.0, 1.0);
}
