// The table lookups of every pass that reads the tables, bake and frame alike. Every table is a
// texture: the 2D tables (μ, r) and (μs, r) as texture_2d, the 4D scattering tables packed in
// 3D as (ν·μs, μ, r), x fastest. Their bindings (group 2) are declared by one of two modules:
// common/published_table_bindings.wgsl (imported here: the tables a bake publishes, which the
// frame passes and a host read) or, composed in its place for the bake's passes
// (`gpu::shader::TableBindings::Bake`), common/bake_table_bindings.wgsl (the bake's own
// intermediate tables). Each names its transmittance `transmittance_table` and gives
// `irradiance_table_at` and `scattering_table_at` over its own textures.
// The filtering lives in one of two modules, chosen when a pass is composed
// (`gpu::shader::TableFiltering`): the sampler's own bilinear/trilinear filtering, or the same
// filtering written out over textureLoad for adapters that cannot filter rgba32float. The CPU
// sampler (LutData, src/lut/mod.rs) filters as the second does; the first differs from it only
// by the adapter's weight precision.
// #import common/lut_layout.wgsl
// #import common/table_filtering.wgsl
// #import common/published_table_bindings.wgsl

// The 4D scattering tables, as `sample_scattering` names them (the published bindings read
// single A as the final scattering table, single B as single Mie, the delta multiple as the
// final multiple scattering, the density as the orders' density summed).
const TABLE_SINGLE_A: u32 = 0u;
const TABLE_SINGLE_B: u32 = 1u;
const TABLE_DELTA_MULTIPLE: u32 = 2u;
const TABLE_DENSITY: u32 = 3u;

// Optical depth (dimensionless) from radius r along μ to the top of the atmosphere, bilinear in
// the transmittance table, which stores τ rather than exp(−τ).
fn table_optical_depth_to_top(r: Length, mu: Number) -> Spectrum4 {
    return filtered_2d(transmittance_table, transmittance_uv(r, mu));
}

// Transmittance from radius r along μ to the top of the atmosphere (Bruneton 2017,
// GetTransmittanceToTopAtmosphereBoundary): exp(−τ) of the table's optical depth.
fn transmittance_to_top(r: Length, mu: Number) -> Spectrum4 {
    return exp(-table_optical_depth_to_top(r, mu));
}

// Optical depth (dimensionless, per channel) between (r, μ) and the point at distance d along
// the ray, taken toward the ground when the ray hits it: the difference of two optical depths to
// the top (Bruneton 2017, GetTransmittance, whose ratio of transmittances it replaces), at least 0.
fn optical_depth_along(r: Length, mu: Number, d: Length, intersects_ground: bool) -> Spectrum4 {
    let r_d = clamp_radius(sqrt(max(d * d + 2.0 * r * mu * d + r * r, 0.0)));
    let mu_d = clamp_cosine(ratio_or(r * mu + d, r_d, 1.0));
    var depth = Spectrum4();
    if (intersects_ground) {
        depth = table_optical_depth_to_top(r_d, -mu_d) - table_optical_depth_to_top(r, -mu);
    } else {
        depth = table_optical_depth_to_top(r, mu) - table_optical_depth_to_top(r_d, mu_d);
    }
    return max(depth, Spectrum4(0.0));
}

// Transmittance between (r, μ) and the point at distance d along the ray (Bruneton 2017,
// GetTransmittance): exp(−τ) of optical_depth_along, at most 1. No division: exact where each
// exp(−τ) to the top alone would underflow.
fn transmittance_along(r: Length, mu: Number, d: Length, intersects_ground: bool) -> Spectrum4 {
    return exp(-optical_depth_along(r, mu, d, intersects_ground));
}

// Transmittance to a point sun at zenith cosine μs: zero where the planet hides it (the f64
// reference makes the same choice).
fn transmittance_to_sun(r: Length, mu_s: Number) -> Spectrum4 {
    return select(transmittance_to_top(r, mu_s), Spectrum4(0.0), ray_intersects_ground(r, mu_s));
}

// Delta irradiance at (r, μs), bilinear (the final ground irradiance in the frame passes).
// Zero where the table is absent (LutLayout.absent_tables: orders off).
fn delta_irradiance(r: Length, mu_s: Number) -> Spectrum4 {
    if (table_absent(ABSENT_IRRADIANCE)) {
        return Spectrum4(0.0);
    }
    return irradiance_table_at(irradiance_uv(r, mu_s));
}

// Trilinear filtering inside ν slice `nu_index` of a 3D-packed 4D table, at the slice's own
// coordinates (u_μs, u_μ, u_r). u_μs lies between the slice's first and last texel centres
// (texcoord_from_unit), so the filter never reaches into the next slice.
fn scattering_slice(table: u32, nu_index: u32, uvwz: vec4<f32>) -> vec4<f32> {
    let uvw = vec3<f32>((f32(nu_index) + uvwz.y) / f32(lut.scattering_size.x), uvwz.z, uvwz.w);
    return scattering_table_at(table, uvw);
}

// A 4D scattering table at (r, μ, μs, ν) (Bruneton 2017, GetScattering): linear in ν between
// two slices, trilinear inside each. Zero for a table bound to a placeholder (table B without
// a scatterer in it, or the multiple table without orders: LutLayout.absent_tables).
fn sample_scattering(table: u32, r: Length, mu: Number, mu_s: Number, nu: Number, intersects_ground: bool) -> vec4<f32> {
    if ((table == TABLE_SINGLE_B && table_absent(ABSENT_SINGLE_B)) || (table == TABLE_DELTA_MULTIPLE && table_absent(ABSENT_MULTIPLE))) {
        return vec4<f32>(0.0);
    }
    return sample_scattering_uvwz(table, scattering_uvwz(r, mu, mu_s, nu, intersects_ground));
}

// A 4D scattering table at table coordinates uvwz (scattering_uvwz): linear in ν between two
// slices, trilinear inside each.
fn sample_scattering_uvwz(table: u32, uvwz: vec4<f32>) -> vec4<f32> {
    let nu_size = lut.scattering_size.x;
    let nu_coordinate = uvwz.x * f32(nu_size - 1u);
    let nu_floor = floor(nu_coordinate);
    let nu_index = min(u32(nu_floor), nu_size - 1u);
    let nu_weight = nu_coordinate - nu_floor;
    let first = scattering_slice(table, nu_index, uvwz);
    let second = scattering_slice(table, min(nu_index + 1u, nu_size - 1u), uvwz);
    return mix(first, second, nu_weight);
}

// Where u_ν falls between the ν slices of a 4D table: the first slice, and the second's weight
// (0 when u_ν lies on a slice, to within WGSL's f32 rounding of the texel's own ν).
struct NuSlices {
    first: u32,
    weight: f32,
}

fn nu_slices(u_nu: f32) -> NuSlices {
    let nu_size = lut.scattering_size.x;
    let coordinate = u_nu * f32(nu_size - 1u);
    let nearest = round(coordinate);
    if (abs(coordinate - nearest) < 1e-4) {
        return NuSlices(min(u32(nearest), nu_size - 1u), 0.0);
    }
    let first = floor(coordinate);
    return NuSlices(min(u32(first), nu_size - 1u), coordinate - first);
}

// Radiance of scattering order `order` at (r, μ, μs, ν): the single-scattering tables with their
// render-time phase functions for order 1, the delta multiple-scattering table above.
fn scattered_radiance_of_order(r: Length, mu: Number, mu_s: Number, nu: Number, intersects_ground: bool, order: u32) -> Spectrum4 {
    if (order == 1u) {
        let table_a = sample_scattering(TABLE_SINGLE_A, r, mu, mu_s, nu, intersects_ground);
        let table_b = sample_scattering(TABLE_SINGLE_B, r, mu, mu_s, nu, intersects_ground);
        return table_a * phase_function(PHASE_RAYLEIGH, 0.0, nu) + table_b * phase_function(lut.phase_b_kind, lut.phase_b_g, nu);
    }
    return sample_scattering(TABLE_DELTA_MULTIPLE, r, mu, mu_s, nu, intersects_ground);
}

// The ratio of constituent `index`'s phase function to the render-time phase of the table it
// is stored in: 1 for a constituent whose phase is the table's own.
fn phase_ratio_to_table(index: u32, nu: Number) -> f32 {
    let constituent = atmosphere.constituents[index];
    var table_phase = f32();
    if (constituent.scattering_table == 0u) {
        table_phase = phase_function(PHASE_RAYLEIGH, 0.0, nu);
    } else {
        table_phase = phase_function(lut.phase_b_kind, lut.phase_b_g, nu);
    }
    return phase_function(constituent.phase_kind, constituent.phase_g, nu) / max(table_phase, 1e-30);
}
