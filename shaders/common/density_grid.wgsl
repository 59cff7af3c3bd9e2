// The grid of incident directions of the scattering density (Bruneton 2017,
// ComputeScatteringDensity), shared by incident_radiance.wgsl, which fills it, and
// scattering_density.wgsl, which sums over it. At radius r, in the frame of the local zenith z
// with the sun in the xz plane (ω_s = (sin θs, 0, μs)): lut.density_directions steps of zenith
// angle θ over [0, π] and twice as many of azimuth φ over [0, 2π), φ measured from the sun.
//
// Unlike Bruneton's uniform zenith grid, the zenith steps are split at the horizon of the point
// (half above, half below) and packed toward it: the incident radiance peaks just above the
// horizon and drops to the ground's below it, and a uniform grid that straddles that edge
// underestimates the density (measured: 10–20 % low with 8 steps against a fine grid).
//
// The incident radiance of direction (θ, φ) depends on (r, μs, μ_i = cos θ, ν_i = μs cos θ +
// sin θs sin θ cos φ) only: it is the same for every view direction of one (r, μs), and the
// same for φ and −φ (the grid's azimuths are symmetric about the sun's plane, φ_m and
// φ_{2N−1−m} = 2π − φ_m). So the radiance is stored once per (r, μs) for the N zenith and the N
// azimuth steps of [0, π), and each view direction sums over the pairs (φ_m, −φ_m).
// #import common/lut_layout.wgsl

// Zenith steps of the grid (lut.density_directions, at least 2).
fn density_theta_steps() -> u32 {
    return max(lut.density_directions, 2u);
}

// One zenith step of the grid at radius r: cos θ, sin θ, and dθ · dφ · sin θ, the solid angle
// of each of its 2N directions.
struct GridZenith {
    cos_theta: Number,
    sin_theta: Number,
    d_omega: f32,
}

fn grid_zenith(r: Length, l: u32, theta_steps: u32) -> GridZenith {
    let d_phi = PI / f32(theta_steps);
    // Zenith angle of the horizon seen from radius r (π/2 on the ground).
    let horizon_theta = PI - asin(clamp(atmosphere.bottom_radius_km / r, 0.0, 1.0));
    let above_steps = theta_steps / 2u;
    let below_steps = theta_steps - above_steps;
    // Above the horizon θ = θ_h (1 − (1 − u)²), below θ = θ_h + (π − θ_h) u², u at the
    // midpoints of equal steps: both packed toward the horizon.
    var theta = f32();
    var d_theta = f32();
    if (l < above_steps) {
        let u = (f32(l) + 0.5) / f32(above_steps);
        theta = horizon_theta * (1.0 - (1.0 - u) * (1.0 - u));
        d_theta = 2.0 * horizon_theta * (1.0 - u) / f32(above_steps);
    } else {
        let u = (f32(l - above_steps) + 0.5) / f32(below_steps);
        theta = horizon_theta + (PI - horizon_theta) * u * u;
        d_theta = 2.0 * (PI - horizon_theta) * u / f32(below_steps);
    }
    let sin_theta = sin(theta);
    return GridZenith(cos(theta), sin_theta, d_theta * d_phi * sin_theta);
}

// Azimuth of step m (0 ≤ m < 2N), measured from the sun's azimuth: midpoints of equal steps.
fn grid_azimuth(m: u32, theta_steps: u32) -> Angle {
    return (f32(m) + 0.5) * PI / f32(theta_steps);
}

// (r, μs) of the scattering table's texel centre in r slice `r_index` and μs column
// `mu_s_index` (μ and ν do not enter the incident field).
fn grid_r_mu_s(mu_s_index: u32, r_index: u32) -> vec2<f32> {
    let c = scattering_texel_coordinates(vec3<u32>(mu_s_index, 0u, r_index));
    return vec2<f32>(c.r, c.mu_s);
}

// Texel of the incident-radiance table (a 3D texture) of direction (l, m < N) at μs column
// `mu_s_index` of the step's r slice `slice` (r_index − lut.r_slice_offset): x = l · N + m.
fn incident_texel(l: u32, m: u32, mu_s_index: u32, slice: u32, theta_steps: u32) -> vec3<u32> {
    return vec3<u32>(l * theta_steps + m, mu_s_index, slice);
}
