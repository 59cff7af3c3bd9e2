// Bench pass: sky radiance (direct sun excluded, per unit of the atmosphere's solar irradiance
// unit and steradian) by one of the techniques `skylut bench` compares, for a list of rays (to
// hold against the f64 reference) or for every pixel of a frame (to time it). Lengths in km.
//   (a) TECHNIQUE_TABLES: Bruneton 2017's 4D in-scatter tables, one lookup per pixel
//       (GetSkyRadiance; table B apart, not folded into alpha).
//   (b) TECHNIQUE_SKY_VIEW: Hillaire 2020's sky-view table (section 5.3): per camera and sun, a
//       latitude–longitude table around the camera's zenith, azimuth measured from the sun's,
//       built by the march of (c) below with Ψ (TECHNIQUE_SKY_VIEW_BUILD, one table per z
//       slice), then one bilinear lookup per pixel.
//   (c) TECHNIQUE_MARCH_TRANSFER: a march along the view ray with the transmittance table toward
//       the sun, single scattering of every constituent with its own phase function, plus
//       Hillaire 2020's multiple-scattering term σ_s(x) Ψ_ms(r, μs) (eq. 10 of "A Scalable and
//       Production Ready Sky and Atmosphere Rendering Technique") from the Ψ table;
//       TECHNIQUE_MARCH_SINGLE: the same march without Ψ (single scattering only).
//   (d) TECHNIQUE_NESTED: no tables, the seed's approach after O'Neil 2005 (GPU Gems 2, ch. 16):
//       view samples, and at each a march of `light_steps` samples toward the sun for its optical
//       depth; single scattering only. O'Neil's fitted scale function holds for one scale height
//       ratio only, so the optical depth toward the sun is integrated instead.
// The light between the camera and a point at a given distance along the ray (aerial
// perspective: in-scattering and transmittance), by three of them:
//   (a) TECHNIQUE_TABLES_TO_POINT: the 4D tables, Bruneton 2017's GetSkyRadianceToPoint (the
//       light pass's own aerial_perspective);
//   (b) TECHNIQUE_AERIAL_VOLUME: Hillaire 2020's aerial-perspective volume (section 5.4): froxels
//       of the camera's frustum, in-scattering and transmittance at equal depths out to
//       `aerial_depth_km`, built per camera and sun by the march of (c) along each column
//       (TECHNIQUE_AERIAL_VOLUME_BUILD), then one trilinear lookup per pixel;
//   (c) TECHNIQUE_MARCH_TO_POINT: the march of (c) with Ψ from the camera to the point;
//   (e) TECHNIQUE_DENSITY_MARCH_TO_POINT: the light pass's march to the point with the orders'
//       scattering density (inscatter_marched), in `view_steps` steps (0: the light pass's).
// Group 2: the final tables in the slots of common/lut_tables.wgsl as render.wgsl binds them
// (0 transmittance, 2 table A, 3 table B, 4 multiple scattering). Group 3: below.
// #import common/lut_tables.wgsl
// #import common/sky_from_tables.wgsl

const TECHNIQUE_TABLES: u32 = 0u;
const TECHNIQUE_MARCH_TRANSFER: u32 = 1u;
const TECHNIQUE_MARCH_SINGLE: u32 = 2u;
const TECHNIQUE_NESTED: u32 = 3u;
const TECHNIQUE_SKY_VIEW_BUILD: u32 = 4u;
const TECHNIQUE_SKY_VIEW: u32 = 5u;
const TECHNIQUE_TABLES_TO_POINT: u32 = 6u;
const TECHNIQUE_MARCH_TO_POINT: u32 = 7u;
const TECHNIQUE_AERIAL_VOLUME_BUILD: u32 = 8u;
const TECHNIQUE_AERIAL_VOLUME: u32 = 9u;
const TECHNIQUE_DENSITY_MARCH_TO_POINT: u32 = 10u;

// The radiance of a grey surface seen through the aerial perspective in the frame mode, so that
// a frame pays for the transmittance as a real one would (atmosphere's irradiance unit per sr).
const FRAME_SURFACE_RADIANCE: f32 = 0.1;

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
    // Froxels of each aerial-perspective volume (b): across, down, depth slices (offset 112);
    // the depth its last slice reaches (km); in the march of its build, steps per slice in
    // view_steps.
    aerial_volume_size: vec3<u32>,
    aerial_depth_km: f32,
}

// Mirrors src/bench/techniques.rs `ProbeRayGpu`: camera in km from the planet's centre, unit
// view and sun directions; camera_km.w: the ray's sky-view table or aerial-perspective volume
// (b), or, when building them, probe_rays[k] is table k's camera and sun (and, for a volume,
// its forward direction: its rays pass through the volume's centre); view.w: the distance to
// the point (km) of the aerial-perspective techniques.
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
// Two texels a froxel: in-scattering (solar irradiance unit per sr), transmittance.
@group(3) @binding(5) var<storage, read> aerial_volume: array<vec4<f32>>;

// The technique pass reads table B apart (`TechniqueProbe::dispatch` refuses tables with Mie in
// alpha), so common/sky_from_tables.wgsl never extrapolates from alpha here: no coefficients.
fn no_alpha_extrapolation() -> AlphaReferenceScattering {
    return AlphaReferenceScattering(Spectrum4(0.0), Spectrum4(0.0));
}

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

// Equal steps along the view ray from its start to the ground or the top: the scattering-angle
// cosine ν and the step length (km).
struct ViewSteps {
    nu: Number,
    dt: Length,
}

fn view_steps_of(start: CameraInAtmosphere, view: vec3<f32>, sun: vec3<f32>, steps: u32) -> ViewSteps {
    return ViewSteps(clamp_cosine(dot(view, sun)), length_inside(start) / f32(max(steps, 1u)));
}

// Light scattered toward a ray's origin and the transmittance back to it, per unit of solar
// irradiance: what the march below has gathered so far.
struct MarchState {
    radiance: Spectrum4,
    transmittance: Spectrum4,
}

// (c) Adds to `state` the stretch of the ray from `origin` along `view` between the distances
// `from_km` and `to_km` in `steps` equal steps, each a midpoint sample with the step's
// transmittance integrated exactly for constant coefficients (step_integral, Hillaire 2015); the
// sun's transmittance from the table, zero where the planet hides it; with `with_transfer`,
// Hillaire's σ_s Ψ_ms added. `state.transmittance` enters as the transmittance from the origin
// to `from_km`.
fn march_interval(origin: vec3<f32>, view: vec3<f32>, sun: vec3<f32>, from_km: Length, to_km: Length, steps: u32, with_transfer: bool, state_in: MarchState) -> MarchState {
    var state = state_in;
    let nu = clamp_cosine(dot(view, sun));
    let dt = max(to_km - from_km, 0.0) / f32(max(steps, 1u));
    for (var step = 0u; step < steps; step++) {
        let point = origin + view * (from_km + (f32(step) + 0.5) * dt);
        let r_point = clamp_radius(length(point));
        let medium = medium_at(r_point - atmosphere.bottom_radius_km, nu);
        let mu_s_point = clamp_cosine(dot(point, sun) / max(r_point, 1e-6));
        var source = medium.phased_scattering * transmittance_to_sun(r_point, mu_s_point);
        if (with_transfer) {
            source += medium.scattering * transfer_at(r_point, mu_s_point);
        }
        let extinction = medium.extinction;
        state.radiance += state.transmittance * source * step_integral(extinction, dt);
        state.transmittance *= exp(-extinction * dt);
    }
    return state;
}

fn no_light_yet() -> MarchState {
    return MarchState(Spectrum4(0.0), Spectrum4(1.0));
}

// Distance from a ray's start in the atmosphere to the ground or the top (km).
fn length_inside(start: CameraInAtmosphere) -> Length {
    let mu = clamp_cosine(start.r_mu / start.r);
    return distance_to_nearest_boundary(start.r, mu, ray_intersects_ground(start.r, mu));
}

// (c) The whole view ray from its start to the ground or the top.
fn radiance_from_march(start: CameraInAtmosphere, view: vec3<f32>, sun: vec3<f32>, steps: u32, with_transfer: bool) -> Spectrum4 {
    return march_interval(start.position, view, sun, 0.0, length_inside(start), steps, with_transfer, no_light_yet()).radiance;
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
    var v = f32();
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
    var zenith_angle = Angle();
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
    if (kind == TECHNIQUE_TABLES) {
        return sky_radiance(camera_km, view, sun, no_alpha_extrapolation()).radiance;
    }
    let start = enter_atmosphere(camera_km, view);
    if (!start.inside) {
        return Spectrum4(0.0);
    }
    var radiance = Spectrum4();
    switch kind {
        case TECHNIQUE_MARCH_TRANSFER: { radiance = radiance_from_march(start, view, sun, technique.view_steps, true); }
        case TECHNIQUE_MARCH_SINGLE: { radiance = radiance_from_march(start, view, sun, technique.view_steps, false); }
        default: { radiance = radiance_from_nested_samples(start, view, sun, technique.view_steps, technique.light_steps); }
    }
    return max(radiance * atmosphere.solar_irradiance, Spectrum4(0.0));
}

// ---------------------------------------------------------------------------------------------
// Aerial perspective.

// A frustum: the pinhole camera of the frame mode, or, in the list mode, one at `camera_km`
// looking along `forward` (the volume's ray: every ray of a volume has its camera and direction)
// with the frame's field of view and aspect, its up toward the local zenith.
struct Frustum {
    camera_km: vec3<f32>,
    forward: vec3<f32>,
    right: vec3<f32>,
    up: vec3<f32>,
}

fn volume_frustum(camera_km: vec3<f32>, forward: vec3<f32>) -> Frustum {
    if (technique.width > 0u) {
        return Frustum(technique.camera_km, technique.forward, technique.right, technique.up);
    }
    let zenith = normalize(select(vec3<f32>(0.0, 0.0, 1.0), camera_km, dot(camera_km, camera_km) > 0.0));
    var right = cross(forward, zenith);
    if (dot(right, right) < 1e-12) {
        right = cross(forward, select(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0, 1.0, 0.0), abs(forward.x) > 0.9));
    }
    right = normalize(right);
    return Frustum(camera_km, forward, right, cross(right, forward));
}

// The direction through normalised device coordinates `ndc` (x right, y down, both in [−1, 1]).
fn frustum_direction(frustum: Frustum, ndc: vec2<f32>) -> vec3<f32> {
    return normalize(frustum.forward + frustum.right * (ndc.x * technique.tan_half_fov * technique.aspect) - frustum.up * (ndc.y * technique.tan_half_fov));
}

// The inverse of frustum_direction: screen coordinates in [0, 1] (texel centres at (i + ½)/n).
fn frustum_screen(frustum: Frustum, view: vec3<f32>) -> vec2<f32> {
    let depth = max(dot(view, frustum.forward), 1e-6);
    let ndc = vec2<f32>(dot(view, frustum.right) / (depth * technique.tan_half_fov * technique.aspect), -dot(view, frustum.up) / (depth * technique.tan_half_fov));
    return 0.5 * (ndc + vec2<f32>(1.0));
}

fn aerial_froxel_index(volume: u32, froxel: vec3<u32>) -> u32 {
    let size = technique.aerial_volume_size;
    return 2u * (volume * size.x * size.y * size.z + index_3d(froxel, size.x, size.y));
}

// (b) Builds column (x, y) of aerial-perspective volume `volume`: the march of (c) with Ψ along
// the column's direction, `view_steps` steps per slice, slice k holding the light between the
// camera and depth (k + 1)·Δ, Δ = aerial_depth_km / slices. Where the column leaves the
// atmosphere or meets the ground the light stops growing; from space it starts where the
// column enters.
fn build_aerial_column(column: vec2<u32>, volume: u32) {
    let size = technique.aerial_volume_size;
    let frustum = volume_frustum(probe_rays[volume].camera_km.xyz, probe_rays[volume].view.xyz);
    let sun = select(probe_rays[volume].sun.xyz, technique.sun_direction, technique.width > 0u);
    let ndc = (vec2<f32>(column) + vec2<f32>(0.5)) / vec2<f32>(size.xy) * 2.0 - vec2<f32>(1.0);
    let view = frustum_direction(frustum, ndc);
    let start = enter_atmosphere(frustum.camera_km, view);
    let entry = select(0.0, start.entry_distance, start.inside);
    let exit = select(0.0, entry + length_inside(start), start.inside);
    let slice_km = technique.aerial_depth_km / f32(max(size.z, 1u));
    var state = no_light_yet();
    for (var slice = 0u; slice < size.z; slice++) {
        // This slice's stretch of the ray inside the atmosphere, as distances from the camera.
        let from_km = clamp(f32(slice) * slice_km, entry, exit);
        let to_km = clamp(f32(slice + 1u) * slice_km, entry, exit);
        state = march_interval(start.position, view, sun, from_km - entry, to_km - entry, technique.view_steps, true, state);
        let index = aerial_froxel_index(volume, vec3<u32>(column, slice));
        radiance_out[index] = max(state.radiance * atmosphere.solar_irradiance, Spectrum4(0.0));
        radiance_out[index + 1u] = state.transmittance;
    }
}

// (b) The light between the camera and the point at `distance_km` along `view` from volume
// `volume` (in the list mode, the volume of the ray from `camera_km` along `view`): bilinear across the frustum, linear in depth between the slices, and from no light
// at the camera to slice 0 before it; clamped to the last slice beyond the volume.
fn aerial_from_volume(volume: u32, camera_km: vec3<f32>, view: vec3<f32>, distance_km: Length) -> SkySample {
    let size = technique.aerial_volume_size;
    let screen = frustum_screen(volume_frustum(camera_km, view), view);
    let x = linear_taps(screen.x, size.x);
    let y = linear_taps(screen.y, size.y);
    let slices = distance_km / (technique.aerial_depth_km / f32(max(size.z, 1u)));
    var near_slice = 0u;
    var far_slice = 0u;
    var far_weight = clamp(slices, 0.0, 1.0);
    var near_is_camera = true;
    if (slices >= 1.0) {
        near_is_camera = false;
        near_slice = min(u32(floor(slices)) - 1u, size.z - 1u);
        far_slice = min(near_slice + 1u, size.z - 1u);
        far_weight = select(slices - floor(slices), 0.0, near_slice == far_slice);
    }
    var radiance = Spectrum4(0.0);
    var transmittance = Spectrum4(0.0);
    for (var corner = 0u; corner < 4u; corner++) {
        let column = vec2<u32>(select(x.first, x.second, (corner & 1u) == 1u), select(y.first, y.second, corner >= 2u));
        let weight = select(1.0 - x.weight, x.weight, (corner & 1u) == 1u) * select(1.0 - y.weight, y.weight, corner >= 2u);
        let far = aerial_froxel_index(volume, vec3<u32>(column, far_slice));
        var near_radiance = Spectrum4(0.0);
        var near_transmittance = Spectrum4(1.0);
        if (!near_is_camera) {
            let near = aerial_froxel_index(volume, vec3<u32>(column, near_slice));
            near_radiance = aerial_volume[near];
            near_transmittance = aerial_volume[near + 1u];
        }
        radiance += weight * mix(near_radiance, aerial_volume[far], far_weight);
        transmittance += weight * mix(near_transmittance, aerial_volume[far + 1u], far_weight);
    }
    return SkySample(radiance, transmittance);
}

// The light between the camera and the point at `distance_km` along `view`, by `kind`; for
// TECHNIQUE_AERIAL_VOLUME from volume `volume`.
fn aerial_light(kind: u32, camera_km: vec3<f32>, view: vec3<f32>, sun: vec3<f32>, distance_km: Length, volume: u32) -> SkySample {
    switch kind {
        case TECHNIQUE_TABLES_TO_POINT: { return aerial_perspective_from_ends(camera_km, camera_km + view * distance_km, sun, no_alpha_extrapolation()); }
        case TECHNIQUE_DENSITY_MARCH_TO_POINT: {
            let stretch = aerial_stretch(camera_km, camera_km + view * distance_km);
            if (!stretch.inside) {
                return SkySample(Spectrum4(0.0), Spectrum4(1.0));
            }
            let steps = select(technique.view_steps, aerial_march_steps(stretch.d), technique.view_steps == 0u);
            return SkySample(inscatter_marched(stretch, sun, steps), transmittance_along(stretch.start.r, stretch.mu, stretch.d, stretch.ground));
        }
        case TECHNIQUE_AERIAL_VOLUME: { return aerial_from_volume(volume, camera_km, view, distance_km); }
        default: {
            let start = enter_atmosphere(camera_km, view);
            if (!start.inside) {
                return SkySample(Spectrum4(0.0), Spectrum4(1.0));
            }
            let inside = clamp(distance_km - start.entry_distance, 0.0, length_inside(start));
            let state = march_interval(start.position, view, sun, 0.0, inside, technique.view_steps, true, no_light_yet());
            return SkySample(max(state.radiance * atmosphere.solar_irradiance, Spectrum4(0.0)), state.transmittance);
        }
    }
}

fn is_aerial(kind: u32) -> bool {
    return kind == TECHNIQUE_TABLES_TO_POINT || kind == TECHNIQUE_MARCH_TO_POINT || kind == TECHNIQUE_AERIAL_VOLUME || kind == TECHNIQUE_DENSITY_MARCH_TO_POINT;
}

// ---------------------------------------------------------------------------------------------
// Dispatch.

// Texel (x, y) of sky-view table z, for the camera and sun of probe_rays[z].
fn build_sky_view_texel(id: vec3<u32>) {
    let size = technique.sky_view_size;
    if (id.x >= size.x || id.y >= size.y || id.z >= technique.ray_count) {
        return;
    }
    let camera_km = probe_rays[id.z].camera_km.xyz;
    let sun = probe_rays[id.z].sun.xyz;
    let r = max(length(camera_km), atmosphere.bottom_radius_km);
    let view = sky_view_direction(r, id.xy, sky_view_frame(camera_km, sun));
    radiance_out[id.z * size.x * size.y + index_2d(id.xy, size.x)] = technique_radiance(TECHNIQUE_MARCH_TRANSFER, camera_km, view, sun);
}

// Pixel (x, y) of the frame. The aerial-perspective techniques take the point at the volume's
// depth or where the pixel's ray leaves the atmosphere or meets the ground, whichever is nearer,
// in front of a grey surface.
fn shade_pixel(pixel: vec2<u32>) {
    if (pixel.x >= technique.width || pixel.y >= technique.height) {
        return;
    }
    let ndc = (vec2<f32>(pixel) + vec2<f32>(0.5)) / vec2<f32>(f32(technique.width), f32(technique.height)) * 2.0 - vec2<f32>(1.0);
    let camera_km = technique.camera_km;
    let sun = technique.sun_direction;
    let view = frustum_direction(Frustum(camera_km, technique.forward, technique.right, technique.up), ndc);
    var radiance = Spectrum4();
    if (technique.technique == TECHNIQUE_SKY_VIEW) {
        radiance = radiance_from_sky_view(0u, camera_km, view, sun);
    } else if (is_aerial(technique.technique)) {
        let start = enter_atmosphere(camera_km, view);
        let boundary = select(0.0, start.entry_distance + length_inside(start), start.inside);
        let light = aerial_light(technique.technique, camera_km, view, sun, min(technique.aerial_depth_km, boundary), 0u);
        radiance = light.radiance + light.transmittance * FRAME_SURFACE_RADIANCE;
    } else {
        radiance = technique_radiance(technique.technique, camera_km, view, sun);
    }
    radiance_out[pixel.x + technique.width * pixel.y] = radiance;
}

// Ray `index` of the list; the aerial-perspective techniques write two texels a ray,
// in-scattering and transmittance.
fn shade_ray(index: u32) {
    let ray = probe_rays[index];
    let kind = technique.technique;
    if (kind == TECHNIQUE_SKY_VIEW) {
        radiance_out[index] = radiance_from_sky_view(u32(ray.camera_km.w), ray.camera_km.xyz, ray.view.xyz, ray.sun.xyz);
    } else if (is_aerial(kind)) {
        let light = aerial_light(kind, ray.camera_km.xyz, ray.view.xyz, ray.sun.xyz, ray.view.w, u32(ray.camera_km.w));
        radiance_out[2u * index] = light.radiance;
        radiance_out[2u * index + 1u] = light.transmittance;
    } else {
        radiance_out[index] = technique_radiance(kind, ray.camera_km.xyz, ray.view.xyz, ray.sun.xyz);
    }
}

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if (technique.technique == TECHNIQUE_SKY_VIEW_BUILD) {
        build_sky_view_texel(id);
        return;
    }
    if (technique.technique == TECHNIQUE_AERIAL_VOLUME_BUILD) {
        // Column (x, y) of volume z: probe_rays[z] in the list mode, the frame's in the frame mode.
        let size = technique.aerial_volume_size;
        if (id.x < size.x && id.y < size.y && id.z < max(technique.ray_count, 1u)) {
            build_aerial_column(id.xy, id.z);
        }
        return;
    }
    if (technique.width > 0u) {
        shade_pixel(id.xy);
        return;
    }
    let index = id.x + RAY_ROW * id.y;
    if (id.x < RAY_ROW && index < technique.ray_count) {
        shade_ray(index);
    }
}
