// The tables' layout and the mappings between (r, μ, μs, ν) and table coordinates, after
// Bruneton 2017 (functions.glsl, "Precomputations"), mirrored in src/lut/mapping.rs for the CPU
// sampler. Lengths in kilometres. Every square root and division is guarded: WGSL lets drivers
// assume NaN and Inf do not exist, so no code may rely on them.
//
// Group 1 of every bake pass:
//   binding 0: LutLayout (uniform)
// #import common/atmosphere_bindings.wgsl

struct LutLayout {
    // Transmittance table (μ, r) size.
    transmittance_size: vec2<u32>,
    // Ground irradiance table (μs, r) size.
    irradiance_size: vec2<u32>,
    // Scattering table sizes: ν, μs, μ, r. Stored as 3D (ν·μs, μ, r), x fastest.
    scattering_size: vec4<u32>,
    // Cosine of the largest sun zenith angle the scattering table covers.
    mu_s_min: Number,
    // The scattering order a pass computes (2…N for the multiple-scattering passes).
    scattering_order: u32,
    transmittance_samples: u32,
    scattering_samples: u32,
    // Directions per π of zenith angle in the scattering-density and irradiance integrals.
    density_directions: u32,
    // 1: single Mie (table B) red is kept in the alpha channel of the scattering table.
    mie_in_alpha: u32,
    // Render-time phase function of table B (table A's is always Rayleigh).
    phase_b_kind: u32,
    phase_b_g: Number,
    // Hillaire's multiple-scattering transfer table (μs, r) size.
    transfer_size: vec2<u32>,
    // First r slice of a dispatch that covers part of the scattering table: the scattering
    // passes add it to their invocation's z (a bake step split into slices).
    r_slice_offset: u32,
    // The ratio geometric_tail.wgsl clamps each texel's to (`bake::GEOMETRIC_TAIL_TEXEL_RATIO`,
    // or the table's measured ratio where larger: `OrderConvergence::texel_ratio_clamp`).
    geometric_tail_max_ratio: Number,
    // The optional tables bound to a one-texel placeholder (ABSENT_* bits): their lookups
    // return zero.
    absent_tables: u32,
    // Strength s of the logarithmic warp of the scattering table's μ rows (mu_row_unit below);
    // 0: Bruneton's rows, linear in distance.
    mu_warp: Number,
    _padding1: u32,
    _padding2: u32,
}

// Bits of LutLayout.absent_tables (mirrors src/gpu/uniforms.rs `ABSENT_*`).
const ABSENT_SINGLE_B: u32 = 1u;
const ABSENT_MULTIPLE: u32 = 2u;
const ABSENT_IRRADIANCE: u32 = 4u;
const ABSENT_MULTIPLE_DENSITY: u32 = 8u;

fn table_absent(bit: u32) -> bool {
    return (lut.absent_tables & bit) != 0u;
}

@group(1) @binding(0) var<uniform> lut: LutLayout;

fn safe_sqrt(a: f32) -> f32 {
    return sqrt(max(a, 0.0));
}

fn clamp_cosine(mu: Number) -> Number {
    return clamp(mu, -1.0, 1.0);
}

fn clamp_radius(r: Length) -> Length {
    return clamp(r, atmosphere.bottom_radius_km, atmosphere.top_radius_km);
}

// r² − radius², written (r − radius)(r + radius): near the ground r² alone is ~4·10⁷ km², whose
// f32 spacing (4 km²) is 3 % of r² − b² 10 m up; the difference r − radius is exact in f32
// (Sterbenz) when the two are within a factor 2.
fn squared_radius_above(r: Length, radius: Length) -> f32 {
    return (r - radius) * (r + radius);
}

// Distance from radius r along a ray of zenith cosine μ to the top of the atmosphere: the
// larger root of d² + 2rμd + r² − r_top² = 0.
fn distance_to_top(r: Length, mu: Number) -> Length {
    let discriminant = (r * mu) * (r * mu) - squared_radius_above(r, atmosphere.top_radius_km);
    return max(-r * mu + safe_sqrt(discriminant), 0.0);
}

// Distance from radius r along a ray of zenith cosine μ to the ground (when it hits it): the
// smaller root of d² + 2rμd + r² − r_bottom² = 0, as (r² − r_bottom²) over the larger root
// (−rμ + √Δ) so that it keeps its digits when both roots are far apart (a ray from just above
// the ground, where the subtraction −rμ − √Δ would cancel).
fn distance_to_bottom(r: Length, mu: Number) -> Length {
    let discriminant = (r * mu) * (r * mu) - squared_radius_above(r, atmosphere.bottom_radius_km);
    let far_root = -r * mu + safe_sqrt(discriminant);
    return max(ratio_or(squared_radius_above(r, atmosphere.bottom_radius_km), far_root, 0.0), 0.0);
}

fn ray_intersects_ground(r: Length, mu: Number) -> bool {
    return mu < 0.0 && (r * mu) * (r * mu) - squared_radius_above(r, atmosphere.bottom_radius_km) >= 0.0;
}

fn distance_to_nearest_boundary(r: Length, mu: Number, intersects_ground: bool) -> Length {
    if (intersects_ground) {
        return distance_to_bottom(r, mu);
    }
    return distance_to_top(r, mu);
}

struct CameraInAtmosphere {
    // Where the ray starts inside the atmosphere (the camera, or where it enters from space).
    position: vec3<f32>,
    r: Length,
    r_mu: Length,
    // False when a ray from space misses the atmosphere.
    inside: bool,
    // Distance from the camera to `position`.
    entry_distance: Length,
}

// Moves a camera below the ground onto it, and a camera in space to where its ray enters the
// atmosphere. The discriminant uses |camera × view|², which keeps its precision far away.
fn enter_atmosphere(camera_in: vec3<f32>, view: vec3<f32>) -> CameraInAtmosphere {
    var camera = camera_in;
    var r = length(camera);
    let bottom = atmosphere.bottom_radius_km;
    let top = atmosphere.top_radius_km;
    if (r < bottom) {
        camera = select(vec3<f32>(0.0, 0.0, bottom), camera * (bottom / r), r > 0.0);
        r = bottom;
    }
    var r_mu = dot(camera, view);
    if (r <= top) {
        return CameraInAtmosphere(camera, r, r_mu, true, 0.0);
    }
    let across = cross(camera, view);
    let discriminant = top * top - dot(across, across);
    let distance = -r_mu - safe_sqrt(discriminant);
    if (discriminant < 0.0 || distance <= 0.0) {
        return CameraInAtmosphere(camera, r, r_mu, false, 0.0);
    }
    return CameraInAtmosphere(camera + view * distance, top, r_mu + distance, true, distance);
}

// Texel-centre mapping of x in [0, 1] to a coordinate of a table of n texels, and back.
fn texcoord_from_unit(x: f32, n: u32) -> f32 {
    let size = f32(n);
    return 0.5 / size + x * (1.0 - 1.0 / size);
}

fn unit_from_texcoord(u: f32, n: u32) -> f32 {
    let size = f32(n);
    return (u - 0.5 / size) / (1.0 - 1.0 / size);
}

// H: distance to the top for a horizontal ray on the ground.
fn horizon_length() -> Length {
    let top = atmosphere.top_radius_km;
    let bottom = atmosphere.bottom_radius_km;
    return safe_sqrt(squared_radius_above(top, bottom));
}

// Guarded ratio a / b for b ≥ 0 that may vanish.
fn ratio_or(a: f32, b: f32, fallback: f32) -> f32 {
    return select(fallback, a / b, b > 0.0);
}

// Transmittance table coordinates of (r, μ): x_μ through the distance to the top between
// d_min = r_top − r and d_max = ρ + H, x_r = ρ / H.
fn transmittance_uv(r: Length, mu: Number) -> vec2<f32> {
    let big_h = horizon_length();
    let rho = safe_sqrt(squared_radius_above(r, atmosphere.bottom_radius_km));
    let d = distance_to_top(r, mu);
    let d_min = atmosphere.top_radius_km - r;
    let d_max = rho + big_h;
    let x_mu = clamp(ratio_or(d - d_min, d_max - d_min, 0.0), 0.0, 1.0);
    let x_r = clamp(ratio_or(rho, big_h, 0.0), 0.0, 1.0);
    return vec2<f32>(texcoord_from_unit(x_mu, lut.transmittance_size.x), texcoord_from_unit(x_r, lut.transmittance_size.y));
}

// Inverse of transmittance_uv: (r, μ) of table coordinates.
fn transmittance_r_mu(uv: vec2<f32>) -> vec2<f32> {
    let x_mu = unit_from_texcoord(uv.x, lut.transmittance_size.x);
    let x_r = unit_from_texcoord(uv.y, lut.transmittance_size.y);
    let big_h = horizon_length();
    let rho = big_h * x_r;
    let r = sqrt(rho * rho + atmosphere.bottom_radius_km * atmosphere.bottom_radius_km);
    let d_min = atmosphere.top_radius_km - r;
    let d_max = rho + big_h;
    let d = d_min + x_mu * (d_max - d_min);
    let mu = select(clamp_cosine((big_h * big_h - rho * rho - d * d) / (2.0 * r * d)), 1.0, d <= 0.0);
    return vec2<f32>(r, mu);
}

// Irradiance table coordinates of (r, μs).
fn irradiance_uv(r: Length, mu_s: Number) -> vec2<f32> {
    let x_r = clamp((r - atmosphere.bottom_radius_km) / (atmosphere.top_radius_km - atmosphere.bottom_radius_km), 0.0, 1.0);
    let x_mu_s = clamp(mu_s * 0.5 + 0.5, 0.0, 1.0);
    return vec2<f32>(texcoord_from_unit(x_mu_s, lut.irradiance_size.x), texcoord_from_unit(x_r, lut.irradiance_size.y));
}

// (r, μs) at the centre of irradiance texel `texel`.
fn irradiance_texel_r_mu_s(texel: vec2<u32>) -> vec2<f32> {
    return irradiance_r_mu_s((vec2<f32>(texel) + 0.5) / vec2<f32>(lut.irradiance_size));
}

fn irradiance_r_mu_s(uv: vec2<f32>) -> vec2<f32> {
    let x_mu_s = unit_from_texcoord(uv.x, lut.irradiance_size.x);
    let x_r = unit_from_texcoord(uv.y, lut.irradiance_size.y);
    let r = atmosphere.bottom_radius_km + x_r * (atmosphere.top_radius_km - atmosphere.bottom_radius_km);
    return vec2<f32>(r, clamp_cosine(2.0 * x_mu_s - 1.0));
}

// The unit row coordinate x ∈ [0, 1] of a scattering-table μ row from the distance d ∈ [d_min,
// d_max] to the boundary the ray meets. Bruneton 2017 spaces rows linearly in d; on a shell
// much thinner than its planet (a plane-parallel slab) that puts every μ ∈ [0.5, 1] within a row
// or two of d_min, since d ≈ thickness / μ there while d_max ≈ √(2 R thickness). With
// lut.mu_warp = s > 0 rows are spaced linearly in ln(d + c), c = thickness / s (km): for c much
// larger than d_max this is Bruneton's spacing again, for c ≪ thickness it is even in ln(1/μ)
// near the zenith. Both ends stay where they were (d_min → 0, d_max → 1), so the horizon and
// the ground/sky split do not move.
fn mu_row_unit(d: Length, d_min: Length, d_max: Length) -> f32 {
    if (lut.mu_warp <= 0.0) {
        return clamp(ratio_or(d - d_min, d_max - d_min, 0.0), 0.0, 1.0);
    }
    let offset = mu_warp_offset();
    let span = log((d_max + offset) / (d_min + offset));
    return clamp(ratio_or(log((max(d, d_min) + offset) / (d_min + offset)), span, 0.0), 0.0, 1.0);
}

// Inverse of mu_row_unit: the distance d of unit row coordinate x.
fn mu_row_distance(x: f32, d_min: Length, d_max: Length) -> Length {
    if (lut.mu_warp <= 0.0) {
        return d_min + (d_max - d_min) * x;
    }
    let offset = mu_warp_offset();
    let distance = (d_min + offset) * pow((d_max + offset) / (d_min + offset), x) - offset;
    return clamp(distance, d_min, max(d_max, d_min));
}

// c of mu_row_unit: the shell's thickness over the warp's strength, km (positive).
fn mu_warp_offset() -> Length {
    return max((atmosphere.top_radius_km - atmosphere.bottom_radius_km) / lut.mu_warp, 1e-6);
}

// Scattering table coordinates (u_ν, u_μs, u_μ, u_r) of (r, μ, μs, ν); μ is split into rays
// that hit the ground (u_μ < 0.5) and rays that do not (u_μ > 0.5).
fn scattering_uvwz(r: Length, mu: Number, mu_s: Number, nu: Number, intersects_ground: bool) -> vec4<f32> {
    let u_mu_r = scattering_u_mu_r(r, mu, intersects_ground);
    return vec4<f32>(scattering_u_nu(nu), scattering_u_mu_s(mu_s), u_mu_r.x, u_mu_r.y);
}

// (u_μ, u_r) of scattering_uvwz: what a point along a ray shares with every (μs, ν).
fn scattering_u_mu_r(r: Length, mu: Number, intersects_ground: bool) -> vec2<f32> {
    let bottom = atmosphere.bottom_radius_km;
    let top = atmosphere.top_radius_km;
    let big_h = horizon_length();
    let rho_squared = max(squared_radius_above(r, bottom), 0.0);
    let rho = sqrt(rho_squared);
    let u_r = texcoord_from_unit(clamp(ratio_or(rho, big_h, 0.0), 0.0, 1.0), lut.scattering_size.w);
    let r_mu = r * mu;
    let discriminant = r_mu * r_mu - rho_squared;
    let half_mu = lut.scattering_size.z / 2u;
    var u_mu = f32();
    if (intersects_ground) {
        // The near root of the ground's quadratic, as ρ² over the far one (distance_to_bottom).
        let d = ratio_or(rho_squared, -r_mu + safe_sqrt(discriminant), 0.0);
        let d_min = r - bottom;
        let d_max = rho;
        let x = mu_row_unit(d, d_min, d_max);
        u_mu = 0.5 - 0.5 * texcoord_from_unit(x, half_mu);
    } else {
        let d = -r_mu + safe_sqrt(discriminant + big_h * big_h);
        let d_min = top - r;
        let d_max = rho + big_h;
        let x = mu_row_unit(d, d_min, d_max);
        u_mu = 0.5 + 0.5 * texcoord_from_unit(x, half_mu);
    }
    return vec2<f32>(u_mu, u_r);
}

// u_μs of scattering_uvwz: from the distance to the top of a ray from the ground at μs,
// compressed so that μs below lut.mu_s_min (the largest sun zenith angle kept) leave the table.
fn scattering_u_mu_s(mu_s: Number) -> f32 {
    let bottom = atmosphere.bottom_radius_km;
    let top = atmosphere.top_radius_km;
    let big_h = horizon_length();
    let d = distance_to_top(bottom, mu_s);
    let d_min = top - bottom;
    let d_max = big_h;
    let a = ratio_or(d - d_min, d_max - d_min, 0.0);
    let big_d = distance_to_top(bottom, lut.mu_s_min);
    let big_a = ratio_or(big_d - d_min, d_max - d_min, 1.0);
    return texcoord_from_unit(clamp(ratio_or(max(1.0 - a / big_a, 0.0), 1.0 + a, 0.0), 0.0, 1.0), lut.scattering_size.y);
}

// u_ν of scattering_uvwz.
fn scattering_u_nu(nu: Number) -> f32 {
    return clamp((nu + 1.0) / 2.0, 0.0, 1.0);
}

struct ScatteringCoordinates {
    r: Length,
    mu: Number,
    mu_s: Number,
    nu: Number,
    intersects_ground: bool,
}

// Inverse of scattering_uvwz.
fn scattering_r_mu_mu_s_nu(uvwz: vec4<f32>) -> ScatteringCoordinates {
    let bottom = atmosphere.bottom_radius_km;
    let top = atmosphere.top_radius_km;
    let big_h = horizon_length();
    let rho = big_h * unit_from_texcoord(uvwz.w, lut.scattering_size.w);
    let r = sqrt(rho * rho + bottom * bottom);
    let half_mu = lut.scattering_size.z / 2u;
    var result = ScatteringCoordinates();
    result.r = r;
    if (uvwz.z < 0.5) {
        let d_min = r - bottom;
        let d_max = rho;
        let d = mu_row_distance(unit_from_texcoord(1.0 - 2.0 * uvwz.z, half_mu), d_min, d_max);
        result.mu = select(clamp_cosine(-(rho * rho + d * d) / (2.0 * r * d)), -1.0, d <= 0.0);
        result.intersects_ground = true;
    } else {
        let d_min = top - r;
        let d_max = rho + big_h;
        let d = mu_row_distance(unit_from_texcoord(2.0 * uvwz.z - 1.0, half_mu), d_min, d_max);
        result.mu = select(clamp_cosine((big_h * big_h - rho * rho - d * d) / (2.0 * r * d)), 1.0, d <= 0.0);
        result.intersects_ground = false;
    }
    let x_mu_s = unit_from_texcoord(uvwz.y, lut.scattering_size.y);
    let d_min = top - bottom;
    let d_max = big_h;
    let big_d = distance_to_top(bottom, lut.mu_s_min);
    let big_a = ratio_or(big_d - d_min, d_max - d_min, 1.0);
    let a = (big_a - x_mu_s * big_a) / (1.0 + x_mu_s * big_a);
    let d = d_min + min(a, big_a) * (d_max - d_min);
    result.mu_s = select(clamp_cosine((big_h * big_h - d * d) / (2.0 * bottom * d)), 1.0, d <= 0.0);
    result.nu = clamp_cosine(uvwz.x * 2.0 - 1.0);
    return result;
}

// (r, μ, μs, ν) of the centre of scattering texel (x, y, z); ν is clamped to the values that
// μ and μs allow.
fn scattering_texel_coordinates(texel: vec3<u32>) -> ScatteringCoordinates {
    let nu_size = lut.scattering_size.x;
    let mu_s_size = lut.scattering_size.y;
    let nu_index = texel.x / mu_s_size;
    let mu_s_index = texel.x % mu_s_size;
    let uvwz = vec4<f32>(
        ratio_or(f32(nu_index), f32(nu_size - 1u), 0.0),
        (f32(mu_s_index) + 0.5) / f32(mu_s_size),
        (f32(texel.y) + 0.5) / f32(lut.scattering_size.z),
        (f32(texel.z) + 0.5) / f32(lut.scattering_size.w),
    );
    var coordinates = scattering_r_mu_mu_s_nu(uvwz);
    let spread = safe_sqrt((1.0 - coordinates.mu * coordinates.mu) * (1.0 - coordinates.mu_s * coordinates.mu_s));
    coordinates.nu = clamp(coordinates.nu, coordinates.mu * coordinates.mu_s - spread, coordinates.mu * coordinates.mu_s + spread);
    return coordinates;
}

// Whether invocation `id` lies outside the 3D-packed scattering table (its workgroups overhang).
// The scattering texel of an invocation: its id, moved by the dispatch's first r slice.
fn scattering_texel_of(id: vec3<u32>) -> vec3<u32> {
    return id + vec3<u32>(0u, 0u, lut.r_slice_offset);
}

fn outside_scattering_table(id: vec3<u32>) -> bool {
    return id.x >= lut.scattering_size.x * lut.scattering_size.y || id.y >= lut.scattering_size.z || id.z >= lut.scattering_size.w;
}

// A point at distance d along the ray (r, μ) with the sun at μs and ν: its radius and the zenith
// cosines of the ray and of the sun there (Bruneton 2017, eq. 12 and its notes).
struct RayPoint {
    r: Length,
    mu: Number,
    mu_s: Number,
}

fn point_along_ray(r: Length, mu: Number, mu_s: Number, nu: Number, d: Length) -> RayPoint {
    var point = RayPoint();
    point.r = clamp_radius(sqrt(max(d * d + 2.0 * r * mu * d + r * r, 0.0)));
    point.mu = clamp_cosine(ratio_or(r * mu + d, point.r, 1.0));
    point.mu_s = clamp_cosine(ratio_or(r * mu_s + d * nu, point.r, 1.0));
    return point;
}

// Index of scattering texel `id` in its buffer.
fn scattering_index(id: vec3<u32>) -> u32 {
    return id.x + lut.scattering_size.x * lut.scattering_size.y * (id.y + lut.scattering_size.z * id.z);
}

// Index of texel (x, y) of a 2D table of width w, and of texel (x, y, z) of a 3D table.
fn index_2d(texel: vec2<u32>, width: u32) -> u32 {
    return texel.x + width * texel.y;
}

fn index_3d(texel: vec3<u32>, width: u32, height: u32) -> u32 {
    return texel.x + width * (texel.y + height * texel.z);
}

// Bilinear filtering weights of coordinate u in a table of n texels (clamp to edge): the two
// texel indices and the weight of the second.
struct LinearTaps {
    first: u32,
    second: u32,
    weight: f32,
}

fn linear_taps(u: f32, n: u32) -> LinearTaps {
    let x = clamp(u * f32(n) - 0.5, 0.0, f32(n - 1u));
    let first = min(u32(floor(x)), n - 1u);
    var taps = LinearTaps();
    taps.first = first;
    taps.second = min(first + 1u, n - 1u);
    taps.weight = x - f32(first);
    return taps;
}
