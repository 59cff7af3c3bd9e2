//! The cloud layer's reference: Monte Carlo paths in f64 through the CPU twin of the cloud's
//! density (`clouds::noise::CloudField`), the answer the marched layer (shaders/render_clouds.wgsl)
//! is measured against, ray by ray, with a standard error.
//!
//! It computes what the march writes: the light the cloud scatters toward the camera along a
//! view ray, each event weighted by the cloud's transmittance in front of it (the air is the
//! aerial perspective's, outside this term), and the ray's transmittance through the cloud.
//! The light is the sun only: E_sun times the atmosphere's transmittance to the sun (the f64
//! reference's `sun_transmittance`), times the cloud's own toward it; the sky's light and the
//! ground's are not counted, so the march is compared with `ambient = false`.
//!
//! Free flights are sampled by delta tracking (Woodcock) against the majorant
//! `extinction_per_km`, which bounds the density's extinction everywhere; at each real
//! collision the weight is multiplied by the single-scattering albedo and the sun is sampled
//! explicitly (next-event estimation) with the cloud's transmittance toward it by a midpoint
//! quadrature of `step_km`; the next direction is drawn from the two-lobe phase function (a lobe
//! chosen by its weight, then its Henyey–Greenstein cosine), so the weight stays unchanged.
//! A path ends where it leaves the layer's shell or passes the surface the view ray meets.

use super::geometry::sphere_intersections;
use super::monte_carlo::{rotate_about, sample_phase_cosine};
use super::rng::Rng;
use super::sun_transmittance;
use crate::atmosphere::{Atmosphere, PhaseFunction};
use crate::clouds::noise::CloudField;
use crate::scene::Clouds;
use glam::DVec3;
use rayon::prelude::*;

/// Independent batches of paths (each its own random stream), so the answer does not depend
/// on the number of threads.
const BATCHES: u32 = 32;
/// Orders past which a path is cut (only conservative, extremely thick clouds reach it).
const ORDER_CAP: u32 = 20_000;

/// How the reference integrates a cloud ray.
#[derive(Clone, Copy, Debug)]
pub struct CloudReferenceSettings {
    /// Paths per ray.
    pub paths: u32,
    /// Highest scattering order counted (`None`: all).
    pub max_order: Option<u32>,
    /// Step of the midpoint quadratures of the cloud's optical depth (toward the sun at every
    /// event, and along the view ray for its transmittance), km.
    pub step_km: f64,
    /// Seed of the random numbers.
    pub seed: u64,
}

impl Default for CloudReferenceSettings {
    fn default() -> Self {
        CloudReferenceSettings {
            paths: 4096,
            max_order: None,
            step_km: 0.01,
            seed: 0xC10D,
        }
    }
}

/// The reference's answer for one view ray.
#[derive(Clone, Debug, PartialEq)]
pub struct CloudRadiance {
    /// The light the cloud scatters toward the camera, per channel, in the atmosphere's solar
    /// irradiance unit per steradian.
    pub radiance: Vec<f64>,
    /// Its standard error per channel.
    pub standard_error: Vec<f64>,
    /// The view ray's transmittance through the cloud.
    pub transmittance: f64,
}

/// A cloud layer to trace: its density field, phase function and the atmosphere lighting it.
pub struct CloudScene<'a> {
    /// The density, as the GPU has it.
    pub field: &'a CloudField,
    /// The scene's layer (phase lobes, albedo).
    pub clouds: &'a Clouds,
    /// The atmosphere whose transmittance reaches the cloud.
    pub atmosphere: &'a Atmosphere,
}

/// The spans (near, far) of a ray inside the layer's shell before `limit_km`, as the march's
/// `cloud_shell_spans` finds them: at most two, empty ones dropped.
pub fn shell_spans(
    field: &CloudField,
    origin: DVec3,
    direction: DVec3,
    limit_km: f64,
) -> Vec<(f64, f64)> {
    let top = field.layer.top_radius_km as f64;
    let bottom = field.layer.bottom_radius_km as f64;
    let Some((outer_near, outer_far)) = sphere_intersections(origin, direction, top) else {
        return Vec::new();
    };
    let near = outer_near.max(0.0);
    let far = outer_far.min(limit_km);
    if !(near < far) {
        return Vec::new();
    }
    match sphere_intersections(origin, direction, bottom) {
        Some((inner_near, inner_far)) if inner_near < inner_far && inner_far > near => {
            if inner_near <= near {
                if inner_far < far {
                    vec![(inner_far, far)]
                } else {
                    Vec::new()
                }
            } else {
                let mut spans = vec![(near, inner_near.min(far))];
                if inner_far < far {
                    spans.push((inner_far, far));
                }
                spans
            }
        }
        _ => vec![(near, far)],
    }
}

impl CloudScene<'_> {
    fn extinction(&self, point: DVec3) -> f64 {
        self.field
            .extinction([point.x as f32, point.y as f32, point.z as f32]) as f64
    }

    /// The cloud's optical depth from `origin` along `direction` over the shell's spans before
    /// `limit_km`, by the midpoint rule with steps of at most `step_km`.
    pub fn optical_depth(
        &self,
        origin: DVec3,
        direction: DVec3,
        limit_km: f64,
        step_km: f64,
    ) -> f64 {
        let limit_km = self.before_ground(origin, direction, limit_km);
        shell_spans(self.field, origin, direction, limit_km)
            .into_iter()
            .map(|(near, far)| {
                let steps = ((far - near) / step_km).ceil().max(1.0) as usize;
                let step = (far - near) / steps as f64;
                (0..steps)
                    .map(|i| self.extinction(origin + direction * (near + (i as f64 + 0.5) * step)))
                    .sum::<f64>()
                    * step
            })
            .sum()
    }

    /// The two-lobe phase function at scattering-angle cosine `nu`, per steradian.
    fn phase(&self, nu: f64) -> f64 {
        crate::clouds::cloud_phase(self.clouds, 1.0, nu)
    }

    /// `limit_km`, or less where the ray meets the planet's ground sphere first.
    fn before_ground(&self, origin: DVec3, direction: DVec3, limit_km: f64) -> f64 {
        match sphere_intersections(origin, direction, self.field.bottom_radius_km as f64) {
            Some((near, _)) if near >= 0.0 => limit_km.min(near),
            _ => limit_km,
        }
    }

    /// Where a free flight from `origin` along `direction` meets the cloud, by delta tracking
    /// over the shell's spans before the ground and `limit_km`, or None when it leaves them.
    fn sample_collision(
        &self,
        origin: DVec3,
        direction: DVec3,
        limit_km: f64,
        rng: &mut Rng,
    ) -> Option<DVec3> {
        let majorant = self.field.layer.extinction_per_km as f64;
        let limit_km = self.before_ground(origin, direction, limit_km);
        for (near, far) in shell_spans(self.field, origin, direction, limit_km) {
            let mut t = near;
            loop {
                t += -(1.0 - rng.uniform()).ln() / majorant;
                if t >= far {
                    break;
                }
                let point = origin + direction * t;
                if rng.uniform() * majorant < self.extinction(point) {
                    return Some(point);
                }
            }
        }
        None
    }

    /// The sun's light reaching `point` through the atmosphere and the cloud, per channel, per
    /// unit solar irradiance times the solar irradiance.
    fn sunlight(&self, point: DVec3, sun: DVec3, step_km: f64) -> Vec<f64> {
        let atmosphere = self.atmosphere;
        let through_air =
            sun_transmittance(atmosphere, crate::units::m_from_km_vector(point), sun, 1e-6);
        if through_air.iter().all(|t| *t == 0.0) {
            return through_air;
        }
        let through_cloud = (-self.optical_depth(point, sun, f64::INFINITY, step_km)).exp();
        through_air
            .iter()
            .zip(&atmosphere.solar_irradiance)
            .map(|(t, e)| t * e * through_cloud)
            .collect()
    }

    /// A new direction after scattering from `direction`, drawn from the two-lobe phase.
    fn sample_direction(&self, direction: DVec3, rng: &mut Rng) -> DVec3 {
        let clouds = self.clouds;
        let g = if rng.uniform() < clouds.forward_weight {
            clouds.forward_g
        } else {
            clouds.backward_g
        };
        let cosine = sample_phase_cosine(PhaseFunction::HenyeyGreenstein { g }, rng);
        rotate_about(direction, cosine, rng)
    }

    /// One path's estimate of the radiance along the view ray, per channel.
    fn trace(
        &self,
        camera: DVec3,
        view: DVec3,
        sun: DVec3,
        limit_km: f64,
        settings: &CloudReferenceSettings,
        rng: &mut Rng,
    ) -> Vec<f64> {
        let channels = self.atmosphere.channel_count();
        let albedo = self.clouds.single_scattering_albedo;
        let max_order = settings.max_order.unwrap_or(ORDER_CAP).min(ORDER_CAP);
        let mut estimate = vec![0.0; channels];
        let (mut origin, mut direction, mut limit) = (camera, view, limit_km);
        let mut weight = 1.0;
        for _order in 0..max_order {
            let Some(point) = self.sample_collision(origin, direction, limit, rng) else {
                break;
            };
            weight *= albedo;
            let light = self.sunlight(point, sun, settings.step_km);
            let phase = self.phase(direction.dot(sun));
            for (sum, light) in estimate.iter_mut().zip(&light) {
                *sum += weight * phase * light;
            }
            if weight == 0.0 {
                break;
            }
            direction = self.sample_direction(direction, rng);
            origin = point;
            limit = f64::INFINITY;
        }
        estimate
    }

    /// The reference's answer for the view ray from `camera` (km from the planet's centre)
    /// along `view`, up to `limit_km` (the surface it meets), under the sun along `sun`.
    pub fn radiance(
        &self,
        camera: DVec3,
        view: DVec3,
        sun: DVec3,
        limit_km: f64,
        settings: &CloudReferenceSettings,
    ) -> CloudRadiance {
        let channels = self.atmosphere.channel_count();
        let per_batch = settings.paths.div_ceil(BATCHES);
        let batches: Vec<(Vec<f64>, Vec<f64>)> = (0..BATCHES)
            .into_par_iter()
            .map(|batch| {
                let mut rng = Rng::new(settings.seed, batch as u64);
                let mut sum = vec![0.0; channels];
                let mut squares = vec![0.0; channels];
                for _ in 0..per_batch {
                    let path = self.trace(camera, view, sun, limit_km, settings, &mut rng);
                    for channel in 0..channels {
                        sum[channel] += path[channel];
                        squares[channel] += path[channel] * path[channel];
                    }
                }
                (sum, squares)
            })
            .collect();
        let n = (per_batch * BATCHES) as f64;
        let mut radiance = vec![0.0; channels];
        let mut standard_error = vec![0.0; channels];
        for channel in 0..channels {
            let sum: f64 = batches.iter().map(|(sum, _)| sum[channel]).sum();
            let squares: f64 = batches.iter().map(|(_, squares)| squares[channel]).sum();
            let mean = sum / n;
            let variance = (squares / n - mean * mean).max(0.0);
            radiance[channel] = mean;
            standard_error[channel] = (variance / (n - 1.0).max(1.0)).sqrt();
        }
        CloudRadiance {
            radiance,
            standard_error,
            transmittance: (-self.optical_depth(camera, view, limit_km, settings.step_km)).exp(),
        }
    }
}
