// Pass: the orders beyond the last one a bake computed, N = lut.scattering_order, estimated as a
// geometric series and added to the sums of the orders (the successive-orders-of-scattering
// acceleration of radiative-transfer codes, e.g. 6S: Vermote et al. 1997). Orders decay by a
// ratio q that settles after a few orders, so Σ_{k>N} Δ_k ≈ Δ_N q / (1 − q) with
// q = Δ_N / Δ_{N−1}, per channel and per texel, for the radiance of the 4D table and the
// ground irradiance alike. The bake runs it only where the ratio it measured over the whole
// table is safely below 1 (`bake::OrderConvergence::tail_trusted`), from 3 orders.
//
// Group 2 binds order N's delta tables; group 3 order N − 1's and the two sums. One invocation
// per texel of the 3D-packed 4D table (x = ν·μs, y = μ, z = r) and of the irradiance table
// (x = μs, y = r, at z = 0): the dispatch covers the larger of each.
// #import common/thick_quadrature.wgsl

@group(3) @binding(0) var delta_multiple_previous: texture_3d<f32>;
@group(3) @binding(1) var delta_irradiance_previous: texture_2d<f32>;
@group(3) @binding(2) var<storage, read_write> multiple_accumulated: array<vec4<f32>>;
@group(3) @binding(3) var<storage, read_write> irradiance_accumulated: array<vec4<f32>>;
// The orders' densities added up, where the bake stores them (ABSENT_MULTIPLE_DENSITY): the
// density's tail is J_N q / (1 − q) with the ratio q of the same texel's radiance, J_{N+1}
// making the radiance Δ_{N+1} as J_N made Δ_N.
@group(3) @binding(4) var<storage, read_write> density_accumulated: array<vec4<f32>>;

// The tail Δ_N q / (1 − q) of one texel's orders (Δ_N = last_order, Δ_{N−1} = previous_order),
// in the units of the orders. q is clamped to [0, lut.geometric_tail_max_ratio] (0.75, or the
// table's measured ratio where larger), so a texel where both orders are near zero, or where
// interpolation makes Δ_N exceed Δ_{N−1}, adds at most Δ_N q_max / (1 − q_max); 0 for channels
// with no previous order.
fn geometric_tail(last_order: Spectrum4, previous_order: Spectrum4) -> Spectrum4 {
    let max_ratio = Spectrum4(lut.geometric_tail_max_ratio);
    let ratio = clamp(last_order / max(previous_order, Spectrum4(1e-30)), Spectrum4(0.0), max_ratio);
    let tail = last_order * ratio / (Spectrum4(1.0) - ratio);
    return select(Spectrum4(0.0), tail, previous_order > Spectrum4(0.0));
}

@compute @workgroup_size(64, 1, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = lut.scattering_size;
    if (id.x < size.x * size.y && id.y < size.z && id.z < size.w) {
        let last_order = textureLoad(delta_multiple_table, id, 0);
        let previous_order = textureLoad(delta_multiple_previous, id, 0);
        let index = scattering_index(id);
        let tail = geometric_tail(last_order, previous_order);
        multiple_accumulated[index] += tail;
        if (!table_absent(ABSENT_MULTIPLE_DENSITY)) {
            // tail = Δ_N q / (1 − q), so the density's is J_N · tail / Δ_N.
            let altitude = scattering_texel_coordinates(id).r - atmosphere.bottom_radius_km;
            let density = density_of_stored(textureLoad(density_table, id, 0), altitude);
            density_accumulated[index] += select(Spectrum4(0.0), density * tail / max(last_order, Spectrum4(1e-30)), last_order > Spectrum4(0.0));
        }
    }
    let irradiance_size = lut.irradiance_size;
    if (id.z == 0u && id.x < irradiance_size.x && id.y < irradiance_size.y) {
        let last_order = textureLoad(delta_irradiance_table, id.xy, 0);
        let previous_order = textureLoad(delta_irradiance_previous, id.xy, 0);
        let index = index_2d(id.xy, irradiance_size.x);
        irradiance_accumulated[index] += geometric_tail(last_order, previous_order);
    }
}
