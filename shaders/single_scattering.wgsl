// Pass: single scattering for every texel of the 4D table (Bruneton 2017, ComputeSingleScattering),
// per unit solar irradiance and without the render-time phase functions:
//   table A = ∫ T(x, x_i) T_sun(x_i) Σ_{c in A} β_s,c d_c(x_i) P_c(ν)/P_Rayleigh(ν) ds
//   table B = the same for the constituents of table B, relative to phase B,
// by Simpson's rule over lut.scattering_samples steps (rounded up to even) to the nearest
// boundary. Writes both
// tables and the final scattering table: A in rgb, and in alpha B's first channel when
// lut.mie_in_alpha is 1, else A's fourth channel (a four-wavelength bake).
// #import common/lut_tables.wgsl

@group(3) @binding(0) var<storage, read_write> single_a_out: array<vec4<f32>>;
@group(3) @binding(1) var<storage, read_write> single_b_out: array<vec4<f32>>;
@group(3) @binding(2) var<storage, read_write> scattering_out: array<vec4<f32>>;

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) invocation: vec3<u32>) {
    let id = scattering_texel_of(invocation);
    if (outside_scattering_table(id)) {
        return;
    }
    let c = scattering_texel_coordinates(id);
    let steps = simpson_steps(lut.scattering_samples);
    let dx = distance_to_nearest_boundary(c.r, c.mu, c.intersects_ground) / f32(steps);
    var sum_a = Spectrum4(0.0);
    var sum_b = Spectrum4(0.0);
    for (var i = 0u; i <= steps; i++) {
        let d_i = f32(i) * dx;
        let point = point_along_ray(c.r, c.mu, c.mu_s, c.nu, d_i);
        let r_d = point.r;
        let mu_s_d = point.mu_s;
        let transmittance = transmittance_along(c.r, c.mu, d_i, c.intersects_ground) * transmittance_to_sun(r_d, mu_s_d);
        let weight = simpson_weight(i, steps);
        for (var index = 0u; index < atmosphere.constituent_count; index++) {
            let constituent = atmosphere.constituents[index];
            let term = constituent.scattering_per_km * constituent_density(index, r_d - atmosphere.bottom_radius_km) * phase_ratio_to_table(index, c.nu) * (weight * dx);
            if (constituent.scattering_table == 0u) {
                sum_a += term * transmittance;
            } else {
                sum_b += term * transmittance;
            }
        }
    }
    let index = scattering_index(id);
    // Table A's scratch and table B are one-texel placeholders where nothing needs them
    // (no orders; no scatterer in table B, or Mie in alpha without orders).
    if (index < arrayLength(&single_a_out)) {
        single_a_out[index] = sum_a;
    }
    if (index < arrayLength(&single_b_out)) {
        single_b_out[index] = sum_b;
    }
    // Alpha: table B's first channel folded in, or else table A's fourth channel (a spectral bake).
    scattering_out[index] = vec4<f32>(sum_a.xyz, select(sum_a.w, sum_b.x, lut.mie_in_alpha == 1u));
}
