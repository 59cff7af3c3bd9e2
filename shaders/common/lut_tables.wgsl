// Group 2 of every pass that reads the tables, with their lookups. A bake pass that writes one
// of them gets a placeholder in its slot.
//   binding 0: transmittance to the top (μ, r)
//   binding 1: delta irradiance (μs, r): direct for order 2, then indirect of the last order
//              (the frame passes bind the final ground irradiance here)
//   binding 2: single scattering, table A (Rayleigh phase applied at lookup)
//   binding 3: single scattering, table B (phase B applied at lookup)
//   binding 4: delta multiple scattering (radiance of the last order, phase included)
//   binding 5: scattering density of the current order
// The bindings and their texel reads live in two storage modules, imported below: one for the
// transmittance table, one for the other five. Each comes as f32 (`vec4<f32>` texels, what the
// bake writes and reads) and as f16 (four halves packed in a `vec2<u32>`, read with
// unpack2x16float), and the frame passes are composed with the f16 module in place of the f32
// one where a table is stored so (`gpu::shader::TableStorage`). The lookups below see only
// texels as vec4<f32>. Lookups filter by hand (bilinear/trilinear, clamp to edge), exactly as
// LutData::sky_radiance (src/lut/mod.rs) does on the CPU.
// #import common/lut_layout.wgsl
// #import common/transmittance_storage.wgsl
// #import common/scattering_storage.wgsl

// Optical depth (dimensionless) from radius r along μ to the top of the atmosphere, bilinear in
// the transmittance table, which stores τ rather than exp(−τ).
fn table_optical_depth_to_top(r: Length, mu: Number) -> Spectrum4 {
    let uv = transmittance_uv(r, mu);
    let width = lut.transmittance_size.x;
    let x = linear_taps(uv.x, width);
    let y = linear_taps(uv.y, lut.transmittance_size.y);
    let bottom_row = mix(transmittance_texel(index_2d(vec2<u32>(x.first, y.first), width)), transmittance_texel(index_2d(vec2<u32>(x.second, y.first), width)), x.weight);
    let top_row = mix(transmittance_texel(index_2d(vec2<u32>(x.first, y.second), width)), transmittance_texel(index_2d(vec2<u32>(x.second, y.second), width)), x.weight);
    return mix(bottom_row, top_row, y.weight);
}

// Transmittance from radius r along μ to the top of the atmosphere (Bruneton 2017,
// GetTransmittanceToTopAtmosphereBoundary): exp(−τ) of the table's optical depth.
fn transmittance_to_top(r: Length, mu: Number) -> Spectrum4 {
    return exp(-table_optical_depth_to_top(r, mu));
}

// Transmittance between (r, μ) and the point at distance d along the ray (Bruneton 2017,
// GetTransmittance), taken toward the ground when the ray hits it: Bruneton's ratio of two
// transmittances to the top, computed as exp(−(τ₁ − τ₂)) of the difference of their optical
// depths, at most 1. No division: exact where each exp(−τ) alone would underflow.
fn transmittance_along(r: Length, mu: Number, d: Length, intersects_ground: bool) -> Spectrum4 {
    let r_d = clamp_radius(sqrt(max(d * d + 2.0 * r * mu * d + r * r, 0.0)));
    let mu_d = clamp_cosine(ratio_or(r * mu + d, r_d, 1.0));
    var depth: Spectrum4;
    if (intersects_ground) {
        depth = table_optical_depth_to_top(r_d, -mu_d) - table_optical_depth_to_top(r, -mu);
    } else {
        depth = table_optical_depth_to_top(r, mu) - table_optical_depth_to_top(r_d, mu_d);
    }
    return exp(-max(depth, Spectrum4(0.0)));
}

// Transmittance to a point sun at zenith cosine μs: zero where the planet hides it (the f64
// reference makes the same choice).
fn transmittance_to_sun(r: Length, mu_s: Number) -> Spectrum4 {
    return select(transmittance_to_top(r, mu_s), Spectrum4(0.0), ray_intersects_ground(r, mu_s));
}

// Delta irradiance at (r, μs), bilinear.
// Zero where the table is absent (LutLayout.absent_tables: orders off).
fn delta_irradiance(r: Length, mu_s: Number) -> Spectrum4 {
    if (table_absent(ABSENT_IRRADIANCE)) {
        return Spectrum4(0.0);
    }
    let uv = irradiance_uv(r, mu_s);
    let width = lut.irradiance_size.x;
    let x = linear_taps(uv.x, width);
    let y = linear_taps(uv.y, lut.irradiance_size.y);
    let bottom_row = mix(delta_irradiance_texel(index_2d(vec2<u32>(x.first, y.first), width)), delta_irradiance_texel(index_2d(vec2<u32>(x.second, y.first), width)), x.weight);
    let top_row = mix(delta_irradiance_texel(index_2d(vec2<u32>(x.first, y.second), width)), delta_irradiance_texel(index_2d(vec2<u32>(x.second, y.second), width)), x.weight);
    return mix(bottom_row, top_row, y.weight);
}

// Trilinear filtering inside the ν slice `nu_index` of a 3D-packed 4D table.
fn scattering_slice(table: u32, nu_index: u32, mu_s: LinearTaps, mu: LinearTaps, r: LinearTaps) -> vec4<f32> {
    let mu_s_size = lut.scattering_size.y;
    let width = lut.scattering_size.x * mu_s_size;
    let height = lut.scattering_size.z;
    let x0 = nu_index * mu_s_size + mu_s.first;
    let x1 = nu_index * mu_s_size + mu_s.second;
    let c000 = scattering_texel(table, index_3d(vec3<u32>(x0, mu.first, r.first), width, height));
    let c100 = scattering_texel(table, index_3d(vec3<u32>(x1, mu.first, r.first), width, height));
    let c010 = scattering_texel(table, index_3d(vec3<u32>(x0, mu.second, r.first), width, height));
    let c110 = scattering_texel(table, index_3d(vec3<u32>(x1, mu.second, r.first), width, height));
    let c001 = scattering_texel(table, index_3d(vec3<u32>(x0, mu.first, r.second), width, height));
    let c101 = scattering_texel(table, index_3d(vec3<u32>(x1, mu.first, r.second), width, height));
    let c011 = scattering_texel(table, index_3d(vec3<u32>(x0, mu.second, r.second), width, height));
    let c111 = scattering_texel(table, index_3d(vec3<u32>(x1, mu.second, r.second), width, height));
    let near = mix(mix(c000, c100, mu_s.weight), mix(c010, c110, mu_s.weight), mu.weight);
    let far = mix(mix(c001, c101, mu_s.weight), mix(c011, c111, mu_s.weight), mu.weight);
    return mix(near, far, r.weight);
}

// A 4D scattering table at (r, μ, μs, ν) (Bruneton 2017, GetScattering): linear in ν between
// two slices, trilinear inside each. Zero for a table bound to a placeholder (table B without
// a scatterer in it, or the multiple table without orders: LutLayout.absent_tables).
fn sample_scattering(table: u32, r: Length, mu: Number, mu_s: Number, nu: Number, intersects_ground: bool) -> vec4<f32> {
    if ((table == TABLE_SINGLE_B && table_absent(ABSENT_SINGLE_B)) || (table == TABLE_DELTA_MULTIPLE && table_absent(ABSENT_MULTIPLE))) {
        return vec4<f32>(0.0);
    }
    let uvwz = scattering_uvwz(r, mu, mu_s, nu, intersects_ground);
    let nu_size = lut.scattering_size.x;
    let nu_coordinate = uvwz.x * f32(nu_size - 1u);
    let nu_floor = floor(nu_coordinate);
    let nu_index = min(u32(nu_floor), nu_size - 1u);
    let nu_weight = nu_coordinate - nu_floor;
    let mu_s_taps = linear_taps(uvwz.y, lut.scattering_size.y);
    let mu_taps = linear_taps(uvwz.z, lut.scattering_size.z);
    let r_taps = linear_taps(uvwz.w, lut.scattering_size.w);
    let first = scattering_slice(table, nu_index, mu_s_taps, mu_taps, r_taps);
    let second = scattering_slice(table, min(nu_index + 1u, nu_size - 1u), mu_s_taps, mu_taps, r_taps);
    return mix(first, second, nu_weight);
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
    var table_phase: f32;
    if (constituent.scattering_table == 0u) {
        table_phase = phase_function(PHASE_RAYLEIGH, 0.0, nu);
    } else {
        table_phase = phase_function(lut.phase_b_kind, lut.phase_b_g, nu);
    }
    return phase_function(constituent.phase_kind, constituent.phase_g, nu) / max(table_phase, 1e-30);
}
