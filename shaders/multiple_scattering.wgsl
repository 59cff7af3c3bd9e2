// Pass: radiance of scattering order n = lut.scattering_order ≥ 2 for every texel of the 4D table
// (Bruneton 2017, ComputeMultipleScattering): ∫ T(x, x_i) J_n(x_i) ds of the scattering density
// along the ray, by Simpson's rule over lut.scattering_samples steps (rounded up to even). Writes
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
// each sample lies in the table's μ and r. A workgroup is WORKGROUP_TEXELS texels (ν·μs) of one
// ray; its invocations first lay out SAMPLES_PER_ROUND samples in workgroup memory, one each,
// then every invocation adds up its texel over them, which leaves per texel and sample the
// density lookup at the sample's μs. workgroup_id: x = texel block, y = μ, z = r slice.
// #import common/lut_tables.wgsl

@group(3) @binding(0) var delta_multiple_out: texture_storage_3d<rgba32float, write>;
@group(3) @binding(1) var<storage, read_write> multiple_accumulated: array<vec4<f32>>;

const WORKGROUP_TEXELS: u32 = 64u;
const SAMPLES_PER_ROUND: u32 = 64u;

// One sample of the view ray: T(x, x_i) times its quadrature weight (Simpson's weight · step),
// its table coordinates (u_μ, u_r), and its radius r_i and distance d_i.
var<workgroup> view_weight: array<Spectrum4, SAMPLES_PER_ROUND>;
var<workgroup> sample_u_mu_r: array<vec2<f32>, SAMPLES_PER_ROUND>;
var<workgroup> radius_distance: array<vec2<f32>, SAMPLES_PER_ROUND>;

@compute @workgroup_size(64, 1, 1)
fn main(@builtin(workgroup_id) group: vec3<u32>, @builtin(local_invocation_index) lane: u32) {
    let size = lut.scattering_size;
    let texel = vec3<u32>(group.x * WORKGROUP_TEXELS + lane, group.y, group.z + lut.r_slice_offset);
    // Invocations past the table's end still lay out samples and meet the barriers.
    let inside = !outside_scattering_table(texel);
    let c = scattering_texel_coordinates(min(texel, vec3<u32>(size.x * size.y - 1u, size.z - 1u, size.w - 1u)));
    let steps = simpson_steps(lut.scattering_samples);
    let dx = distance_to_nearest_boundary(c.r, c.mu, c.intersects_ground) / f32(steps);
    // ν is the texel's all along the ray: on a slice of the table unless it was clamped, and
    // then one trilinear lookup a sample does.
    let u_nu = scattering_u_nu(c.nu);
    let slices = nu_slices(u_nu);
    let second_slice = min(slices.first + 1u, size.x - 1u);
    var radiance = Spectrum4(0.0);
    for (var round_start = 0u; round_start <= steps; round_start += SAMPLES_PER_ROUND) {
        let i = round_start + lane;
        if (i <= steps) {
            let d_i = f32(i) * dx;
            let r_i = clamp_radius(sqrt(max(d_i * d_i + 2.0 * c.r * c.mu * d_i + c.r * c.r, 0.0)));
            let mu_i = clamp_cosine(ratio_or(c.r * c.mu + d_i, r_i, 1.0));
            view_weight[lane] = transmittance_along(c.r, c.mu, d_i, c.intersects_ground) * (simpson_weight(i, steps) * dx);
            sample_u_mu_r[lane] = scattering_u_mu_r(r_i, mu_i, c.intersects_ground);
            radius_distance[lane] = vec2<f32>(r_i, d_i);
        }
        workgroupBarrier();
        let count = min(SAMPLES_PER_ROUND, steps + 1u - round_start);
        for (var k = 0u; k < count; k++) {
            let r_i = radius_distance[k].x;
            let mu_s_i = clamp_cosine(ratio_or(c.r * c.mu_s + radius_distance[k].y * c.nu, r_i, 1.0));
            let uvwz = vec4<f32>(u_nu, scattering_u_mu_s(mu_s_i), sample_u_mu_r[k]);
            var density = scattering_slice(TABLE_DENSITY, slices.first, uvwz);
            if (slices.weight > 0.0) {
                density = mix(density, scattering_slice(TABLE_DENSITY, second_slice, uvwz), slices.weight);
            }
            radiance += density * view_weight[k];
        }
        workgroupBarrier();
    }
    if (!inside) {
        return;
    }
    var tail = Spectrum4(0.0);
    if (lut.geometric_tail == 1u && lut.scattering_order >= 3u) {
        tail = geometric_tail(radiance, textureLoad(delta_multiple_table, texel, 0));
    }
    textureStore(delta_multiple_out, texel, radiance);
    let index = scattering_index(texel);
    multiple_accumulated[index] += radiance + tail;
}
