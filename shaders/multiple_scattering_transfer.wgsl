// Pass: Hillaire 2020's multiple-scattering transfer table Ψ_ms(r, μs) (section 5.5 of "A
// Scalable and Production Ready Sky and Atmosphere Rendering Technique"), per unit solar
// irradiance: from a point at radius r with the sun at zenith cosine μs, over 64 directions
// spread evenly on the sphere (an 8 × 8 grid in azimuth and cos θ),
//   L₂   = 1/64 Σ_ω ∫ T σ_s T_sun / (4π) dt  (+ the Lambertian ground lit by the sun)
//   f_ms = 1/64 Σ_ω ∫ T σ_s dt
// and Ψ_ms = L₂ / (1 − f_ms): the radiance an isotropic medium of unit scattering coefficient
// would send from every order ≥ 2, summed as a geometric series. A renderer adds σ_s(x) Ψ_ms
// at each sample of its ray march. 20 steps per direction, as in the paper.
// #import common/lut_tables.wgsl

@group(3) @binding(0) var<storage, read_write> transfer_out: array<vec4<f32>>;

const TRANSFER_DIRECTIONS_SQRT: u32 = 8u;
const TRANSFER_STEPS: u32 = 20u;

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = lut.transfer_size;
    if (id.x >= size.x || id.y >= size.y) {
        return;
    }
    let uv = (vec2<f32>(id.xy) + 0.5) / vec2<f32>(size);
    let x_mu_s = unit_from_texcoord(uv.x, size.x);
    let x_r = unit_from_texcoord(uv.y, size.y);
    let bottom = atmosphere.bottom_radius_km;
    let r = bottom + x_r * (atmosphere.top_radius_km - bottom);
    let mu_s = clamp_cosine(2.0 * x_mu_s - 1.0);
    let position = vec3<f32>(0.0, 0.0, r);
    let sun = vec3<f32>(safe_sqrt(1.0 - mu_s * mu_s), 0.0, mu_s);
    var second_order = Spectrum4(0.0);
    var transfer = Spectrum4(0.0);
    let count = TRANSFER_DIRECTIONS_SQRT * TRANSFER_DIRECTIONS_SQRT;
    for (var i = 0u; i < TRANSFER_DIRECTIONS_SQRT; i++) {
        for (var j = 0u; j < TRANSFER_DIRECTIONS_SQRT; j++) {
            let phi = 2.0 * PI * (f32(i) + 0.5) / f32(TRANSFER_DIRECTIONS_SQRT);
            let cos_theta = 1.0 - 2.0 * (f32(j) + 0.5) / f32(TRANSFER_DIRECTIONS_SQRT);
            let sin_theta = safe_sqrt(1.0 - cos_theta * cos_theta);
            let direction = vec3<f32>(sin_theta * cos(phi), sin_theta * sin(phi), cos_theta);
            let hits_ground = ray_intersects_ground(r, cos_theta);
            let ray_length = distance_to_nearest_boundary(r, cos_theta, hits_ground);
            let dt = ray_length / f32(TRANSFER_STEPS);
            var transmittance = Spectrum4(1.0);
            var luminance = Spectrum4(0.0);
            var transfer_along = Spectrum4(0.0);
            for (var step = 0u; step < TRANSFER_STEPS; step++) {
                let point = position + direction * ((f32(step) + 0.5) * dt);
                let r_point = clamp_radius(length(point));
                let altitude = r_point - bottom;
                let extinction = extinction_at(altitude);
                let scattering = scattering_at(altitude);
                let mu_s_point = clamp_cosine(dot(point, sun) / max(r_point, 1e-6));
                let sun_light = transmittance_to_sun(r_point, mu_s_point) / (4.0 * PI);
                // The step integrated exactly for constant coefficients (step_integral).
                let step_transmittance = exp(-extinction * dt);
                let integral = step_integral(extinction, dt);
                luminance += transmittance * scattering * sun_light * integral;
                transfer_along += transmittance * scattering * integral;
                transmittance *= step_transmittance;
            }
            if (hits_ground) {
                let ground = position + direction * ray_length;
                let normal = normalize(ground);
                let mu_s_ground = dot(normal, sun);
                luminance += transmittance * transmittance_to_sun(bottom, mu_s_ground) * max(mu_s_ground, 0.0) * atmosphere.ground_albedo / PI;
            }
            second_order += luminance / f32(count);
            transfer += transfer_along / f32(count);
        }
    }
    transfer_out[index_2d(id.xy, size.x)] = second_order / max(Spectrum4(1.0) - transfer, Spectrum4(1e-3));
}
