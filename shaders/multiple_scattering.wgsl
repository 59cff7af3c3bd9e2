// Pass: radiance of scattering order n = lut.scattering_order ≥ 2 for every texel of the 4D table
// (Bruneton 2017, ComputeMultipleScattering): ∫ T(x, x_i) J_n(x_i) ds of the scattering density
// along the ray, by Simpson's rule, or in optical depth where steps are thick or cross a thin
// layer (EXPONENTIAL_QUADRATURE; common/thick_quadrature.wgsl), over lut.scattering_samples steps
// (rounded up to even). Writes
// the delta table (the radiance of this order, for the next density) and adds it to the sum of
// the orders. Bruneton 2017 adds it, divided by the Rayleigh phase function, to the
// single-scattering table instead; that breaks where the ν of neighbouring texels is clamped
// differently (near μs = 1 every ν collapses to μ), and measured 12 % low on second-order sky
// radiance at sun zenith 30°. A table of its own costs nothing more here: it replaces the copy
// of first-order scattering that accumulation needed (the orders beyond the last are added by
// geometric_tail.wgsl).
//
// It also measures the order for the bake's convergence test (`bake::OrderMeasure`): each
// workgroup writes to order_sums, at 2 · its index, the sum over its texels of this order's
// radiance, and in order 2 at 2 · its index + 1 that of single scattering, with its phase
// functions at the texel's ν (what scattered_radiance_of_order gives for order 1), from which
// the bake adds up the sky's. The bake reads them back and adds them up in f64.
//
// Every texel of one (μ, r) shares its view ray: the transmittance to each sample, and where
// each sample lies in the table's μ and r. An invocation adds up TEXELS_PER_INVOCATION texels
// (ν·μs) of one ray and evaluates what they share once a sample, which leaves per texel and
// sample the density lookup at the sample's μs. Nothing goes through workgroup memory, as in
// single scattering (lavapipe reads it one lane at a time: 1.41 against 1.10 s at the default
// sizes, docs/bench/speed/scattering-passes.md). workgroup_id: x = texel block, y = μ,
// z = r slice.
// #import common/thick_quadrature.wgsl

@group(3) @binding(0) var delta_multiple_out: texture_storage_3d<rgba32float, write>;
@group(3) @binding(1) var<storage, read_write> multiple_accumulated: array<vec4<f32>>;
@group(3) @binding(2) var<storage, read_write> order_sums: array<vec4<f32>>;

// A workgroup's sums of this order's radiance and of single scattering's, lane by lane, before
// lane 0 adds them up.
var<workgroup> lane_order: array<vec4<f32>, INVOCATIONS>;
var<workgroup> lane_single: array<vec4<f32>, INVOCATIONS>;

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
fn main(@builtin(workgroup_id) group: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>, @builtin(local_invocation_index) lane: u32) {
    let size = lut.scattering_size;
    let last = vec3<u32>(size.x * size.y - 1u, size.z - 1u, size.w - 1u);
    // Invocations past the table's end add up a clamped texel and store nothing.
    var texels = array<vec3<u32>, TEXELS_PER_INVOCATION>();
    var coordinates = array<ScatteringCoordinates, TEXELS_PER_INVOCATION>();
    var slices = array<TexelSlices, TEXELS_PER_INVOCATION>();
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
    var radiance = array<Spectrum4, TEXELS_PER_INVOCATION>();
    if (EXPONENTIAL_QUADRATURE) {
        // The rule in optical depth (common/thick_quadrature.wgsl), node by node: each step
        // from the node before (its optical depth from x and its stored density J / σ_ext per
        // texel) to this one, steps where the extinction changes fast cut into sub-steps.
        var depth_before = Spectrum4(0.0);
        var extinction_before = density_extinction_at(c.r - atmosphere.bottom_radius_km);
        var density_before = array<Spectrum4, TEXELS_PER_INVOCATION>();
        let u_mu_r_start = scattering_u_mu_r(c.r, c.mu, c.intersects_ground);
        for (var j = 0u; j < TEXELS_PER_INVOCATION; j++) {
            density_before[j] = texel_density(slices[j], coordinates[j].mu_s, u_mu_r_start);
        }
        var cursor = RayCursor(0u, 0u, 0u);
        while (ray_cursor_advance(&cursor, c.r, c.mu, steps, dx)) {
            let node = ray_node(c.r, c.mu, cursor, dx);
            let d_i = node.distance;
            let r_i = node.radius;
            let mu_i = clamp_cosine(ratio_or(c.r * c.mu + d_i, r_i, 1.0));
            let depth = optical_depth_along(c.r, c.mu, d_i, c.intersects_ground);
            // The step's optical depth: the table's where no layer is thin against the steps
            // (no extinction to evaluate at each node), else the atmosphere's log-mean.
            var step = max(depth - depth_before, Spectrum4(0.0));
            var extinction = extinction_before;
            if (SUB_STEPS) {
                extinction = density_extinction_at(r_i - atmosphere.bottom_radius_km);
                step = step_optical_depth(extinction_before, extinction, node.length);
            }
            let w = optical_step_weights(step, depth_before, depth);
            let u_mu_r = scattering_u_mu_r(r_i, mu_i, c.intersects_ground);
            for (var j = 0u; j < TEXELS_PER_INVOCATION; j++) {
                let mu_s_i = clamp_cosine(ratio_or(c.r * coordinates[j].mu_s + d_i * coordinates[j].nu, r_i, 1.0));
                let density = texel_density(slices[j], mu_s_i, u_mu_r);
                radiance[j] += w[0] * density_before[j] + w[1] * density;
                density_before[j] = density;
            }
            depth_before = depth;
            extinction_before = extinction;
        }
    }
    for (var i = 0u; i <= steps && !EXPONENTIAL_QUADRATURE; i++) {
        // What the texels share at sample i: its distance d_i, radius r_i and view cosine μ_i,
        // T(x, x_i) times the rule's weight, and the sample's table coordinates (u_μ, u_r).
        let d_i = f32(i) * dx;
        let r_i = radius_along(c.r, c.mu, d_i);
        let mu_i = clamp_cosine(ratio_or(c.r * c.mu + d_i, r_i, 1.0));
        let view_weight = transmittance_along(c.r, c.mu, d_i, c.intersects_ground) * (simpson_weight(i, steps) * dx);
        let u_mu_r = scattering_u_mu_r(r_i, mu_i, c.intersects_ground);
        for (var j = 0u; j < TEXELS_PER_INVOCATION; j++) {
            let mu_s_i = clamp_cosine(ratio_or(c.r * coordinates[j].mu_s + d_i * coordinates[j].nu, r_i, 1.0));
            radiance[j] += texel_density(slices[j], mu_s_i, u_mu_r) * view_weight;
        }
    }
    let first_order = lut.scattering_order == 2u;
    var order_sum = Spectrum4(0.0);
    var single_sum = Spectrum4(0.0);
    for (var j = 0u; j < TEXELS_PER_INVOCATION; j++) {
        let texel = texels[j];
        if (outside_scattering_table(texel)) {
            continue;
        }
        textureStore(delta_multiple_out, texel, radiance[j]);
        let index = scattering_index(texel);
        multiple_accumulated[index] += radiance[j];
        order_sum += radiance[j];
        if (first_order) {
            single_sum += single_scattering_radiance(texel, coordinates[j].nu);
        }
    }
    lane_order[lane] = order_sum;
    lane_single[lane] = single_sum;
    workgroupBarrier();
    if (lane == 0u) {
        for (var k = 1u; k < INVOCATIONS; k++) {
            order_sum += lane_order[k];
            single_sum += lane_single[k];
        }
        // The dispatch's x is the row's workgroups (`RowSplit`, which the buffer is sized by).
        let workgroup = ((group.z + lut.r_slice_offset) * size.z + group.y) * groups.x + group.x;
        order_sums[2u * workgroup] = order_sum;
        order_sums[2u * workgroup + 1u] = single_sum;
    }
}

// The density table at a sample of a texel's ray: its ν slices, the sample's μs and (u_μ, u_r).
fn texel_density(slices: TexelSlices, mu_s: Number, u_mu_r: vec2<f32>) -> Spectrum4 {
    let uvwz = vec4<f32>(slices.u_nu, scattering_u_mu_s(mu_s), u_mu_r);
    var density = scattering_slice(TABLE_DENSITY, slices.first, uvwz);
    if (slices.weight > 0.0) {
        density = mix(density, scattering_slice(TABLE_DENSITY, slices.second, uvwz), slices.weight);
    }
    return density;
}

// Single-scattering radiance of a texel of the 4D table whose view–sun cosine is ν, per unit
// solar irradiance per sr: tables A and B times their render-time phase functions (Bruneton
// 2017, GetSkyRadiance without the multiple term), as scattered_radiance_of_order reads order 1
// between texels.
fn single_scattering_radiance(texel: vec3<u32>, nu: Number) -> Spectrum4 {
    var single = textureLoad(single_a_table, texel, 0) * phase_function(PHASE_RAYLEIGH, 0.0, nu);
    if (!table_absent(ABSENT_SINGLE_B)) {
        single += textureLoad(single_b_table, texel, 0) * phase_function(lut.phase_b_kind, lut.phase_b_g, nu);
    }
    return single;
}
