//! Spectral bakes against a 40-wavelength reference: how many wavelengths a bake needs for the
//! colour of a sunset. An N-wavelength bake is ⌈N/4⌉ GPU bakes of four channels each; its
//! radiance samples, and the reference's, become CIE XYZ through the 1931 colour-matching
//! functions (`spectrum::spectral_radiance_to_xyz`: linear in wavelength between samples,
//! constant beyond the ends). The RGB bake (680, 550, 440 nm) goes through the same conversion.
//!
//! The spectral earth: the `earth` preset's profiles, phase functions and albedo, with
//! Rayleigh scattering 1.24062·10⁻⁶ (λ in µm)⁻⁴ m⁻¹ (Bruneton 2017's demo; 5.802·10⁻⁶ at 680 nm, the
//! preset's value), a grey aerosol (Ångström exponent 0, as the preset), and the ozone absorption
//! at the tent's peak and the solar irradiance from the 10 nm table of Bruneton 2017's demo
//! (`bruneton2017_spectra_10nm.csv` in the shared data folder, read at run time, interpolated
//! linearly). At 680, 550 and 440 nm it is the `earth` preset.

use super::rays::{reference_answers, BenchRay, ReferenceSet};
use super::BakeTimes;
use crate::atmosphere::{earth, Atmosphere};
use crate::bake::{BakeSettings, Baker};
use crate::gpu::GpuContext;
use crate::lut::LutData;
use crate::spectrum::{interpolate_samples, spectral_radiance_to_xyz, CMF_FIRST_NM, CMF_LAST_NM};
use std::path::{Path, PathBuf};

/// Wavelengths of the reference.
pub const REFERENCE_WAVELENGTHS: usize = 40;

/// The file the spectral earth is read from.
pub const SPECTRA_FILE: &str = "bruneton2017_spectra_10nm.csv";

/// The shared data folder: `SKYLUT_SHARED_DATA`, else `../shared/data` from the working folder
/// or from the crate's folder; `None` where none holds the spectra.
pub fn shared_data_folder() -> Option<PathBuf> {
    let candidates = [
        std::env::var_os("SKYLUT_SHARED_DATA").map(PathBuf::from),
        Some(PathBuf::from("../shared/data")),
        Some(Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data")),
    ];
    candidates
        .into_iter()
        .flatten()
        .find(|folder| folder.join(SPECTRA_FILE).is_file())
}

/// The 10 nm table: wavelength (nm), solar irradiance (W m⁻² nm⁻¹), ozone absorption at the
/// tent's peak (m⁻¹).
#[derive(Clone, Debug)]
pub struct Spectra {
    pub wavelengths_nm: Vec<f64>,
    pub solar_irradiance: Vec<f64>,
    pub ozone_absorption_per_m: Vec<f64>,
}

impl Spectra {
    pub fn load(folder: &Path) -> anyhow::Result<Spectra> {
        let path = folder.join(SPECTRA_FILE);
        let text = std::fs::read_to_string(&path)
            .map_err(|error| anyhow::anyhow!("cannot read {}: {error}", path.display()))?;
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
        let column = |name: &str| {
            header
                .iter()
                .position(|field| field.trim() == name)
                .ok_or_else(|| anyhow::anyhow!("{}: no column {name}", path.display()))
        };
        let (wavelength, solar, ozone) = (
            column("wavelength_nm")?,
            column("solar_irradiance_W_m2_nm")?,
            column("ozone_absorption_coeff_at_peak_1_per_m")?,
        );
        let mut spectra = Spectra {
            wavelengths_nm: Vec::new(),
            solar_irradiance: Vec::new(),
            ozone_absorption_per_m: Vec::new(),
        };
        for (number, line) in lines
            .enumerate()
            .filter(|(_, line)| !line.trim().is_empty())
        {
            let fields: Vec<f64> = line
                .split(',')
                .map(|field| field.trim().parse::<f64>())
                .collect::<Result<_, _>>()
                .map_err(|error| anyhow::anyhow!("{}:{}: {error}", path.display(), number + 2))?;
            let get = |index: usize| {
                fields.get(index).copied().ok_or_else(|| {
                    anyhow::anyhow!("{}:{}: too few fields", path.display(), number + 2)
                })
            };
            spectra.wavelengths_nm.push(get(wavelength)?);
            spectra.solar_irradiance.push(get(solar)?);
            spectra.ozone_absorption_per_m.push(get(ozone)?);
        }
        if spectra.wavelengths_nm.len() < 2 {
            anyhow::bail!("{}: fewer than two wavelengths", path.display());
        }
        Ok(spectra)
    }

    /// The spectral earth at `wavelengths_nm`.
    pub fn earth_at(&self, wavelengths_nm: &[f64]) -> Atmosphere {
        let mut atmosphere = earth();
        let per = |f: &dyn Fn(f64) -> f64| {
            wavelengths_nm
                .iter()
                .map(|&wavelength| f(wavelength))
                .collect::<Vec<f64>>()
        };
        for constituent in &mut atmosphere.constituents {
            let (scattering, absorption) = match constituent.name.as_str() {
                "rayleigh" => (
                    per(&|wavelength| 1.24062e-6 / (wavelength / 1000.0).powi(4)),
                    per(&|_| 0.0),
                ),
                "mie" => (
                    per(&|_| constituent.scattering_per_m[0]),
                    per(&|_| constituent.absorption_per_m[0]),
                ),
                "ozone" => (
                    per(&|_| 0.0),
                    per(&|wavelength| {
                        interpolate_samples(
                            &self.wavelengths_nm,
                            &self.ozone_absorption_per_m,
                            wavelength,
                        )
                    }),
                ),
                _ => continue,
            };
            constituent.scattering_per_m = scattering;
            constituent.absorption_per_m = absorption;
        }
        atmosphere.ground_albedo = per(&|_| atmosphere.ground_albedo[0]);
        atmosphere.solar_irradiance = per(&|wavelength| {
            interpolate_samples(&self.wavelengths_nm, &self.solar_irradiance, wavelength)
        });
        atmosphere.wavelengths_nm = wavelengths_nm.to_vec();
        atmosphere
    }
}

/// The wavelengths of an N-wavelength bake: the RGB preset's for 3, else the centres of N equal
/// bins over 360–830 nm.
pub fn bake_wavelengths(count: usize) -> Vec<f64> {
    if count == 3 {
        return crate::atmosphere::RGB_WAVELENGTHS_NM.to_vec();
    }
    let width = (CMF_LAST_NM - CMF_FIRST_NM) / count as f64;
    (0..count)
        .map(|index| CMF_FIRST_NM + (index as f64 + 0.5) * width)
        .collect()
}

/// Sunset rays: a camera on the ground, the sun at zenith 80–90°, views toward the sun, across
/// and away from it, near the horizon and higher.
pub fn sunset_rays(quick: bool) -> Vec<BenchRay> {
    let suns: &[f64] = if quick {
        &[85.0, 90.0]
    } else {
        &[80.0, 85.0, 88.0, 90.0]
    };
    let views: &[(f64, f64)] = &[
        (0.0, 0.0),
        (60.0, 180.0),
        (85.0, 0.0),
        (85.0, 90.0),
        (85.0, 180.0),
        (88.0, 0.0),
    ];
    let mut rays = Vec::new();
    for &sun_zenith_deg in suns {
        for &(view_zenith_deg, view_azimuth_deg) in views {
            rays.push(BenchRay {
                altitude_m: 0.0,
                view_zenith_deg,
                view_azimuth_deg,
                sun_zenith_deg,
            });
        }
    }
    rays
}

/// Colour error of one N-wavelength bake.
#[derive(Clone, Debug)]
pub struct SpectralMeasured {
    pub wavelengths: usize,
    /// GPU bakes of four channels.
    pub bakes: usize,
    pub bake: BakeTimes,
    pub table_bytes: u64,
    /// Device bytes of one bake of four channels (the bakes run one after another).
    pub device_bytes: u64,
    pub rays: usize,
    /// RMS over rays of the largest relative error of X, Y and Z.
    pub xyz_rms: f64,
    pub xyz_max: f64,
    /// RMS relative luminance (Y) error.
    pub luminance_rms: f64,
    /// RMS distance in CIE 1931 (x, y) chromaticity.
    pub chromaticity_rms: f64,
}

/// The reference for the spectral comparison: the spectral earth at 40 wavelengths over the
/// sunset rays (cached like the main reference).
pub fn spectral_reference(
    spectra: &Spectra,
    quick: bool,
    accuracy: u32,
    cache: Option<&Path>,
) -> anyhow::Result<(Atmosphere, ReferenceSet)> {
    let atmosphere = spectra.earth_at(&bake_wavelengths(REFERENCE_WAVELENGTHS));
    let (set, _) = reference_answers(&atmosphere, &sunset_rays(quick), accuracy, cache)?;
    Ok((atmosphere, set))
}

/// Bakes the spectral earth at `count` wavelengths (`runs` times, medians) with `settings` and
/// measures its colour against `reference`.
pub fn measure(
    context: &GpuContext,
    spectra: &Spectra,
    count: usize,
    settings: &BakeSettings,
    runs: u32,
    reference: &ReferenceSet,
) -> anyhow::Result<SpectralMeasured> {
    let wavelengths = bake_wavelengths(count);
    let atmosphere = spectra.earth_at(&wavelengths);
    let chunks: Vec<std::ops::Range<usize>> = (0..count)
        .step_by(4)
        .map(|first| first..(first + 4).min(count))
        .collect();
    let mut settings = settings.clone();
    // Mie folds into alpha only with three channels or fewer.
    settings.mie_in_alpha &= count <= 3;
    let mut tables = Vec::new();
    let mut totals = Vec::new();
    for run in 0..runs.max(1) {
        let mut total = BakeTimes::default();
        for chunk in &chunks {
            let part = atmosphere.channel_subset(chunk.clone());
            let mut baker = Baker::new(context)?;
            let report = baker.bake(context, &part, &settings)?;
            let steps: super::StepTimings = report
                .runs
                .into_iter()
                .map(|run| (run.step, run.passes))
                .collect();
            let times = super::bake_times(&steps, settings.scattering_orders);
            total.transmittance += times.transmittance;
            total.single_scattering += times.single_scattering;
            total.multiple_scattering += times.multiple_scattering;
            total.transfer += times.transfer;
            total.publish += times.publish;
            total.total += times.total;
            if run == 0 {
                tables.push((chunk.clone(), LutData::read_back(context, &baker, &part)?));
            }
        }
        totals.push(total);
    }
    let pick = |field: fn(&BakeTimes) -> f64| super::median(totals.iter().map(field).collect());
    let bake = BakeTimes {
        transmittance: pick(|t| t.transmittance),
        single_scattering: pick(|t| t.single_scattering),
        multiple_scattering: pick(|t| t.multiple_scattering),
        transfer: pick(|t| t.transfer),
        publish: pick(|t| t.publish),
        total: pick(|t| t.total),
    };
    let reference_atmosphere_radius = atmosphere.bottom_radius_m;
    let (mut xyz_squares, mut xyz_max, mut luminance_squares, mut chromaticity_squares, mut rays) =
        (0.0, 0.0f64, 0.0, 0.0, 0usize);
    for (ray, truth) in reference.rays.iter().zip(&reference.answers) {
        let noisy = truth
            .radiance
            .iter()
            .zip(&truth.radiance_error)
            .any(|(value, error)| {
                !(*error <= super::errors::noise_limit(reference.accuracy) * value)
            });
        if noisy {
            continue;
        }
        let camera = glam::DVec3::new(0.0, 0.0, reference_atmosphere_radius + ray.altitude_m);
        let mut radiance = vec![0.0; count];
        for (chunk, data) in &tables {
            let (values, _) = data.sky_radiance(camera, ray.view(), ray.sun());
            for (offset, channel) in chunk.clone().enumerate() {
                radiance[channel] = values[offset];
            }
        }
        let reference_wavelengths = bake_wavelengths(REFERENCE_WAVELENGTHS);
        let (ours, theirs) = (
            spectral_radiance_to_xyz(&wavelengths, &radiance),
            spectral_radiance_to_xyz(&reference_wavelengths, &truth.radiance),
        );
        let relative = [
            (ours.x - theirs.x) / theirs.x,
            (ours.y - theirs.y) / theirs.y,
            (ours.z - theirs.z) / theirs.z,
        ]
        .map(f64::abs);
        let worst = relative.iter().copied().fold(0.0, f64::max);
        xyz_squares += worst * worst;
        xyz_max = xyz_max.max(worst);
        luminance_squares += relative[1] * relative[1];
        let (a, b) = (
            crate::spectrum::chromaticity(ours),
            crate::spectrum::chromaticity(theirs),
        );
        chromaticity_squares += (a.0 - b.0).powi(2) + (a.1 - b.1).powi(2);
        rays += 1;
    }
    let rms = |sum: f64| {
        if rays == 0 {
            f64::NAN
        } else {
            (sum / rays as f64).sqrt()
        }
    };
    // The tables of one chunk's bake (the first), counted once per chunk.
    let first_chunk = atmosphere.channel_subset(chunks[0].clone());
    Ok(SpectralMeasured {
        wavelengths: count,
        bakes: chunks.len(),
        bake,
        table_bytes: chunks.len() as u64
            * super::TablePrecisions::F32
                .apply(&settings)
                .published_bytes(&first_chunk),
        device_bytes: settings.device_bytes(&first_chunk),
        rays,
        xyz_rms: rms(xyz_squares),
        xyz_max,
        luminance_rms: rms(luminance_squares),
        chromaticity_rms: rms(chromaticity_squares),
    })
}
