// Pass: single scattering for every texel of the 4D table (Bruneton 2017, ComputeSingleScattering),
// per unit solar irradiance and without the render-time phase functions:
//   table A = ∫ T(x, x_i) T_sun(x_i) Σ_{c in A} β_s,c d_c(x_i) P_c(ν)/P_Rayleigh(ν) ds
//   table B = the same for the constituents of table B, relative to phase B,
// by Simpson's rule, or in optical depth where steps are thick or cross a thin layer
// (EXPONENTIAL_QUADRATURE; common/thick_quadrature.wgsl), over lut.scattering_samples steps
// (rounded up to even) to the nearest boundary. In optical depth each texel integrates
// T(x, x_i) T_sun(x_i) as one exponential, the view ray's optical depth and the sun's path's
// together, and only the scattering per unit extinction as the linear source: in a thick medium
// under a low sun the sun's light falls by e^{12} from one sample to the next (τ = 50 in 10 km,
// 50 steps, μs = 0.08), and as part of a parabola's source it reflected up to 3.4 times the
// light the slab received. A step the planet's shadow crosses keeps the view ray's exponent
// with the sun's light as the source. Writes both tables; the publish pass makes the final scattering table of them (A in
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
// #import common/thick_quadrature.wgsl
// #import common/scattering_of_atmosphere.wgsl

@group(3) @binding(0) var single_a_out: texture_storage_3d<rgba32float, write>;
@group(3) @binding(1) var single_b_out: texture_storage_3d<rgba32float, write>;

// INVOCATIONS and TEXELS_PER_INVOCATION come from common/scattering_variant.wgsl, which the
// bake generates; an invocation's texels are INVOCATIONS apart.

@compute @workgroup_size(INVOCATIONS, 1, 1)
fn main(@builtin(workgroup_id) group: vec3<u32>, @builtin(local_invocation_index) lane: u32) {
    let size = lut.scattering_size;
    let last = vec3<u32>(size.x * size.y - 1u, size.z - 1u, size.w - 1u);
    // Invocations past the table's end add up a clamped texel and store nothing.
    var texels = array<vec3<u32>, TEXELS_PER_INVOCATION>();
    var coordinates = array<ScatteringCoordinates, TEXELS_PER_INVOCATION>();
    for (var j = 0u; j < TEXELS_PER_INVOCATION; j++) {
        texels[j] = vec3<u32>((group.x * TEXELS_PER_INVOCATION + j) * INVOCATIONS + lane, group.y, group.z + lut.r_slice_offset);
        coordinates[j] = scattering_texel_coordinates(min(texels[j], last));
    }
    // The invocation's ray (r, μ), the same for each of its texels.
    let c = coordinates[0];
    let steps = simpson_steps(lut.scattering_samples);
    let dx = distance_to_nearest_boundary(c.r, c.mu, c.intersects_ground) / f32(steps);
    let bottom = atmosphere.bottom_radius_km;
    var sum_a = array<Spectrum4, TEXELS_PER_INVOCATION>();
    var sum_b = array<Spectrum4, TEXELS_PER_INVOCATION>();
    if (EXPONENTIAL_QUADRATURE) {
        // The rule in optical depth (common/thick_quadrature.wgsl), node by node: the view ray's
        // optical depth from x as the variable, the sun's path's added in the exponent per
        // texel, and the scattering per unit extinction as the linear source; a step with an
        // end in the planet's shadow keeps the view ray's exponent with the sun's light in the
        // source. Steps where the extinction changes fast are cut into sub-steps. `before`
        // holds the node before.
        var view_before = Spectrum4(0.0);
        var extinction_before = density_extinction_at(c.r - bottom);
        var before = array<SunlitSample, TEXELS_PER_INVOCATION>();
        let start = NodeScattering(c.r - bottom, table_scattering_at(c.r - bottom), 1.0 / extinction_before);
        for (var j = 0u; j < TEXELS_PER_INVOCATION; j++) {
            before[j] = sunlit_sample(c.r, coordinates[j].mu_s, coordinates[j].nu, start);
        }
        var cursor = RayCursor(0u, 0u, 0u);
        while (ray_cursor_advance(&cursor, c.r, c.mu, steps, dx)) {
            let ray_at = ray_node(c.r, c.mu, cursor, dx);
            let d_i = ray_at.distance;
            let r_i = ray_at.radius;
            let view_depth = optical_depth_along(c.r, c.mu, d_i, c.intersects_ground);
            let extinction = density_extinction_at(r_i - bottom);
            let step = step_optical_depth(extinction_before, extinction, ray_at.length);
            let at_node = NodeScattering(r_i - bottom, table_scattering_at(r_i - bottom), 1.0 / extinction);
            for (var j = 0u; j < TEXELS_PER_INVOCATION; j++) {
                let mu_s_i = clamp_cosine(ratio_or(c.r * coordinates[j].mu_s + d_i * coordinates[j].nu, r_i, 1.0));
                let node = sunlit_sample(r_i, mu_s_i, coordinates[j].nu, at_node);
                let start = before[j];
                if (!start.hidden && !node.hidden) {
                    let w = optical_step_weights(step, view_before + start.sun_depth, view_depth + node.sun_depth);
                    sum_a[j] += w[0] * start.source_a + w[1] * node.source_a;
                    sum_b[j] += w[0] * start.source_b + w[1] * node.source_b;
                } else {
                    let w = optical_step_weights(step, view_before, view_depth);
                    sum_a[j] += w[0] * start.light * start.source_a + w[1] * node.light * node.source_a;
                    sum_b[j] += w[0] * start.light * start.source_b + w[1] * node.light * node.source_b;
                }
                before[j] = node;
            }
            view_before = view_depth;
            extinction_before = extinction;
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

// What the exponential rule keeps of one texel's sample for the step after it: the sun's path's
// optical depth, the sun's light (zero in the planet's shadow), whether the planet hides the
// sun, and the scattering per unit extinction of tables A and B (with the phase ratios).
struct SunlitSample {
    sun_depth: Spectrum4,
    light: Spectrum4,
    hidden: bool,
    source_a: Spectrum4,
    source_b: Spectrum4,
}

// What the texels of one ray share at a node: its altitude, the scattering coefficients of the
// constituents whose phase is their table's, and 1 / σ_ext (density_extinction_at).
struct NodeScattering {
    altitude_km: Length,
    scattering: TableScattering,
    per_extinction: Spectrum4,
}

// A texel's node at radius r where the sun's zenith cosine is μs, for a view–sun cosine ν.
fn sunlit_sample(r: Length, mu_s: Number, nu: Number, at_node: NodeScattering) -> SunlitSample {
    var node = SunlitSample(table_optical_depth_to_top(r, mu_s), Spectrum4(0.0), ray_intersects_ground(r, mu_s), at_node.scattering.a, at_node.scattering.b);
    node.light = select(exp(-node.sun_depth), Spectrum4(0.0), node.hidden);
    if (WITH_PHASE_RATIOS) {
        let ratios = phase_ratio_scattering_at(at_node.altitude_km, nu);
        node.source_a += ratios.a;
        node.source_b += ratios.b;
    }
    node.source_a *= at_node.per_extinction;
    node.source_b *= at_node.per_extinction;
    return node;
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
