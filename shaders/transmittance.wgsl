// Pass: transmittance to the top of the atmosphere for every (r, μ) of the table
// (Bruneton 2017, ComputeTransmittanceToTopAtmosphereBoundaryTexture): exp(−τ) with the optical
// depth τ = ∫ Σ_c β_ext,c d_c ds by the trapezoidal rule over lut.transmittance_samples steps.
// #import common/lut_tables.wgsl

@group(3) @binding(0) var<storage, read_write> transmittance_out: array<vec4<f32>>;

fn optical_depth_to_top(r: Length, mu: Number) -> Spectrum4 {
    let steps = max(lut.transmittance_samples, 1u);
    let dx = distance_to_top(r, mu) / f32(steps);
    var depth = Spectrum4(0.0);
    for (var i = 0u; i <= steps; i++) {
        let d_i = f32(i) * dx;
        let r_i = sqrt(max(d_i * d_i + 2.0 * r * mu * d_i + r * r, 0.0));
        let weight = select(1.0, 0.5, i == 0u || i == steps);
        depth += extinction_at(r_i - atmosphere.bottom_radius_km) * (weight * dx);
    }
    return depth;
}

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = lut.transmittance_size;
    if (id.x >= size.x || id.y >= size.y) {
        return;
    }
    let uv = (vec2<f32>(id.xy) + 0.5) / vec2<f32>(size);
    let r_mu = transmittance_r_mu(uv);
    transmittance_out[index_2d(id.xy, size.x)] = exp(-optical_depth_to_top(r_mu.x, r_mu.y));
}
