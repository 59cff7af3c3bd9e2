// The sky and the aerial perspective from the final tables, as the light pass shades them and
// as the bench's techniques pass measures them (Bruneton 2017: GetSkyRadiance,
// GetSkyRadianceToPoint, GetExtrapolatedSingleMieScattering). Radiance in the atmosphere's solar
// irradiance unit per steradian, lengths in km. The caller passes `alpha`, the scattering
// coefficients table A's alpha channel was made with, which GetExtrapolatedSingleMieScattering
// needs when Mie is folded into alpha.
// #import common/lut_tables.wgsl

// Table A's channels (a) and table B's (b) scattering coefficients at the reference altitude, for
// Bruneton's extrapolation of table B's channels from table A's alpha.
struct AlphaReferenceScattering {
    scattering_a: Spectrum4,
    scattering_b: Spectrum4,
}

// Half-width in μ of the band around the horizon over which in-scattering toward a point is
// interpolated between just above and just below (the horizon guard of Bruneton 2017's
// GetSkyRadianceToPoint): the table's two halves do not meet exactly there.
const HORIZON_GUARD_MU: f32 = 0.004;

// Single scattering of table B from table A's texel: its own table, or Bruneton 2017's
// GetExtrapolatedSingleMieScattering when Mie is folded into alpha.
fn single_mie_of(table_a: vec4<f32>, r: Length, mu: Number, mu_s: Number, nu: Number, ground: bool, alpha: AlphaReferenceScattering) -> Spectrum4 {
    if (lut.mie_in_alpha == 0u) {
        return sample_scattering(TABLE_SINGLE_B, r, mu, mu_s, nu, ground);
    }
    return extrapolated_mie(table_a, alpha);
}

fn extrapolated_mie(table_a: vec4<f32>, alpha: AlphaReferenceScattering) -> Spectrum4 {
    let a = alpha.scattering_a;
    let b = alpha.scattering_b;
    if (table_a.x <= 0.0 || b.x <= 0.0) {
        return Spectrum4(0.0);
    }
    let ratio = table_a.w / table_a.x * (a.x / b.x);
    let per_channel = vec3<f32>(
        select(0.0, table_a.x * ratio * b.x / a.x, a.x > 0.0),
        select(0.0, table_a.y * ratio * b.y / max(a.y, 1e-30), a.y > 0.0),
        select(0.0, table_a.z * ratio * b.z / max(a.z, 1e-30), a.z > 0.0),
    );
    return Spectrum4(per_channel, 0.0);
}

// Radiance scattered toward the camera along the whole view ray from (r, μ, μs, ν): tables A
// and B with their phase functions plus the higher orders, times the solar irradiance.
fn radiance_from_tables(table_a: vec4<f32>, mie: Spectrum4, multiple: Spectrum4, nu: Number) -> Spectrum4 {
    let rayleigh_phase = phase_function(PHASE_RAYLEIGH, 0.0, nu);
    let mie_phase = phase_function(lut.phase_b_kind, lut.phase_b_g, nu);
    let single_a = Spectrum4(table_a.xyz, select(table_a.w, 0.0, lut.mie_in_alpha == 1u));
    return max((single_a * rayleigh_phase + mie * mie_phase + multiple) * atmosphere.solar_irradiance, Spectrum4(0.0));
}

struct SkySample {
    radiance: Spectrum4,
    transmittance: Spectrum4,
}

// Transmittance toward the sun from (r, μs), faded over the sun's disc as it sets behind the
// planet (Bruneton 2017's demo, GetTransmittanceToSun): the share of the disc above the horizon
// taken as a smoothstep over the disc's angular radius.
fn transmittance_to_sun_disc(r: Length, mu_s: Number) -> Spectrum4 {
    let sin_horizon = atmosphere.bottom_radius_km / r;
    let cos_horizon = -safe_sqrt(1.0 - sin_horizon * sin_horizon);
    let radius = atmosphere.sun_angular_radius_rad;
    let visible = smoothstep(-sin_horizon * radius, sin_horizon * radius, mu_s - cos_horizon);
    return transmittance_to_top(r, mu_s) * visible;
}

// Sky radiance along the view ray, direct sun excluded, and the transmittance to where the ray
// leaves the atmosphere or meets the ground (Bruneton 2017, GetSkyRadiance).
fn sky_radiance(camera_km: vec3<f32>, view: vec3<f32>, sun: vec3<f32>, alpha: AlphaReferenceScattering) -> SkySample {
    let start = enter_atmosphere(camera_km, view);
    if (!start.inside) {
        return SkySample(Spectrum4(0.0), Spectrum4(1.0));
    }
    let r = start.r;
    let mu = clamp_cosine(start.r_mu / r);
    let mu_s = clamp_cosine(dot(start.position, sun) / r);
    let nu = clamp_cosine(dot(view, sun));
    let ground = ray_intersects_ground(r, mu);
    var transmittance = transmittance_to_top(r, mu);
    if (ground) {
        transmittance = transmittance_along(r, mu, distance_to_bottom(r, mu), true);
    }
    let table_a = sample_scattering(TABLE_SINGLE_A, r, mu, mu_s, nu, ground);
    let mie = single_mie_of(table_a, r, mu, mu_s, nu, ground, alpha);
    let multiple = sample_scattering(TABLE_DELTA_MULTIPLE, r, mu, mu_s, nu, ground);
    return SkySample(radiance_from_tables(table_a, mie, multiple, nu), transmittance);
}

// In-scattering between (r, μ) and the point at distance d along the ray (km), from the
// difference of the two table lookups S(camera) − T·S(point) (Bruneton 2017,
// GetSkyRadianceToPoint), with the Mie of a sun below the horizon faded out as there.
fn inscatter_to_point(r: Length, mu: Number, mu_s: Number, nu: Number, d: Length, ground: bool, alpha: AlphaReferenceScattering) -> SkySample {
    let transmittance = transmittance_along(r, mu, d, ground);
    let r_p = clamp_radius(safe_sqrt(d * d + 2.0 * r * mu * d + r * r));
    let mu_p = clamp_cosine((r * mu + d) / r_p);
    let mu_s_p = clamp_cosine((r * mu_s + d * nu) / r_p);
    let table_a = sample_scattering(TABLE_SINGLE_A, r, mu, mu_s, nu, ground);
    let table_a_p = sample_scattering(TABLE_SINGLE_A, r_p, mu_p, mu_s_p, nu, ground);
    let multiple = sample_scattering(TABLE_DELTA_MULTIPLE, r, mu, mu_s, nu, ground);
    let multiple_p = sample_scattering(TABLE_DELTA_MULTIPLE, r_p, mu_p, mu_s_p, nu, ground);
    var mie = Spectrum4();
    var table_a_between = vec4<f32>();
    if (lut.mie_in_alpha == 0u) {
        let mie_camera = sample_scattering(TABLE_SINGLE_B, r, mu, mu_s, nu, ground);
        let mie_point = sample_scattering(TABLE_SINGLE_B, r_p, mu_p, mu_s_p, nu, ground);
        mie = max(mie_camera - transmittance * mie_point, Spectrum4(0.0));
        table_a_between = max(table_a - transmittance * table_a_p, vec4<f32>(0.0));
    } else {
        // Alpha holds table B's first channel: its transmittance is the first channel's.
        let transmittance_alpha = vec4<f32>(transmittance.xyz, transmittance.x);
        table_a_between = max(table_a - transmittance_alpha * table_a_p, vec4<f32>(0.0));
        mie = extrapolated_mie(table_a_between, alpha);
    }
    mie *= smoothstep(0.0, 0.01, mu_s);
    let multiple_between = max(multiple - transmittance * multiple_p, Spectrum4(0.0));
    return SkySample(radiance_from_tables(table_a_between, mie, multiple_between, nu), transmittance);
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
        let constituent = atmosphere.constituents[index];
        let density = constituent_density(index, altitude_km);
        let scattering = constituent.scattering_per_km * density;
        medium.extinction += scattering + constituent.absorption_per_km * density;
        medium.scattering += scattering;
        medium.phased_scattering += scattering * phase_function(constituent.phase_kind, constituent.phase_g, nu);
    }
    return medium;
}

// Samples of the aerial perspective's march (aerial_perspective_marched) along a stretch of
// `length_km`: one every AERIAL_MARCH_STEP_KM, at least AERIAL_MARCH_MIN_STEPS and at most
// AERIAL_MARCH_MAX_STEPS.
const AERIAL_MARCH_STEP_KM: f32 = 2.0;
const AERIAL_MARCH_MIN_STEPS: u32 = 4u;
const AERIAL_MARCH_MAX_STEPS: u32 = 16u;

fn aerial_march_steps(length_km: Length) -> u32 {
    return clamp(u32(ceil(length_km / AERIAL_MARCH_STEP_KM)), AERIAL_MARCH_MIN_STEPS, AERIAL_MARCH_MAX_STEPS);
}

// The part of the ray from the camera toward a surface point that lies in the atmosphere: where
// it starts (enter_atmosphere), its direction, zenith cosine there and whether it meets the
// ground, and its length d (km) up to the point, at most to where the ray leaves the atmosphere
// or meets the ground. `inside` is false where no such part is (the point on the camera, or a
// ray from space that misses the atmosphere).
struct AerialStretch {
    start: CameraInAtmosphere,
    view: vec3<f32>,
    mu: Number,
    ground: bool,
    d: Length,
    inside: bool,
}

fn aerial_stretch(camera_km: vec3<f32>, point_km: vec3<f32>) -> AerialStretch {
    let to_point = point_km - camera_km;
    let d_total = length(to_point);
    var stretch = AerialStretch();
    stretch.inside = false;
    if (d_total <= 0.0) {
        return stretch;
    }
    stretch.view = to_point / d_total;
    stretch.start = enter_atmosphere(camera_km, stretch.view);
    if (!stretch.start.inside) {
        return stretch;
    }
    let r = stretch.start.r;
    stretch.mu = clamp_cosine(stretch.start.r_mu / r);
    stretch.ground = ray_intersects_ground(r, stretch.mu);
    stretch.d = clamp(d_total - stretch.start.entry_distance, 0.0, distance_to_nearest_boundary(r, stretch.mu, stretch.ground));
    stretch.inside = true;
    return stretch;
}

// The light scattered toward the camera over `stretch` (from its start, d km along its view),
// marched: the radiative-transfer integral
//   L = ∫₀ᵈ T(0, t) [Σ_c β_s,c ρ_c(h) P_c(ν) T_sun(t) + J_{≥2}(t)] dt · E_sun
// (Bruneton 2017, eq. 3 and 8 without the ground term), single scattering from the atmosphere's
// own profiles and phase functions with the sun's transmittance from the table, the higher
// orders from the orders' scattering density J_{≥2} (the multiple_density table, the very
// source the multiple-scattering table integrates to the atmosphere's edge). Midpoint samples
// over `steps` equal steps, each step's transmittance integrated exactly for the sample's
// extinction (step_integral); T(0, t) to each step from the transmittance table, so that no
// step's error compounds. No difference of two large lookups, which near the horizon and over
// short stretches cancels catastrophically (inscatter_to_point). Radiance in the solar
// irradiance unit per sr.
fn inscatter_marched(stretch: AerialStretch, sun: vec3<f32>, steps: u32) -> Spectrum4 {
    let start = stretch.start;
    let view = stretch.view;
    let d = stretch.d;
    let r = start.r;
    let mu = stretch.mu;
    let ground = stretch.ground;
    let nu = clamp_cosine(dot(view, sun));
    let dt = d / f32(max(steps, 1u));
    var radiance = Spectrum4(0.0);
    for (var step = 0u; step < steps; step++) {
        let t = (f32(step) + 0.5) * dt;
        let point = start.position + view * t;
        let r_t = clamp_radius(length(point));
        let mu_t = clamp_cosine((r * mu + t) / r_t);
        let mu_s_t = clamp_cosine(dot(point, sun) / r_t);
        let medium = medium_at(r_t - atmosphere.bottom_radius_km, nu);
        let higher_orders = sample_scattering(TABLE_DENSITY, r_t, mu_t, mu_s_t, nu, ray_intersects_ground(r_t, mu_t));
        let source = medium.phased_scattering * transmittance_to_sun(r_t, mu_s_t) + higher_orders;
        // T(0, t − dt/2) times the step's own ∫ exp(−β s) ds.
        let to_step = transmittance_along(r, mu, max(t - 0.5 * dt, 0.0), ground);
        radiance += to_step * source * step_integral(medium.extinction, dt);
    }
    return max(radiance * atmosphere.solar_irradiance, Spectrum4(0.0));
}

// The light between the camera and a surface point, marched (inscatter_marched): in-scattering
// and the transmittance from the table.
fn aerial_perspective_marched(camera_km: vec3<f32>, point_km: vec3<f32>, sun: vec3<f32>) -> SkySample {
    let stretch = aerial_stretch(camera_km, point_km);
    if (!stretch.inside) {
        return SkySample(Spectrum4(0.0), Spectrum4(1.0));
    }
    let radiance = inscatter_marched(stretch, sun, aerial_march_steps(stretch.d));
    return SkySample(radiance, transmittance_along(stretch.start.r, stretch.mu, stretch.d, stretch.ground));
}

// The light between the camera and a surface point as the frame shades it: marched where the set
// has the orders' density (aerial_perspective_marched), else from the tables at the stretch's
// two ends (aerial_perspective_from_ends).
fn aerial_perspective(camera_km: vec3<f32>, point_km: vec3<f32>, sun: vec3<f32>, alpha: AlphaReferenceScattering) -> SkySample {
    if (table_absent(ABSENT_MULTIPLE_DENSITY) && !table_absent(ABSENT_MULTIPLE)) {
        return aerial_perspective_from_ends(camera_km, point_km, sun, alpha);
    }
    return aerial_perspective_marched(camera_km, point_km, sun);
}

// The light between the camera and a surface point from the tables at its two ends
// (inscatter_to_point): in-scattering and transmittance, with the horizon guard (values at
// μ_horizon ± HORIZON_GUARD_MU interpolated inside the band).
fn aerial_perspective_from_ends(camera_km: vec3<f32>, point_km: vec3<f32>, sun: vec3<f32>, alpha: AlphaReferenceScattering) -> SkySample {
    let stretch = aerial_stretch(camera_km, point_km);
    if (!stretch.inside) {
        return SkySample(Spectrum4(0.0), Spectrum4(1.0));
    }
    let d = stretch.d;
    let r = stretch.start.r;
    let mu = stretch.mu;
    let mu_s = clamp_cosine(dot(stretch.start.position, sun) / r);
    let nu = clamp_cosine(dot(stretch.view, sun));
    let bottom_ratio = atmosphere.bottom_radius_km / r;
    let mu_horizon = -safe_sqrt(1.0 - bottom_ratio * bottom_ratio);
    // Inside the band, two evaluations (at the band's edges) blended; outside, one. A loop
    // keeps one copy of the lookups in the compiled shader.
    let in_band = abs(mu - mu_horizon) < HORIZON_GUARD_MU;
    let weight_above = clamp((mu - (mu_horizon - HORIZON_GUARD_MU)) / (2.0 * HORIZON_GUARD_MU), 0.0, 1.0);
    var radiance = Spectrum4(0.0);
    let evaluations = select(1u, 2u, in_band);
    for (var evaluation = 0u; evaluation < evaluations; evaluation++) {
        var mu_k = mu;
        var ground_k = stretch.ground;
        var weight = 1.0;
        if (in_band) {
            ground_k = evaluation == 0u;
            mu_k = select(mu_horizon + HORIZON_GUARD_MU, mu_horizon - HORIZON_GUARD_MU, ground_k);
            weight = select(weight_above, 1.0 - weight_above, ground_k);
        }
        radiance += weight * inscatter_to_point(r, mu_k, mu_s, nu, d, ground_k, alpha).radiance;
    }
    return SkySample(radiance, transmittance_along(r, mu, d, stretch.ground));
}
