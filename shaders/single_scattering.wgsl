// Pass: single scattering for every texel of the 4D table (Bruneton 2017, ComputeSingleScattering),
// per unit solar irradiance and without the render-time phase functions:
//   table A = ∫ T(x, x_i) T_sun(x_i) Σ_{c in A} β_s,c d_c(x_i) P_c(ν)/P_Rayleigh(ν) ds
//   table B = the same for the constituents of table B, relative to phase B,
// by Simpson's rule over lut.scattering_samples steps (rounded up to even) to the nearest
// boundary. Writes both tables; the publish pass makes the final scattering table of them (A in
// rgb, and in alpha B's first channel when lut.mie_in_alpha is 1, else A's fourth channel).
//
// Every texel of one (μ, r) shares its view ray: the samples' radii, the transmittance from the
// texel's point to each, the densities there. A workgroup is WORKGROUP_TEXELS texels (ν·μs) of
// one ray; its invocations first lay out SAMPLES_PER_ROUND samples of the ray in workgroup
// memory, one each, then every invocation adds up its texel over them, which leaves per texel
// and sample only what depends on μs and ν: the sun's transmittance (and the phase ratios of
// the constituents whose phase is not their table's own). workgroup_id: x = texel block, y = μ,
// z = r slice.
// #import common/lut_tables.wgsl

@group(3) @binding(0) var single_a_out: texture_storage_3d<rgba32float, write>;
@group(3) @binding(1) var single_b_out: texture_storage_3d<rgba32float, write>;

const WORKGROUP_TEXELS: u32 = 64u;
const SAMPLES_PER_ROUND: u32 = 64u;

// One sample of the view ray: T(x, x_i) times its quadrature weight (Simpson's weight · step),
// alone and times the scattering coefficients of the constituents whose phase is their table's
// (A and B); and (r_i, 1 / r_i, d_i / r_i), so that μs at the sample is an affine function of
// the texel's μs and ν: μs_i = (r μs + d_i ν) / r_i.
var<workgroup> view_weight: array<Spectrum4, SAMPLES_PER_ROUND>;
var<workgroup> scattered_a: array<Spectrum4, SAMPLES_PER_ROUND>;
var<workgroup> scattered_b: array<Spectrum4, SAMPLES_PER_ROUND>;
var<workgroup> geometry: array<vec4<f32>, SAMPLES_PER_ROUND>;

// Whether constituent `index` scatters with its table's own phase, so that its phase ratio is
// 1 for every ν (Rayleigh-like ones in table A; table B's defining phase in table B).
fn has_table_phase(constituent: Constituent) -> bool {
    if (constituent.scattering_table == 0u) {
        return constituent.phase_kind == PHASE_RAYLEIGH;
    }
    return constituent.phase_kind == lut.phase_b_kind && constituent.phase_g == lut.phase_b_g;
}

@compute @workgroup_size(64, 1, 1)
fn main(@builtin(workgroup_id) group: vec3<u32>, @builtin(local_invocation_index) lane: u32) {
    let size = lut.scattering_size;
    let texel = vec3<u32>(group.x * WORKGROUP_TEXELS + lane, group.y, group.z + lut.r_slice_offset);
    // Invocations past the table's end still lay out samples and meet the barriers.
    let inside = !outside_scattering_table(texel);
    let c = scattering_texel_coordinates(min(texel, vec3<u32>(size.x * size.y - 1u, size.z - 1u, size.w - 1u)));
    let steps = simpson_steps(lut.scattering_samples);
    let dx = distance_to_nearest_boundary(c.r, c.mu, c.intersects_ground) / f32(steps);
    let bottom = atmosphere.bottom_radius_km;
    // Whether some scattering constituent's phase is not its table's: then its ratio at this
    // texel's ν enters every sample (none does in the presets).
    var any_ratio = false;
    for (var index = 0u; index < atmosphere.constituent_count; index++) {
        let constituent = atmosphere.constituents[index];
        any_ratio = any_ratio || (!has_table_phase(constituent) && any(constituent.scattering_per_km != Spectrum4(0.0)));
    }
    var sum_a = Spectrum4(0.0);
    var sum_b = Spectrum4(0.0);
    for (var round_start = 0u; round_start <= steps; round_start += SAMPLES_PER_ROUND) {
        // Lay out the round's samples, one per invocation (r and μ are the workgroup's, so
        // every invocation computes the same ray).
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
        let r_mu_s = c.r * c.mu_s;
        for (var k = 0u; k < count; k++) {
            let sample = geometry[k];
            let sun = transmittance_to_sun(sample.x, clamp_cosine(r_mu_s * sample.y + c.nu * sample.z));
            sum_a += sun * scattered_a[k];
            sum_b += sun * scattered_b[k];
        }
        // The constituents whose phase is not their table's, with their ratio at this ν: a loop
        // of their own, which atmospheres without them skip.
        if (any_ratio) {
            for (var k = 0u; k < count; k++) {
                let sample = geometry[k];
                let light = view_weight[k] * transmittance_to_sun(sample.x, clamp_cosine(r_mu_s * sample.y + c.nu * sample.z));
                for (var index = 0u; index < atmosphere.constituent_count; index++) {
                    let constituent = atmosphere.constituents[index];
                    if (!has_table_phase(constituent)) {
                        let scattering = constituent.scattering_per_km * constituent_density(index, sample.x - bottom) * phase_ratio_to_table(index, c.nu);
                        if (constituent.scattering_table == 0u) {
                            sum_a += light * scattering;
                        } else {
                            sum_b += light * scattering;
                        }
                    }
                }
            }
        }
        workgroupBarrier();
    }
    if (!inside) {
        return;
    }
    textureStore(single_a_out, texel, sum_a);
    // Table B is a one-texel placeholder where no constituent of it scatters.
    if (all(texel < textureDimensions(single_b_out))) {
        textureStore(single_b_out, texel, sum_b);
    }
}
