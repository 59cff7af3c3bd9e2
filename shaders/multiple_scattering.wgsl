// Pass: radiance of scattering order n = lut.scattering_order ≥ 2 for every texel of the 4D table
// (Bruneton 2017, ComputeMultipleScattering): ∫ T(x, x_i) J_n(x_i) ds of the scattering density
// along the ray, by Simpson's rule over lut.scattering_samples steps (rounded up to even). Writes the delta table (the
// radiance of this order, for the next density) and adds it to the final multiple-scattering
// table. Bruneton 2017 adds it, divided by the Rayleigh phase function, to the single-scattering
// table instead; that breaks where the ν of neighbouring texels is clamped differently (near
// μs = 1 every ν collapses to μ), and measured 12 % low on second-order sky radiance at sun
// zenith 30°. A table of its own costs nothing more here: it replaces the copy of first-order
// scattering that accumulation needed. In the last order of a bake with lut.geometric_tail = 1
// it also adds the orders beyond it, geometric_tail of this order and the last (the delta table
// still holds order n − 1 when this pass reads it; order 2 has none there, so the tail starts
// at 3 orders).
// #import common/lut_tables.wgsl

@group(3) @binding(0) var<storage, read_write> delta_multiple_out: array<vec4<f32>>;
@group(3) @binding(1) var<storage, read_write> multiple_accumulated: array<vec4<f32>>;

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) invocation: vec3<u32>) {
    let id = scattering_texel_of(invocation);
    if (outside_scattering_table(id)) {
        return;
    }
    let c = scattering_texel_coordinates(id);
    let steps = simpson_steps(lut.scattering_samples);
    let dx = distance_to_nearest_boundary(c.r, c.mu, c.intersects_ground) / f32(steps);
    var radiance = Spectrum4(0.0);
    for (var i = 0u; i <= steps; i++) {
        let d_i = f32(i) * dx;
        let point = point_along_ray(c.r, c.mu, c.mu_s, c.nu, d_i);
        let weight = simpson_weight(i, steps);
        radiance += sample_scattering(TABLE_DENSITY, point.r, point.mu, point.mu_s, c.nu, c.intersects_ground) * transmittance_along(c.r, c.mu, d_i, c.intersects_ground) * (weight * dx);
    }
    let index = scattering_index(id);
    var tail = Spectrum4(0.0);
    if (lut.geometric_tail == 1u && lut.scattering_order >= 3u) {
        tail = geometric_tail(radiance, delta_multiple_out[index]);
    }
    delta_multiple_out[index] = radiance;
    multiple_accumulated[index] += radiance + tail;
}
