// Bench pass: sky radiance (direct sun excluded, per unit of the atmosphere's solar irradiance
// unit and steradian) by one of the techniques `skylut bench` compares, for a list of rays (to
// hold against the f64 reference) or for every pixel of a frame (to time it). Lengths in km.
//   (a) TECHNIQUE_TABLES: Bruneton 2017's 4D in-scatter tables, one lookup per pixel
//       (GetSkyRadiance; table B apart, not folded into alpha).
//   (b) TECHNIQUE_SKY_VIEW: Hillaire 2020's sky-view table (section 5.3): per camera and sun, a
//       latitude–longitude table around the camera's zenith, azimuth measured from the sun's,
//       built by the march of (c) below with Ψ (TECHNIQUE_SKY_VIEW_BUILD, one table per z
//       slice), then one bilinear lookup per pixel. (Its aerial-perspective volume is not built: the bench's
//       rays measure the sky.)
//   (c) TECHNIQUE_MARCH_TRANSFER: a march along the view ray with the transmittance table toward
//       the sun, single scattering of every constituent with its own phase function, plus
//       Hillaire 2020's multiple-scattering term σ_s(x) Ψ_ms(r, μs) (eq. 10 of "A Scalable and
//       Production Ready Sky and Atmosphere Rendering Technique") from the Ψ table;
//       TECHNIQUE_MARCH_SINGLE: the same march without Ψ (single scattering only).
//   (d) TECHNIQUE_NESTED: no tables, the seed's approach after O'Neil 2005 (GPU Gems 2, ch. 16):
//       view samples, and at each a march of `light_steps` samples toward the sun for its optical
//       depth; single scattering only. O'Neil's fitted scale function holds for one scale height
//       ratio only, so the optical depth toward the sun is integrated instead.
// Group 2: the final tables in the slots of common/lut_tables.wgsl as render.wgsl binds them
// (0 transmittance, 2 table A, 3 table B, 4 multiple scattering). Group 3: below.
// #import common/lut_tables.wgsl

const TECHNIQUE_TABLES: u32 = 0u;
const TECHNIQUE_MARCH_TRANSFER: u32 = 1u;
const TECHNIQUE_MARCH_SINGLE: u32 = 2u;
const TECHNIQUE_NESTED: u32 = 3u;
const TECHNIQUE_SKY_VIEW_BUILD: u32 = 4u;
const TECHNIQUE_SKY_VIEW: u32 = 5u;

// Rays of the list mode, laid out in rows of this many invocations.
const RAY_ROW: u32 = 256u;

// Mirrors src/bench/techniques.rs `TechniqueParamsGpu`.
struct TechniqueParams {
    // Frame mode (width > 0): a pinhole camera at camera_km looking along forward.
    camera_km: vec3<f32>,
    tan_half_fov: f32,
    forward: vec3<f32>,
    aspect: f32,
    right: vec3<f32>,
    width: u32,
    up: vec3<f32>,
    height: u32,
    sun_direction: vec3<f32>,
    technique: u32,
    // List mode (width = 0): how many rays `rays` holds.
    ray_count: u32,
    // Samples along the view ray (techniques c and d) and toward the sun (d).
    view_steps: u32,
    light_steps: u32,
    // Size of each sky-view table (b): azimuth, zenith (at offset 96, after 4 bytes of padding).
    sky_view_size: vec2<u32>,
}

// Mirrors src/bench/techniques.rs `ProbeRayGpu`: camera in km from the planet's centre, unit
// view and sun directions; camera_km.w: the ray's sky-view table (b), or, when building them,
// probe_rays[k] is table k's camera and sun.
struct ProbeRay {
    camera_km: vec4<f32>,
    view: vec4<f32>,
    sun: vec4<f32>,
}

@group(3) @binding(0) var<uniform> technique: TechniqueParams;
@group(3) @binding(1) var<storage, read> probe_rays: array<ProbeRay>;
@group(3) @binding(2) var<storage, read> transfer_table: array<vec4<f32>>;
@group(3) @binding(3) var<storage, read_write> radiance_out: array<vec4<f32>>;
@group(3) @binding(4) var<storage, read> sky_view_table: array<vec4<f32>>;

// Hillaire's Ψ_ms at (r, μs), bilinear; the table's axes are linear in μs ∈ [−1, 1] and in r
// between the ground and the top (multiple_scattering_transfer.wgsl).
fn transfer_at(r: Length, mu_s: Number) -> Spectrum4 {
    let size = lut.transfer_size;
    let bottom = atmosphere.bottom_radius_km;
    let x_mu_s = clamp(0.5 * (mu_s + 1.0), 0.0, 1.0);
    let x_r = clamp(ratio_or(r - bottom, atmosphere.top_radius_km - bottom, 0.0), 0.0, 1.0);
    let x = linear_taps(texcoord_from_unit(x_mu_s, size.x), size.x);
    let y = linear_taps(texcoord_from_unit(x_r, size.y), size.y);
    let bottom_row = mix(transfer_table[index_2d(vec2<u32>(x.first, y.first), size.x)], transfer_table[index_2d(vec2<u32>(x.second, y.first), size.x)], x.weight);
    let top_row = mix(transfer_table[index_2d(vec2<u32>(x.first, y.second), size.x)], transfer_table[index_2d(vec2<u32>(x.second, y.second), size.x)], x.weight);
    return mix(bottom_row, top_row, y.weight);
}

// The medium at altitude_km seen along a ray of scattering-angle cosine ν (per km): extinction,
// scattering, and Σ_i σ_s,i ρ_i(h) P_i(ν), the single-scattering source of all constituents per
// steradian, each with its own phase function; one pass over the constituents.
struct Medium {
    extinction: Spectrum4,
    scattering: Spectrum4,
    phased_scattering: Spectrum4,
}

fn medium_at(altitude_km: Length, nu: Number) -> Medium {
    var medium = Medium(Spectrum4(0.0), Spectrum4(0.0), Spectrum4(0.0));
    for (var index = 0u; index < atmosphere.constituent_count; index++) {
        let constituent = constituents[index];
        let density = constituent_density(index, altitude_km);
        let scattering = constituent.scattering_per_km * density;
        medium.extinction += scattering + constituent.absorption_per_km * density;
        medium.scattering += scattering;
        medium.phased_scattering += scattering * phase_function(constituent.phase_kind, constituent.phase_g, nu);
    }
    return medium;
}

// (a) One lookup of the 4D tables at the ray's start (Bruneton 2017, GetSkyRadiance).
fn radiance_from_lookup(start: CameraInAtmosphere, view: vec3<f32>, sun: vec3<f32>) -> Spectrum4 {
    let r = start.r;
    let mu = clamp_cosine(start.r_mu / r);
    let mu_s = clamp_cosine(dot(start.position, sun) / r);
    let nu = clamp_cosine(dot(view, sun));
    let ground = ray_intersects_ground(r, mu);
    let table_a = sample_scattering(TABLE_SINGLE_A, r, mu, mu_s, nu, ground);
    let table_b = sample_scattering(TABLE_SINGLE_B, r, mu, mu_s, nu, ground);
    let multiple = sample_scattering(TABLE_DELTA_MULTIPLE, r, mu, mu_s, nu, ground);
    return table_a * phase_function(PHASE_RAYLEIGH, 0.0, nu) + table_b * phase_function(lut.phase_b_kind, lut.phase_b_g, nu) + multiple;
}

// Equal steps along the view ray from its start to the ground or the top: the scattering-angle
// cosine ν and the step length (km).
struct ViewSteps {
    nu: Number,
    dt: Length,
}

fn view_steps_of(start: CameraInAtmosphere, view: vec3<f32>, sun: vec3<f32>, steps: u32) -> ViewSteps {
    let mu = clamp_cosine(start.r_mu / start.r);
    let ray_length = distance_to_nearest_boundary(start.r, mu, ray_intersects_ground(start.r, mu));
    return ViewSteps(clamp_cosine(dot(view, sun)), ray_length / f32(max(steps, 1u)));
}

// (c) The view ray from its start to the ground or the top in `steps` equal steps, each a
// midpoint sample with the step's transmittance integrated exactly for constant coefficients
// (step_integral, Hillaire 2015); the sun's transmittance from
// the table, zero where the planet hides it; with `with_transfer`, Hillaire's σ_s Ψ_ms added.
fn radiance_from_march(start: CameraInAtmosphere, view: vec3<f32>, sun: vec3<f32>, steps: u32, with_transfer: bool) -> Spectrum4 {
    let along = view_steps_of(start, view, sun, steps);
    let nu = along.nu;
    let dt = along.dt;
    var transmittance = Spectrum4(1.0);
    var radiance = Spectrum4(0.0);
    for (var step = 0u; step < steps; step++) {
        let point = start.position + view * ((f32(step) + 0.5) * dt);
        let r_point = clamp_radius(length(point));
        let medium = medium_at(r_point - atmosphere.bottom_radius_km, nu);
        let mu_s_point = clamp_cosine(dot(point, sun) / max(r_point, 1e-6));
        var source = medium.phased_scattering * transmittance_to_sun(r_point, mu_s_point);
        if (with_transfer) {
            source += medium.scattering * transfer_at(r_point, mu_s_point);
        }
        let extinction = medium.extinction;
        let step_transmittance = exp(-extinction * dt);
        let integral = step_integral(extinction, dt);
        radiance += transmittance * source * integral;
        transmittance *= step_transmittance;
    }
    return radiance;
}

// Optical depth from `point` toward the sun to the top in `steps` midpoint samples; −1 where the
// planet hides the sun.
fn optical_depth_to_sun(point: vec3<f32>, sun: vec3<f32>, steps: u32) -> Spectrum4 {
    let r = clamp_radius(length(point));
    let mu_s = clamp_cosine(dot(point, sun) / max(r, 1e-6));
    if (ray_intersects_ground(r, mu_s)) {
        return Spectrum4(-1.0);
    }
    let ds = distance_to_top(r, mu_s) / f32(max(steps, 1u));
    var depth = Spectrum4(0.0);
    for (var step = 0u; step < steps; step++) {
        let sample_point = point + sun * ((f32(step) + 0.5) * ds);
        depth += extinction_at(clamp_radius(length(sample_point)) - atmosphere.bottom_radius_km) * ds;
    }
    return depth;
}

// (d) Nested midpoint sums, no tables: at each view sample the light that reaches it from the
// sun (exp of the marched optical depth) scattered toward the camera and dimmed by the optical
// depth back to the camera (Nishita et al. 1993, O'Neil 2005).
fn radiance_from_nested_samples(start: CameraInAtmosphere, view: vec3<f32>, sun: vec3<f32>, view_steps: u32, light_steps: u32) -> Spectrum4 {
    let along = view_steps_of(start, view, sun, view_steps);
    let nu = along.nu;
    let dt = along.dt;
    var depth_to_camera = Spectrum4(0.0);
    var radiance = Spectrum4(0.0);
    for (var step = 0u; step < view_steps; step++) {
        let point = start.position + view * ((f32(step) + 0.5) * dt);
        let medium = medium_at(clamp_radius(length(point)) - atmosphere.bottom_radius_km, nu);
        let extinction = medium.extinction;
        let depth_here = depth_to_camera + 0.5 * extinction * dt;
        depth_to_camera += extinction * dt;
        let depth_to_sun = optical_depth_to_sun(point, sun, light_steps);
        if (depth_to_sun.x < 0.0) {
            continue;
        }
        radiance += medium.phased_scattering * exp(-(depth_here + depth_to_sun)) * dt;
    }
    return radiance;
}

// The camera's local frame for the sky-view table: zenith, the horizontal direction toward the
// sun's azimuth, and the one at right angles to both (any horizontal pair when the sun is at
// the zenith or the nadir).
struct SkyViewFrame {
    zenith: vec3<f32>,
    toward_sun: vec3<f32>,
    side: vec3<f32>,
}

fn sky_view_frame(camera_km: vec3<f32>, sun: vec3<f32>) -> SkyViewFrame {
    let zenith = normalize(select(vec3<f32>(0.0, 0.0, 1.0), camera_km, dot(camera_km, camera_km) > 0.0));
    var toward_sun = sun - zenith * dot(sun, zenith);
    if (dot(toward_sun, toward_sun) < 1e-12) {
        toward_sun = select(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0, 1.0, 0.0), abs(zenith.x) > 0.9);
        toward_sun -= zenith * dot(toward_sun, zenith);
    }
    toward_sun = normalize(toward_sun);
    return SkyViewFrame(zenith, toward_sun, cross(zenith, toward_sun));
}

// Zenith angle of the geometric horizon seen from radius r: π − arccos(√(r² − R²)/r) (π/2 on
// the ground).
fn horizon_zenith_angle(r: Length) -> Angle {
    let bottom = atmosphere.bottom_radius_km;
    let below = acos(clamp(safe_sqrt(r * r - bottom * bottom) / max(r, bottom), -1.0, 1.0));
    return PI - below;
}

// Sky-view table coordinates of a view at zenith angle θ and azimuth φ from the sun's (both
// radians): u = √((1 − cos φ)/2) puts more texels toward the sun; v takes the zenith angle to
// [0, ½] above the horizon and [½, 1] below it, through a square root on each side that puts
// more texels at the horizon (after Hillaire 2020, section 5.3); texel centres at the ends.
fn sky_view_uv(r: Length, zenith_angle: Angle, cos_azimuth: Number) -> vec2<f32> {
    let horizon = horizon_zenith_angle(r);
    var v: f32;
    if (zenith_angle < horizon) {
        v = 0.5 * (1.0 - safe_sqrt(1.0 - zenith_angle / horizon));
    } else {
        v = 0.5 + 0.5 * safe_sqrt(clamp((zenith_angle - horizon) / max(PI - horizon, 1e-6), 0.0, 1.0));
    }
    let u = safe_sqrt(0.5 * (1.0 - clamp_cosine(cos_azimuth)));
    return vec2<f32>(texcoord_from_unit(u, technique.sky_view_size.x), texcoord_from_unit(v, technique.sky_view_size.y));
}

// The view direction at the centre of sky-view texel `texel`: the inverse of sky_view_uv.
fn sky_view_direction(r: Length, texel: vec2<u32>, frame: SkyViewFrame) -> vec3<f32> {
    let u = f32(texel.x) / f32(max(technique.sky_view_size.x - 1u, 1u));
    let v = f32(texel.y) / f32(max(technique.sky_view_size.y - 1u, 1u));
    let horizon = horizon_zenith_angle(r);
    var zenith_angle: Angle;
    if (v < 0.5) {
        let above = 1.0 - 2.0 * v;
        zenith_angle = horizon * (1.0 - above * above);
    } else {
        let below = 2.0 * v - 1.0;
        zenith_angle = horizon + below * below * (PI - horizon);
    }
    let cos_azimuth = 1.0 - 2.0 * u * u;
    let sin_azimuth = safe_sqrt(1.0 - cos_azimuth * cos_azimuth);
    let horizontal = frame.toward_sun * cos_azimuth + frame.side * sin_azimuth;
    return normalize(frame.zenith * cos(zenith_angle) + horizontal * sin(zenith_angle));
}

// (b) The sky-view table `table` at the view's (θ, φ), bilinear (clamp to edge).
fn radiance_from_sky_view(table: u32, camera_km: vec3<f32>, view: vec3<f32>, sun: vec3<f32>) -> Spectrum4 {
    let frame = sky_view_frame(camera_km, sun);
    let r = max(length(camera_km), atmosphere.bottom_radius_km);
    let zenith_angle = acos(clamp_cosine(dot(view, frame.zenith)));
    let horizontal = view - frame.zenith * dot(view, frame.zenith);
    let horizontal_length = length(horizontal);
    let cos_azimuth = select(1.0, dot(horizontal, frame.toward_sun) / max(horizontal_length, 1e-12), horizontal_length > 1e-6);
    let uv = sky_view_uv(r, zenith_angle, cos_azimuth);
    let size = technique.sky_view_size;
    let x = linear_taps(uv.x, size.x);
    let y = linear_taps(uv.y, size.y);
    let base = table * size.x * size.y;
    let bottom_row = mix(sky_view_table[base + index_2d(vec2<u32>(x.first, y.first), size.x)], sky_view_table[base + index_2d(vec2<u32>(x.second, y.first), size.x)], x.weight);
    let top_row = mix(sky_view_table[base + index_2d(vec2<u32>(x.first, y.second), size.x)], sky_view_table[base + index_2d(vec2<u32>(x.second, y.second), size.x)], x.weight);
    return mix(bottom_row, top_row, y.weight);
}

fn technique_radiance(kind: u32, camera_km: vec3<f32>, view: vec3<f32>, sun: vec3<f32>) -> Spectrum4 {
    let start = enter_atmosphere(camera_km, view);
    if (!start.inside) {
        return Spectrum4(0.0);
    }
    var radiance: Spectrum4;
    switch kind {
        case TECHNIQUE_TABLES: { radiance = radiance_from_lookup(start, view, sun); }
        case TECHNIQUE_MARCH_TRANSFER: { radiance = radiance_from_march(start, view, sun, technique.view_steps, true); }
        case TECHNIQUE_MARCH_SINGLE: { radiance = radiance_from_march(start, view, sun, technique.view_steps, false); }
        default: { radiance = radiance_from_nested_samples(start, view, sun, technique.view_steps, technique.light_steps); }
    }
    return max(radiance * atmosphere.solar_irradiance, Spectrum4(0.0));
}

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if (technique.technique == TECHNIQUE_SKY_VIEW_BUILD) {
        // Texel (x, y) of sky-view table z, for the camera and sun of probe_rays[z].
        let size = technique.sky_view_size;
        if (id.x >= size.x || id.y >= size.y || id.z >= technique.ray_count) {
            return;
        }
        let camera_km = probe_rays[id.z].camera_km.xyz;
        let sun = probe_rays[id.z].sun.xyz;
        let r = max(length(camera_km), atmosphere.bottom_radius_km);
        let view = sky_view_direction(r, id.xy, sky_view_frame(camera_km, sun));
        radiance_out[id.z * size.x * size.y + index_2d(id.xy, size.x)] = technique_radiance(TECHNIQUE_MARCH_TRANSFER, camera_km, view, sun);
        return;
    }
    if (technique.width > 0u) {
        if (id.x >= technique.width || id.y >= technique.height) {
            return;
        }
        let ndc = (vec2<f32>(id.xy) + vec2<f32>(0.5)) / vec2<f32>(f32(technique.width), f32(technique.height)) * 2.0 - vec2<f32>(1.0);
        let view = normalize(technique.forward + technique.right * (ndc.x * technique.tan_half_fov * technique.aspect) - technique.up * (ndc.y * technique.tan_half_fov));
        var radiance: Spectrum4;
        if (technique.technique == TECHNIQUE_SKY_VIEW) {
            radiance = radiance_from_sky_view(0u, technique.camera_km, view, technique.sun_direction);
        } else {
            radiance = technique_radiance(technique.technique, technique.camera_km, view, technique.sun_direction);
        }
        radiance_out[id.x + technique.width * id.y] = radiance;
        return;
    }
    let index = id.x + RAY_ROW * id.y;
    if (id.x >= RAY_ROW || index >= technique.ray_count) {
        return;
    }
    let ray = probe_rays[index];
    if (technique.technique == TECHNIQUE_SKY_VIEW) {
        radiance_out[index] = radiance_from_sky_view(u32(ray.camera_km.w), ray.camera_km.xyz, ray.view.xyz, ray.sun.xyz);
    } else {
        radiance_out[index] = technique_radiance(technique.technique, ray.camera_km.xyz, ray.view.xyz, ray.sun.xyz);
    }
}
