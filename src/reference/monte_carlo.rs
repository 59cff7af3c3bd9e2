//! Monte Carlo path tracing in f64: the reference's method for multiple scattering, independent
//! of any table parameterisation, with a standard error for every answer.
//!
//! Paths are traced backward from the camera, one channel at a time. Free flights are sampled
//! by delta tracking (Woodcock) against the majorant `Σ_i β_ext,i`, which bounds the extinction
//! everywhere because every profile's density is clamped to [0, 1]. At each real collision the
//! path's weight is multiplied by the local single-scattering albedo, and the sun is sampled
//! explicitly (next-event estimation) with its transmittance computed by quadrature; the next
//! direction is drawn from the phase function of a constituent chosen in proportion to its
//! local scattering coefficient, so the sampling pdf is the mixture phase function and the
//! weight stays unchanged. The ground is Lambertian: explicit sun sampling with `ρ/π · μs`,
//! continuation in a cosine-weighted direction with weight × ρ. A collision or a ground bounce
//! is one scattering order, as in Bruneton 2017's order-by-order scheme (light reflected by the
//! ground once and scattered once is order 2).

use super::geometry::{atmosphere_segment, clamp_above_ground, sun_hidden_by_planet, Segment};
use super::rng::Rng;
use super::{altitude_m, sun_transmittance};
use crate::atmosphere::{Atmosphere, PhaseFunction};
use glam::DVec3;
use rayon::prelude::*;
use std::f64::consts::PI;

/// Relative tolerance of the sun transmittance at each path vertex; far below the Monte Carlo
/// noise.
const VERTEX_SUN_TOLERANCE: f64 = 1e-7;
/// Orders past which a path is cut regardless (only reached by pathological, conservative and
/// extremely thick atmospheres).
const ORDER_CAP: u32 = 100_000;
/// Paths are traced in this many independent batches (each with its own random stream), so
/// the answer is the same for any number of threads.
const BATCHES: u32 = 64;

/// Monte Carlo settings.
#[derive(Clone, Copy, Debug)]
pub struct MonteCarloSettings {
    /// Paths per channel (the first round, when `target_relative_error` is set).
    pub paths: u32,
    /// When set, rounds of 4× more paths are added until the standard error is below this
    /// fraction of the radiance in every channel (the Monte Carlo mean plus the caller's
    /// deterministic part, see [`scattered_radiance_to_target`]), or `max_paths` is reached.
    pub target_relative_error: Option<f64>,
    /// Most paths per channel with a target.
    pub max_paths: u32,
    /// Highest scattering order counted; `None`: every order (paths end when they leave).
    pub max_order: Option<u32>,
    /// Seed of the random numbers (the same seed, the same answer).
    pub seed: u64,
}

impl Default for MonteCarloSettings {
    fn default() -> Self {
        MonteCarloSettings {
            paths: 20_000,
            target_relative_error: None,
            max_paths: 20_000,
            max_order: None,
            seed: 0x5EED,
        }
    }
}

/// A Monte Carlo answer per channel: the mean and its standard error.
#[derive(Clone, Debug, PartialEq)]
pub struct MonteCarloEstimate {
    /// The mean per channel.
    pub mean: Vec<f64>,
    /// Its standard error per channel.
    pub standard_error: Vec<f64>,
}

/// Where a free flight ends.
enum FlightEnd {
    Medium(f64),
    Ground(f64),
    Escaped,
}

/// Samples the distance to the next real collision on `segment` by delta tracking.
fn sample_flight(
    atmosphere: &Atmosphere,
    channel: usize,
    origin: DVec3,
    direction: DVec3,
    segment: Segment,
    majorant: f64,
    rng: &mut Rng,
) -> FlightEnd {
    let boundary = || {
        if segment.hits_ground {
            FlightEnd::Ground(segment.end_m)
        } else {
            FlightEnd::Escaped
        }
    };
    if majorant <= 0.0 {
        return boundary();
    }
    let mut distance = segment.start_m;
    loop {
        distance += -(1.0 - rng.uniform()).ln() / majorant;
        if distance >= segment.end_m {
            return boundary();
        }
        let altitude = altitude_m(atmosphere, (origin + direction * distance).length());
        let extinction: f64 = atmosphere
            .constituents
            .iter()
            .map(|constituent| {
                constituent.profile.density_at(altitude)
                    * (constituent.scattering_per_m[channel]
                        + constituent.absorption_per_m[channel])
            })
            .sum();
        if rng.uniform() * majorant < extinction {
            return FlightEnd::Medium(distance);
        }
    }
}

/// Cosine of a scattering angle drawn from `phase`.
pub fn sample_phase_cosine(phase: PhaseFunction, rng: &mut Rng) -> f64 {
    let henyey_greenstein = |g: f64, rng: &mut Rng| {
        let xi = rng.uniform();
        if g.abs() < 1e-4 {
            2.0 * xi - 1.0
        } else {
            let fraction = (1.0 - g * g) / (1.0 - g + 2.0 * g * xi);
            ((1.0 + g * g - fraction * fraction) / (2.0 * g)).clamp(-1.0, 1.0)
        }
    };
    match phase {
        PhaseFunction::Isotropic => 2.0 * rng.uniform() - 1.0,
        PhaseFunction::HenyeyGreenstein { g } => henyey_greenstein(g, rng),
        // Rayleigh ∝ 1 + μ²: isotropic proposals accepted with probability (1 + μ²) / 2.
        PhaseFunction::Rayleigh => loop {
            let mu = 2.0 * rng.uniform() - 1.0;
            if 2.0 * rng.uniform() < 1.0 + mu * mu {
                break mu;
            }
        },
        // Cornette–Shanks = HG × (3/2)(1 + μ²)/(2 + g²): HG proposals accepted with (1 + μ²)/2.
        PhaseFunction::CornetteShanks { g } => loop {
            let mu = henyey_greenstein(g, rng);
            if 2.0 * rng.uniform() < 1.0 + mu * mu {
                break mu;
            }
        },
    }
}

/// A unit vector at angle acos(`cosine`) from `axis`, at a uniformly random azimuth.
pub(crate) fn rotate_about(axis: DVec3, cosine: f64, rng: &mut Rng) -> DVec3 {
    let (tangent, bitangent) = axis.any_orthonormal_pair();
    let sine = (1.0 - cosine * cosine).max(0.0).sqrt();
    let azimuth = 2.0 * PI * rng.uniform();
    (axis * cosine + (tangent * azimuth.cos() + bitangent * azimuth.sin()) * sine).normalize()
}

/// What a path estimates.
#[derive(Clone, Copy, Debug)]
struct PathKind {
    /// Lowest order counted (1 includes single scattering).
    min_order: u32,
    max_order: Option<u32>,
    /// Whether the first segment's ground hit reflects (for fluxes), or ends the path (sky
    /// radiance excludes the ground's own radiance).
    first_ground_hit_reflects: bool,
    /// How far along the first segment the first event may lie (metres): the light scattered
    /// toward the origin by the air within that distance (infinite for the whole ray).
    first_flight_max_m: f64,
}

/// One path's estimate of radiance in `channel` arriving at `origin` from `direction`.
fn trace_path(
    atmosphere: &Atmosphere,
    channel: usize,
    origin: DVec3,
    direction: DVec3,
    sun: DVec3,
    kind: PathKind,
    rng: &mut Rng,
) -> f64 {
    let majorant: f64 = atmosphere
        .constituents
        .iter()
        .map(|constituent| {
            constituent.scattering_per_m[channel] + constituent.absorption_per_m[channel]
        })
        .sum();
    let irradiance = atmosphere.solar_irradiance[channel];
    let max_order = kind.max_order.unwrap_or(ORDER_CAP).min(ORDER_CAP);
    let counts = |order: u32| order >= kind.min_order && order <= max_order;
    let mut position = origin;
    let mut direction = direction;
    let mut weight = 1.0;
    let mut order = 0u32;
    let mut total = 0.0;
    let mut densities = vec![0.0; atmosphere.constituents.len()];
    while let Some(mut segment) = atmosphere_segment(atmosphere, position, direction) {
        if order == 0 && segment.end_m > kind.first_flight_max_m {
            // Past the point the path's first event does not count: as if the ray ended there.
            segment.end_m = kind.first_flight_max_m.max(segment.start_m);
            segment.hits_ground = false;
        }
        match sample_flight(
            atmosphere, channel, position, direction, segment, majorant, rng,
        ) {
            FlightEnd::Escaped => break,
            FlightEnd::Ground(distance) => {
                if order == 0 && !kind.first_ground_hit_reflects {
                    break;
                }
                let normal = (position + direction * distance).normalize();
                let ground = normal * atmosphere.bottom_radius_m;
                order += 1;
                let albedo = atmosphere.ground_albedo[channel];
                let cos_sun = normal.dot(sun);
                if counts(order) && cos_sun > 0.0 && albedo > 0.0 {
                    let to_sun =
                        sun_transmittance(atmosphere, ground, sun, VERTEX_SUN_TOLERANCE)[channel];
                    total += weight * albedo / PI * cos_sun * to_sun * irradiance;
                }
                if order >= max_order || albedo == 0.0 {
                    break;
                }
                weight *= albedo;
                // Cosine-weighted direction about the normal.
                direction = rotate_about(normal, rng.uniform().sqrt(), rng);
                position = ground;
            }
            FlightEnd::Medium(distance) => {
                let point = position + direction * distance;
                let altitude = altitude_m(atmosphere, point.length());
                let mut scattering = 0.0;
                let mut extinction = 0.0;
                for (index, constituent) in atmosphere.constituents.iter().enumerate() {
                    densities[index] = constituent.profile.density_at(altitude);
                    scattering += densities[index] * constituent.scattering_per_m[channel];
                    extinction += densities[index]
                        * (constituent.scattering_per_m[channel]
                            + constituent.absorption_per_m[channel]);
                }
                order += 1;
                if scattering <= 0.0 || extinction <= 0.0 {
                    break;
                }
                weight *= scattering / extinction;
                if counts(order) && !sun_hidden_by_planet(atmosphere, point, sun) {
                    // Mixture phase function toward the sun. Tracing backward, the light arrives
                    // along −sun and leaves along −direction: cos θ = direction · sun.
                    let nu = direction.dot(sun);
                    let phase: f64 = atmosphere
                        .constituents
                        .iter()
                        .zip(&densities)
                        .map(|(constituent, density)| {
                            density
                                * constituent.scattering_per_m[channel]
                                * constituent.phase.evaluate(nu)
                        })
                        .sum::<f64>()
                        / scattering;
                    let to_sun =
                        sun_transmittance(atmosphere, point, sun, VERTEX_SUN_TOLERANCE)[channel];
                    total += weight * phase * to_sun * irradiance;
                }
                if order >= max_order {
                    break;
                }
                // Choose the scatterer, then its phase function.
                let mut pick = rng.uniform() * scattering;
                let mut phase = atmosphere.constituents[0].phase;
                for (constituent, density) in atmosphere.constituents.iter().zip(&densities) {
                    let share = density * constituent.scattering_per_m[channel];
                    if share > 0.0 {
                        phase = constituent.phase;
                        if pick < share {
                            break;
                        }
                        pick -= share;
                    }
                }
                direction = rotate_about(direction, sample_phase_cosine(phase, rng), rng);
                position = point;
            }
        }
        // Russian roulette on low weights keeps converged estimates unbiased and finite.
        if order >= 4 && weight < 0.25 {
            let survival = weight / 0.25;
            if rng.uniform() >= survival {
                break;
            }
            weight /= survival;
        }
    }
    total
}

/// Fewest paths that must score (contribute light) before a sample variance is believed: with
/// fewer, a thin medium that no path has yet scattered in would look converged at zero.
const MIN_SCORING_PATHS: f64 = 100.0;

/// Mean and standard error of samples of `sample(rng)`, in deterministic batches, with rounds
/// of 4× more paths while a target error is set and not met. When fewer than
/// [`MIN_SCORING_PATHS`] paths scored by the end, the standard error is unknown and reported as
/// infinite.
fn estimate(
    settings: MonteCarloSettings,
    stream: u64,
    deterministic_part: f64,
    sample: impl Fn(&mut Rng) -> f64 + Sync,
) -> (f64, f64) {
    let (mut count, mut sum, mut sum_squares, mut scoring) = (0.0, 0.0, 0.0, 0.0);
    let mut round_paths = settings.paths.max(1);
    let mut round = 0u64;
    loop {
        let (round_count, round_sum, round_squares, round_scoring) = estimate_round(
            round_paths,
            settings.seed.wrapping_add(round.wrapping_mul(0x9E37_79B9)),
            stream,
            &sample,
        );
        count += round_count;
        sum += round_sum;
        sum_squares += round_squares;
        scoring += round_scoring;
        let mean = sum / count;
        let variance =
            ((sum_squares / count - mean * mean) * count / (count - 1.0).max(1.0)).max(0.0);
        let standard_error = (variance / count).sqrt();
        let out_of_paths = count >= settings.max_paths as f64;
        let done = match settings.target_relative_error {
            None => true,
            Some(target) => {
                out_of_paths
                    || (scoring >= MIN_SCORING_PATHS
                        && standard_error <= target * (mean + deterministic_part).abs())
            }
        };
        if done {
            let believed = scoring
                >= MIN_SCORING_PATHS
                    .min(settings.max_paths as f64 * 0.01)
                    .max(10.0);
            return (
                mean,
                if believed {
                    standard_error
                } else {
                    f64::INFINITY
                },
            );
        }
        round += 1;
        round_paths = ((count * 3.0) as u32)
            .min(settings.max_paths.saturating_sub(count as u32))
            .max(1);
    }
}

/// Count, sum, sum of squares and number of non-zero samples of `paths` samples, in batches of
/// independent streams.
fn estimate_round(
    paths: u32,
    seed: u64,
    stream: u64,
    sample: &(impl Fn(&mut Rng) -> f64 + Sync),
) -> (f64, f64, f64, f64) {
    let per_batch = paths.div_ceil(BATCHES).max(1);
    let sums: Vec<(f64, f64, u32, u32)> = (0..BATCHES)
        .into_par_iter()
        .map(|batch| {
            let mut rng = Rng::new(
                seed,
                stream
                    .wrapping_mul(BATCHES as u64)
                    .wrapping_add(batch as u64),
            );
            let (mut sum, mut sum_squares, mut scoring) = (0.0, 0.0, 0u32);
            for _ in 0..per_batch {
                let value = sample(&mut rng);
                sum += value;
                sum_squares += value * value;
                scoring += (value != 0.0) as u32;
            }
            (sum, sum_squares, per_batch, scoring)
        })
        .collect();
    (
        sums.iter().map(|entry| entry.2 as f64).sum(),
        sums.iter().map(|entry| entry.0).sum(),
        sums.iter().map(|entry| entry.1).sum(),
        sums.iter().map(|entry| entry.3 as f64).sum(),
    )
}

/// Radiance per channel of scattering orders `min_order` and above (to `settings.max_order`)
/// reaching `camera` from `view_direction`. With `min_order = 2` this is the multiple
/// scattering that completes [`super::single_scattering`].
pub fn scattered_radiance(
    atmosphere: &Atmosphere,
    camera: DVec3,
    view_direction: DVec3,
    sun: DVec3,
    min_order: u32,
    settings: MonteCarloSettings,
) -> MonteCarloEstimate {
    scattered_radiance_to_target(
        atmosphere,
        camera,
        view_direction,
        sun,
        min_order,
        settings,
        &vec![0.0; atmosphere.channel_count()],
    )
}

/// [`scattered_radiance`], with the target error of `settings` taken relative to the whole
/// radiance: the Monte Carlo mean plus `deterministic_part` per channel (the single scattering
/// a caller computed by quadrature).
pub fn scattered_radiance_to_target(
    atmosphere: &Atmosphere,
    camera: DVec3,
    view_direction: DVec3,
    sun: DVec3,
    min_order: u32,
    settings: MonteCarloSettings,
    deterministic_part: &[f64],
) -> MonteCarloEstimate {
    scattered_radiance_within(
        atmosphere,
        camera,
        view_direction,
        sun,
        min_order,
        f64::INFINITY,
        settings,
        deterministic_part,
    )
}

/// [`scattered_radiance_to_target`] of the paths whose first event lies within `max_distance_m`
/// of the camera along the view ray: the light the air between the camera and that point
/// scatters toward it (the in-scattering of an aerial perspective).
#[allow(clippy::too_many_arguments)]
pub fn scattered_radiance_within(
    atmosphere: &Atmosphere,
    camera: DVec3,
    view_direction: DVec3,
    sun: DVec3,
    min_order: u32,
    max_distance_m: f64,
    settings: MonteCarloSettings,
    deterministic_part: &[f64],
) -> MonteCarloEstimate {
    let camera = clamp_above_ground(atmosphere, camera);
    let kind = PathKind {
        min_order,
        max_order: settings.max_order,
        first_ground_hit_reflects: false,
        first_flight_max_m: max_distance_m,
    };
    let (mean, standard_error) = (0..atmosphere.channel_count())
        .map(|channel| {
            estimate(
                settings,
                channel as u64,
                deterministic_part[channel],
                |rng| trace_path(atmosphere, channel, camera, view_direction, sun, kind, rng),
            )
        })
        .unzip();
    MonteCarloEstimate {
        mean,
        standard_error,
    }
}

/// Diffuse flux per channel through a horizontal surface at `position`, arriving from the
/// hemisphere that `facing` points into (`up` at the ground: the downward sky irradiance;
/// `down` at the top: the upward flux leaving the atmosphere), every order from 1, the direct
/// beam excluded: `F = ∫ L |cos θ| dω`, sampled with cosine-weighted directions (`F = π E[L]`).
pub fn diffuse_flux(
    atmosphere: &Atmosphere,
    position: DVec3,
    facing: DVec3,
    sun: DVec3,
    settings: MonteCarloSettings,
) -> MonteCarloEstimate {
    let position = clamp_above_ground(atmosphere, position);
    let kind = PathKind {
        min_order: 1,
        max_order: settings.max_order,
        first_ground_hit_reflects: true,
        first_flight_max_m: f64::INFINITY,
    };
    let (mean, standard_error) = (0..atmosphere.channel_count())
        .map(|channel| {
            let (mean, error) = estimate(settings, 1000 + channel as u64, 0.0, |rng| {
                let direction = rotate_about(facing, rng.uniform().sqrt(), rng);
                trace_path(atmosphere, channel, position, direction, sun, kind, rng)
            });
            (mean * PI, error * PI)
        })
        .unzip();
    MonteCarloEstimate {
        mean,
        standard_error,
    }
}
