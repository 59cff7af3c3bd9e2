// Pass: single scattering for every texel of the 4D table (Bruneton 2017, ComputeSingleScattering),
// per unit solar irradiance and without the render-time phase functions:
//   table A = ∫ T(x, x_i) T_sun(x_i) Σ_{c in A} β_s,c d_c(x_i) P_c(ν)/P_Rayleigh(ν) ds
//   table B = the same for the constituents of table B, relative to phase B,
// by Simpson's rule over lut.scattering_samples steps (rounded up to even) to the nearest
// boundary. Writes both tables; the publish pass makes the final scattering table of them (A in
// rgb, and in alpha B's first channel when lut.mie_in_alpha is 1, else A's fourth channel).
//
// Every texel of one (μ, r) shares its view ray: the samples' radii, the transmittance from the
// texel's point to each, the densities there. A workgroup is INVOCATIONS · TEXELS_PER_INVOCATION texels (ν·μs) of
// one ray; its invocations first lay out SAMPLES_PER_ROUND samples of the ray in workgroup
// memory, one each, then every invocation adds up its TEXELS_PER_INVOCATION texels over them,
// which leaves per texel and sample only what depends on μs and ν: the sun's transmittance (and
// the phase ratios of the constituents whose phase is not their table's own). Each sample read
// from workgroup memory serves up to four texels: on lavapipe those reads, not the arithmetic, were
// most of the pass (one texel an invocation: 2.2–2.5 s at the default sizes, four: 1.0–1.2 s).
// workgroup_id: x = texel block, y = μ, z = r slice.
// #import common/lut_tables.wgsl
// #import common/scattering_variant.wgsl

@group(3) @binding(0) var single_a_out: texture_storage_3d<rgba32float, write>;
@group(3) @binding(1) var single_b_out: texture_storage_3d<rgba32float, write>;

// INVOCATIONS and TEXELS_PER_INVOCATION come from common/scattering_variant.wgsl, which the
// bake generates; an invocation's texels are INVOCATIONS apart.
const SAMPLES_PER_ROUND: u32 = INVOCATIONS;

// One sample of the view ray: T(x, x_i) times its quadrature weight (Simpson's weight · step),
// alone and times the scattering coefficients of the constituents whose phase is their table's
// (A and B); and (r_i, 1 / r_i, d_i / r_i), so that μs at the sample is an affine function of
// the texel's μs and ν: μs_i = (r μs + d_i ν) / r_i.
var<workgroup> view_weight: array<Spectrum4, SAMPLES_PER_ROUND>;
var<workgroup> scattered_a: array<Spectrum4, SAMPLES_PER_ROUND>;
var<workgroup> scattered_b: array<Spectrum4, SAMPLES_PER_ROUND>;
var<workgroup> geometry: array<vec4<f32>, SAMPLES_PER_ROUND>;

// Whether the constituent scatters with its table's own phase, so that its phase ratio is 1
// for every ν (Rayleigh-like ones in table A; table B's defining phase in table B).
fn has_table_phase(constituent: Constituent) -> bool {
    return constituent.phase_is_tables == 1u;
}

@compute @workgroup_size(INVOCATIONS, 1, 1)
fn main(@builtin(workgroup_id) group: vec3<u32>, @builtin(local_invocation_index) lane: u32) {
    let size = lut.scattering_size;
    let last = vec3<u32>(size.x * size.y - 1u, size.z - 1u, size.w - 1u);
    // Invocations past the table's end still lay out samples and meet the barriers.
    var texels: array<vec3<u32>, TEXELS_PER_INVOCATION>;
    var coordinates: array<ScatteringCoordinates, TEXELS_PER_INVOCATION>;
    for (var j = 0u; j < TEXELS_PER_INVOCATION; j++) {
        texels[j] = vec3<u32>((group.x * TEXELS_PER_INVOCATION + j) * INVOCATIONS + lane, group.y, group.z + lut.r_slice_offset);
        coordinates[j] = scattering_texel_coordinates(min(texels[j], last));
    }
    // The workgroup's ray (r, μ), the same for each of its texels.
    let c = coordinates[0];
    let steps = simpson_steps(lut.scattering_samples);
    let dx = distance_to_nearest_boundary(c.r, c.mu, c.intersects_ground) / f32(steps);
    let bottom = atmosphere.bottom_radius_km;
    var sum_a: array<Spectrum4, TEXELS_PER_INVOCATION>;
    var sum_b: array<Spectrum4, TEXELS_PER_INVOCATION>;
    for (var round_start = 0u; round_start <= steps; round_start += SAMPLES_PER_ROUND) {
        // Lay out the round's samples, one per invocation.
        let i = round_start + lane;
        if (i <= steps) {
            let d_i = f32(i) * dx;
            let r_i = clamp_radius(sqrt(max(d_i * d_i + 2.0 * c.r * c.mu * d_i + c.r * c.r, 0.0)));
            var a = Spectrum4(0.0);
            var b = Spectrum4(0.0);
            for (var index = 0u; index < atmosphere.constituent_count; index++) {
                let constituent = atmosphere.constituents[index];
                if (has_table_phase(constituent)) {
                    let scattering = constituent.scattering_per_km * constituent_density(index, r_i - bottom);
                    if (constituent.scattering_table == 0u) {
                        a += scattering;
                    } else {
                        b += scattering;
                    }
                }
            }
            let weight = transmittance_along(c.r, c.mu, d_i, c.intersects_ground) * (simpson_weight(i, steps) * dx);
            view_weight[lane] = weight;
            scattered_a[lane] = weight * a;
            scattered_b[lane] = weight * b;
            geometry[lane] = vec4<f32>(r_i, 1.0 / r_i, d_i / r_i, 0.0);
        }
        workgroupBarrier();
        let count = min(SAMPLES_PER_ROUND, steps + 1u - round_start);
        for (var k = 0u; k < count; k++) {
            let sample = geometry[k];
            let a = scattered_a[k];
            let b = scattered_b[k];
            for (var j = 0u; j < TEXELS_PER_INVOCATION; j++) {
                let mu_s_i = clamp_cosine(c.r * coordinates[j].mu_s * sample.y + coordinates[j].nu * sample.z);
                let sun = transmittance_to_sun(sample.x, mu_s_i);
                sum_a[j] += sun * a;
                sum_b[j] += sun * b;
            }
        }
        // The constituents whose phase is not their table's, with their ratio at each texel's
        // ν: a loop of their own.
        if (WITH_PHASE_RATIOS) {
            for (var k = 0u; k < count; k++) {
                let sample = geometry[k];
                for (var j = 0u; j < TEXELS_PER_INVOCATION; j++) {
                    let mu_s_i = clamp_cosine(c.r * coordinates[j].mu_s * sample.y + coordinates[j].nu * sample.z);
                    let light = view_weight[k] * transmittance_to_sun(sample.x, mu_s_i);
                    for (var index = 0u; index < atmosphere.constituent_count; index++) {
                        let constituent = atmosphere.constituents[index];
                        if (!has_table_phase(constituent)) {
                            let scattering = constituent.scattering_per_km * constituent_density(index, sample.x - bottom) * phase_ratio_to_table(index, coordinates[j].nu);
                            if (constituent.scattering_table == 0u) {
                                sum_a[j] += light * scattering;
                            } else {
                                sum_b[j] += light * scattering;
                            }
                        }
                    }
                }
            }
        }
        workgroupBarrier();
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
