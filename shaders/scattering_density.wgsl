// Pass: the scattering density of order n = lut.scattering_order ≥ 2 for every texel of the 4D
// table (Bruneton 2017, ComputeScatteringDensity): the radiance arriving from every direction
// ω_i (incident_radiance.wgsl: order n − 1 plus the ground's bounce of order n − 2) times
// Σ_c β_s,c d_c(r) P_c(ω·ω_i), integrated over the sphere on the grid of
// common/density_grid.wgsl (zenith steps split at the horizon, azimuth measured from the sun).
// The incident field of one (r, μs) serves every (μ, ν) texel, so this pass reads no table: per
// texel it is a sum of phase × radiance, pairs of directions (φ, −φ) at a time.
//
// Each constituent's phase function is normalised on the grid itself: its contribution is
// divided by Σ_i P_c(ω·ω_i) dω_i, so that the discrete scattering conserves energy. Without it
// a peaked phase (Henyey–Greenstein g = 0.75) summed to more than 1 on the grid and the orders
// of a conservative slab grew instead of fading (measured: radiance 3–7 times the published
// answers at τ = 8).
//
// Invocations: a workgroup is MU_PER_WORKGROUP μ rows of one (μs, r) and one chunk of
// NU_PER_INVOCATION ν slices, so that the lanes of a workgroup read the same incident radiance
// at the same time; each invocation sums its NU_PER_INVOCATION texels (one μ, consecutive ν)
// off each radiance it loads. workgroup_id: x = μ block + (μ blocks) · ν chunk, y = μs, z = r
// slice of the step (from lut.r_slice_offset).
// #import common/thick_quadrature.wgsl
// #import common/density_grid.wgsl

@group(3) @binding(0) var density_out: texture_storage_3d<rgba32float, write>;
// The incident field (incident_radiance.wgsl), read with textureLoad: lavapipe reads a storage
// buffer lane by lane, which took most of this pass's time (docs/bench/speed/incident-texture.md).
@group(3) @binding(1) var incident: texture_3d<f32>;
// The orders' densities added up (J₂ + … + J_n, texels as the 4D table's, x fastest), which
// the aerial perspective's march reads once published; one texel, left alone, where the bake
// does not store it (ABSENT_MULTIPLE_DENSITY).
@group(3) @binding(2) var<storage, read_write> density_accumulated: array<vec4<f32>>;

const MU_PER_WORKGROUP: u32 = 64u;
const NU_PER_INVOCATION: u32 = 4u;

// For each of an invocation's four texels: Σ_i P(ω·ω_i) L_i dω_i (`weighted`) and
// Σ_i P(ω·ω_i) dω_i (`weights`), for one phase function.
struct PhaseSums {
    weighted: array<vec4<f32>, 4>,
    weights: vec4<f32>,
}

// The sums of phase function (kind, g) over the grid for four view directions ω_k of one
// (r, μs): ω_k = (sin θ_v cos φ_k, sin θ_v sin φ_k, μ) in the sun's frame, so that
// ω_k·ω_i = μ cos θ_i + sin θ_v sin θ_i cos(φ_k ∓ φ_i) for the pair (φ_i, −φ_i).
fn phase_sums(kind: u32, g: Number, mu: Number, sin_view: Number, cos_phi: vec4<f32>, sin_phi: vec4<f32>, r: Length, mu_s_index: u32, slice: u32) -> PhaseSums {
    let theta_steps = density_theta_steps();
    let d_phi = PI / f32(theta_steps);
    let rotate_cos = cos(d_phi);
    let rotate_sin = sin(d_phi);
    var sums = PhaseSums();
    for (var l = 0u; l < theta_steps; l++) {
        let zenith = grid_zenith(r, l, theta_steps);
        let along = mu * zenith.cos_theta;
        let across = sin_view * zenith.sin_theta;
        var row = PhaseSums();
        // cos and sin of the azimuth φ_m, advanced by a rotation of dφ per step.
        var cos_m = cos(0.5 * d_phi);
        var sin_m = sin(0.5 * d_phi);
        let row_start = incident_texel(l, 0u, mu_s_index, slice, theta_steps);
        for (var m = 0u; m < theta_steps; m++) {
            let radiance = textureLoad(incident, row_start + vec3<u32>(m, 0u, 0u), 0);
            let parallel = cos_phi * cos_m;
            let perpendicular = sin_phi * sin_m;
            let weight = phase_function4(kind, g, along + across * (parallel + perpendicular)) + phase_function4(kind, g, along + across * (parallel - perpendicular));
            row.weights += weight;
            row.weighted[0] += weight.x * radiance;
            row.weighted[1] += weight.y * radiance;
            row.weighted[2] += weight.z * radiance;
            row.weighted[3] += weight.w * radiance;
            let next_cos = cos_m * rotate_cos - sin_m * rotate_sin;
            sin_m = sin_m * rotate_cos + cos_m * rotate_sin;
            cos_m = next_cos;
        }
        sums.weights += row.weights * zenith.d_omega;
        sums.weighted[0] += row.weighted[0] * zenith.d_omega;
        sums.weighted[1] += row.weighted[1] * zenith.d_omega;
        sums.weighted[2] += row.weighted[2] * zenith.d_omega;
        sums.weighted[3] += row.weighted[3] * zenith.d_omega;
    }
    return sums;
}

@compute @workgroup_size(MU_PER_WORKGROUP, 1, 1)
fn main(@builtin(workgroup_id) group: vec3<u32>, @builtin(local_invocation_index) lane: u32) {
    let size = lut.scattering_size;
    let mu_blocks = (size.z + MU_PER_WORKGROUP - 1u) / MU_PER_WORKGROUP;
    let mu_index = (group.x % mu_blocks) * MU_PER_WORKGROUP + lane;
    let nu_first = (group.x / mu_blocks) * NU_PER_INVOCATION;
    let mu_s_index = group.y;
    let slice = group.z;
    let r_index = slice + lut.r_slice_offset;
    if (mu_index >= size.z || nu_first >= size.x || mu_s_index >= size.y || r_index >= size.w) {
        return;
    }
    // The four texels' coordinates (the last ones repeat the last ν slice past the table's
    // end; they are not stored). ν is clamped per texel to what μ and μs allow.
    var nu = vec4<f32>(0.0);
    var texels = array<vec3<u32>, 4>();
    var c = ScatteringCoordinates();
    for (var k = 0u; k < NU_PER_INVOCATION; k++) {
        let nu_index = min(nu_first + k, size.x - 1u);
        texels[k] = vec3<u32>(nu_index * size.y + mu_s_index, mu_index, r_index);
        c = scattering_texel_coordinates(texels[k]);
        nu[k] = c.nu;
    }
    let mu = c.mu;
    let mu_s = c.mu_s;
    let r = c.r;
    // The view's azimuth from the sun: cos φ = (ν − μ μs) / (sin θ_v sin θs); any azimuth where
    // the view or the sun is at the zenith (then φ does not matter).
    let sin_view = safe_sqrt(1.0 - mu * mu);
    let across = sin_view * safe_sqrt(1.0 - mu_s * mu_s);
    let cos_phi = clamp(select(vec4<f32>(1.0), (nu - vec4<f32>(mu * mu_s)) / across, across > 0.0), vec4<f32>(-1.0), vec4<f32>(1.0));
    let sin_phi = sqrt(max(vec4<f32>(1.0) - cos_phi * cos_phi, vec4<f32>(0.0)));
    // Σ_c β_s,c d_c P_c / (grid sum of P_c), each scattering constituent on its own.
    var density = array<vec4<f32>, 4>();
    let altitude = r - atmosphere.bottom_radius_km;
    for (var index = 0u; index < atmosphere.constituent_count; index++) {
        let constituent = atmosphere.constituents[index];
        let scattering = constituent.scattering_per_km * constituent_density(index, altitude);
        if (all(scattering == Spectrum4(0.0))) {
            continue;
        }
        let sums = phase_sums(constituent.phase_kind, constituent.phase_g, mu, sin_view, cos_phi, sin_phi, r, mu_s_index, slice);
        let normalisation = vec4<f32>(1.0) / max(sums.weights, vec4<f32>(1e-6));
        density[0] += scattering * sums.weighted[0] * normalisation.x;
        density[1] += scattering * sums.weighted[1] * normalisation.y;
        density[2] += scattering * sums.weighted[2] * normalisation.z;
        density[3] += scattering * sums.weighted[3] * normalisation.w;
    }
    let accumulate = !table_absent(ABSENT_MULTIPLE_DENSITY);
    for (var k = 0u; k < NU_PER_INVOCATION; k++) {
        if (nu_first + k < size.x) {
            textureStore(density_out, texels[k], stored_density(density[k], altitude));
            if (accumulate) {
                density_accumulated[scattering_index(texels[k])] += density[k];
            }
        }
    }
}
