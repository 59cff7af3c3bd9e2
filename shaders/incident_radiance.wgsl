// Pass: the radiance of order n − 1 = lut.scattering_order − 1 arriving at each (r, μs) of the
// scattering table from each direction of the density's grid (common/density_grid.wgsl), plus
// the light of order n − 2 reflected by the Lambertian ground toward it (for n = 2 the direct
// sunlight, computed here from the transmittance table), per unit solar irradiance and per
// steradian: what scattering_density.wgsl then sums with the phase functions
// (Bruneton 2017, ComputeScatteringDensity, its incident term). One invocation a direction
// (l, m < N) of one (μs, r); z covers the step's r slices from lut.r_slice_offset. The field is
// a function of (r, μs) and the direction relative to the sun only, so it is looked up here
// once for every (μ, ν) texel that shares it: 2 N² table lookups per (r, μs) where summing per
// texel took 2 N² per texel.
// #import common/lut_tables.wgsl
// #import common/density_grid.wgsl

@group(3) @binding(0) var incident_out: texture_storage_3d<rgba32float, write>;

// Irradiance on the ground (a horizontal surface at r = R) of order n − 2 where the sun's zenith
// cosine there is μs, per unit solar irradiance. For n = 2 it is the direct sunlight (Bruneton
// 2017, ComputeDirectIrradiance, with a point sun): T(R, μs) · max(μs, 0), zero where the planet
// hides the sun, from the transmittance table at this very μs. Bruneton stores it in an
// irradiance texture first and reads it back bilinearly; evaluating it here spares that pass
// (lavapipe compiles every pipeline at its first dispatch, at some 40 ms even for a copy:
// docs/bench/speed/cold-pipelines.txt) and the interpolation of a function with a kink at the
// horizon. From n = 3, the delta irradiance the order before made.
fn ground_irradiance_of_order(mu_s: Number, order: u32) -> Spectrum4 {
    let bottom = atmosphere.bottom_radius_km;
    if (order == 2u) {
        return transmittance_to_sun(bottom, mu_s) * max(mu_s, 0.0);
    }
    return delta_irradiance(bottom, mu_s);
}

@compute @workgroup_size(64, 1, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let theta_steps = density_theta_steps();
    let r_index = id.z + lut.r_slice_offset;
    if (id.x >= theta_steps * theta_steps || id.y >= lut.scattering_size.y || r_index >= lut.scattering_size.w) {
        return;
    }
    let l = id.x / theta_steps;
    let m = id.x % theta_steps;
    let r_mu_s = grid_r_mu_s(id.y, r_index);
    let r = r_mu_s.x;
    let mu_s = r_mu_s.y;
    let zenith = grid_zenith(r, l, theta_steps);
    let phi = grid_azimuth(m, theta_steps);
    let omega_i = vec3<f32>(zenith.sin_theta * cos(phi), zenith.sin_theta * sin(phi), zenith.cos_theta);
    let omega_s = vec3<f32>(safe_sqrt(1.0 - mu_s * mu_s), 0.0, mu_s);
    let toward_ground = ray_intersects_ground(r, omega_i.z);
    var incident = scattered_radiance_of_order(r, omega_i.z, mu_s, dot(omega_s, omega_i), toward_ground, lut.scattering_order - 1u);
    if (toward_ground) {
        // The ground point this direction sees, lit by the ground irradiance of order n − 2,
        // reflected by the Lambertian ground (albedo / π) and attenuated on the way.
        let distance_to_ground = distance_to_bottom(r, omega_i.z);
        let transmittance_to_ground = transmittance_along(r, omega_i.z, distance_to_ground, true);
        let ground_normal = normalize(vec3<f32>(0.0, 0.0, r) + omega_i * distance_to_ground);
        let ground_irradiance = ground_irradiance_of_order(dot(ground_normal, omega_s), lut.scattering_order);
        incident += transmittance_to_ground * atmosphere.ground_albedo * (1.0 / PI) * ground_irradiance;
    }
    textureStore(incident_out, incident_texel(l, m, id.y, id.z, theta_steps), incident);
}
