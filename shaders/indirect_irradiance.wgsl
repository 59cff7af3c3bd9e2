// Pass: indirect irradiance on a horizontal surface from sky light of order
// n − 1 = lut.scattering_order − 1 (Bruneton 2017, ComputeIndirectIrradiance): ∫ L cos θ dω over
// the upper hemisphere on a grid of density_directions zenith steps and four times as many
// azimuth steps. Writes the delta irradiance and adds it to the final irradiance table (the
// orders beyond the last are added by geometric_tail.wgsl).
// #import common/lut_tables.wgsl

@group(3) @binding(0) var delta_irradiance_out: texture_storage_2d<rgba32float, write>;
@group(3) @binding(1) var<storage, read_write> irradiance_accumulated: array<vec4<f32>>;

// One row of 64 texels a workgroup; y covers the step's rows of the table from
// lut.r_slice_offset (a bake step split into ranges).
@compute @workgroup_size(64, 1, 1)
fn main(@builtin(global_invocation_id) invocation: vec3<u32>) {
    let size = lut.irradiance_size;
    let id = invocation.xy + vec2<u32>(0u, lut.r_slice_offset);
    if (id.x >= size.x || id.y >= size.y) {
        return;
    }
    let r_mu_s = irradiance_texel_r_mu_s(id.xy);
    let r = r_mu_s.x;
    let mu_s = r_mu_s.y;
    let order = lut.scattering_order - 1u;
    let theta_steps = max(lut.density_directions, 1u);
    let d_theta = PI / f32(2u * theta_steps);
    let d_phi = PI / f32(2u * theta_steps);
    let omega_s = vec3<f32>(safe_sqrt(1.0 - mu_s * mu_s), 0.0, mu_s);
    // The sun lies in the x–z plane, so the radiance at azimuth φ equals that at 2π − φ (the
    // same μ and ν): the 4N azimuth steps over [0, 2π) pair up, and the first 2N, counted twice,
    // give the same sum for half the lookups.
    var irradiance = Spectrum4(0.0);
    for (var j = 0u; j < theta_steps; j++) {
        let theta = (f32(j) + 0.5) * d_theta;
        let mu = cos(theta);
        let d_omega = d_theta * d_phi * sin(theta);
        for (var i = 0u; i < 2u * theta_steps; i++) {
            let phi = (f32(i) + 0.5) * d_phi;
            let nu = cos(phi) * sin(theta) * omega_s.x + mu * mu_s;
            irradiance += scattered_radiance_of_order(r, mu, mu_s, nu, false, order) * mu * (2.0 * d_omega);
        }
    }
    let index = index_2d(id.xy, size.x);
    textureStore(delta_irradiance_out, id.xy, irradiance);
    irradiance_accumulated[index] += irradiance;
}
