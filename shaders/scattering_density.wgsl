// Pass: the scattering density of order n = lut.scattering_order ≥ 2 for every texel of the 4D
// table (Bruneton 2017, ComputeScatteringDensity): radiance of order n − 1 arriving from every
// direction ω_i (plus light of order n − 2 reflected by the Lambertian ground), times
// Σ_c β_s,c d_c P_c(ω·ω_i), integrated over the sphere on a grid of density_directions steps
// of zenith angle and twice as many of azimuth.
// Unlike Bruneton's uniform zenith grid, the zenith steps are split at the horizon of the point
// (half above, half below) and packed toward it: the incident radiance peaks just above the
// horizon and drops to the ground's below it, and a uniform grid that straddles that edge
// underestimates the density (measured: 10–20 % low with 8 steps against a fine grid).
// #import common/lut_tables.wgsl

@group(3) @binding(0) var<storage, read_write> density_out: array<vec4<f32>>;

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let width = lut.scattering_size.x * lut.scattering_size.y;
    let height = lut.scattering_size.z;
    if (id.x >= width || id.y >= height || id.z >= lut.scattering_size.w) {
        return;
    }
    let c = scattering_texel_coordinates(id);
    let order = lut.scattering_order;
    let zenith = vec3<f32>(0.0, 0.0, 1.0);
    let omega = vec3<f32>(safe_sqrt(1.0 - c.mu * c.mu), 0.0, c.mu);
    let sun_x = ratio_or(c.nu - c.mu * c.mu_s, omega.x, 0.0);
    let sun_y = safe_sqrt(1.0 - sun_x * sun_x - c.mu_s * c.mu_s);
    let omega_s = vec3<f32>(sun_x, sun_y, c.mu_s);
    let theta_steps = max(lut.density_directions, 2u);
    let d_phi = PI / f32(theta_steps);
    // Zenith angle of the horizon seen from radius r (π/2 on the ground).
    let horizon_theta = PI - asin(clamp(atmosphere.bottom_radius_km / c.r, 0.0, 1.0));
    let above_steps = theta_steps / 2u;
    let below_steps = theta_steps - above_steps;
    var density = Spectrum4(0.0);
    for (var l = 0u; l < theta_steps; l++) {
        // Above the horizon θ = θ_h (1 − (1 − u)²), below θ = θ_h + (π − θ_h) u², u at the
        // midpoints of equal steps: both packed toward the horizon.
        var theta: f32;
        var d_theta: f32;
        if (l < above_steps) {
            let u = (f32(l) + 0.5) / f32(above_steps);
            theta = horizon_theta * (1.0 - (1.0 - u) * (1.0 - u));
            d_theta = 2.0 * horizon_theta * (1.0 - u) / f32(above_steps);
        } else {
            let u = (f32(l - above_steps) + 0.5) / f32(below_steps);
            theta = horizon_theta + (PI - horizon_theta) * u * u;
            d_theta = 2.0 * (PI - horizon_theta) * u / f32(below_steps);
        }
        let cos_theta = cos(theta);
        let sin_theta = sin(theta);
        let toward_ground = ray_intersects_ground(c.r, cos_theta);
        var distance_to_ground: Length = 0.0;
        var transmittance_to_ground = Spectrum4(0.0);
        var albedo = Spectrum4(0.0);
        if (toward_ground) {
            distance_to_ground = distance_to_bottom(c.r, cos_theta);
            transmittance_to_ground = transmittance_along(c.r, cos_theta, distance_to_ground, true);
            albedo = atmosphere.ground_albedo;
        }
        for (var m = 0u; m < 2u * theta_steps; m++) {
            let phi = (f32(m) + 0.5) * d_phi;
            let omega_i = vec3<f32>(cos(phi) * sin_theta, sin(phi) * sin_theta, cos_theta);
            let d_omega = d_theta * d_phi * sin_theta;
            let nu_1 = dot(omega_s, omega_i);
            var incident = scattered_radiance_of_order(c.r, omega_i.z, c.mu_s, nu_1, toward_ground, order - 1u);
            if (toward_ground) {
                let ground_normal = normalize(zenith * c.r + omega_i * distance_to_ground);
                let ground_irradiance = delta_irradiance(atmosphere.bottom_radius_km, dot(ground_normal, omega_s));
                incident += transmittance_to_ground * albedo * (1.0 / PI) * ground_irradiance;
            }
            density += incident * scattering_with_phase(c.r, dot(omega, omega_i)) * d_omega;
        }
    }
    density_out[index_3d(id, width, height)] = density;
}
