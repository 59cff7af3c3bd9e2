// Pass: irradiance on a horizontal surface from the sun alone, per unit solar irradiance, for
// every (r, μs) of the table: T(r, μs) · max(μs, 0), zero where the planet hides the (point)
// sun. Stored as the delta irradiance that lights the ground for scattering order 2; the final
// irradiance table holds only the indirect part (the renderer adds the direct sun itself), as in
// Bruneton 2017.
// #import common/lut_tables.wgsl

@group(3) @binding(0) var delta_irradiance_out: texture_storage_2d<rgba32float, write>;

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = lut.irradiance_size;
    if (id.x >= size.x || id.y >= size.y) {
        return;
    }
    let r_mu_s = irradiance_texel_r_mu_s(id.xy);
    textureStore(delta_irradiance_out, id.xy, transmittance_to_sun(r_mu_s.x, r_mu_s.y) * max(r_mu_s.y, 0.0));
}
