// Pass: radiance of scattering order n = lut.scattering_order ≥ 2 for every texel of the 4D table
// (Bruneton 2017, ComputeMultipleScattering): ∫ T(x, x_i) J_n(x_i) ds of the scattering density
// along the ray, by Simpson's rule, or its exponential form where steps are optically thick
// (EXPONENTIAL_QUADRATURE; common/atmosphere.wgsl), over lut.scattering_samples steps (rounded up to even). Writes
// the delta table (the radiance of this order, for the next density) and adds it to the sum of
// the orders. Bruneton 2017 adds it, divided by the Rayleigh phase function, to the
// single-scattering table instead; that breaks where the ν of neighbouring texels is clamped
// differently (near μs = 1 every ν collapses to μ), and measured 12 % low on second-order sky
// radiance at sun zenith 30°. A table of its own costs nothing more here: it replaces the copy
// of first-order scattering that accumulation needed. In the last order of a bake with
// lut.geometric_tail = 1 it also adds the orders beyond it, geometric_tail of this order and the
// last (the bake binds the delta table of order n − 1 as the one this pass reads, binding 4;
// order 2 has none, so the tail starts at 3 orders).
//
// Every texel of one (μ, r) shares its view ray: the transmittance to each sample, and where
// each sample lies in the table's μ and r. An invocation adds up TEXELS_PER_INVOCATION texels
// (ν·μs) of one ray and evaluates what they share once a sample, which leaves per texel and
// sample the density lookup at the sample's μs. Nothing goes through workgroup memory, as in
// single scattering (lavapipe reads it one lane at a time: 1.41 against 1.10 s at the default
// sizes, docs/bench/speed/scattering-passes.md). workgroup_id: x = texel block, y = μ,
// z = r slice.
// #import common/lut_tables.wgsl
// #import common/scattering_variant.wgsl

@group(3) @binding(0) var delta_multiple_out: texture_storage_3d<rgba32float, write>;
@group(3) @binding(1) var<storage, read_write> multiple_accumulated: array<vec4<f32>>;

// INVOCATIONS and TEXELS_PER_INVOCATION come from common/scattering_variant.wgsl, which the
// bake generates; an invocation's texels are INVOCATIONS apart.

// The ν slices of one texel's lookups: ν is the texel's all along the ray, so on a slice of the
// table unless it was clamped, and then one trilinear lookup a sample does.
struct TexelSlices {
    u_nu: f32,
    first: u32,
    second: u32,
    weight: f32,
}

@compute @workgroup_size(INVOCATIONS, 1, 1)
fn main(@builtin(workgroup_id) group: vec3<u32>, @builtin(local_invocation_index) lane: u32) {
    let size = lut.scattering_size;
    let last = vec3<u32>(size.x * size.y - 1u, size.z - 1u, size.w - 1u);
    // Invocations past the table's end add up a clamped texel and store nothing.
    var texels: array<vec3<u32>, TEXELS_PER_INVOCATION>;
    var coordinates: array<ScatteringCoordinates, TEXELS_PER_INVOCATION>;
    var slices: array<TexelSlices, TEXELS_PER_INVOCATION>;
    for (var j = 0u; j < TEXELS_PER_INVOCATION; j++) {
        texels[j] = vec3<u32>((group.x * TEXELS_PER_INVOCATION + j) * INVOCATIONS + lane, group.y, group.z + lut.r_slice_offset);
        coordinates[j] = scattering_texel_coordinates(min(texels[j], last));
        let u_nu = scattering_u_nu(coordinates[j].nu);
        let nu = nu_slices(u_nu);
        slices[j] = TexelSlices(u_nu, nu.first, min(nu.first + 1u, size.x - 1u), nu.weight);
    }
    // The invocation's ray (r, μ), the same for each of its texels.
    let c = coordinates[0];
    let steps = simpson_steps(lut.scattering_samples);
    let dx = distance_to_nearest_boundary(c.r, c.mu, c.intersects_ground) / f32(steps);
    var radiance: array<Spectrum4, TEXELS_PER_INVOCATION>;
    var quadrature = RayQuadrature(Spectrum4(0.0), Spectrum4(0.0), Spectrum4(0.0));
    for (var i = 0u; i <= steps; i++) {
        // What the texels share at sample i: its distance d_i, radius r_i and view cosine μ_i,
        // T(x, x_i) times the rule's weight, and the sample's table coordinates (u_μ, u_r).
        let d_i = f32(i) * dx;
        let r_i = clamp_radius(sqrt(max(d_i * d_i + 2.0 * c.r * c.mu * d_i + c.r * c.r, 0.0)));
        let mu_i = clamp_cosine(ratio_or(c.r * c.mu + d_i, r_i, 1.0));
        var view_weight: Spectrum4;
        if (EXPONENTIAL_QUADRATURE) {
            view_weight = ray_sample_weight(&quadrature, c.r, c.mu, c.intersects_ground, i, steps, dx);
        } else {
            view_weight = transmittance_along(c.r, c.mu, d_i, c.intersects_ground) * (simpson_weight(i, steps) * dx);
        }
        let u_mu_r = scattering_u_mu_r(r_i, mu_i, c.intersects_ground);
        for (var j = 0u; j < TEXELS_PER_INVOCATION; j++) {
            let mu_s_i = clamp_cosine(ratio_or(c.r * coordinates[j].mu_s + d_i * coordinates[j].nu, r_i, 1.0));
            let uvwz = vec4<f32>(slices[j].u_nu, scattering_u_mu_s(mu_s_i), u_mu_r);
            var density = scattering_slice(TABLE_DENSITY, slices[j].first, uvwz);
            if (slices[j].weight > 0.0) {
                density = mix(density, scattering_slice(TABLE_DENSITY, slices[j].second, uvwz), slices[j].weight);
            }
            radiance[j] += density * view_weight;
        }
    }
    for (var j = 0u; j < TEXELS_PER_INVOCATION; j++) {
        let texel = texels[j];
        if (outside_scattering_table(texel)) {
            continue;
        }
        var tail = Spectrum4(0.0);
        if (lut.geometric_tail == 1u && lut.scattering_order >= 3u) {
            tail = geometric_tail(radiance[j], textureLoad(delta_multiple_table, texel, 0));
        }
        textureStore(delta_multiple_out, texel, radiance[j]);
        let index = scattering_index(texel);
        multiple_accumulated[index] += radiance[j] + tail;
    }
}
