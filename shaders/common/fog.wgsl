// Height fog in the light pass: the part of a view ray inside the fog's shell marched in
// `frame.fog.march_steps` equal steps. Each step's optical depth is integrated in closed form
// for an altitude linear along each half of the step (mean_fog_density); each step scatters
// toward the camera T(0, t)·(1 − e^(−Δτ))·J, exact for a source J constant over the step, so a
// step of any optical depth keeps the energy. The source, per unit extinction:
//   J = ϖ [P_CS(ν) E_sun T_air(sun) T_fog(sun) + (E_sky (1 + ρ) + ρ μs E_sun T_air T_fog) / 2π]
// the sun through the transmittance table and the fog above the sample (fog_column_toward), the
// sky's light on the sample as the irradiance table's horizontal irradiance E_sky spread over the
// upper hemisphere, the ground's (albedo ρ) over the lower one (an isotropic share, 1/4π per sr,
// of each hemisphere's 2π sr). Higher orders inside the fog are not counted (docs/fog.md,
// "Accuracy"). The CPU twin is src/fog/mod.rs `FogMedium::light_pass`. Lengths in km.
// #import common/heightfield.wgsl
// #import common/sky_from_tables.wgsl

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
    let phase = phase_function(PHASE_CORNETTE_SHANKS, frame.fog.phase_g, nu);
    let albedo = atmosphere.ground_albedo;
    let steps = max(frame.fog.march_steps, 1u);
    let dt = (far - near) / f32(steps);
    var weight_sum = 0.0;
    var weighted_distance = 0.0;
    // Altitude at t as h₀ + (2 r₀ μ t + t²) / (r(t) + r₀): no difference of two radii near R.
    var t = near;
    var increase = 2.0 * r_mu * t + t * t;
    var altitude_a = camera_altitude + increase / max(sqrt(max(camera_radius * camera_radius + increase, 0.0)) + camera_radius, 1e-9);
    for (var step = 0u; step < steps; step++) {
        let t_m = near + (f32(step) + 0.5) * dt;
        let t_b = near + f32(step + 1u) * dt;
        increase = 2.0 * r_mu * t_m + t_m * t_m;
        let altitude_m = camera_altitude + increase / max(sqrt(max(camera_radius * camera_radius + increase, 0.0)) + camera_radius, 1e-9);
        increase = 2.0 * r_mu * t_b + t_b * t_b;
        let altitude_b = camera_altitude + increase / max(sqrt(max(camera_radius * camera_radius + increase, 0.0)) + camera_radius, 1e-9);
        let depth = sigma * dt * 0.5 * (mean_fog_density(altitude_a, altitude_m) + mean_fog_density(altitude_m, altitude_b));
        let step_transmittance = exp(-depth);
        let weight = result.transmittance * (1.0 - step_transmittance);
        if (weight > 0.0) {
            let point = camera + view * t_m;
            let radius = length(point);
            let r = clamp_radius(radius);
            let mu_s = clamp_cosine(dot(point, sun) / radius);
            let sun_light = transmittance_to_sun(r, mu_s) * exp(-sigma * fog_column_toward(radius, mu_s));
            let sky = delta_irradiance(r, mu_s);
            let ambient = (sky * (Spectrum4(1.0) + albedo) + albedo * max(mu_s, 0.0) * sun_light) / (2.0 * PI);
            let source = frame.fog.single_scattering_albedo * atmosphere.solar_irradiance * (phase * sun_light + ambient);
            result.radiance += weight * source;
            weight_sum += weight;
            weighted_distance += weight * t_m;
        }
        result.transmittance *= step_transmittance;
        altitude_a = altitude_b;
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
