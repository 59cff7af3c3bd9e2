// Pass: the scattering density of order n = lut.scattering_order ≥ 2 for every texel of the 4D
// table (Bruneton 2017, ComputeScatteringDensity): radiance of order n − 1 arriving from every
// direction ω_i (plus light of order n − 2 reflected by the Lambertian ground), times
// Σ_c β_s,c d_c P_c(ω·ω_i), integrated over the sphere on a grid of density_directions steps
// of zenith angle and twice as many of azimuth.
// Unlike Bruneton's uniform zenith grid, the zenith steps are split at the horizon of the point
// (half above, half below) and packed toward it: the incident radiance peaks just above the
// horizon and drops to the ground's below it, and a uniform grid that straddles that edge
// underestimates the density (measured: 10–20 % low with 8 steps against a fine grid).
// Each constituent's phase function is normalised on the grid itself: its contribution is
// divided by Σ_i P_c(ω·ω_i) dω_i, so that the discrete scattering conserves energy. Without it
// a peaked phase (Henyey–Greenstein g = 0.75) summed to more than 1 on the grid and the orders
// of a conservative slab grew instead of fading (measured: radiance 3–7 times the published
// answers at τ = 8).
// Constituents past MAX_NORMALISED_CONSTITUENTS are used unnormalised.
// #import common/lut_tables.wgsl

@group(3) @binding(0) var<storage, read_write> density_out: array<vec4<f32>>;

const MAX_NORMALISED_CONSTITUENTS: u32 = 16u;

// Direction (l, m) of the density grid at radius r: the direction and its solid angle.
struct GridDirection {
    omega_i: vec3<f32>,
    d_omega: f32,
}

fn grid_direction(r: Length, l: u32, m: u32, theta_steps: u32) -> GridDirection {
    let d_phi = PI / f32(theta_steps);
    // Zenith angle of the horizon seen from radius r (π/2 on the ground).
    let horizon_theta = PI - asin(clamp(atmosphere.bottom_radius_km / r, 0.0, 1.0));
    let above_steps = theta_steps / 2u;
    let below_steps = theta_steps - above_steps;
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
    let phi = (f32(m) + 0.5) * d_phi;
    var direction: GridDirection;
    direction.omega_i = vec3<f32>(cos(phi) * sin(theta), sin(phi) * sin(theta), cos(theta));
    direction.d_omega = d_theta * d_phi * sin(theta);
    return direction;
}

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) invocation: vec3<u32>) {
    let id = scattering_texel_of(invocation);
    if (outside_scattering_table(id)) {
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
    // The grid's sum of each constituent's phase function toward ω.
    var inverse_phase_sums = array<f32, 16>();
    let normalised = min(atmosphere.constituent_count, MAX_NORMALISED_CONSTITUENTS);
    for (var index = 0u; index < normalised; index++) {
        let constituent = atmosphere.constituents[index];
        var phase_sum: f32 = 0.0;
        for (var l = 0u; l < theta_steps; l++) {
            for (var m = 0u; m < 2u * theta_steps; m++) {
                let direction = grid_direction(c.r, l, m, theta_steps);
                phase_sum += phase_function(constituent.phase_kind, constituent.phase_g, dot(omega, direction.omega_i)) * direction.d_omega;
            }
        }
        inverse_phase_sums[index] = 1.0 / max(phase_sum, 1e-6);
    }
    var density = Spectrum4(0.0);
    for (var l = 0u; l < theta_steps; l++) {
        let first = grid_direction(c.r, l, 0u, theta_steps);
        let cos_theta = first.omega_i.z;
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
            let direction = grid_direction(c.r, l, m, theta_steps);
            let omega_i = direction.omega_i;
            let nu_1 = dot(omega_s, omega_i);
            var incident = scattered_radiance_of_order(c.r, omega_i.z, c.mu_s, nu_1, toward_ground, order - 1u);
            if (toward_ground) {
                let ground_normal = normalize(zenith * c.r + omega_i * distance_to_ground);
                let ground_irradiance = delta_irradiance(atmosphere.bottom_radius_km, dot(ground_normal, omega_s));
                incident += transmittance_to_ground * albedo * (1.0 / PI) * ground_irradiance;
            }
            // Σ_c β_s,c d_c P_c(ω·ω_i) / (grid sum of P_c).
            let nu_2 = dot(omega, omega_i);
            var scattering = Spectrum4(0.0);
            for (var index = 0u; index < atmosphere.constituent_count; index++) {
                let constituent = atmosphere.constituents[index];
                let normalisation = select(1.0, inverse_phase_sums[min(index, MAX_NORMALISED_CONSTITUENTS - 1u)], index < MAX_NORMALISED_CONSTITUENTS);
                scattering += constituent.scattering_per_km * constituent_density(index, c.r - atmosphere.bottom_radius_km) * phase_function(constituent.phase_kind, constituent.phase_g, nu_2) * normalisation;
            }
            density += incident * scattering * direction.d_omega;
        }
    }
    density_out[scattering_index(id)] = density;
}
