//! The aerial-perspective volume on the CPU: the twin of shaders/common/aerial_volume.wgsl and
//! its pass, shaders/render_aerial_volume.wgsl. For a camera inside the atmosphere and a sun,
//! the march of [`LutData::radiance_to_point_marched`] done once per view direction of a grid
//! (view zenith cosine μ, azimuth φ from the sun's) out to the volume's depth, its integrals kept
//! at each distance slice; a stretch's light is then the trilinear interpolation of the grid,
//! each single-scattering integral times its phase at the stretch's own ν. The sizes and the
//! samples per slice are read from the shader, so that the two never differ.

use super::{step_integral, LutData};
use crate::atmosphere::{Atmosphere, PhaseFunction};
use crate::units::{km_from_m, km_from_m_vector, m_from_km};
use glam::DVec3;

const SHADER: &str = "common/aerial_volume.wgsl";

fn shader_u32(name: &str) -> u32 {
    crate::gpu::shader::u32_constant(SHADER, name)
        .unwrap_or_else(|error| panic!("the embedded {SHADER} declares {name}: {error}"))
}

/// Texels of the volume along distance, view zenith cosine and azimuth (x, y, z of its
/// textures): `AERIAL_VOLUME_DISTANCES`, `AERIAL_VOLUME_ZENITHS`, `AERIAL_VOLUME_AZIMUTHS`.
pub fn size() -> [u32; 3] {
    static SIZE: std::sync::OnceLock<[u32; 3]> = std::sync::OnceLock::new();
    *SIZE.get_or_init(|| {
        [
            "AERIAL_VOLUME_DISTANCES",
            "AERIAL_VOLUME_ZENITHS",
            "AERIAL_VOLUME_AZIMUTHS",
        ]
        .map(shader_u32)
    })
}

/// Midpoint samples of the march between two distance slices
/// (`AERIAL_VOLUME_SAMPLES_PER_SLICE`).
pub fn samples_per_slice() -> u32 {
    static SAMPLES: std::sync::OnceLock<u32> = std::sync::OnceLock::new();
    *SAMPLES.get_or_init(|| shader_u32("AERIAL_VOLUME_SAMPLES_PER_SLICE"))
}

/// The camera's frame for the volume (`AerialVolumeFrame`): the zenith at the camera, the sun's
/// horizontal direction and the one across it, the camera's radius, the volume's depth (km) and
/// the ground horizon's zenith cosine.
#[derive(Clone, Copy, Debug)]
struct VolumeFrame {
    up: DVec3,
    toward_sun: DVec3,
    across_sun: DVec3,
    r: f64,
    depth_km: f64,
    mu_horizon: f64,
}

impl VolumeFrame {
    fn new(lut: &LutData, camera_km: DVec3, sun: DVec3) -> VolumeFrame {
        let mapping = &lut.mapping;
        let (bottom, top) = (mapping.bottom_radius_km, mapping.top_radius_km);
        let r = camera_km.length().max(bottom);
        let up = camera_km.normalize();
        let mut horizontal = sun - up * sun.dot(up);
        if horizontal.length_squared() < 1e-12 {
            let any = if up.x.abs() > 0.9 { DVec3::Y } else { DVec3::X };
            horizontal = any - up * any.dot(up);
        }
        let toward_sun = horizontal.normalize();
        let to_horizon = ((r - bottom) * (r + bottom)).max(0.0).sqrt();
        let depth_km = (to_horizon + ((top - bottom) * (top + bottom)).max(0.0).sqrt()).max(1e-6);
        VolumeFrame {
            up,
            toward_sun,
            across_sun: up.cross(toward_sun),
            r,
            depth_km,
            mu_horizon: -to_horizon / r,
        }
    }

    fn unit_from_mu(&self, mu: f64) -> f64 {
        let h = self.mu_horizon;
        if mu >= h {
            0.5 + 0.5 * ((mu - h) / (1.0 - h).max(1e-6)).max(0.0).sqrt()
        } else {
            0.5 - 0.5 * ((h - mu) / (1.0 + h).max(1e-6)).max(0.0).sqrt()
        }
    }

    fn mu_from_unit(&self, u: f64) -> f64 {
        let x = (2.0 * u - 1.0) * (2.0 * u - 1.0);
        if u >= 0.5 {
            self.mu_horizon + x * (1.0 - self.mu_horizon)
        } else {
            self.mu_horizon - x * (1.0 + self.mu_horizon)
        }
    }

    fn direction(&self, mu: f64, phi: f64) -> DVec3 {
        let horizontal = (1.0 - mu * mu).max(0.0).sqrt();
        self.up * mu + (self.toward_sun * phi.cos() + self.across_sun * phi.sin()) * horizontal
    }

    /// (u_d, u_μ, u_φ), each 0–1, of a stretch of length d (km) along the unit `view`.
    fn units(&self, view: DVec3, d: f64) -> [f64; 3] {
        let mu = view.dot(self.up).clamp(-1.0, 1.0);
        let horizontal = view - self.up * mu;
        let cos_phi = if horizontal.length() > 1e-6 {
            (horizontal.dot(self.toward_sun) / horizontal.length()).clamp(-1.0, 1.0)
        } else {
            1.0
        };
        [
            (d / self.depth_km).max(0.0).sqrt().clamp(0.0, 1.0),
            self.unit_from_mu(mu),
            cos_phi.acos() / std::f64::consts::PI,
        ]
    }
}

fn slice_distance(slice: u32, depth_km: f64) -> f64 {
    let u = slice as f64 / (size()[0] - 1) as f64;
    depth_km * u * u
}

/// The three integrals at one texel: single scattering of table A's and of table B's
/// constituents (their phases left out), and the higher orders, per unit solar irradiance.
type Texel = [[f64; 4]; 3];

/// A camera's aerial-perspective volume, made on the CPU as its pass makes it on the GPU.
#[derive(Clone, Debug)]
pub struct AerialVolume {
    frame: VolumeFrame,
    /// x (distance) fastest, then μ, then φ.
    texels: Vec<Texel>,
}

impl LutData {
    /// The aerial-perspective volume of a camera at `camera_m` (metres from the centre) under
    /// the unit `sun`, from this set and its `atmosphere` (whose profiles give single
    /// scattering); None for a camera outside the atmosphere, where the frame marches per pixel.
    /// Needs the orders' density for the higher orders (without it they are left out).
    pub fn aerial_volume(
        &self,
        atmosphere: &Atmosphere,
        camera_m: DVec3,
        sun: DVec3,
    ) -> Option<AerialVolume> {
        let camera_km = km_from_m_vector(camera_m);
        if camera_km.length() > self.mapping.top_radius_km {
            return None;
        }
        let frame = VolumeFrame::new(self, camera_km, sun);
        let [distances, zeniths, azimuths] = size();
        let mut texels = vec![[[0.0; 4]; 3]; (distances * zeniths * azimuths) as usize];
        for azimuth in 0..azimuths {
            for zenith in 0..zeniths {
                let first = ((zenith + zeniths * azimuth) * distances) as usize;
                let column = self.volume_column(atmosphere, &frame, sun, zenith, azimuth);
                texels[first..first + distances as usize].copy_from_slice(&column);
            }
        }
        Some(AerialVolume { frame, texels })
    }

    /// One column of the volume, as one invocation of shaders/render_aerial_volume.wgsl makes
    /// it: the march along view (μ_zenith, φ_azimuth), the integrals at every distance slice.
    fn volume_column(
        &self,
        atmosphere: &Atmosphere,
        frame: &VolumeFrame,
        sun: DVec3,
        zenith: u32,
        azimuth: u32,
    ) -> Vec<Texel> {
        let mapping = &self.mapping;
        let [distances, zeniths, azimuths] = size();
        let samples = samples_per_slice();
        let mu = frame.mu_from_unit(zenith as f64 / (zeniths - 1) as f64);
        let phi = std::f64::consts::PI * azimuth as f64 / (azimuths - 1) as f64;
        let view = frame.direction(mu, phi);
        let nu = view.dot(sun).clamp(-1.0, 1.0);
        let start = frame.up * frame.r;
        let channels = self.channels.min(4);
        let mut texel: Texel = [[0.0; 4]; 3];
        let mut optical_depth = [0.0f64; 4];
        let mut column = vec![texel];
        let mut previous = 0.0;
        for slice in 1..distances {
            let next = slice_distance(slice, frame.depth_km);
            let dt = (next - previous) / samples as f64;
            for sample in 0..samples {
                let t = previous + (sample as f64 + 0.5) * dt;
                let point = start + view * t;
                let radius = point.length();
                if radius > mapping.top_radius_km {
                    continue;
                }
                let r_t = mapping.clamp_radius(radius);
                let mu_t = (point.dot(view) / radius).clamp(-1.0, 1.0);
                let mu_s_t = (point.dot(sun) / radius).clamp(-1.0, 1.0);
                let medium =
                    self.medium_at(atmosphere, m_from_km(r_t - mapping.bottom_radius_km), nu);
                let (to_sun, higher_orders) = self.march_sources(r_t, mu_t, mu_s_t, nu);
                for channel in 0..channels {
                    let extinction = medium.extinction[channel];
                    let weight = (-optical_depth[channel]).exp() * step_integral(extinction, dt);
                    texel[0][channel] += weight * medium.scattering_a[channel] * to_sun[channel];
                    texel[1][channel] += weight * medium.scattering_b[channel] * to_sun[channel];
                    texel[2][channel] += weight * higher_orders[channel];
                    optical_depth[channel] += extinction * dt;
                }
            }
            column.push(texel);
            previous = next;
        }
        column
    }
}

/// Clamp-to-edge linear taps of unit coordinate u over n texels whose centres are at
/// (i + 1/2)/n, as a sampler filters at texcoord_from_unit(u, n): the first texel, the second,
/// and the second's weight.
fn taps(u: f64, n: u32) -> (usize, usize, f64) {
    let coordinate = (u * (n - 1) as f64).clamp(0.0, (n - 1) as f64);
    let first = (coordinate.floor() as usize).min(n as usize - 1);
    let second = (first + 1).min(n as usize - 1);
    (first, second, coordinate - first as f64)
}

impl AerialVolume {
    /// The volume's texels, x (distance) fastest, then μ, then φ: single scattering A, B and
    /// the higher orders at each (what the GPU pass writes into its three textures).
    pub fn texels(&self) -> &[[[f64; 4]; 3]] {
        &self.texels
    }

    /// The light scattered toward the camera over the stretch to the point `distance_m` along
    /// the unit `view` (no ground, no direct sun), in the atmosphere's irradiance unit per
    /// steradian, and its transmittance, as the frame reads them from its volume
    /// (`frame_aerial_perspective` in shaders/render.wgsl). `lut` is the set the volume was
    /// made from; the camera is the volume's.
    pub fn radiance_to_point(
        &self,
        lut: &LutData,
        view: DVec3,
        sun: DVec3,
        distance_m: f64,
    ) -> ([f64; 4], [f64; 4]) {
        let mapping = &lut.mapping;
        let frame = &self.frame;
        let (r, mu) = (frame.r, view.dot(frame.up).clamp(-1.0, 1.0));
        let ground = mapping.ray_intersects_ground(r, mu);
        let d =
            km_from_m(distance_m).clamp(0.0, mapping.distance_to_nearest_boundary(r, mu, ground));
        if !(d > 0.0) {
            return ([0.0; 4], [1.0; 4]);
        }
        let [distances, zeniths, azimuths] = size();
        let [u_d, u_mu, u_phi] = frame.units(view, d);
        let (x0, x1, wx) = taps(u_d, distances);
        let (y0, y1, wy) = taps(u_mu, zeniths);
        let (z0, z1, wz) = taps(u_phi, azimuths);
        let at = |x: usize, y: usize, z: usize| {
            &self.texels[x + distances as usize * (y + zeniths as usize * z)]
        };
        let nu = view.dot(sun).clamp(-1.0, 1.0);
        let phases = [
            PhaseFunction::Rayleigh.evaluate(nu),
            lut.phase_b.evaluate(nu),
            1.0,
        ];
        let mut radiance = [0.0; 4];
        for (z, weight_z) in [(z0, 1.0 - wz), (z1, wz)] {
            for (y, weight_y) in [(y0, 1.0 - wy), (y1, wy)] {
                for (x, weight_x) in [(x0, 1.0 - wx), (x1, wx)] {
                    let weight = weight_x * weight_y * weight_z;
                    let texel = at(x, y, z);
                    for (integral, phase) in texel.iter().zip(phases) {
                        for channel in 0..4 {
                            radiance[channel] += weight * phase * integral[channel];
                        }
                    }
                }
            }
        }
        for (channel, value) in radiance.iter_mut().enumerate() {
            *value = (*value * lut.solar_irradiance.get(channel).copied().unwrap_or(0.0)).max(0.0);
        }
        (radiance, lut.transmittance_along(r, mu, d, ground))
    }
}
