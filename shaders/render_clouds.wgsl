// Frame pass: the cloud layer, one invocation per block of march_scale × march_scale pixels (1:
// every pixel). Marches the view ray through the block's centre through the layer's shell up to
// the farthest surface of the block's pixels (`hits`; the sky farthest of all) and
// `max_distance_km`, and writes per block the light the cloud scatters toward the camera, the
// transmittance through it, the mean distance of its scattering and the distance the march
// stopped at (common/cloud_layer.wgsl, bindings 9 and 11, x fastest over the blocks); the
// shading pass puts them over what lies behind and the air in front (cloud_at in render.wgsl,
// which weighs the blocks around a pixel by how near that distance is to its own). Each sample is lit by
//   - the sun: solar irradiance × the atmosphere's transmittance to the sun (the table) × the
//     cloud's own along `light_steps` samples toward the sun, through the dual-lobe phase, summed
//     over Wrenninge et al. 2013's octaves Σᵢ aⁱ e^(−bⁱ τ) p(cⁱ g, ν) (multiple scattering);
//   - the sky (if `ambient`): the irradiance table's E at the sample, as isotropic light from
//     the upper hemisphere, E / (2π) per unit scattering, dimmed by e^(−σ (r_top − r)), the
//     optical depth to the layer's top at the sample's own density.
// Each step integrates its in-scattering exactly for a constant source and extinction over the
// step, (1 − e^(−σΔt)) / σ (Hillaire 2016), so a dense step does not gain energy. The steps
// are jittered per pixel. Units: the atmosphere's solar irradiance unit per steradian.
// #import common/lut_tables.wgsl
// #import common/sky_from_tables.wgsl
// #import common/cloud_layer.wgsl

struct CloudMarch {
    radiance: Spectrum4,
    transmittance: f32,
    // Σ t·(transmittance lost at t), for the mean distance of the scattering.
    weighted_distance: f32,
}

// Radiance per unit scattering coefficient that the sun and the sky send toward the camera from
// a point of the cloud (per steradian; multiplied by σ_s it is the source term per km).
fn cloud_source(point: vec3<f32>, extinction: f32, view: vec3<f32>, sun: vec3<f32>) -> Spectrum4 {
    let r = length(point);
    let up = point / r;
    let mu_s = clamp_cosine(dot(up, sun));
    let nu = dot(view, sun);
    let depth_to_sun = cloud_optical_depth_toward(point, sun);
    var octaves = 0.0;
    var weight = 1.0;
    var depth_scale = 1.0;
    var asymmetry_scale = 1.0;
    for (var octave = 0u; octave < cloud_layer.octaves; octave++) {
        octaves += weight * exp(-depth_scale * depth_to_sun) * cloud_phase(asymmetry_scale, nu);
        weight *= cloud_layer.octave_scattering;
        depth_scale *= cloud_layer.octave_extinction;
        asymmetry_scale *= cloud_layer.octave_asymmetry;
    }
    var light = transmittance_to_sun_disc(clamp_radius(r), mu_s) * octaves;
    if (cloud_layer.ambient != 0u) {
        let visibility = exp(-extinction * max(cloud_layer.top_radius_km - r, 0.0));
        light += delta_irradiance(clamp_radius(r), mu_s) * (visibility / (2.0 * PI));
    }
    return atmosphere.solar_irradiance * light;
}

// Marches `steps` jittered samples of one span of the view ray.
fn march_span(state: ptr<function, CloudMarch>, camera: vec3<f32>, view: vec3<f32>, sun: vec3<f32>, span: vec2<f32>, steps: u32, jitter: f32) {
    let step = (span.y - span.x) / f32(max(steps, 1u));
    var sample = 0u;
    while (sample < steps && (*state).transmittance > CLOUD_OPAQUE_TRANSMITTANCE) {
        let t = span.x + (f32(sample) + jitter) * step;
        let point = camera + view * t;
        let extinction = cloud_extinction(point);
        if (extinction > 0.0) {
            let step_transmittance = exp(-extinction * step);
            // (1 − e^(−σΔt)) / σ, written so it stays Δt as σΔt → 0.
            let optical = extinction * step;
            let integral = select((1.0 - step_transmittance) / extinction, step * (1.0 - 0.5 * optical), optical < 1e-3);
            let source = cloud_layer.single_scattering_albedo * extinction * cloud_source(point, extinction, view, sun);
            (*state).radiance += (*state).transmittance * integral * source;
            (*state).weighted_distance += t * (*state).transmittance * (1.0 - step_transmittance);
            (*state).transmittance *= step_transmittance;
        }
        sample++;
    }
}

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let scale = max(cloud_layer.march_scale, 1u);
    let blocks = cloud_blocks(scale);
    if (id.x >= blocks.x || id.y >= blocks.y) {
        return;
    }
    let index = id.x + blocks.x * id.y;
    let first_pixel = id.xy * scale;
    let last_pixel = min(first_pixel + vec2<u32>(scale - 1u), frame.size - vec2<u32>(1u));
    let view = direction_at(frame, 0.5 * (vec2<f32>(first_pixel) + vec2<f32>(last_pixel + vec2<u32>(1u))));
    let camera = frame.camera_km;
    let sun = frame.sun_direction;
    // The farthest surface of the block's pixels (the sky: no surface, farthest of all).
    var farthest = 0.0;
    for (var y = first_pixel.y; y <= last_pixel.y; y++) {
        for (var x = first_pixel.x; x <= last_pixel.x; x++) {
            let hit_distance = hits[x + frame.size.x * y].x;
            farthest = max(farthest, select(1e30, hit_distance, hit_distance >= 0.0));
        }
    }
    let limit = min(farthest, cloud_layer.max_distance_km);
    let spans = cloud_shell_spans(camera, view, limit);
    let first = max(spans.first.y - spans.first.x, 0.0);
    let second = max(spans.second.y - spans.second.x, 0.0);
    var state = CloudMarch(Spectrum4(0.0), 1.0, 0.0);
    if (first + second > 0.0) {
        // The steps spread over the spans by their lengths; the jitter moves every sample by
        // the same fraction of its step.
        let first_steps = u32(round(f32(cloud_layer.march_steps) * first / (first + second)));
        let jitter = f32(hash_u32(id.x ^ hash_u32(id.y ^ hash_u32(frame.frame_index))) >> 8u) / 16777216.0;
        march_span(&state, camera, view, sun, spans.first, first_steps, jitter);
        march_span(&state, camera, view, sun, spans.second, cloud_layer.march_steps - first_steps, jitter);
    }
    let lost = 1.0 - state.transmittance;
    let depth = select(0.0, state.weighted_distance / lost, lost > 1e-6);
    clouds[index] = state.radiance;
    cloud_through[index] = vec4<f32>(state.transmittance, depth, limit, 0.0);
}
