//! The converged f64 CPU reference: radiance and transmittance for any ray, without tables.
//! It is slow, it is the truth the tables are measured against, and it never reads a table.
//!
//! Geometry: the planet's centre is the origin; positions are in metres; directions are unit
//! vectors. Radiance is per channel, in the unit of the atmosphere's solar irradiance per
//! steradian; the direct sun is never part of sky radiance. Methods:
//! - optical depth: adaptive Gauss–Kronrod quadrature (relative tolerance 1e-11) split at layer
//!   boundaries and at the ray's closest approach to the centre;
//! - single scattering: adaptive quadrature of `T(x_c, x) · Σ_i β_s,i d_i(x) P_i(ν) · T_sun(x) · E`
//!   along the view ray, the planet's shadow on the sun ray included (Bruneton 2017 eq. 3 and
//!   its notes; the sun as a collimated beam);
//! - multiple scattering: Monte Carlo path tracing in f64 ([`monte_carlo`]), an independent
//!   method with a reported standard error;
//! - ground irradiance: direct `E μs T_sun` and sky irradiance by Monte Carlo.

pub mod clouds;
pub mod geometry;
pub mod monte_carlo;
pub mod quadrature;
pub mod rng;

use crate::atmosphere::Atmosphere;
use geometry::{atmosphere_segment, clamp_above_ground, sun_hidden_by_planet};
use glam::DVec3;
/// A value with its error estimate.
pub use quadrature::Estimate;

/// Relative tolerance of every optical-depth integral.
pub const OPTICAL_DEPTH_RELATIVE_TOLERANCE: f64 = 1e-11;

/// Altitude (metres above the bottom radius) of a point at distance `radius_m` from the centre.
pub fn altitude_m(atmosphere: &Atmosphere, radius_m: f64) -> f64 {
    radius_m - atmosphere.bottom_radius_m
}

/// Extinction per channel (per metre) at a position, written into `out`.
pub fn extinction_at_position(atmosphere: &Atmosphere, position: DVec3, out: &mut [f64]) {
    extinction_at_altitude(atmosphere, altitude_m(atmosphere, position.length()), out)
}

/// Altitude (metres above the ground) at distance `s` (metres) along the ray from `start` in
/// the unit direction `direction`, as `h₀ + (2 r₀ μ s + s²) / (r(s) + r₀)`: the increment over
/// the start's altitude keeps its relative precision, where `|start + s·direction| − R` would
/// round to the spacing of f64 numbers at the planet's radius (10⁻⁷ m at 10⁹ m) and make the
/// integrand of a thin layer noisy.
pub fn altitude_along_ray_m(
    atmosphere: &Atmosphere,
    start: DVec3,
    direction: DVec3,
    s: f64,
) -> f64 {
    let start_radius = start.length();
    let r_mu = start.dot(direction);
    let increase = 2.0 * r_mu * s + s * s;
    let radius = (start_radius * start_radius + increase).max(0.0).sqrt();
    let denominator = radius + start_radius;
    altitude_m(atmosphere, start_radius)
        + if denominator > 0.0 {
            increase / denominator
        } else {
            0.0
        }
}

/// Extinction per channel (per metre) at `altitude` metres above the ground, written into
/// `out`.
pub fn extinction_at_altitude(atmosphere: &Atmosphere, altitude: f64, out: &mut [f64]) {
    out.iter_mut().for_each(|value| *value = 0.0);
    for constituent in &atmosphere.constituents {
        let density = constituent.profile.density_at(altitude);
        if density > 0.0 {
            for (channel, value) in out.iter_mut().enumerate() {
                *value += density
                    * (constituent.scattering_per_m[channel]
                        + constituent.absorption_per_m[channel]);
            }
        }
    }
}

/// Distances along the segment where the integrand is not smooth or changes on a scale far
/// below the segment's: crossings of every kink altitude of every profile (layer boundaries,
/// clamps) and of its resolution altitudes ([`crate::atmosphere::DensityProfile::resolution_altitudes_m`])
/// where the ray spans more than 16 scale heights of altitude, and the point closest to the centre.
/// Crossings solve `s² + 2 r₀ μ s + (r₀² − r_k²) = 0` with `r₀² − r_k² = (h₀ − h_k)(r₀ + R + h_k)`
/// written in altitudes, so they agree with [`altitude_along_ray_m`] (the integrand's altitude)
/// to its precision rather than to the spacing of f64 numbers at the planet's radius.
pub fn segment_breakpoints(
    atmosphere: &Atmosphere,
    start: DVec3,
    direction: DVec3,
    distance_m: f64,
) -> Vec<f64> {
    let mut points = Vec::new();
    let along = start.dot(direction);
    if -along > 0.0 && -along < distance_m {
        points.push(-along);
    }
    let start_radius = start.length();
    let start_altitude = altitude_m(atmosphere, start_radius);
    // The altitude range the segment covers: its ends and, when it passes it, the closest point.
    let end_altitude = altitude_along_ray_m(atmosphere, start, direction, distance_m);
    let lowest_altitude = if -along > 0.0 && -along < distance_m {
        altitude_along_ray_m(atmosphere, start, direction, -along)
    } else {
        start_altitude.min(end_altitude)
    };
    let altitude_span = start_altitude.max(end_altitude) - lowest_altitude;
    for constituent in &atmosphere.constituents {
        let profile = &constituent.profile;
        let smallest_scale_m = profile
            .layers
            .iter()
            .filter(|layer| layer.exp_term != 0.0 && layer.exp_scale_per_m != 0.0)
            .map(|layer| 1.0 / layer.exp_scale_per_m.abs())
            .fold(f64::INFINITY, f64::min);
        let mut altitudes = profile.kink_altitudes_m();
        if altitude_span > 16.0 * smallest_scale_m {
            altitudes.extend(profile.resolution_altitudes_m());
        }
        for kink_altitude in altitudes {
            let c = (start_altitude - kink_altitude)
                * (start_radius + atmosphere.bottom_radius_m + kink_altitude);
            let discriminant = along * along - c;
            if discriminant < 0.0 {
                continue;
            }
            let q = if along > 0.0 {
                -along - discriminant.sqrt()
            } else {
                -along + discriminant.sqrt()
            };
            let roots = if q == 0.0 { [0.0, 0.0] } else { [q, c / q] };
            for s in roots {
                if s > 0.0 && s < distance_m {
                    points.push(s);
                }
            }
        }
    }
    points
}

/// Optical depth (dimensionless) per channel along the segment from `start` (metres) to
/// `start + distance_m · direction`, `τ = ∫ Σ_i β_ext,i d_i(h(s)) ds`, to the given relative
/// tolerance.
pub fn optical_depth_with_tolerance(
    atmosphere: &Atmosphere,
    start: DVec3,
    direction: DVec3,
    distance_m: f64,
    relative_tolerance: f64,
) -> Vec<Estimate> {
    let channels = atmosphere.channel_count();
    if atmosphere.constituents.is_empty() || !(distance_m > 0.0) {
        return vec![
            Estimate {
                value: 0.0,
                error: 0.0
            };
            channels
        ];
    }
    let breakpoints = segment_breakpoints(atmosphere, start, direction, distance_m);
    quadrature::integrate_channels(
        |s, out| {
            extinction_at_altitude(
                atmosphere,
                altitude_along_ray_m(atmosphere, start, direction, s),
                out,
            )
        },
        channels,
        0.0,
        distance_m,
        &breakpoints,
        relative_tolerance,
        1e-300,
        4096,
    )
}

/// [`optical_depth_with_tolerance`] at the reference tolerance, 1e-11.
pub fn optical_depth(
    atmosphere: &Atmosphere,
    start: DVec3,
    direction: DVec3,
    distance_m: f64,
) -> Vec<Estimate> {
    optical_depth_with_tolerance(
        atmosphere,
        start,
        direction,
        distance_m,
        OPTICAL_DEPTH_RELATIVE_TOLERANCE,
    )
}

/// Optical depth per channel of the vertical column from altitude `from_m` to `to_m` (metres
/// above the ground).
pub fn vertical_optical_depth(atmosphere: &Atmosphere, from_m: f64, to_m: f64) -> Vec<Estimate> {
    let start = DVec3::new(0.0, 0.0, atmosphere.bottom_radius_m + from_m);
    optical_depth(atmosphere, start, DVec3::Z, to_m - from_m)
}

/// Transmittance per channel between two points, `exp(−τ)`; symmetric by construction of the
/// integral, in [0, 1].
pub fn transmittance_between(atmosphere: &Atmosphere, a: DVec3, b: DVec3) -> Vec<f64> {
    let offset = b - a;
    let distance = offset.length();
    if distance == 0.0 {
        return vec![1.0; atmosphere.channel_count()];
    }
    optical_depth(atmosphere, a, offset / distance, distance)
        .iter()
        .map(|depth| (-depth.value).exp())
        .collect()
}

/// Transmittance per channel from `position` along `direction` to where the ray leaves the
/// atmosphere or meets the ground (0 past the ground is never reached: the ray stops there).
pub fn transmittance_along(atmosphere: &Atmosphere, position: DVec3, direction: DVec3) -> Vec<f64> {
    let position = clamp_above_ground(atmosphere, position);
    match atmosphere_segment(atmosphere, position, direction) {
        Some(segment) => optical_depth(
            atmosphere,
            position + direction * segment.start_m,
            direction,
            segment.end_m - segment.start_m,
        )
        .iter()
        .map(|depth| (-depth.value).exp())
        .collect(),
        None => vec![1.0; atmosphere.channel_count()],
    }
}

/// Transmittance per channel from `position` toward the sun, to the top of the atmosphere;
/// zero in every channel where the planet hides the sun (a point sun, as Bruneton's single
/// scattering assumes). `relative_tolerance` of the optical depth.
pub fn sun_transmittance(
    atmosphere: &Atmosphere,
    position: DVec3,
    sun_direction: DVec3,
    relative_tolerance: f64,
) -> Vec<f64> {
    if sun_hidden_by_planet(atmosphere, position, sun_direction) {
        return vec![0.0; atmosphere.channel_count()];
    }
    match atmosphere_segment(atmosphere, position, sun_direction) {
        Some(segment) => optical_depth_with_tolerance(
            atmosphere,
            position + sun_direction * segment.start_m,
            sun_direction,
            segment.end_m - segment.start_m,
            relative_tolerance,
        )
        .iter()
        .map(|depth| (-depth.value).exp())
        .collect(),
        None => vec![1.0; atmosphere.channel_count()],
    }
}

/// Scattering coefficient times phase function, summed over constituents, per channel, at a
/// position for scattering-angle cosine `nu` (per metre per steradian).
pub fn scattering_phase_at(atmosphere: &Atmosphere, position: DVec3, nu: f64, out: &mut [f64]) {
    let altitude = altitude_m(atmosphere, position.length());
    out.iter_mut().for_each(|value| *value = 0.0);
    for constituent in &atmosphere.constituents {
        let density = constituent.profile.density_at(altitude);
        if density > 0.0 {
            let phase = constituent.phase.evaluate(nu);
            for (channel, value) in out.iter_mut().enumerate() {
                *value += density * constituent.scattering_per_m[channel] * phase;
            }
        }
    }
}

/// Accuracy settings of the single-scattering quadrature.
#[derive(Clone, Copy, Debug)]
pub struct SingleScatteringSettings {
    /// Relative tolerance of the outer integral along the view ray.
    pub relative_tolerance: f64,
    /// Relative tolerance of the optical depths inside it.
    pub optical_depth_tolerance: f64,
}

impl Default for SingleScatteringSettings {
    fn default() -> Self {
        SingleScatteringSettings {
            relative_tolerance: 1e-7,
            optical_depth_tolerance: 1e-9,
        }
    }
}

/// Single-scattered radiance per channel reaching `camera` from `view_direction` (the
/// direction the camera looks), with the sun in `sun_direction`:
/// `L₁ = ∫ T(c, x) Σ_i β_s,i d_i(x) P_i(v·s) T_sun(x) E ds` over the part of the view ray inside
/// the atmosphere, stopping at the ground. A camera below the ground is moved onto it.
pub fn single_scattering(
    atmosphere: &Atmosphere,
    camera: DVec3,
    view_direction: DVec3,
    sun_direction: DVec3,
    settings: SingleScatteringSettings,
) -> Vec<Estimate> {
    single_scattering_within(
        atmosphere,
        camera,
        view_direction,
        sun_direction,
        f64::INFINITY,
        settings,
    )
}

/// [`single_scattering`] from the part of the view ray within `max_distance_m` of the camera
/// (metres): the single scattering of an aerial perspective toward a point at that distance.
pub fn single_scattering_within(
    atmosphere: &Atmosphere,
    camera: DVec3,
    view_direction: DVec3,
    sun_direction: DVec3,
    max_distance_m: f64,
    settings: SingleScatteringSettings,
) -> Vec<Estimate> {
    let channels = atmosphere.channel_count();
    let camera = clamp_above_ground(atmosphere, camera);
    let Some(segment) = atmosphere_segment(atmosphere, camera, view_direction) else {
        return vec![
            Estimate {
                value: 0.0,
                error: 0.0
            };
            channels
        ];
    };
    let nu = view_direction.dot(sun_direction);
    let entry = camera + view_direction * segment.start_m;
    let length = segment.end_m.min(max_distance_m) - segment.start_m;
    if !(length > 0.0) {
        return vec![
            Estimate {
                value: 0.0,
                error: 0.0
            };
            channels
        ];
    }
    let mut breakpoints = segment_breakpoints(atmosphere, entry, view_direction, length);
    // Where the view ray crosses into the planet's shadow the integrand jumps.
    if let Some(shadow) = shadow_crossing(atmosphere, entry, view_direction, sun_direction, length)
    {
        breakpoints.push(shadow);
    }
    let mut scattering = vec![0.0; channels];
    let mut estimates = quadrature::integrate_channels(
        |s, out| {
            let point = entry + view_direction * s;
            let to_sun = sun_transmittance(
                atmosphere,
                point,
                sun_direction,
                settings.optical_depth_tolerance,
            );
            if to_sun.iter().all(|&value| value == 0.0) {
                out.iter_mut().for_each(|value| *value = 0.0);
                return;
            }
            let to_camera = optical_depth_with_tolerance(
                atmosphere,
                entry,
                view_direction,
                s,
                settings.optical_depth_tolerance,
            );
            scattering_phase_at(atmosphere, point, nu, &mut scattering);
            for channel in 0..channels {
                out[channel] = (-to_camera[channel].value).exp()
                    * scattering[channel]
                    * to_sun[channel]
                    * atmosphere.solar_irradiance[channel];
            }
        },
        channels,
        0.0,
        length,
        &breakpoints,
        settings.relative_tolerance,
        1e-30,
        2048,
    );
    for estimate in &mut estimates {
        estimate.value = estimate.value.max(0.0);
    }
    estimates
}

/// Distance along the segment where it enters or leaves the planet's shadow cylinder (the
/// points whose sun ray grazes the ground), found by bisection on the sign change; `None`
/// without one.
fn shadow_crossing(
    atmosphere: &Atmosphere,
    entry: DVec3,
    direction: DVec3,
    sun_direction: DVec3,
    length: f64,
) -> Option<f64> {
    const STEPS: usize = 64;
    let hidden = |s: f64| sun_hidden_by_planet(atmosphere, entry + direction * s, sun_direction);
    let mut previous = hidden(0.0);
    for step in 1..=STEPS {
        let s = length * step as f64 / STEPS as f64;
        let current = hidden(s);
        if current != previous {
            let (mut lo, mut hi) = (length * (step - 1) as f64 / STEPS as f64, s);
            for _ in 0..80 {
                let middle = 0.5 * (lo + hi);
                if hidden(middle) == previous {
                    lo = middle
                } else {
                    hi = middle
                }
            }
            return Some(0.5 * (lo + hi));
        }
        previous = current;
    }
    None
}

/// Settings of a reference radiance.
#[derive(Clone, Copy, Debug, Default)]
pub struct ReferenceSettings {
    /// The single-scattering quadrature's tolerances.
    pub single: SingleScatteringSettings,
    /// The Monte Carlo of orders 2 and up: paths, error target, orders.
    pub monte_carlo: monte_carlo::MonteCarloSettings,
}

impl ReferenceSettings {
    /// Settings by accuracy level, 0 to 3: the Monte Carlo adds paths until the standard error
    /// of the radiance is under 2 %, 0.5 %, 0.2 % or 0.1 % of it (from 2 000 paths, at most
    /// 20 000, 200 000, 2 000 000 or 20 000 000), and the quadrature tolerances tighten from 1e-5
    /// to 1e-8.
    pub fn with_accuracy(level: u32, max_order: Option<u32>) -> ReferenceSettings {
        let (target, max_paths, tolerance) = match level {
            0 => (0.02, 20_000, 1e-5),
            1 => (0.005, 200_000, 1e-6),
            2 => (0.002, 2_000_000, 1e-7),
            _ => (0.001, 20_000_000, 1e-8),
        };
        ReferenceSettings {
            single: SingleScatteringSettings {
                relative_tolerance: tolerance,
                optical_depth_tolerance: tolerance * 1e-2,
            },
            monte_carlo: monte_carlo::MonteCarloSettings {
                paths: 2_000,
                target_relative_error: Some(target),
                max_paths,
                max_order,
                seed: 0x5EED,
            },
        }
    }
}

/// The reference's answer for one ray, per channel.
#[derive(Clone, Debug)]
pub struct RayRadiance {
    /// Single plus multiple scattering (to the settings' order), the direct sun excluded.
    pub radiance: Vec<f64>,
    /// One standard error of `radiance`: the quadrature's error and the Monte Carlo standard
    /// error, in quadrature.
    pub radiance_error: Vec<f64>,
    /// Single scattering per channel, with its quadrature error.
    pub single: Vec<Estimate>,
    /// Orders 2 and up, with the Monte Carlo's standard error.
    pub multiple: monte_carlo::MonteCarloEstimate,
    /// From the camera to where the view ray leaves the atmosphere or meets the ground.
    pub transmittance: Vec<f64>,
}

/// Sky radiance reaching `camera` (metres from the planet's centre) from `view_direction`, with
/// the sun toward `sun_direction`: single scattering by quadrature, orders 2 and up by Monte
/// Carlo (none when `max_order` is 1).
pub fn radiance(
    atmosphere: &Atmosphere,
    camera: DVec3,
    view_direction: DVec3,
    sun_direction: DVec3,
    settings: ReferenceSettings,
) -> RayRadiance {
    let mut answer = radiance_within(
        atmosphere,
        camera,
        view_direction,
        sun_direction,
        f64::INFINITY,
        settings,
    );
    answer.transmittance = transmittance_along(atmosphere, camera, view_direction);
    answer
}

/// The aerial perspective between `camera` and the point `distance_m` along `view_direction`
/// (metres): the radiance the air in between scatters toward the camera (single scattering by
/// quadrature over that stretch, the higher orders by Monte Carlo paths whose first event lies
/// on it), and in `transmittance` the transmittance from the camera to the point. Equal to
/// L(camera) − T · L(point) for the sky radiances L at both ends, without that difference's
/// noise.
pub fn radiance_to_point(
    atmosphere: &Atmosphere,
    camera: DVec3,
    view_direction: DVec3,
    sun_direction: DVec3,
    distance_m: f64,
    settings: ReferenceSettings,
) -> RayRadiance {
    let mut answer = radiance_within(
        atmosphere,
        camera,
        view_direction,
        sun_direction,
        distance_m,
        settings,
    );
    let camera = clamp_above_ground(atmosphere, camera);
    answer.transmittance =
        transmittance_between(atmosphere, camera, camera + view_direction * distance_m);
    answer
}

/// Scattered radiance from the part of the view ray within `max_distance_m` of the camera; its
/// `transmittance` is left for the caller.
fn radiance_within(
    atmosphere: &Atmosphere,
    camera: DVec3,
    view_direction: DVec3,
    sun_direction: DVec3,
    max_distance_m: f64,
    settings: ReferenceSettings,
) -> RayRadiance {
    let channels = atmosphere.channel_count();
    let single = single_scattering_within(
        atmosphere,
        camera,
        view_direction,
        sun_direction,
        max_distance_m,
        settings.single,
    );
    let multiple = if settings.monte_carlo.max_order == Some(1) {
        monte_carlo::MonteCarloEstimate {
            mean: vec![0.0; channels],
            standard_error: vec![0.0; channels],
        }
    } else {
        let single_values: Vec<f64> = single.iter().map(|estimate| estimate.value).collect();
        monte_carlo::scattered_radiance_within(
            atmosphere,
            camera,
            view_direction,
            sun_direction,
            2,
            max_distance_m,
            settings.monte_carlo,
            &single_values,
        )
    };
    let radiance = (0..channels)
        .map(|channel| single[channel].value + multiple.mean[channel])
        .collect();
    let radiance_error = (0..channels)
        .map(|channel| {
            single[channel]
                .error
                .hypot(multiple.standard_error[channel])
        })
        .collect();
    RayRadiance {
        radiance,
        radiance_error,
        single,
        multiple,
        transmittance: Vec::new(),
    }
}

/// Irradiance on a horizontal ground surface at `ground_point` (moved onto the ground), per
/// channel: the direct sun `E μs T_sun` and the sky's diffuse irradiance (Monte Carlo, with its
/// standard error).
pub fn ground_irradiance(
    atmosphere: &Atmosphere,
    ground_point: DVec3,
    sun_direction: DVec3,
    settings: monte_carlo::MonteCarloSettings,
) -> (Vec<f64>, monte_carlo::MonteCarloEstimate) {
    let normal = ground_point.normalize_or(DVec3::Z);
    let point = normal * atmosphere.bottom_radius_m;
    let cos_sun = normal.dot(sun_direction).max(0.0);
    let to_sun = sun_transmittance(
        atmosphere,
        point,
        sun_direction,
        OPTICAL_DEPTH_RELATIVE_TOLERANCE,
    );
    let direct = (0..atmosphere.channel_count())
        .map(|channel| atmosphere.solar_irradiance[channel] * cos_sun * to_sun[channel])
        .collect();
    (
        direct,
        monte_carlo::diffuse_flux(atmosphere, point, normal, sun_direction, settings),
    )
}
