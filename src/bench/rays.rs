//! The bench's ray set and its f64 reference answers, cached on disk.
//!
//! Rays are (camera altitude, view zenith and azimuth, sun zenith), the sun at azimuth 0. The
//! full set: cameras on the ground, at 1 km, 10 km and 50 km and in space (100 km above the
//! top); sun zenith 0, 30, 60, 75, 85, 90, 92.5 and 95°; view zenith 0, 30, 60, 75, 85 and 89°,
//! below the horizon 100, 130 and 170°, and at the camera's horizon ±0.25°, ±0.5° and ±0.9°
//! (denser near the horizon, where the tables' μ mapping is hardest); view azimuth 0, 60, 120
//! and 180°. The quick set keeps three cameras (ground, 10 km, space), five sun zeniths, every
//! direction class and two azimuths. The ground set is the full set's rays from the cameras on
//! the ground and at 1 km: what a ground-bound camera (`camera.ground_bound`) sees.
//!
//! The aerial rays measure the aerial perspective, the light between the camera and a point:
//! cameras on the ground and at 1 km, view zenith 60, 80, 88, 90 and 92°, view azimuth 0, 90 and
//! 180°, sun zenith 30, 60, 80, 88 and 92°, points 1, 4, 12 and 30 km away (inside Hillaire's
//! 32 km volume), leaving out the rays that would pass below the ground before their point. The
//! quick aerial set: the camera at 1 km, views 70 and 85°, azimuths 0 and 180°, suns 30 and 80°,
//! points 4 and 16 km away.

use crate::atmosphere::Atmosphere;
use crate::reference::geometry::direction_from_angles;
use crate::reference::{radiance, radiance_to_point, ReferenceSettings};
use glam::DVec3;
use rayon::prelude::*;
use std::path::Path;

/// Which ray set.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum RaySet {
    Full,
    Quick,
    Ground,
}

/// One ray of the bench.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BenchRay {
    pub altitude_m: f64,
    pub view_zenith_deg: f64,
    pub view_azimuth_deg: f64,
    pub sun_zenith_deg: f64,
}

/// Zenith angle of the geometric horizon (the ground's tangent) seen from `altitude_m`, degrees:
/// 90° + arccos(R / (R + h)).
pub fn horizon_zenith_deg(atmosphere: &Atmosphere, altitude_m: f64) -> f64 {
    let bottom = atmosphere.bottom_radius_m;
    90.0 + (bottom / (bottom + altitude_m.max(0.0)))
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees()
}

impl BenchRay {
    /// Camera position, metres from the planet's centre (on the z axis).
    pub fn camera(&self, atmosphere: &Atmosphere) -> DVec3 {
        DVec3::new(0.0, 0.0, atmosphere.bottom_radius_m + self.altitude_m)
    }

    pub fn view(&self) -> DVec3 {
        direction_from_angles(
            self.view_zenith_deg.to_radians(),
            self.view_azimuth_deg.to_radians(),
        )
    }

    pub fn sun(&self) -> DVec3 {
        direction_from_angles(self.sun_zenith_deg.to_radians(), 0.0)
    }

    /// Within 1° of the camera's geometric horizon.
    pub fn near_horizon(&self, atmosphere: &Atmosphere) -> bool {
        (self.view_zenith_deg - horizon_zenith_deg(atmosphere, self.altitude_m)).abs() <= 1.0
    }

    /// Sun at or below the horizon (sun zenith 90–95°).
    pub fn twilight(&self) -> bool {
        self.sun_zenith_deg >= 90.0
    }
}

/// One aerial-perspective ray: a bench ray and the distance from its camera to its point.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AerialRay {
    pub ray: BenchRay,
    pub distance_m: f64,
}

/// The aerial rays (module documentation); `quick`: the quick set.
pub fn aerial_rays(atmosphere: &Atmosphere, quick: bool) -> Vec<AerialRay> {
    type Axes<'a> = (&'a [f64], &'a [f64], &'a [f64], &'a [f64], &'a [f64]);
    let (altitudes, zeniths, azimuths, suns, distances_km): Axes = if quick {
        (
            &[1_000.0],
            &[70.0, 85.0],
            &[0.0, 180.0],
            &[30.0, 80.0],
            &[4.0, 16.0],
        )
    } else {
        (
            &[0.0, 1_000.0],
            &[60.0, 80.0, 88.0, 90.0, 92.0],
            &[0.0, 90.0, 180.0],
            &[30.0, 60.0, 80.0, 88.0, 92.0],
            &[1.0, 4.0, 12.0, 30.0],
        )
    };
    let mut rays = Vec::new();
    for &altitude_m in altitudes {
        for &sun_zenith_deg in suns {
            for &view_zenith_deg in zeniths {
                for &view_azimuth_deg in azimuths {
                    for &distance_km in distances_km {
                        let ray = AerialRay {
                            ray: BenchRay {
                                altitude_m,
                                view_zenith_deg,
                                view_azimuth_deg,
                                sun_zenith_deg,
                            },
                            distance_m: crate::units::m_from_km(distance_km),
                        };
                        if !ray.passes_below_ground(atmosphere) {
                            rays.push(ray);
                        }
                    }
                }
            }
        }
    }
    rays
}

impl AerialRay {
    /// The point, metres from the planet's centre.
    pub fn point(&self, atmosphere: &Atmosphere) -> DVec3 {
        self.ray.camera(atmosphere) + self.ray.view() * self.distance_m
    }

    /// Whether the stretch from the camera to the point dips below the ground (by more than a
    /// millimetre: a horizontal ray from the ground only touches it).
    pub fn passes_below_ground(&self, atmosphere: &Atmosphere) -> bool {
        let camera = self.ray.camera(atmosphere);
        let view = self.ray.view();
        let nearest = (-camera.dot(view)).clamp(0.0, self.distance_m);
        (camera + view * nearest).length() < atmosphere.bottom_radius_m - 1e-3
    }
}

/// The rays of `set` for `atmosphere` (the horizon rays depend on its radius).
pub fn ray_set(atmosphere: &Atmosphere, set: RaySet) -> Vec<BenchRay> {
    let full_suns: &[f64] = &[0.0, 30.0, 60.0, 75.0, 85.0, 90.0, 92.5, 95.0];
    let full_azimuths: &[f64] = &[0.0, 60.0, 120.0, 180.0];
    let (altitudes, suns, azimuths): (&[f64], &[f64], &[f64]) = match set {
        RaySet::Full => (
            &[0.0, 1_000.0, 10_000.0, 50_000.0, 160_000.0],
            full_suns,
            full_azimuths,
        ),
        RaySet::Ground => (
            &[0.0, crate::scene::GROUND_BOUND_MAX_ALTITUDE_M],
            full_suns,
            full_azimuths,
        ),
        RaySet::Quick => (
            &[0.0, 10_000.0, 160_000.0],
            &[30.0, 60.0, 85.0, 90.0, 95.0],
            &[0.0, 120.0],
        ),
    };
    let mut rays = Vec::new();
    for &altitude_m in altitudes {
        let horizon = horizon_zenith_deg(atmosphere, altitude_m);
        let mut zeniths: Vec<f64> = vec![0.0, 30.0, 60.0, 75.0, 85.0, 89.0, 100.0, 130.0, 170.0];
        let offsets: &[f64] = match set {
            RaySet::Full | RaySet::Ground => &[-0.9, -0.5, -0.25, 0.25, 0.5, 0.9],
            RaySet::Quick => &[-0.5, 0.5],
        };
        zeniths.extend(offsets.iter().map(|offset| horizon + offset));
        for &sun_zenith_deg in suns {
            for &view_zenith_deg in &zeniths {
                for &view_azimuth_deg in azimuths {
                    rays.push(BenchRay {
                        altitude_m,
                        view_zenith_deg,
                        view_azimuth_deg,
                        sun_zenith_deg,
                    });
                }
            }
        }
    }
    rays
}

/// The reference's answer for one ray, RGB-or-more channels. Non-finite values (the undefined
/// relative error of an empty segment) are stored as JSON null and read back as NaN.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ReferenceAnswer {
    /// Radiance per channel, in the atmosphere's irradiance unit per steradian, the direct sun
    /// excluded.
    #[serde(with = "non_finite_as_null")]
    pub radiance: Vec<f64>,
    /// One standard error of `radiance`.
    #[serde(with = "non_finite_as_null")]
    pub radiance_error: Vec<f64>,
    /// Camera to where the ray leaves the atmosphere or meets the ground.
    #[serde(with = "non_finite_as_null")]
    pub transmittance: Vec<f64>,
}

/// Lists of f64 with NaN and infinities as null (JSON has no such numbers).
mod non_finite_as_null {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(values: &[f64], serializer: S) -> Result<S::Ok, S::Error> {
        values
            .iter()
            .map(|value| value.is_finite().then_some(*value))
            .collect::<Vec<Option<f64>>>()
            .serialize(serializer)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(deserializer: D) -> Result<Vec<f64>, D::Error> {
        Ok(Vec::<Option<f64>>::deserialize(deserializer)?
            .into_iter()
            .map(|value| value.unwrap_or(f64::NAN))
            .collect())
    }
}

/// The reference answers for a ray set, as cached.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct ReferenceSet {
    /// What the answers depend on, hashed: the atmosphere, the rays and the accuracy level.
    pub key: String,
    pub accuracy: u32,
    pub rays: Vec<BenchRay>,
    pub answers: Vec<ReferenceAnswer>,
    /// Seconds the reference took when it was computed.
    pub seconds: f64,
}

/// The cache key of (atmosphere, rays, accuracy).
pub fn reference_key(atmosphere: &Atmosphere, rays: &[BenchRay], accuracy: u32) -> String {
    let text = serde_json::to_string(&(atmosphere, rays, accuracy, "skylut bench reference v1"))
        .unwrap_or_default();
    format!("{:016x}", crate::files::fnv1a64(text.as_bytes()))
}

/// The reference answers for `rays`: read from `cache_folder` when a file there has the same key,
/// else computed (in parallel, with a progress bar) and written there atomically.
pub fn reference_answers(
    atmosphere: &Atmosphere,
    rays: &[BenchRay],
    accuracy: u32,
    cache_folder: Option<&Path>,
) -> anyhow::Result<(ReferenceSet, bool)> {
    let key = reference_key(atmosphere, rays, accuracy);
    let settings = ReferenceSettings::with_accuracy(accuracy, None);
    cached_answers(key, accuracy, rays, cache_folder, |index| {
        let ray = &rays[index];
        let answer = radiance(
            atmosphere,
            ray.camera(atmosphere),
            ray.view(),
            ray.sun(),
            settings,
        );
        ReferenceAnswer {
            radiance: answer.radiance,
            radiance_error: answer.radiance_error,
            transmittance: answer.transmittance,
        }
    })
}

/// The reference's aerial perspective of each aerial ray (`reference::radiance_to_point`), as a
/// ray set: `rays` holds the aerial rays' bench rays (so the ray classes apply), each answer's
/// `radiance` the in-scattering between the camera and the point and its `transmittance` the
/// transmittance between them; cached as [`reference_answers`] are.
pub fn aerial_reference_answers(
    atmosphere: &Atmosphere,
    rays: &[AerialRay],
    accuracy: u32,
    cache_folder: Option<&Path>,
) -> anyhow::Result<(ReferenceSet, bool)> {
    let text = serde_json::to_string(&(
        atmosphere,
        rays,
        accuracy,
        "skylut bench aerial reference v1",
    ))
    .unwrap_or_default();
    let key = format!("{:016x}", crate::files::fnv1a64(text.as_bytes()));
    let settings = ReferenceSettings::with_accuracy(accuracy, None);
    let bench_rays: Vec<BenchRay> = rays.iter().map(|ray| ray.ray).collect();
    cached_answers(key, accuracy, &bench_rays, cache_folder, |index| {
        let ray = &rays[index];
        let answer = radiance_to_point(
            atmosphere,
            ray.ray.camera(atmosphere),
            ray.ray.view(),
            ray.ray.sun(),
            ray.distance_m,
            settings,
        );
        ReferenceAnswer {
            radiance: answer.radiance,
            radiance_error: answer.radiance_error,
            transmittance: answer.transmittance,
        }
    })
}

/// The answers cached under `key` in `cache_folder`, or `answer(index)` for each of `rays`
/// computed in parallel with a progress bar and written there atomically.
fn cached_answers(
    key: String,
    accuracy: u32,
    rays: &[BenchRay],
    cache_folder: Option<&Path>,
    answer: impl Fn(usize) -> ReferenceAnswer + Sync,
) -> anyhow::Result<(ReferenceSet, bool)> {
    let path = cache_folder.map(|folder| folder.join(format!("reference-{key}.json")));
    if let Some(path) = &path {
        if let Ok(text) = std::fs::read_to_string(path) {
            match serde_json::from_str::<ReferenceSet>(&text) {
                Ok(set)
                    if set.key == key && set.rays == rays && set.answers.len() == rays.len() =>
                {
                    return Ok((set, true))
                }
                _ => eprintln!(
                    "ignoring the unreadable or stale reference cache {}",
                    path.display()
                ),
            }
        }
    }
    let start = std::time::Instant::now();
    let progress = crate::progress::Progress::new("reference", "rays", Some(rays.len() as u64));
    let answers: Vec<ReferenceAnswer> = (0..rays.len())
        .into_par_iter()
        .map(|index| {
            let value = answer(index);
            progress.inc(1);
            value
        })
        .collect();
    progress.finish();
    let set = ReferenceSet {
        key,
        accuracy,
        rays: rays.to_vec(),
        answers,
        seconds: start.elapsed().as_secs_f64(),
    };
    if let Some(path) = &path {
        if let Some(folder) = path.parent() {
            std::fs::create_dir_all(folder)?;
        }
        crate::files::write_atomically(path, serde_json::to_string(&set)?.as_bytes())?;
    }
    Ok((set, false))
}
