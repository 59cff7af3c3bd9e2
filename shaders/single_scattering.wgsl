// Pass: single scattering for every texel of the 4D table (Bruneton 2017, ComputeSingleScattering),
// per unit solar irradiance and without the render-time phase functions:
//   table A = ∫ T(x, x_i) T_sun(x_i) Σ_{c in A} β_s,c d_c(x_i) P_c(ν)/P_Rayleigh(ν) ds
//   table B = the same for the constituents of table B, relative to phase B,
// by Simpson's rule, or its exponential form where steps are optically thick
// (EXPONENTIAL_QUADRATURE; common/atmosphere.wgsl), over lut.scattering_samples steps (rounded up to even) to the nearest
// boundary. In the exponential form each texel integrates T(x, x_i) T_sun(x_i) as one exponential,
// the view ray's optical depth and the sun's path's together, and only the scattering
// coefficients as a parabola: in a thick medium under a low sun the sun's light falls by e^{12}
// from one sample to the next (τ = 50 in 10 km, 50 steps, μs = 0.08), and as part of the
// parabola's source it reflected up to 3.4 times the light the slab received. A pair of steps the
// planet's shadow crosses keeps the view ray's weights with the sun's light as the source. Writes both tables; the publish pass makes the final scattering table of them (A in
// rgb, and in alpha B's first channel when lut.mie_in_alpha is 1, else A's fourth channel).
//
// Every texel of one (μ, r) shares its view ray: the samples' radii, the transmittance from the
// texel's point to each, the densities there. An invocation adds up TEXELS_PER_INVOCATION texels
// (ν·μs) of one ray and evaluates what they share once a sample, which leaves per texel and
// sample only what depends on μs and ν: the sun's transmittance (and the phase ratios of the
// constituents whose phase is not their table's). A workgroup (INVOCATIONS invocations) shares
// nothing through workgroup memory: lavapipe (Mesa 22.3) reads workgroup memory one lane at a
// time, so laying each sample out once a workgroup and reading it back in every invocation was
// slower than each invocation evaluating it again (1.22 against 0.89 s at the default sizes,
// docs/bench/speed/scattering-passes.md).
// workgroup_id: x = texel block, y = μ, z = r slice.
// #import common/lut_tables.wgsl
// #import common/scattering_of_atmosphere.wgsl
// #import common/scattering_variant.wgsl

@group(3) @binding(0) var single_a_out: texture_storage_3d<rgba32float, write>;
@group(3) @binding(1) var single_b_out: texture_storage_3d<rgba32float, write>;

// INVOCATIONS and TEXELS_PER_INVOCATION come from common/scattering_variant.wgsl, which the
// bake generates; an invocation's texels are INVOCATIONS apart.

@compute @workgroup_size(INVOCATIONS, 1, 1)
fn main(@builtin(workgroup_id) group: vec3<u32>, @builtin(local_invocation_index) lane: u32) {
    let size = lut.scattering_size;
    let last = vec3<u32>(size.x * size.y - 1u, size.z - 1u, size.w - 1u);
    // Invocations past the table's end add up a clamped texel and store nothing.
    var texels: array<vec3<u32>, TEXELS_PER_INVOCATION>;
    var coordinates: array<ScatteringCoordinates, TEXELS_PER_INVOCATION>;
    for (var j = 0u; j < TEXELS_PER_INVOCATION; j++) {
        texels[j] = vec3<u32>((group.x * TEXELS_PER_INVOCATION + j) * INVOCATIONS + lane, group.y, group.z + lut.r_slice_offset);
        coordinates[j] = scattering_texel_coordinates(min(texels[j], last));
    }
    // The invocation's ray (r, μ), the same for each of its texels.
    let c = coordinates[0];
    let steps = simpson_steps(lut.scattering_samples);
    let dx = distance_to_nearest_boundary(c.r, c.mu, c.intersects_ground) / f32(steps);
    let bottom = atmosphere.bottom_radius_km;
    var sum_a: array<Spectrum4, TEXELS_PER_INVOCATION>;
    var sum_b: array<Spectrum4, TEXELS_PER_INVOCATION>;
    if (EXPONENTIAL_QUADRATURE) {
        for (var pair = 0u; pair < steps / 2u; pair++) {
            // What the texels share at the pair's three samples: distance, radius, the view
            // ray's optical depth from x, the scattering coefficients.
            var d: array<f32, 3>;
            var r_k: array<f32, 3>;
            var view_depth: array<Spectrum4, 3>;
            var scattering: array<TableScattering, 3>;
            for (var k = 0u; k < 3u; k++) {
                d[k] = f32(2u * pair + k) * dx;
                r_k[k] = clamp_radius(sqrt(max(d[k] * d[k] + 2.0 * c.r * c.mu * d[k] + c.r * c.r, 0.0)));
                view_depth[k] = optical_depth_along(c.r, c.mu, d[k], c.intersects_ground);
                scattering[k] = table_scattering_at(r_k[k] - bottom);
            }
            let view_pair = exponential_simpson_pair(view_depth[1] - view_depth[0], view_depth[2] - view_depth[0], dx);
            let view_start = exp(-view_depth[0]);
            for (var j = 0u; j < TEXELS_PER_INVOCATION; j++) {
                var sun_depth: array<Spectrum4, 3>;
                var sun: array<Spectrum4, 3>;
                var source_a: array<Spectrum4, 3>;
                var source_b: array<Spectrum4, 3>;
                var lit = true;
                for (var k = 0u; k < 3u; k++) {
                    let mu_s_k = clamp_cosine(ratio_or(c.r * coordinates[j].mu_s + d[k] * coordinates[j].nu, r_k[k], 1.0));
                    let hidden = ray_intersects_ground(r_k[k], mu_s_k);
                    lit = lit && !hidden;
                    sun_depth[k] = table_optical_depth_to_top(r_k[k], mu_s_k);
                    sun[k] = select(exp(-sun_depth[k]), Spectrum4(0.0), hidden);
                    source_a[k] = scattering[k].a;
                    source_b[k] = scattering[k].b;
                    if (WITH_PHASE_RATIOS) {
                        let ratios = phase_ratio_scattering_at(r_k[k] - bottom, coordinates[j].nu);
                        source_a[k] += ratios.a;
                        source_b[k] += ratios.b;
                    }
                }
                if (lit) {
                    let w = exponential_simpson_depths(view_depth[0] + sun_depth[0], view_depth[1] + sun_depth[1], view_depth[2] + sun_depth[2], dx);
                    sum_a[j] += w[0] * source_a[0] + w[1] * source_a[1] + w[2] * source_a[2];
                    sum_b[j] += w[0] * source_b[0] + w[1] * source_b[1] + w[2] * source_b[2];
                } else {
                    for (var k = 0u; k < 3u; k++) {
                        let light = view_start * view_pair[k] * sun[k];
                        sum_a[j] += light * source_a[k];
                        sum_b[j] += light * source_b[k];
                    }
                }
            }
        }
    }
    for (var i = 0u; i <= steps && !EXPONENTIAL_QUADRATURE; i++) {
        // What the texels share at sample i: its distance d_i and radius r_i, T(x, x_i) times
        // the rule's weight, and that times the scattering coefficients of the constituents
        // whose phase is their table's (A and B).
        let d_i = f32(i) * dx;
        let r_i = clamp_radius(sqrt(max(d_i * d_i + 2.0 * c.r * c.mu * d_i + c.r * c.r, 0.0)));
        let scattering = table_scattering_at(r_i - bottom);
        let view_weight = transmittance_along(c.r, c.mu, d_i, c.intersects_ground) * (simpson_weight(i, steps) * dx);
        let scattered_a = scattering.a * view_weight;
        let scattered_b = scattering.b * view_weight;
        // μs at the sample is affine in the texel's μs and ν: μs_i = (r μs + d_i ν) / r_i.
        let r_over_r_i = c.r / r_i;
        let d_over_r_i = d_i / r_i;
        for (var j = 0u; j < TEXELS_PER_INVOCATION; j++) {
            let mu_s_i = clamp_cosine(coordinates[j].mu_s * r_over_r_i + coordinates[j].nu * d_over_r_i);
            let sun = transmittance_to_sun(r_i, mu_s_i);
            sum_a[j] += sun * scattered_a;
            sum_b[j] += sun * scattered_b;
            // The constituents whose phase is not their table's, with their ratio at the
            // texel's ν.
            if (WITH_PHASE_RATIOS) {
                let light = view_weight * sun;
                let ratios = phase_ratio_scattering_at(r_i - bottom, coordinates[j].nu);
                sum_a[j] += light * ratios.a;
                sum_b[j] += light * ratios.b;
            }
        }
    }
    for (var j = 0u; j < TEXELS_PER_INVOCATION; j++) {
        if (outside_scattering_table(texels[j])) {
            continue;
        }
        textureStore(single_a_out, texels[j], sum_a[j]);
        // Table B is a one-texel placeholder where no constituent of it scatters.
        if (all(texels[j] < textureDimensions(single_b_out))) {
            textureStore(single_b_out, texels[j], sum_b[j]);
        }
    }
}

// The scattering coefficients (per km) at altitude_km of the constituents whose phase is not
// their table's, each times its phase's ratio to its table's at ν, summed per table.
fn phase_ratio_scattering_at(altitude_km: Length, nu: Number) -> TableScattering {
    var scattering = TableScattering(Spectrum4(0.0), Spectrum4(0.0));
    for (var index = 0u; index < atmosphere.constituent_count; index++) {
        let constituent = atmosphere.constituents[index];
        if (!has_table_phase(constituent)) {
            let coefficient = constituent.scattering_per_km * constituent_density(index, altitude_km) * phase_ratio_to_table(index, nu);
            if (constituent.scattering_table == 0u) {
                scattering.a += coefficient;
            } else {
                scattering.b += coefficient;
            }
        }
    }
    return scattering;
}
