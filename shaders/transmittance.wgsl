// Pass: the transmittance table, for every (r, μ) (Bruneton 2017,
// ComputeTransmittanceToTopAtmosphereBoundaryTexture): it stores the optical depth to the top
// τ = ∫ Σ_c β_ext,c d_c ds (trapezoidal rule over lut.transmittance_samples steps), not exp(−τ),
// so that ratios of transmittances become differences of depths and stay exact where exp(−τ)
// would underflow f32 (an optically thick atmosphere seen toward the ground).
// #import common/lut_tables.wgsl
// #import common/extinction_of_atmosphere.wgsl

@group(3) @binding(0) var transmittance_out: texture_storage_2d<rgba32float, write>;

// Altitude (km) at distance d (km) along the ray from radius r with zenith cosine μ, whose start
// is start_altitude above the ground: h₀ + (2 r μ d + d²) / (r(d) + r). Free of the cancellation
// in r(d) − R, which in f32 rounds altitudes to 0.5 m at the Earth's radius (60 m at 10⁶ km).
fn altitude_along(r: Length, mu: Number, start_altitude: Length, d: Length) -> Length {
    let increase = d * (2.0 * r * mu + d);
    let r_d = sqrt(max(r * r + increase, 0.0));
    return start_altitude + ratio_or(increase, r_d + r, 0.0);
}

// Optical depth from (r, μ) to the top: ∫ β_ext ds by the trapezoidal rule, the ray split at its
// lowest point (for μ < 0, at d = −r μ) into a part up to the top and a part back down to the
// start, each integrated in u after the substitution d = lowest + (end − lowest) u²: samples
// crowd toward the lowest, densest point of the ray, the first step (end − lowest) / steps²
// long, so a layer of a few metres' scale height is resolved on a ray of hundreds of
// kilometres. The parts share the lut.transmittance_samples steps in proportion to their
// lengths (at least one each), so that a ray costs the same samples whichever way it points;
// both run in one loop, so the invocations of a SIMD group, whose rays split at different
// points, stay in step instead of each running the longer of every group's two loops.
fn optical_depth_to_top(r: Length, mu: Number, start_altitude: Length) -> Spectrum4 {
    let steps = max(lut.transmittance_samples, 2u);
    let to_top = distance_to_top(r, mu);
    let lowest = clamp(-r * mu, 0.0, to_top);
    var down_steps = 0u;
    if (lowest > 0.0) {
        down_steps = clamp(u32(round(f32(steps) * lowest / to_top)), 1u, steps - 1u);
    }
    let up_steps = steps - down_steps;
    // Samples 0..=up_steps go up, the next down_steps + 1 (none for a ray that starts at its
    // lowest point) go down.
    let samples = up_steps + 1u + select(0u, down_steps + 1u, down_steps > 0u);
    var column = column_start();
    for (var k = 0u; k < samples; k++) {
        let up = k <= up_steps;
        let i = select(k - up_steps - 1u, k, up);
        let part_steps = f32(select(down_steps, up_steps, up));
        let span = select(0.0, to_top, up) - lowest;
        let u = f32(i) / part_steps;
        let weight = select(1.0, 0.5, i == 0u || f32(i) == part_steps);
        let d = lowest + span * u * u;
        column = column_add(column, altitude_along(r, mu, start_altitude, d), weight * 2.0 * abs(span) * u / part_steps);
    }
    return optical_depth_of_column(column);
}

// One invocation a texel, a workgroup 64 texels of one row; y covers the step's rows from
// lut.r_slice_offset.
@compute @workgroup_size(64, 1, 1)
fn main(@builtin(global_invocation_id) invocation: vec3<u32>) {
    let size = lut.transmittance_size;
    let id = invocation.xy + vec2<u32>(0u, lut.r_slice_offset);
    if (id.x >= size.x || id.y >= size.y) {
        return;
    }
    let uv = (vec2<f32>(id.xy) + 0.5) / vec2<f32>(size);
    let r_mu = transmittance_r_mu(uv);
    // The start's altitude from the mapping's ρ (r² = ρ² + R²): h₀ = ρ² / (r + R), exact where
    // r − R would cancel.
    let rho = horizon_length() * unit_from_texcoord(uv.y, size.y);
    let start_altitude = rho * rho / (r_mu.x + atmosphere.bottom_radius_km);
    textureStore(transmittance_out, id.xy, optical_depth_to_top(r_mu.x, r_mu.y, start_altitude));
}
