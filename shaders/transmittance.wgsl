// Pass: the transmittance table, for every (r, μ) (Bruneton 2017,
// ComputeTransmittanceToTopAtmosphereBoundaryTexture): it stores the optical depth to the top
// τ = ∫ Σ_c β_ext,c d_c ds (trapezoidal rule over lut.transmittance_samples steps), not exp(−τ),
// so that ratios of transmittances become differences of depths and stay exact where exp(−τ)
// would underflow f32 (an optically thick atmosphere seen toward the ground).
// #import common/lut_tables.wgsl

@group(3) @binding(0) var transmittance_out: texture_storage_2d<rgba32float, write>;

// Altitude (km) at distance d (km) along the ray from radius r with zenith cosine μ, whose start
// is start_altitude above the ground: h₀ + (2 r μ d + d²) / (r(d) + r). Free of the cancellation
// in r(d) − R, which in f32 rounds altitudes to 0.5 m at the Earth's radius (60 m at 10⁶ km).
fn altitude_along(r: Length, mu: Number, start_altitude: Length, d: Length) -> Length {
    let increase = d * (2.0 * r * mu + d);
    let r_d = sqrt(max(r * r + increase, 0.0));
    return start_altitude + ratio_or(increase, r_d + r, 0.0);
}

// ∫ β_ext ds along the ray between the distances `dense` and `other` (km), by the trapezoidal
// rule in u after the substitution d = dense + (other − dense) u²: samples crowd toward `dense`
// (the lowest, densest point of the ray), the first step (other − dense) / steps² long, so a
// layer of a few metres' scale height is resolved on a ray of hundreds of kilometres.
fn optical_depth_toward(r: Length, mu: Number, start_altitude: Length, dense: Length, other: Length, steps: u32) -> Spectrum4 {
    let span = other - dense;
    var depth = Spectrum4(0.0);
    for (var i = 0u; i <= steps; i++) {
        let u = f32(i) / f32(steps);
        let weight = select(1.0, 0.5, i == 0u || i == steps);
        let d = dense + span * u * u;
        depth += extinction_at(altitude_along(r, mu, start_altitude, d)) * (weight * 2.0 * abs(span) * u / f32(steps));
    }
    return depth;
}

// Optical depth from (r, μ) to the top: the ray split at its lowest point (for μ < 0, at
// d = −r μ), each part integrated with samples crowding toward that point. The parts share the
// lut.transmittance_samples steps in proportion to their lengths (at least one each), so that a
// ray costs the same samples whichever way it points.
fn optical_depth_to_top(r: Length, mu: Number, start_altitude: Length) -> Spectrum4 {
    let steps = max(lut.transmittance_samples, 2u);
    let to_top = distance_to_top(r, mu);
    let lowest = clamp(-r * mu, 0.0, to_top);
    if (lowest <= 0.0) {
        return optical_depth_toward(r, mu, start_altitude, 0.0, to_top, steps);
    }
    let down_steps = clamp(u32(round(f32(steps) * lowest / to_top)), 1u, steps - 1u);
    return optical_depth_toward(r, mu, start_altitude, lowest, to_top, steps - down_steps) + optical_depth_toward(r, mu, start_altitude, lowest, 0.0, down_steps);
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
