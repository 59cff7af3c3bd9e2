//! Error of a table set against the reference over the bench's rays: relative radiance error per
//! channel (RMS, 99th percentile, maximum) and relative luminance error, for three classes of
//! rays, and the relative error of the view ray's transmittance.

use super::rays::{BenchRay, ReferenceSet};
use crate::atmosphere::Atmosphere;
use crate::lut::LutData;

/// Rays whose reference radiance is below this (per unit solar irradiance, per steradian) are
/// the night side: left out of relative errors.
pub const DARK_RADIANCE: f64 = 1e-6;

/// Rays whose reference standard error exceeds this fraction of their radiance are left out
/// (the reference cannot judge them).
pub fn noise_limit(accuracy: u32) -> f64 {
    if accuracy == 0 {
        0.03
    } else {
        0.01
    }
}

/// Which rays a figure is over.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RayClass {
    /// Sun above the horizon, view more than 1° from the horizon: the headline figure.
    Main,
    /// View within 1° of the camera's horizon (any sun).
    Horizon,
    /// Sun zenith 90–95°, view more than 1° from the horizon.
    Twilight,
}

impl RayClass {
    pub const ALL: [RayClass; 3] = [RayClass::Main, RayClass::Horizon, RayClass::Twilight];

    pub fn name(&self) -> &'static str {
        match self {
            RayClass::Main => "main",
            RayClass::Horizon => "horizon",
            RayClass::Twilight => "twilight",
        }
    }

    pub fn of(ray: &BenchRay, atmosphere: &Atmosphere) -> RayClass {
        if ray.near_horizon(atmosphere) {
            RayClass::Horizon
        } else if ray.twilight() {
            RayClass::Twilight
        } else {
            RayClass::Main
        }
    }
}

/// Relative errors of one class of rays.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ClassErrors {
    pub rays: usize,
    /// Per channel R, G, B.
    pub rms: [f64; 3],
    pub p99: [f64; 3],
    pub max: [f64; 3],
    pub luminance_rms: f64,
    pub luminance_max: f64,
    /// RMS of the reference's own relative standard error over these rays, worst channel: the
    /// floor under which an error cannot be told from the reference's noise.
    pub reference_noise_rms: f64,
}

impl ClassErrors {
    /// The worst channel's RMS.
    pub fn worst_rms(&self) -> f64 {
        self.rms.iter().copied().fold(0.0, f64::max)
    }

    fn from_samples(channels: &[Vec<f64>; 3], luminance: &[f64], noise: &[f64]) -> ClassErrors {
        let rms = |values: &[f64]| {
            if values.is_empty() {
                f64::NAN
            } else {
                (values.iter().map(|v| v * v).sum::<f64>() / values.len() as f64).sqrt()
            }
        };
        let max = |values: &[f64]| {
            values
                .iter()
                .copied()
                .fold(if values.is_empty() { f64::NAN } else { 0.0 }, f64::max)
        };
        let p99 = |values: &[f64]| {
            if values.is_empty() {
                return f64::NAN;
            }
            let mut sorted = values.to_vec();
            sorted.sort_by(f64::total_cmp);
            // Nearest rank.
            let rank = ((0.99 * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
            sorted[rank - 1]
        };
        ClassErrors {
            rays: luminance.len(),
            rms: std::array::from_fn(|c| rms(&channels[c])),
            p99: std::array::from_fn(|c| p99(&channels[c])),
            max: std::array::from_fn(|c| max(&channels[c])),
            luminance_rms: rms(luminance),
            luminance_max: max(luminance),
            reference_noise_rms: rms(noise),
        }
    }
}

/// Every error figure of one table set.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Errors {
    pub main: ClassErrors,
    pub horizon: ClassErrors,
    pub twilight: ClassErrors,
    /// Relative transmittance error over rays with reference transmittance above 1e-3, every
    /// channel pooled.
    pub transmittance_rms: f64,
    pub transmittance_max: f64,
    /// Rays left out: dark, or too noisy in the reference.
    pub left_out: usize,
}

impl Errors {
    pub fn class(&self, class: RayClass) -> &ClassErrors {
        match class {
            RayClass::Main => &self.main,
            RayClass::Horizon => &self.horizon,
            RayClass::Twilight => &self.twilight,
        }
    }

    /// The headline figure: the worst channel's RMS relative radiance error over the main rays.
    pub fn headline(&self) -> f64 {
        self.main.worst_rms()
    }
}

/// Relative transmittance errors, pooled over rays and channels where the true transmittance
/// exceeds 1e-3 (below, the relative error of a vanishing number says little).
#[derive(Clone, Copy, Debug, Default)]
pub struct TransmittanceErrors {
    squares: f64,
    count: usize,
    pub max: f64,
}

impl TransmittanceErrors {
    /// Adds the first three channels of one ray.
    pub fn add(&mut self, table: [f64; 4], truth: &[f64]) {
        for (channel, &expected) in truth.iter().enumerate().take(3) {
            if expected > 1e-3 {
                let error = (table[channel] - expected).abs() / expected;
                self.squares += error * error;
                self.count += 1;
                self.max = self.max.max(error);
            }
        }
    }

    pub fn rms(&self) -> f64 {
        (self.squares / self.count.max(1) as f64).sqrt()
    }
}

/// Luminance (arbitrary but common scale) of RGB-channel radiance at `wavelengths_nm`, through
/// the CIE functions (`spectrum::luminance`).
fn luminance(wavelengths_nm: &[f64], radiance: &[f64]) -> f64 {
    crate::spectrum::luminance(wavelengths_nm, radiance)
}

/// The errors of `tables` against `reference` (its rays and answers), per ray class.
pub fn measure(tables: &LutData, atmosphere: &Atmosphere, reference: &ReferenceSet) -> Errors {
    measure_answers(atmosphere, reference, |_, ray| {
        let (radiance, transmittance) =
            tables.sky_radiance(ray.camera(atmosphere), ray.view(), ray.sun());
        (radiance, Some(transmittance))
    })
}

/// The errors of a technique's answers against `reference`: `answer(index, ray)` gives the
/// radiance of ray `index` and, where the technique computes it, its transmittance (the
/// transmittance figures are NaN when no ray has one).
pub fn measure_answers(
    atmosphere: &Atmosphere,
    reference: &ReferenceSet,
    answer: impl Fn(usize, &BenchRay) -> ([f64; 4], Option<[f64; 4]>),
) -> Errors {
    let limit = noise_limit(reference.accuracy);
    let wavelengths = &atmosphere.wavelengths_nm[..3.min(atmosphere.wavelengths_nm.len())];
    // Per ray class (main, horizon, twilight): each channel's relative errors, the luminance's,
    // and the reference's relative noise.
    type ChannelSamples = ([Vec<f64>; 3], Vec<f64>, Vec<f64>);
    let mut samples: Vec<ChannelSamples> = (0..3)
        .map(|_| (Default::default(), Vec::new(), Vec::new()))
        .collect();
    let mut transmittance_errors = TransmittanceErrors::default();
    let mut left_out = 0;
    let mut has_transmittance = false;
    for (index, (ray, truth)) in reference.rays.iter().zip(&reference.answers).enumerate() {
        let (radiance, transmittance) = answer(index, ray);
        if let Some(transmittance) = transmittance {
            has_transmittance = true;
            transmittance_errors.add(transmittance, &truth.transmittance);
        }
        let dark = truth
            .radiance
            .iter()
            .take(3)
            .any(|&value| !(value > DARK_RADIANCE));
        let noisy = (0..3)
            .any(|channel| !(truth.radiance_error[channel] <= limit * truth.radiance[channel]));
        if dark || noisy {
            left_out += 1;
            continue;
        }
        let class = RayClass::of(ray, atmosphere) as usize;
        let (channels, luminances, noise) = &mut samples[class];
        for channel in 0..3 {
            channels[channel].push(
                (radiance[channel] - truth.radiance[channel]).abs() / truth.radiance[channel],
            );
        }
        let true_luminance = luminance(wavelengths, &truth.radiance[..3]);
        luminances
            .push((luminance(wavelengths, &radiance[..3]) - true_luminance).abs() / true_luminance);
        noise.push(
            (0..3)
                .map(|channel| truth.radiance_error[channel] / truth.radiance[channel])
                .fold(0.0, f64::max),
        );
    }
    let [main, horizon, twilight] = std::array::from_fn(|class| {
        let (channels, luminances, noise) = &samples[class];
        ClassErrors::from_samples(channels, luminances, noise)
    });
    Errors {
        main,
        horizon,
        twilight,
        transmittance_rms: if has_transmittance {
            transmittance_errors.rms()
        } else {
            f64::NAN
        },
        transmittance_max: if has_transmittance {
            transmittance_errors.max
        } else {
            f64::NAN
        },
        left_out,
    }
}
