//! A table set in Bruneton 2017's conventions, for hosts whose shaders are his
//! `functions.glsl` (`atmosphere/model.cc`) or three-geospatial's atmosphere package, which
//! loads raw half-float files (`PrecomputedTexturesLoader` with `format: 'binary'`).
//!
//! skylut's own files (docs/tables.md) keep the quantities its shaders want: optical depth τ,
//! everything per unit solar irradiance, the multiple scattering with its phase functions in.
//! Bruneton's textures hold, with E the solar irradiance of each wavelength and P_R the
//! Rayleigh phase function (docs/tables.md, "Bruneton's conventions", writes every formula out):
//!
//! - transmittance: T = exp(−τ) (rgb), alpha 1;
//! - scattering: E · (S_A + M / P_R(ν)) (rgb), alpha E₀ · S_B,₀: the single Rayleigh-like
//!   scattering S_A plus the orders 2 and up M divided by the Rayleigh phase of the ν of the
//!   texel's column, and
//!   the first channel of the single Mie-like scattering S_B (his "combined" texture);
//! - single_mie_scattering: E · S_B (rgb), alpha 1 (for hosts that do not combine);
//! - higher_order_scattering: E · M / P_R(ν) (rgb), alpha 0 (three-geospatial's extra texture);
//! - irradiance: E · I (rgb), the indirect irradiance of a horizontal surface, alpha 1.
//!
//! The mappings between texels and (r, μ, μs, ν) are the same as skylut's (both are Bruneton
//! 2017's), so a host uses its own lookups with this set's radii and μs_min; lengths in
//! kilometres. Files are RGBA, little-endian, x fastest, then y, then the depth slice, no
//! header: the transmittance in f32 as his model keeps it (or f16 for three-geospatial's loader,
//! [`BrunetonOptions`]), the rest in f16. `bruneton.json` beside them says what each holds, its
//! texel format, the constants a host compiles in and the `AtmosphereParameters` of his
//! `definitions.glsl` (radii, the sun's angular radius, each density profile and coefficient,
//! the ground albedo), so that a host can generate his header from the files alone.

use super::files::TableSet;
use super::LutData;
use crate::atmosphere::{Atmosphere, DensityProfile, PhaseFunction};
use crate::scene::Precision;
use crate::units::{km_from_m, per_km_from_per_m};
use anyhow::{bail, Context};
use serde::Serialize;
use std::path::Path;

/// Name of the description written beside the files.
pub const DESCRIPTION_NAME: &str = "bruneton.json";
/// Table sizes of Bruneton's `constants.h`, which three-geospatial also compiles in:
/// transmittance (μ, r), scattering (ν, μs, μ, r), irradiance (μs, r).
pub const BRUNETON_TRANSMITTANCE_SIZE: [u32; 2] = [256, 64];
/// See [`BRUNETON_TRANSMITTANCE_SIZE`].
pub const BRUNETON_SCATTERING_SIZE: [u32; 4] = [8, 32, 128, 32];
/// See [`BRUNETON_TRANSMITTANCE_SIZE`].
pub const BRUNETON_IRRADIANCE_SIZE: [u32; 2] = [64, 16];

/// One texture in Bruneton's conventions: RGBA per texel, x fastest.
#[derive(Clone, Debug, PartialEq)]
pub struct BrunetonTexture {
    /// File stem: `transmittance`, `scattering`, `single_mie_scattering`,
    /// `higher_order_scattering` or `irradiance`.
    pub name: &'static str,
    /// Width, height and depth in texels (depth 1 for a 2D texture).
    pub size: [u32; 3],
    /// Its texels, x fastest, then y, then z.
    pub texels: Vec<[f32; 4]>,
    /// What a texel holds, with its unit.
    pub quantity: &'static str,
    /// How its file stores a channel.
    pub precision: Precision,
}

/// The choices of an export in Bruneton's conventions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BrunetonOptions {
    /// How the transmittance file stores a channel: f32 as his model's texture (the default;
    /// half floats lose the thin blue of long rays to subnormals and zeros), or f16 for
    /// three-geospatial's loader, which reads half floats only.
    pub transmittance_precision: Precision,
}

impl Default for BrunetonOptions {
    fn default() -> Self {
        BrunetonOptions {
            transmittance_precision: Precision::F32,
        }
    }
}

/// The textures of a set in Bruneton's conventions, and the files left out with the reason.
#[derive(Clone, Debug)]
pub struct BrunetonTables {
    /// The textures the set has data for.
    pub textures: Vec<BrunetonTexture>,
    /// (file stem, why) of those it has none for.
    pub left_out: Vec<(&'static str, String)>,
}

/// One file as `bruneton.json` lists it.
#[derive(Clone, Debug, Serialize)]
pub struct BrunetonFile {
    /// The file's name.
    pub file: String,
    /// Width, texels.
    pub width: u32,
    /// Height, texels.
    pub height: u32,
    /// Depth, texels (1 for a 2D texture).
    pub depth: u32,
    /// Its size, bytes.
    pub bytes: u64,
    /// How a texel is stored: `RGBA f32 little-endian` or `RGBA f16 little-endian`.
    pub pixel_format: String,
    /// What a texel holds, with its unit.
    pub quantity: String,
}

/// One layer of a density profile as Bruneton's `DensityProfileLayer` has it, lengths in
/// kilometres: density = exp_term · exp(exp_scale · h) + linear_term · h + constant_term, clamped
/// to [0, 1], h the altitude.
#[derive(Clone, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct BrunetonDensityLayer {
    /// Width of the layer, km (the last layer's is ignored).
    pub width_km: f64,
    /// Factor of the exponential term.
    pub exp_term: f64,
    /// Its scale, per km.
    pub exp_scale_per_km: f64,
    /// The linear term, per km.
    pub linear_term_per_km: f64,
    /// The constant term.
    pub constant_term: f64,
}

/// Bruneton's `AtmosphereParameters` (definitions.glsl) for this set, lengths in kilometres:
/// everything his header needs beyond the table sizes, which `constants` holds.
#[derive(Clone, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct BrunetonAtmosphereParameters {
    /// Solar irradiance per channel (the atmosphere's unit; his `solar_irradiance`).
    pub solar_irradiance: Vec<f64>,
    /// Angular radius of the sun, radians.
    pub sun_angular_radius: f64,
    /// Radius of the ground, km.
    pub bottom_radius: f64,
    /// Radius of the top of the atmosphere, km.
    pub top_radius: f64,
    /// The Rayleigh-like constituent's profile: two layers, the second unbounded.
    pub rayleigh_density: [BrunetonDensityLayer; 2],
    /// Its scattering coefficient at density 1, per km.
    pub rayleigh_scattering: Vec<f64>,
    /// The Mie-like constituent's profile.
    pub mie_density: [BrunetonDensityLayer; 2],
    /// Its scattering coefficient at density 1, per km.
    pub mie_scattering: Vec<f64>,
    /// Its extinction coefficient at density 1 (scattering plus absorption), per km.
    pub mie_extinction: Vec<f64>,
    /// The asymmetry g of its Cornette–Shanks phase function.
    pub mie_phase_function_g: f64,
    /// The absorbing-only constituent's profile (ozone's).
    pub absorption_density: [BrunetonDensityLayer; 2],
    /// Its extinction coefficient at density 1, per km.
    pub absorption_extinction: Vec<f64>,
    /// Lambertian albedo of the ground per channel.
    pub ground_albedo: Vec<f64>,
    /// Cosine of the largest sun zenith angle the scattering texture covers.
    pub mu_s_min: f64,
}

/// `bruneton.json`: the files and what a host needs to sample them.
#[derive(Clone, Debug, Serialize)]
pub struct BrunetonDescription {
    /// Which conventions the files follow (Bruneton 2017's, three-geospatial's names).
    pub convention: String,
    /// The raw files' texel format (RGBA, half floats, little-endian).
    pub pixel_format: String,
    /// The files written.
    pub files: Vec<BrunetonFile>,
    /// Files of the full convention this set has no data for, each with the reason.
    pub left_out: Vec<BrunetonLeftOut>,
    /// Bruneton's `constants.h` names with this set's values.
    pub constants: std::collections::BTreeMap<String, u32>,
    /// The `AtmosphereParameters` fields a host's lookups read, lengths in kilometres.
    pub bottom_radius_km: f64,
    /// Radius of the top of the atmosphere, km.
    pub top_radius_km: f64,
    /// Cosine of the largest sun zenith angle the scattering texture covers.
    pub mu_s_min: f64,
    /// The three wavelengths of the rgb channels, nanometres.
    pub wavelengths_nm: Vec<f64>,
    /// Solar irradiance folded into every texture but transmittance, per wavelength, in the
    /// atmosphere's irradiance unit (W m⁻² nm⁻¹ for the Earth presets).
    pub solar_irradiance: Vec<f64>,
    /// Scattering coefficients of the Rayleigh-like (table A) and Mie-like (table B)
    /// constituents at sea level, per kilometre: Bruneton's `rayleigh_scattering` and
    /// `mie_scattering`, which `GetExtrapolatedSingleMieScattering` reads.
    pub rayleigh_scattering_per_km: [f64; 3],
    /// See `rayleigh_scattering_per_km`.
    pub mie_scattering_per_km: [f64; 3],
    /// The phase function the host applies to the single Mie-like scattering (alpha of
    /// `scattering`, or `single_mie_scattering`).
    pub mie_phase_function: PhaseFunction,
    /// Whether the sizes are those of Bruneton's `constants.h` (three-geospatial compiles them
    /// in and reads nothing else).
    pub default_sizes: bool,
    /// His `AtmosphereParameters` for this atmosphere; None where it has no such form (see
    /// `atmosphere_parameters_left_out`).
    pub atmosphere_parameters: Option<BrunetonAtmosphereParameters>,
    /// Why `atmosphere_parameters` is absent.
    pub atmosphere_parameters_left_out: Option<String>,
}

/// A file of the convention this set has no data for.
#[derive(Clone, Debug, Serialize)]
pub struct BrunetonLeftOut {
    /// The file's name.
    pub file: String,
    /// Why it is absent.
    pub reason: String,
}

/// Whether a set of `channels` wavelengths baked with `bake.mu_warp` = `mu_warp` can be
/// converted: his textures are rgb (three wavelengths), and his μ mapping has no warp. The
/// command line asks before it bakes.
pub fn check_convertible(channels: usize, mu_warp: f64) -> anyhow::Result<()> {
    if channels != 3 {
        bail!(
            "Bruneton's textures hold three wavelengths (R, G, B); this atmosphere has {channels} (atmosphere.wavelengths_nm: bake one with three, e.g. the earth preset)"
        );
    }
    if mu_warp != 0.0 {
        bail!("bake.mu_warp = {mu_warp}: Bruneton's μ mapping has no warp; accepted for this export: 0");
    }
    Ok(())
}

/// Converts a set to Bruneton's conventions (refused as [`check_convertible`] says).
pub fn convert(data: &LutData, options: BrunetonOptions) -> anyhow::Result<BrunetonTables> {
    check_convertible(data.channels, data.mapping.mu_warp)?;
    let mapping = &data.mapping;
    let solar = [
        data.solar_irradiance[0] as f32,
        data.solar_irradiance[1] as f32,
        data.solar_irradiance[2] as f32,
    ];
    let rgb_times_solar = |texel: [f32; 4], alpha: f32| {
        [
            texel[0] * solar[0],
            texel[1] * solar[1],
            texel[2] * solar[2],
            alpha,
        ]
    };
    let [nu_size, mu_s_size, mu_size, r_size] = mapping.scattering_size;
    let scattering_size = [nu_size * mu_s_size, mu_size, r_size];
    let texels_3d = scattering_size.iter().product::<u32>() as usize;
    // 1 / P_R(ν) of every column's ν (x = ν·Nμs + μs; 2u_ν − 1, the ν the lookups lerp between),
    // not the texel's ν clamped to what its μ and μs allow, which the bake used: on the golden
    // set's rays the clamped ν put orders 2 and up 35 % off skylut's own lookup, the column's 2 %.
    let inverse_rayleigh_phase: Vec<f32> = (0..scattering_size[0])
        .map(|x| {
            let nu = 2.0 * mapping.nu_unit_of_column(x / mu_s_size) - 1.0;
            (1.0 / PhaseFunction::Rayleigh.evaluate(nu)) as f32
        })
        .collect();
    let column = |index: usize| index % scattering_size[0] as usize;
    let zero = vec![[0.0f32; 4]; texels_3d];
    let multiple = if data.multiple.is_empty() {
        &zero
    } else {
        &data.multiple
    };
    // Orders 2 and up of texel `index` over the Rayleigh phase of its column's ν (zero for one
    // order).
    let higher_over_phase = |index: usize| -> [f32; 4] {
        let over_phase = inverse_rayleigh_phase[column(index)];
        multiple[index].map(|value| value * over_phase)
    };
    let mie_first_channel = |index: usize| -> f32 {
        if data.mie_in_alpha {
            data.scattering[index][3]
        } else {
            data.single_mie.get(index).map_or(0.0, |texel| texel[0])
        }
    };
    let mut left_out = Vec::new();
    let mut textures = vec![
        BrunetonTexture {
            name: "transmittance",
            size: [mapping.transmittance_size[0], mapping.transmittance_size[1], 1],
            texels: data
                .transmittance
                .iter()
                .map(|depth| [(-depth[0]).exp(), (-depth[1]).exp(), (-depth[2]).exp(), 1.0])
                .collect(),
            quantity: "transmittance to the top of the atmosphere T = exp(-tau) (rgb, unitless); alpha 1",
            precision: options.transmittance_precision,
        },
        BrunetonTexture {
            name: "scattering",
            size: scattering_size,
            texels: (0..texels_3d)
                .map(|index| {
                    let (single, higher) = (data.scattering[index], higher_over_phase(index));
                    rgb_times_solar(
                        std::array::from_fn(|c| single[c] + higher[c]),
                        solar[0] * mie_first_channel(index),
                    )
                })
                .collect(),
            quantity: "solar irradiance x (single Rayleigh-like scattering + orders 2 and up / Rayleigh phase) (rgb), solar irradiance x single Mie-like scattering of the first wavelength (alpha); radiance per unit phase",
            precision: Precision::F16,
        },
    ];
    if data.mie_in_alpha || data.single_mie.is_empty() {
        let reason = if data.mie_in_alpha {
            "the set keeps only the first channel of the single Mie-like scattering (bake.mie_in_alpha): it is the alpha of scattering".to_string()
        } else {
            "the atmosphere has no Mie-like scatterer: its single scattering is zero".to_string()
        };
        left_out.push(("single_mie_scattering", reason));
    } else {
        textures.push(BrunetonTexture {
            name: "single_mie_scattering",
            size: scattering_size,
            texels: data
                .single_mie
                .iter()
                .map(|&texel| rgb_times_solar(texel, 1.0))
                .collect(),
            quantity: "solar irradiance x single Mie-like scattering (rgb), radiance per unit phase; alpha 1",
            precision: Precision::F16,
        });
    }
    if data.multiple.is_empty() {
        left_out.push((
            "higher_order_scattering",
            "the set holds one scattering order".to_string(),
        ));
    } else {
        textures.push(BrunetonTexture {
            name: "higher_order_scattering",
            size: scattering_size,
            texels: (0..texels_3d)
                .map(|index| rgb_times_solar(higher_over_phase(index), 0.0))
                .collect(),
            quantity: "solar irradiance x scattering orders 2 and up / Rayleigh phase (rgb), radiance per unit phase; alpha 0",
            precision: Precision::F16,
        });
    }
    // Bruneton's irradiance texture holds only the indirect irradiance, which is zero with one
    // order: written as zeros then, since his shaders and three-geospatial always read it.
    let irradiance_texels =
        mapping.irradiance_size[0] as usize * mapping.irradiance_size[1] as usize;
    textures.push(BrunetonTexture {
        name: "irradiance",
        size: [mapping.irradiance_size[0], mapping.irradiance_size[1], 1],
        texels: if data.irradiance.is_empty() {
            vec![[0.0, 0.0, 0.0, 1.0]; irradiance_texels]
        } else {
            data.irradiance
                .iter()
                .map(|&texel| rgb_times_solar(texel, 1.0))
                .collect()
        },
        quantity: "solar irradiance x indirect irradiance of a horizontal surface (rgb, the atmosphere's irradiance unit); alpha 1",
            precision: Precision::F16,
    });
    Ok(BrunetonTables { textures, left_out })
}

/// The bytes of a texture's file: RGBA at its precision, little-endian, no header. Refuses a
/// value beyond f16's range (65504) in a half-float file, which would read back as infinity.
pub fn encode(texture: &BrunetonTexture) -> anyhow::Result<Vec<u8>> {
    let mut bytes = Vec::with_capacity(texture.texels.len() * 16);
    for (index, texel) in texture.texels.iter().enumerate() {
        for value in texel {
            if texture.precision == Precision::F32 {
                bytes.extend_from_slice(&value.to_le_bytes());
                continue;
            }
            let stored = ::half::f16::from_f32(*value);
            if !stored.is_finite() {
                bail!(
                    "{}[{index}] = {value}: not representable as f16 (at most 65504): the host's half-float texture cannot hold this atmosphere's radiance",
                    texture.name
                );
            }
            bytes.extend_from_slice(&stored.to_le_bytes());
        }
    }
    Ok(bytes)
}

/// Reads a file written by [`encode`] at `precision` back as RGBA texels.
pub fn decode(bytes: &[u8], precision: Precision) -> Vec<[f32; 4]> {
    match precision {
        Precision::F16 => bytes
            .chunks_exact(8)
            .map(|texel| {
                std::array::from_fn(|c| {
                    ::half::f16::from_le_bytes([texel[2 * c], texel[2 * c + 1]]).to_f32()
                })
            })
            .collect(),
        Precision::F32 => bytes
            .chunks_exact(16)
            .map(|texel| {
                std::array::from_fn(|c| {
                    f32::from_le_bytes(texel[4 * c..4 * c + 4].try_into().expect("4 bytes"))
                })
            })
            .collect(),
    }
}

/// The pixel format a file of `precision` states in `bruneton.json`.
pub fn pixel_format(precision: Precision) -> String {
    format!("RGBA {} little-endian", precision.name())
}

/// The precision of a file whose `bruneton.json` entry states `pixel_format`.
pub fn precision_of_pixel_format(pixel_format: &str) -> anyhow::Result<Precision> {
    [Precision::F32, Precision::F16]
        .into_iter()
        .find(|&precision| self::pixel_format(precision) == pixel_format)
        .with_context(|| format!("pixel format {pixel_format:?}: accepted: \"RGBA f32 little-endian\" or \"RGBA f16 little-endian\""))
}

/// Bruneton's form of a profile: his two layers, the second unbounded; None for more layers.
fn bruneton_profile(profile: &DensityProfile) -> Option<[BrunetonDensityLayer; 2]> {
    let layer = |index: usize| {
        profile.layers.get(index).map(|layer| BrunetonDensityLayer {
            width_km: km_from_m(layer.width_m),
            exp_term: layer.exp_term,
            exp_scale_per_km: per_km_from_per_m(layer.exp_scale_per_m),
            linear_term_per_km: per_km_from_per_m(layer.linear_term_per_m),
            constant_term: layer.constant_term,
        })
    };
    let empty = BrunetonDensityLayer {
        width_km: 0.0,
        exp_term: 0.0,
        exp_scale_per_km: 0.0,
        linear_term_per_km: 0.0,
        constant_term: 0.0,
    };
    match profile.layers.len() {
        0 => Some([empty.clone(), empty]),
        1 => Some([empty, layer(0)?]),
        2 => Some([layer(0)?, layer(1)?]),
        _ => None,
    }
}

/// Bruneton's `AtmosphereParameters` of `atmosphere` with the sets's `mu_s_min`: one
/// Rayleigh-phase scatterer, at most one Cornette–Shanks scatterer and at most one constituent
/// that only absorbs, each of at most two layers; else why not.
pub fn atmosphere_parameters(
    atmosphere: &Atmosphere,
    mu_s_min: f64,
) -> Result<BrunetonAtmosphereParameters, String> {
    let per_km = |values: &[f64]| {
        values
            .iter()
            .map(|&value| per_km_from_per_m(value))
            .collect::<Vec<f64>>()
    };
    let scatters = |constituent: &&crate::atmosphere::Constituent| {
        constituent
            .scattering_per_m
            .iter()
            .any(|&value| value > 0.0)
    };
    let active: Vec<_> = atmosphere
        .constituents
        .iter()
        .filter(|constituent| !constituent.is_inert())
        .collect();
    let rayleigh: Vec<_> = active
        .iter()
        .filter(|constituent| scatters(constituent) && constituent.phase == PhaseFunction::Rayleigh)
        .collect();
    let mie: Vec<_> = active
        .iter()
        .filter(|constituent| scatters(constituent) && constituent.phase != PhaseFunction::Rayleigh)
        .collect();
    let absorbing: Vec<_> = active
        .iter()
        .filter(|constituent| !scatters(constituent))
        .collect();
    let one = |list: &[&&crate::atmosphere::Constituent],
               what: &str|
     -> Result<Option<crate::atmosphere::Constituent>, String> {
        match list {
            [] => Ok(None),
            [single] => Ok(Some((**single).clone())),
            _ => Err(format!(
                "the atmosphere has {} {what} constituents; his AtmosphereParameters holds one",
                list.len()
            )),
        }
    };
    let rayleigh = one(&rayleigh, "Rayleigh-phase")?;
    let mie = one(&mie, "Mie-like (Cornette-Shanks or Henyey-Greenstein)")?;
    let absorbing = one(&absorbing, "absorbing-only")?;
    if rayleigh.as_ref().is_some_and(|constituent| {
        constituent
            .absorption_per_m
            .iter()
            .any(|&value| value > 0.0)
    }) {
        return Err(
            "the Rayleigh-phase constituent absorbs; his rayleigh_scattering has no absorption"
                .into(),
        );
    }
    let mie_g = match mie.as_ref().map(|constituent| constituent.phase) {
        None => 0.0,
        Some(PhaseFunction::CornetteShanks { g }) => g,
        Some(other) => {
            return Err(format!(
                "the Mie-like constituent's phase is {other:?}; his shaders apply Cornette-Shanks"
            ))
        }
    };
    let channels = 3;
    let zero = vec![0.0; channels];
    let profile = |constituent: &Option<crate::atmosphere::Constituent>,
                   what: &str|
     -> Result<[BrunetonDensityLayer; 2], String> {
        match constituent {
            None => {
                Ok(bruneton_profile(&DensityProfile { layers: Vec::new() }).expect("no layers"))
            }
            Some(constituent) => bruneton_profile(&constituent.profile).ok_or_else(|| {
                format!(
                    "the {what} profile has {} layers; his DensityProfile has two",
                    constituent.profile.layers.len()
                )
            }),
        }
    };
    let coefficient =
        |constituent: &Option<crate::atmosphere::Constituent>,
         values: fn(&crate::atmosphere::Constituent) -> Vec<f64>| {
            constituent.as_ref().map_or(zero.clone(), |constituent| {
                per_km(&values(constituent)[..channels])
            })
        };
    Ok(BrunetonAtmosphereParameters {
        solar_irradiance: atmosphere.solar_irradiance[..channels].to_vec(),
        sun_angular_radius: atmosphere.sun_angular_radius_rad,
        bottom_radius: km_from_m(atmosphere.bottom_radius_m),
        top_radius: km_from_m(atmosphere.top_radius_m),
        rayleigh_density: profile(&rayleigh, "Rayleigh-phase")?,
        rayleigh_scattering: coefficient(&rayleigh, |constituent| {
            constituent.scattering_per_m.clone()
        }),
        mie_density: profile(&mie, "Mie-like")?,
        mie_scattering: coefficient(&mie, |constituent| constituent.scattering_per_m.clone()),
        mie_extinction: coefficient(&mie, crate::atmosphere::Constituent::extinction_per_m),
        mie_phase_function_g: mie_g,
        absorption_density: profile(&absorbing, "absorbing")?,
        absorption_extinction: coefficient(
            &absorbing,
            crate::atmosphere::Constituent::extinction_per_m,
        ),
        ground_albedo: atmosphere.ground_albedo[..channels].to_vec(),
        mu_s_min,
    })
}

/// Writes `set` in Bruneton's conventions into `folder` (created if needed): one `NAME.bin` per
/// texture, each to a temporary file renamed into place, then `bruneton.json`. Nothing is
/// written when the set cannot be converted.
pub fn export(
    set: &TableSet,
    options: BrunetonOptions,
    folder: &Path,
) -> anyhow::Result<BrunetonDescription> {
    let data = &set.data;
    let tables = convert(data, options)?;
    let encoded = tables
        .textures
        .iter()
        .map(|texture| Ok((texture, encode(texture)?)))
        .collect::<anyhow::Result<Vec<_>>>()?;
    std::fs::create_dir_all(folder)
        .with_context(|| format!("cannot create the folder {}", folder.display()))?;
    let mut files = Vec::new();
    for (texture, bytes) in &encoded {
        let file = format!("{}.bin", texture.name);
        let path = folder.join(&file);
        crate::files::write_atomically(&path, bytes)
            .with_context(|| format!("cannot write {}", path.display()))?;
        files.push(BrunetonFile {
            file,
            width: texture.size[0],
            height: texture.size[1],
            depth: texture.size[2],
            bytes: bytes.len() as u64,
            pixel_format: pixel_format(texture.precision),
            quantity: texture.quantity.to_string(),
        });
    }
    let mapping = &data.mapping;
    let parameters = atmosphere_parameters(&set.provenance.atmosphere, mapping.mu_s_min);
    let constants = [
        ("TRANSMITTANCE_TEXTURE_WIDTH", mapping.transmittance_size[0]),
        (
            "TRANSMITTANCE_TEXTURE_HEIGHT",
            mapping.transmittance_size[1],
        ),
        ("SCATTERING_TEXTURE_NU_SIZE", mapping.scattering_size[0]),
        ("SCATTERING_TEXTURE_MU_S_SIZE", mapping.scattering_size[1]),
        ("SCATTERING_TEXTURE_MU_SIZE", mapping.scattering_size[2]),
        ("SCATTERING_TEXTURE_R_SIZE", mapping.scattering_size[3]),
        ("IRRADIANCE_TEXTURE_WIDTH", mapping.irradiance_size[0]),
        ("IRRADIANCE_TEXTURE_HEIGHT", mapping.irradiance_size[1]),
    ]
    .into_iter()
    .map(|(name, value)| (name.to_string(), value))
    .collect();
    let description = BrunetonDescription {
        convention: "bruneton-2017: T not optical depth; solar irradiance folded in; multiple scattering over the Rayleigh phase; single Mie in scattering's alpha (docs/tables.md)".to_string(),
        pixel_format: "RGBA, little-endian, x fastest, then y, then depth; no header; each file's pixel_format says f32 or f16".to_string(),
        files,
        left_out: tables
            .left_out
            .iter()
            .map(|(name, reason)| BrunetonLeftOut {
                file: format!("{name}.bin"),
                reason: reason.clone(),
            })
            .collect(),
        constants,
        bottom_radius_km: mapping.bottom_radius_km,
        top_radius_km: mapping.top_radius_km,
        mu_s_min: mapping.mu_s_min,
        wavelengths_nm: data.wavelengths_nm.clone(),
        solar_irradiance: data.solar_irradiance.clone(),
        rayleigh_scattering_per_km: std::array::from_fn(|c| per_km_from_per_m(data.scattering_a[c])),
        mie_scattering_per_km: std::array::from_fn(|c| per_km_from_per_m(data.scattering_b[c])),
        mie_phase_function: data.phase_b,
        default_sizes: mapping.transmittance_size == BRUNETON_TRANSMITTANCE_SIZE
            && mapping.scattering_size == BRUNETON_SCATTERING_SIZE
            && mapping.irradiance_size == BRUNETON_IRRADIANCE_SIZE,
        atmosphere_parameters: parameters.as_ref().ok().cloned(),
        atmosphere_parameters_left_out: parameters.err(),
    };
    let mut json = serde_json::to_string_pretty(&description)?;
    json.push('\n');
    let path = folder.join(DESCRIPTION_NAME);
    crate::files::write_atomically(&path, json.as_bytes())
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(description)
}
