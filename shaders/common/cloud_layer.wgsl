// The cloud layer: its parameters, its density field and the geometry of its shell, shared by
// the cloud march (render_clouds.wgsl) and the shading pass (the clouds' shadow on the ground and
// the composite). The CPU twin of the density is src/clouds/noise.rs (`CloudField`). Lengths in
// km from the planet's centre, as in the other frame passes; extinction per km.
//   group 3, binding 6: CloudLayer (uniform)   binding 7: the noise volume (rgba8unorm 3D)
//   binding 8: its sampler (trilinear, repeating)
//   binding 10: the weather map (rgba8unorm 2D, red), sampled with the same sampler
//   binding 9: per pixel, the cloud's radiance toward the camera (already weighted by the
//              transmittance in front of each sample)
//   binding 11: per pixel, (transmittance through the layer, the transmittance-weighted mean
//              distance of the scattering, km); at most 16 bytes a pixel in either, as the other
//              per-pixel buffers (`Renderer::check_size`)
// #import common/heightfield.wgsl
// #import common/cloud_noise.wgsl

// Mirrors src/clouds/mod.rs `CloudLayerGpu`.
struct CloudLayer {
    // Offset of the whole field (wind), km east and north.
    wind_offset_km: vec2<f32>,
    // Radii of the layer's base and top, km.
    bottom_radius_km: f32,
    top_radius_km: f32,
    // Extinction at full density, per km.
    extinction_per_km: f32,
    single_scattering_albedo: f32,
    // The threshold coverage the density is cut at (the scene's coverage through
    // COVERAGE_CALIBRATION, src/clouds/mod.rs).
    coverage: f32,
    // Sides of one tile of the shape and of the detail noise, km.
    shape_scale_km: f32,
    detail_scale_km: f32,
    detail_strength: f32,
    weather_scale_km: f32,
    forward_g: f32,
    backward_g: f32,
    forward_weight: f32,
    light_distance_km: f32,
    max_distance_km: f32,
    march_steps: u32,
    light_steps: u32,
    octaves: u32,
    // CLOUD_CUMULUS or CLOUD_SLAB.
    kind: u32,
    // 1: the sky's light scattered in the cloud; 0: none.
    ambient: u32,
    seed: u32,
    // Texels per side of the noise volume (the march samples the volume in tiles, whatever its
    // size).
    noise_resolution: u32,
    // Wrenninge et al. 2013's multiple-scattering octaves: octave i scales the scattering by
    // aⁱ, the optical depth toward the sun by bⁱ and the phase's asymmetry by cⁱ.
    octave_scattering: f32,
    octave_extinction: f32,
    octave_asymmetry: f32,
    // Pixels per side of the block one view ray is marched for (render_clouds.wgsl).
    march_scale: u32,
    _pad: u32,
}

const CLOUD_CUMULUS: u32 = 0u;
const CLOUD_SLAB: u32 = 1u;
// A march stops where the transmittance through the layer falls under this.
const CLOUD_OPAQUE_TRANSMITTANCE: f32 = 0.002;
// The range the dilated shape noise takes over most of the field (its column maxima lie in
// about 0.74–0.94): stretched to [0, 1] before the coverage thresholds it, so that coverage
// moves the cloud's edge through the whole range of shapes. Mirrors src/clouds/noise.rs.
const SHAPE_NOISE_RANGE: vec2<f32> = vec2<f32>(0.7, 0.95);
// How far the weather moves the local coverage from the layer's: c + (weather − ½)·this, so
// the layer gathers into fields of cloud and clear sky tens of kilometres across.
const WEATHER_CONTRAST: f32 = 2.0;

@group(3) @binding(6) var<uniform> cloud_layer: CloudLayer;
@group(3) @binding(7) var cloud_noise: texture_3d<f32>;
@group(3) @binding(8) var cloud_noise_sampler: sampler;
@group(3) @binding(9) var<storage, read_write> clouds: array<vec4<f32>>;
@group(3) @binding(10) var cloud_weather_map: texture_2d<f32>;
@group(3) @binding(11) var<storage, read_write> cloud_through: array<vec4<f32>>;

// Blocks of `scale` × `scale` pixels over the frame (the last row and column may be partial),
// one march each (render_clouds.wgsl).
fn cloud_blocks(scale: u32) -> vec2<u32> {
    return (frame.size + vec2<u32>(scale - 1u)) / scale;
}

// Horizontal coordinates of a point on the cloud field, km: the azimuthal equidistant map about
// the +z axis (the terrain's centre), so the field keeps its scale along the ground as far as
// the camera sees; near the axis it is the point's (x, y).
fn cloud_field_position(point: vec3<f32>) -> vec2<f32> {
    let horizontal = length(point.xy);
    if (horizontal < 1e-6) {
        return point.xy;
    }
    let arc = atmosphere.bottom_radius_km * atan2(horizontal, point.z);
    return point.xy * (arc / horizontal);
}

// The weather map at a point of the field, in [0, 1]: one tile spans WEATHER_BASE_CELLS
// wavelengths of its first octave, `weather_scale_km` (common/cloud_noise.wgsl), and the seed
// moves the tile by a fraction of itself.
fn cloud_weather(field: vec2<f32>) -> f32 {
    let tile_km = cloud_layer.weather_scale_km * f32(WEATHER_BASE_CELLS);
    let seed = cloud_layer.seed;
    let shift = vec2<f32>(unit_of_hash(hash_u32(seed)), unit_of_hash(hash_u32(seed ^ 0x9e3779b9u)));
    return textureSampleLevel(cloud_weather_map, cloud_noise_sampler, field / tile_km + shift, 0.0).r;
}

// The cumulus height profile over the layer's height fraction h: a quick rise from the flat
// base, a slow rounding toward the top.
fn cumulus_profile(h: f32) -> f32 {
    return smoothstep(0.0, 0.08, h) * (1.0 - smoothstep(0.35, 1.0, h));
}

// (x − low) / (1 − low), clamped to [0, 1]: what is left of x above the threshold `low`,
// stretched back to [0, 1].
fn above_threshold(x: f32, low: f32) -> f32 {
    return clamp((x - low) / max(1.0 - low, 1e-4), 0.0, 1.0);
}

// Extinction coefficient of the cloud at a point, per km.
// Cumulus (after Schneider 2015): the shape volume's Perlin–Worley red channel, dilated by its
// Worley sum and stretched from SHAPE_NOISE_RANGE to [0, 1], times the height profile, is
// thresholded at 1 − c, where c is the threshold coverage moved by the weather map
// (c + (weather − ½)·WEATHER_CONTRAST), and scaled by c; its edges are then eroded by the detail volume's Worley
// sum times `detail_strength`. A slab is `extinction_per_km` throughout.
fn cloud_extinction(point: vec3<f32>) -> InverseLength {
    let r = length(point);
    let h = (r - cloud_layer.bottom_radius_km) / (cloud_layer.top_radius_km - cloud_layer.bottom_radius_km);
    if (!(h >= 0.0 && h <= 1.0)) {
        return 0.0;
    }
    if (cloud_layer.kind == CLOUD_SLAB) {
        return cloud_layer.extinction_per_km;
    }
    let field = cloud_field_position(point) + cloud_layer.wind_offset_km;
    let local_coverage = clamp(cloud_layer.coverage + (cloud_weather(field) - 0.5) * WEATHER_CONTRAST, 0.0, 1.0);
    let altitude = r - atmosphere.bottom_radius_km;
    let shape = textureSampleLevel(cloud_noise, cloud_noise_sampler, vec3<f32>(field, altitude) / cloud_layer.shape_scale_km, 0.0);
    let shape_sum = dot(shape.gba, WORLEY_OCTAVE_WEIGHTS);
    let dilated = above_threshold(shape.r, shape_sum - 1.0);
    let base = clamp((dilated - SHAPE_NOISE_RANGE.x) / (SHAPE_NOISE_RANGE.y - SHAPE_NOISE_RANGE.x), 0.0, 1.0) * cumulus_profile(h);
    var density = above_threshold(base, 1.0 - local_coverage) * local_coverage;
    if (density > 0.0 && cloud_layer.detail_strength > 0.0) {
        let detail = textureSampleLevel(cloud_noise, cloud_noise_sampler, vec3<f32>(field, altitude) / cloud_layer.detail_scale_km, 0.0);
        density = above_threshold(density, cloud_layer.detail_strength * dot(detail.gba, WORLEY_OCTAVE_WEIGHTS));
    }
    return density * cloud_layer.extinction_per_km;
}

// Henyey–Greenstein phase (per steradian) of asymmetry g at scattering-angle cosine nu.
fn henyey_greenstein(g: f32, nu: f32) -> f32 {
    let base = max(1.0 + g * g - 2.0 * g * nu, 1e-12);
    return (1.0 - g * g) / (4.0 * PI * base * sqrt(base));
}

// The cloud's phase function, two Henyey–Greenstein lobes (forward and backward), with both
// asymmetries scaled by `scale` (the octaves' c^i), per steradian.
fn cloud_phase(scale: f32, nu: f32) -> f32 {
    let w = cloud_layer.forward_weight;
    return w * henyey_greenstein(scale * cloud_layer.forward_g, nu) + (1.0 - w) * henyey_greenstein(scale * cloud_layer.backward_g, nu);
}

// The parts of a ray inside the layer's shell and before `limit`: up to two spans (near, far);
// an absent one has near ≥ far. The second exists where the ray dips below the base and
// comes back up (a view from above the layer toward its far side).
struct ShellSpans {
    first: vec2<f32>,
    second: vec2<f32>,
}

fn cloud_shell_spans(origin: vec3<f32>, direction: vec3<f32>, limit: f32) -> ShellSpans {
    let none = vec2<f32>(0.0, 0.0);
    let outer = sphere_span(origin, direction, cloud_layer.top_radius_km);
    let near = max(outer.x, 0.0);
    let far = min(outer.y, limit);
    if (!(near < far)) {
        return ShellSpans(none, none);
    }
    let inner = sphere_span(origin, direction, cloud_layer.bottom_radius_km);
    if (!(inner.x < inner.y) || inner.y <= near) {
        return ShellSpans(vec2<f32>(near, far), none);
    }
    if (inner.x <= near) {
        // Starting below the base: only the part after the ray comes up through it.
        return ShellSpans(vec2<f32>(inner.y, far), none);
    }
    return ShellSpans(vec2<f32>(near, min(inner.x, far)), vec2<f32>(inner.y, far));
}

// Optical depth of the cloud from a point toward the sun (or along any unit direction) through
// the layer, out to `light_distance_km`: `light_steps` midpoint samples spread over the spans.
fn cloud_optical_depth_toward(point: vec3<f32>, direction: vec3<f32>) -> f32 {
    let spans = cloud_shell_spans(point, direction, cloud_layer.light_distance_km);
    let first = max(spans.first.y - spans.first.x, 0.0);
    let second = max(spans.second.y - spans.second.x, 0.0);
    let total = first + second;
    if (total <= 0.0) {
        return 0.0;
    }
    let step = total / f32(cloud_layer.light_steps);
    var depth = 0.0;
    for (var sample = 0u; sample < cloud_layer.light_steps; sample++) {
        let s = (f32(sample) + 0.5) * step;
        let t = select(spans.second.x + (s - first), spans.first.x + s, s < first);
        depth += cloud_extinction(point + direction * t) * step;
    }
    return depth;
}
