//! The physical model of an atmosphere, with no GPU in sight.
//!
//! SI units at this API: lengths in metres, coefficients per metre, irradiance in the caller's
//! unit (W m⁻² nm⁻¹ for the presets). The GPU side receives kilometres (see `gpu::uniforms`) to
//! keep f32 precise; that conversion lives in one place and nowhere else.
//!
//! Per-channel quantities (`Vec<f64>`) have one entry per wavelength of
//! [`Atmosphere::wavelengths_nm`]: 3 for an RGB bake, N for a spectral one.

mod phase;
mod presets;
mod profile;

pub use phase::PhaseFunction;
pub use phase::{PhaseKind, PhaseSection};
pub use presets::{
    earth, earth_hazy, exponential_column_optical_depth, mars, slab, Preset, RGB_WAVELENGTHS_NM,
    SLAB_BOTTOM_RADIUS_M, SLAB_THICKNESS_M, TURBIDITY_REFERENCE_CHANNEL,
};
pub use profile::{DensityLayer, DensityProfile, ProfileSection};

use crate::error::FieldError;
use serde::{Deserialize, Serialize};

/// One constituent of the atmosphere: air molecules, aerosols, an absorber such as ozone.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Constituent {
    /// A name for reports and for the plan ("rayleigh", "mie", "ozone", ...).
    pub name: String,
    /// Scattering coefficient at density 1, per channel, per metre.
    pub scattering_per_m: Vec<f64>,
    /// Absorption coefficient at density 1, per channel, per metre.
    pub absorption_per_m: Vec<f64>,
    /// Relative density as a function of altitude.
    pub profile: DensityProfile,
    /// Angular distribution of the light it scatters.
    pub phase: PhaseFunction,
}

impl Constituent {
    /// Extinction (scattering + absorption) at density 1, per channel, per metre.
    pub fn extinction_per_m(&self) -> Vec<f64> {
        self.scattering_per_m
            .iter()
            .zip(&self.absorption_per_m)
            .map(|(scattering, absorption)| scattering + absorption)
            .collect()
    }

    /// True when the constituent neither scatters nor absorbs in any channel: it then costs
    /// nothing and the plan may drop it.
    pub fn is_inert(&self) -> bool {
        self.scattering_per_m
            .iter()
            .chain(&self.absorption_per_m)
            .all(|&value| value == 0.0)
    }
}

/// A spherical planet and its atmosphere.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Atmosphere {
    /// Radius of the ground sphere, metres.
    pub bottom_radius_m: f64,
    /// Radius of the top of the atmosphere, metres; nothing scatters above it.
    pub top_radius_m: f64,
    /// Every scattering or absorbing constituent; the list may be empty (a vacuum).
    pub constituents: Vec<Constituent>,
    /// Lambertian albedo of the ground per channel, in [0, 1].
    pub ground_albedo: Vec<f64>,
    /// Angular radius of the sun's disc, radians.
    pub sun_angular_radius_rad: f64,
    /// Solar irradiance at the top of the atmosphere on a plane facing the sun, per channel
    /// (W m⁻² nm⁻¹ for the presets; radiance comes out in the same unit per steradian).
    pub solar_irradiance: Vec<f64>,
    /// The wavelength each channel stands for, nanometres.
    pub wavelengths_nm: Vec<f64>,
}

/// Largest planet radius accepted, metres (10¹² m: far beyond near-plane-parallel slabs).
pub const MAX_RADIUS_M: f64 = 1.0e12;

/// Most constituents an atmosphere may have: the capacity of the GPU's atmosphere uniform
/// (`gpu::uniforms::AtmosphereParamsGpu`, and WGSL's `MAX_CONSTITUENTS`, generated from this by
/// `gpu::shader::generated_module`).
pub const MAX_CONSTITUENTS: usize = 16;

/// Most density layers all constituents together may have (WGSL's `MAX_DENSITY_LAYERS` is
/// generated from this).
pub const MAX_DENSITY_LAYERS: usize = 64;

impl Atmosphere {
    /// The same atmosphere restricted to the channels `channels` (every per-channel list sliced):
    /// how a spectral atmosphere of many wavelengths is baked four channels at a time.
    pub fn channel_subset(&self, channels: std::ops::Range<usize>) -> Atmosphere {
        let slice = |values: &[f64]| values[channels.clone()].to_vec();
        Atmosphere {
            constituents: self
                .constituents
                .iter()
                .map(|c| Constituent {
                    scattering_per_m: slice(&c.scattering_per_m),
                    absorption_per_m: slice(&c.absorption_per_m),
                    ..c.clone()
                })
                .collect(),
            ground_albedo: slice(&self.ground_albedo),
            solar_irradiance: slice(&self.solar_irradiance),
            wavelengths_nm: slice(&self.wavelengths_nm),
            ..self.clone()
        }
    }

    /// Number of channels (wavelengths) of every per-channel quantity.
    pub fn channel_count(&self) -> usize {
        self.wavelengths_nm.len()
    }

    /// Thickness of the atmosphere, metres.
    pub fn thickness_m(&self) -> f64 {
        self.top_radius_m - self.bottom_radius_m
    }

    /// Finds the first impossible field. Accepted: finite radii with
    /// `0 < bottom < top ≤ 10¹² m`; one entry per wavelength in every per-channel list;
    /// coefficients finite and ≥ 0; albedo in [0, 1]; irradiance finite and ≥ 0; sun angular
    /// radius in (0, π/2); |g| < 1; at most [`MAX_CONSTITUENTS`] constituents and
    /// [`MAX_DENSITY_LAYERS`] layers in all; at least one layer per profile with finite terms
    /// and non-negative widths; wavelengths finite and > 0.
    pub fn validate(&self) -> Result<(), FieldError> {
        let radius_range = format!("accepted: finite, > 0 and <= {MAX_RADIUS_M:e} m");
        for (field, value) in [
            ("atmosphere.bottom_radius_m", self.bottom_radius_m),
            ("atmosphere.top_radius_m", self.top_radius_m),
        ] {
            if !(value.is_finite() && value > 0.0 && value <= MAX_RADIUS_M) {
                return Err(FieldError::new(field, value, radius_range.clone()));
            }
        }
        if self.top_radius_m <= self.bottom_radius_m {
            return Err(FieldError::new(
                "atmosphere.top_radius_m",
                self.top_radius_m,
                format!(
                    "accepted: greater than bottom_radius_m ({} m)",
                    self.bottom_radius_m
                ),
            ));
        }
        let channels = self.channel_count();
        if channels == 0 {
            return Err(FieldError::new(
                "atmosphere.wavelengths_nm",
                "[]",
                "accepted: at least one wavelength",
            ));
        }
        for (index, &wavelength) in self.wavelengths_nm.iter().enumerate() {
            if !(wavelength.is_finite() && wavelength > 0.0) {
                return Err(FieldError::new(
                    format!("atmosphere.wavelengths_nm[{index}]"),
                    wavelength,
                    "accepted: finite and > 0 nm",
                ));
            }
        }
        check_channels(
            "atmosphere.ground_albedo",
            &self.ground_albedo,
            channels,
            0.0,
            1.0,
        )?;
        check_channels(
            "atmosphere.solar_irradiance",
            &self.solar_irradiance,
            channels,
            0.0,
            f64::MAX,
        )?;
        let sun = self.sun_angular_radius_rad;
        if !(sun.is_finite() && sun > 0.0 && sun < std::f64::consts::FRAC_PI_2) {
            return Err(FieldError::new(
                "atmosphere.sun_angular_radius_rad",
                sun,
                "accepted: in (0, π/2) radians",
            ));
        }
        if self.constituents.len() > MAX_CONSTITUENTS {
            return Err(FieldError::new(
                "atmosphere.constituents",
                format!("{} constituents", self.constituents.len()),
                format!("accepted: at most {MAX_CONSTITUENTS}"),
            ));
        }
        let layers: usize = self
            .constituents
            .iter()
            .map(|constituent| constituent.profile.layers.len())
            .sum();
        if layers > MAX_DENSITY_LAYERS {
            return Err(FieldError::new(
                "atmosphere.constituents[].profile.layers",
                format!("{layers} layers in all"),
                format!("accepted: at most {MAX_DENSITY_LAYERS} layers over all constituents"),
            ));
        }
        for (index, constituent) in self.constituents.iter().enumerate() {
            let prefix = format!("atmosphere.constituents[{index}]");
            check_channels(
                &format!("{prefix}.scattering_per_m"),
                &constituent.scattering_per_m,
                channels,
                0.0,
                f64::MAX,
            )?;
            check_channels(
                &format!("{prefix}.absorption_per_m"),
                &constituent.absorption_per_m,
                channels,
                0.0,
                f64::MAX,
            )?;
            let g = constituent.phase.asymmetry();
            if !(g.is_finite() && g > -1.0 && g < 1.0) {
                return Err(FieldError::new(
                    format!("{prefix}.phase.g"),
                    g,
                    "accepted: -1 < g < 1",
                ));
            }
            if constituent.profile.layers.is_empty() {
                return Err(FieldError::new(
                    format!("{prefix}.profile.layers"),
                    "[]",
                    "accepted: at least one layer",
                ));
            }
            for (layer_index, layer) in constituent.profile.layers.iter().enumerate() {
                let layer_prefix = format!("{prefix}.profile.layers[{layer_index}]");
                if !(layer.width_m.is_finite() && layer.width_m >= 0.0) {
                    return Err(FieldError::new(
                        format!("{layer_prefix}.width_m"),
                        layer.width_m,
                        "accepted: finite and >= 0 m",
                    ));
                }
                for (name, value) in [
                    ("exp_term", layer.exp_term),
                    ("exp_scale_per_m", layer.exp_scale_per_m),
                    ("linear_term_per_m", layer.linear_term_per_m),
                    ("constant_term", layer.constant_term),
                ] {
                    if !value.is_finite() {
                        return Err(FieldError::new(
                            format!("{layer_prefix}.{name}"),
                            value,
                            "accepted: a finite number",
                        ));
                    }
                }
            }
        }
        Ok(())
    }
}

/// Checks that a per-channel list has one finite entry per channel, each in [min, max].
fn check_channels(
    field: &str,
    values: &[f64],
    channels: usize,
    min: f64,
    max: f64,
) -> Result<(), FieldError> {
    if values.len() != channels {
        return Err(FieldError::new(
            field,
            format!("{} values", values.len()),
            format!("accepted: exactly {channels} values, one per wavelength"),
        ));
    }
    for (index, &value) in values.iter().enumerate() {
        if !(value.is_finite() && value >= min && value <= max) {
            let range = if max == f64::MAX {
                format!("accepted: finite and >= {min}")
            } else {
                format!("accepted: in [{min}, {max}]")
            };
            return Err(FieldError::new(format!("{field}[{index}]"), value, range));
        }
    }
    Ok(())
}
