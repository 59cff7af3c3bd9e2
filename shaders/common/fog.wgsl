// Height fog in the light pass: the part of a view ray inside the fog's shell marched in
// `frame.fog.march_steps` equal steps. Each step's optical depth is integrated in closed form
// for an altitude linear along each half of the step (mean_fog_density); each step scatters
// toward the camera T(0, t)·(1 − e^(−Δτ))·J, exact for a source J constant over the step, so a
// step of any optical depth keeps the energy. The source, per unit extinction:
//   J = ϖ [Σᵢ aⁱ P_CS(cⁱg, ν) E_sun T_air(sun) T_fog(sun)^(bⁱ) + (E_sky (1 + ρ) + ρ μs E_sun T_air T_fog) / 2π]
// the sun through the transmittance table and the fog above the sample (fog_column_toward), the
// sky's light on the sample as the irradiance table's horizontal irradiance E_sky spread over the
// upper hemisphere, the ground's (albedo ρ) over the lower one (an isotropic share, 1/4π per sr,
// of each hemisphere's 2π sr). The sun's higher orders inside the fog by Wrenninge et al.'s
// (2013) octaves i ≥ 1 (frame.fog.octaves; 1: single scattering), fitted to the reference by
// `skylut bench --only fog` (docs/fog.md, "Accuracy"). The CPU twin is src/fog/mod.rs `FogMedium::light_pass`. Lengths in km.
// #import common/heightfield.wgsl
// #import common/sky_from_tables.wgsl
// #import common/fog_constants.wgsl

// What the fog does to one view ray: the light it sends toward the camera (before the air in
// front of it), its transmittance, and the mean distance of its scattering (km).
struct FogAlongRay {
    radiance: Spectrum4,
    transmittance: f32,
    mean_distance: f32,
}

// Mean relative density over a straight stretch whose altitude (km) runs linearly from a to b:
// ∫ min(1, e^(−(h − base)/H)) dh in closed form over b − a; the density itself where they agree.
fn mean_fog_density(a: f32, b: f32) -> f32 {
    let base = frame.fog.base_km;
    let height = frame.fog.scale_height_km;
    let low = min(a, b);
    let high = max(a, b);
    if (high <= base) {
        return 1.0;
    }
    if (low >= base) {
        let span = (high - low) / height;
        if (span < 1e-3) {
            return exp(-(0.5 * (low + high) - base) / height);
        }
        return exp(-(low - base) / height) * (1.0 - exp(-span)) / span;
    }
    return ((base - low) + height * (1.0 - exp(-(high - base) / height))) / (high - low);
}

// Chapman's grazing-incidence function for μ ≥ 0 in its parabolic form √(πx/2) · erfcx(μ√(x/2)),
// erfcx from Abramowitz and Stegun's bounds with the blended k (src/fog/mod.rs `chapman` and
// `scaled_complementary_error_function`).
fn fog_chapman(x: f32, mu: f32) -> f32 {
    let y = mu * sqrt(0.5 * x);
    let k = 2.0 - (2.0 - 4.0 / PI) * 0.9 / (0.9 + y);
    return sqrt(0.5 * PI * x) * 2.0 / (sqrt(PI) * (y + sqrt(y * y + k)));
}

// The fog's column (km at unit density) from radius r upward along zenith cosine μ ≥ 0: above
// the base H·d(h)·Ch; below it, the chord through the dense part plus the column above the base.
fn fog_column_upward(r: f32, mu: f32) -> f32 {
    let height = frame.fog.scale_height_km;
    let base_radius = atmosphere.bottom_radius_km + frame.fog.base_km;
    if (r >= base_radius) {
        return height * exp(-(r - base_radius) / height) * fog_chapman(r / height, mu);
    }
    let across = max((base_radius - r) * (base_radius + r) + r * r * mu * mu, 0.0);
    let chord = sqrt(across) - r * mu;
    let mu_base = sqrt(across) / base_radius;
    return chord + height * fog_chapman(base_radius / height, mu_base);
}

// The column toward a direction of zenith cosine μ of either sign (src/fog/mod.rs
// `column_toward`): a downward ray as twice the horizontal column at its lowest point less the
// upward one from the start; one that meets the ground, 10⁹ km.
fn fog_column_toward(r: f32, mu: f32) -> f32 {
    if (mu >= 0.0) {
        return fog_column_upward(r, mu);
    }
    let lowest = r * sqrt(max(1.0 - mu * mu, 0.0));
    if (lowest <= atmosphere.bottom_radius_km) {
        return 1e9;
    }
    return max(2.0 * fog_column_upward(lowest, 0.0) - fog_column_upward(r, -mu), 0.0);
}

// Altitude (km) at distance t along the ray from a camera at radius r₀ and altitude h₀ with
// r₀μ = r_mu, as h₀ + (2 r₀ μ t + t²) / (r(t) + r₀): no difference of two radii near R.
fn fog_altitude_along(camera_radius: f32, camera_altitude: f32, r_mu: f32, t: f32) -> f32 {
    let increase = 2.0 * r_mu * t + t * t;
    return camera_altitude + increase / max(sqrt(max(camera_radius * camera_radius + increase, 0.0)) + camera_radius, 1e-9);
}

// The fog's optical depth between t0 and t1 along the ray, the altitude linear over each half.
fn fog_depth_between(camera_radius: f32, camera_altitude: f32, r_mu: f32, t0: f32, t1: f32) -> f32 {
    let h0 = fog_altitude_along(camera_radius, camera_altitude, r_mu, t0);
    let h_mid = fog_altitude_along(camera_radius, camera_altitude, r_mu, 0.5 * (t0 + t1));
    let h1 = fog_altitude_along(camera_radius, camera_altitude, r_mu, t1);
    return frame.fog.extinction_per_km * (t1 - t0) * 0.5 * (mean_fog_density(h0, h_mid) + mean_fog_density(h_mid, h1));
}

fn fog_substeps(depth: f32, transmittance: f32) -> u32 {
    if (transmittance <= FOG_VISIBLE_TRANSMITTANCE) {
        return 1u;
    }
    return clamp(u32(ceil(depth / FOG_SUBSTEP_OPTICAL_DEPTH)), 1u, FOG_MAX_SUBSTEPS);
}

// Steps of the march over [near, far]: one per FOG_STEP_OPTICAL_DEPTH of the span's optical
// depth (taken over FOG_SPAN_SEGMENTS equal segments), at least FOG_MIN_STEPS and at most
// frame.fog.march_steps (src/fog/mod.rs `FogMedium::march_steps`).
fn fog_march_steps(camera_radius: f32, camera_altitude: f32, r_mu: f32, near: f32, far: f32) -> u32 {
    let most = max(frame.fog.march_steps, 1u);
    let segment = (far - near) / f32(FOG_SPAN_SEGMENTS);
    var depth = 0.0;
    for (var index = 0u; index < FOG_SPAN_SEGMENTS; index++) {
        let t = near + f32(index) * segment;
        depth += fog_depth_between(camera_radius, camera_altitude, r_mu, t, t + segment);
    }
    return clamp(u32(ceil(depth / FOG_STEP_OPTICAL_DEPTH)), min(FOG_MIN_STEPS, most), most);
}

// The fog along the view ray from `camera` (km) along the unit `view` up to `max_distance` (km;
// a surface, or a huge number for the sky).
fn fog_along_ray(camera: vec3<f32>, view: vec3<f32>, sun: vec3<f32>, max_distance: f32) -> FogAlongRay {
    var result = FogAlongRay(Spectrum4(0.0), 1.0, 0.0);
    let span = sphere_span(camera, view, frame.fog.top_radius_km);
    let near = max(span.x, 0.0);
    let far = min(span.y, max_distance);
    if (!(near < far)) {
        return result;
    }
    let bottom = atmosphere.bottom_radius_km;
    let camera_radius = length(camera);
    let camera_altitude = camera_radius - bottom;
    let r_mu = dot(camera, view);
    let sigma = frame.fog.extinction_per_km;
    let nu = clamp_cosine(dot(view, sun));
    let albedo = atmosphere.ground_albedo;
    // The octaves' weights aⁱ·P(cⁱg, ν), the same all along the ray.
    var octave_weights = array<f32, FOG_MAX_OCTAVES>();
    let octaves = clamp(frame.fog.octaves, 1u, FOG_MAX_OCTAVES);
    var scattering_i = 1.0;
    var g = frame.fog.phase_g;
    for (var octave = 0u; octave < octaves; octave++) {
        octave_weights[octave] = scattering_i * phase_function(PHASE_CORNETTE_SHANKS, g, nu);
        scattering_i *= frame.fog.octave_scattering;
        g *= frame.fog.octave_asymmetry;
    }
    let steps = fog_march_steps(camera_radius, camera_altitude, r_mu, near, far);
    let dt = (far - near) / f32(steps);
    var weight_sum = 0.0;
    var weighted_distance = 0.0;
    for (var step = 0u; step < steps; step++) {
        let t_a = near + f32(step) * dt;
        // A step deeper than FOG_SUBSTEP_OPTICAL_DEPTH is split, each part lit at its own middle
        // (src/fog/mod.rs `fog_substeps`).
        let step_depth = fog_depth_between(camera_radius, camera_altitude, r_mu, t_a, t_a + dt);
        let substeps = fog_substeps(step_depth, result.transmittance);
        let sub_dt = dt / f32(substeps);
        for (var substep = 0u; substep < substeps; substep++) {
            let t_0 = t_a + f32(substep) * sub_dt;
            let t_m = t_0 + 0.5 * sub_dt;
            // An unsplit step keeps the depth it was sized by.
            var depth = step_depth;
            if (substeps > 1u) {
                depth = fog_depth_between(camera_radius, camera_altitude, r_mu, t_0, t_0 + sub_dt);
            }
            let step_transmittance = exp(-depth);
            let weight = result.transmittance * (1.0 - step_transmittance);
            if (weight > 0.0 && result.transmittance > FOG_VISIBLE_TRANSMITTANCE) {
                let point = camera + view * t_m;
                let radius = length(point);
                let r = clamp_radius(radius);
                let mu_s = clamp_cosine(dot(point, sun) / radius);
                let air_to_sun = transmittance_to_sun(r, mu_s);
                let fog_depth_to_sun = sigma * fog_column_toward(radius, mu_s);
                let sun_light = air_to_sun * exp(-fog_depth_to_sun);
                // The sun's light scattered once and, by the octaves, more often.
                var sun_octaves = 0.0;
                var depth_factor = 1.0;
                for (var octave = 0u; octave < octaves; octave++) {
                    sun_octaves += octave_weights[octave] * exp(-depth_factor * fog_depth_to_sun);
                    depth_factor *= frame.fog.octave_extinction;
                }
                let sky = delta_irradiance(r, mu_s);
                let ambient = (sky * (Spectrum4(1.0) + albedo) + albedo * max(mu_s, 0.0) * sun_light) / (2.0 * PI);
                let source = frame.fog.single_scattering_albedo * atmosphere.solar_irradiance * (air_to_sun * sun_octaves + ambient);
                result.radiance += weight * source;
                weight_sum += weight;
                weighted_distance += weight * t_m;
            }
            result.transmittance *= step_transmittance;
        }
    }
    result.mean_distance = select(0.0, weighted_distance / weight_sum, weight_sum > 0.0);
    return result;
}

// The sun's transmittance through the fog from a surface point (km): dims the sun on the ground
// inside or under the fog.
fn fog_transmittance_to_sun(point: vec3<f32>, sun: vec3<f32>) -> f32 {
    let radius = length(point);
    return exp(-frame.fog.extinction_per_km * fog_column_toward(radius, clamp_cosine(dot(point, sun) / radius)));
}
