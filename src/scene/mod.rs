//! The scene file (TOML): which atmosphere, which effects, where the camera and the sun are, the
//! terrain, the render and the bake settings. Every key has a default, so an empty file is the
//! default scene. Unknown keys and out-of-range values are errors that name the file, the line
//! and the field. The schema is documented in docs/scenes.md.

mod locate;
mod quality;
mod query;

/// The quality presets (`fast`, `balanced`, `reference-grade`) and what each sets.
pub use quality::Quality;
/// A scene from a page address's query: the web page's knobs.
pub use query::scene_from_query;

use crate::atmosphere::{Atmosphere, Constituent, DensityProfile, PhaseFunction, Preset};
use crate::error::{check_count, check_range, FieldError};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The `[atmosphere]` table: a preset, then overrides.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AtmosphereSection {
    /// `earth` (default), `earth-hazy`, `mars` or `slab`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub preset: Option<Preset>,
    /// Turbidity for `earth-hazy` (≥ 1; default 2): see `atmosphere::presets::earth_hazy`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub turbidity: Option<f64>,
    /// Radius of the ground (the planet), metres; replaces the preset's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bottom_radius_m: Option<f64>,
    /// Radius of the top of the atmosphere, metres; replaces the preset's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub top_radius_m: Option<f64>,
    /// Lambertian albedo of the ground per channel, 0–1; replaces the preset's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ground_albedo: Option<Vec<f64>>,
    /// Solar irradiance at the top of the atmosphere per channel (the unit every radiance of the
    /// scene is then in); replaces the preset's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub solar_irradiance: Option<Vec<f64>>,
    /// Angular radius of the sun's disc, radians; replaces the preset's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sun_angular_radius_rad: Option<f64>,
    /// The channels' wavelengths, nanometres (one per channel of the per-channel lists).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wavelengths_nm: Option<Vec<f64>>,
    /// Multiplies the coefficients of the constituent named `rayleigh` (the seed's Rayleigh
    /// coefficient knob); default 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rayleigh_scale: Option<f64>,
    /// Multiplies the coefficients of the constituent named `mie` (the seed's Mie coefficient
    /// knob); default 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mie_scale: Option<f64>,
    /// Replaces the asymmetry g of the `mie` constituent's phase function (the seed's "Mie
    /// direction").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mie_g: Option<f64>,
    /// Multiplies the coefficients of the constituent named `ozone` (amount of ozone); default 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ozone_scale: Option<f64>,
    /// When given, replaces the preset's list of constituents.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub constituents: Option<Vec<ConstituentSection>>,
}

/// One `[[atmosphere.constituents]]` entry.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConstituentSection {
    /// Its name (`rayleigh`, `mie` and `ozone` are the ones the scale knobs address).
    pub name: String,
    /// Per channel, per metre; default zero.
    #[serde(default)]
    pub scattering_per_m: Option<Vec<f64>>,
    /// Per channel, per metre; default zero.
    #[serde(default)]
    pub absorption_per_m: Option<Vec<f64>>,
    /// Default isotropic.
    #[serde(default)]
    pub phase: Option<PhaseFunction>,
    /// Its density relative to the coefficients above, as a function of altitude.
    pub profile: DensityProfile,
}

/// `[effects]`: what the scene asks the engine to simulate and draw.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Effects {
    /// Constituent named `rayleigh` on.
    pub rayleigh: bool,
    /// Constituent named `mie` on.
    pub mie: bool,
    /// Constituent named `ozone` on.
    pub ozone: bool,
    /// Scattering orders beyond the first (orders from `[bake] scattering_orders`).
    pub multiple_scattering: bool,
    /// The sky pass.
    pub sky: bool,
    /// The sun's disc.
    pub sun_disc: bool,
    /// Limb darkening of the sun's disc.
    pub limb_darkening: bool,
    /// Procedural terrain.
    pub terrain: bool,
    /// Aerial perspective over what stands in front of the sky.
    pub aerial_perspective: bool,
    /// Terrain shadows cast by the sun.
    pub shadows: bool,
    /// Light shafts: shadowed segments of view rays.
    pub light_shafts: bool,
}

impl Default for Effects {
    fn default() -> Self {
        Effects {
            rayleigh: true,
            mie: true,
            ozone: true,
            multiple_scattering: true,
            sky: true,
            sun_disc: true,
            limb_darkening: false,
            terrain: true,
            aerial_perspective: true,
            shadows: false,
            light_shafts: false,
        }
    }
}

/// `[camera]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Camera {
    /// Height above the ground, metres (negative: below the ground; clamped when rendering).
    pub altitude_m: f64,
    /// Angle of the view direction from the zenith, degrees, in [0, 180].
    pub view_zenith_deg: f64,
    /// Azimuth of the view direction, degrees, same origin as the sun's.
    pub view_azimuth_deg: f64,
    /// Vertical field of view, degrees, in (0, 179].
    pub fov_deg: f64,
    /// The camera stays within [`GROUND_BOUND_MAX_ALTITUDE_M`] of the surface (the viewer keeps
    /// it there), so the bake may use fewer r slices of the scattering tables
    /// ([`ground_bound_r_slices`]).
    pub ground_bound: bool,
}

impl Default for Camera {
    fn default() -> Self {
        Camera {
            altitude_m: 150.0,
            view_zenith_deg: 88.0,
            view_azimuth_deg: 30.0,
            fov_deg: 60.0,
            ground_bound: false,
        }
    }
}

/// Highest altitude above the surface of a camera with `camera.ground_bound` (m): the bench's
/// ground rays (`bench::rays::RaySet::Ground`) come from cameras on the ground and here.
pub const GROUND_BOUND_MAX_ALTITUDE_M: f64 = 1000.0;

/// The fewest r slices a ground-bound camera's scattering tables keep. `skylut bench --only
/// ground` (`docs/bench/ground/`) measured the worst channel's RMS error over the ground rays
/// at the default (`balanced`) tables: 0.68 % with all 32 slices, 0.79 % with 16 (horizon
/// 1.19 %, twilight 1.82 %: under `balanced`'s 1.5 % and 3 %), 2.11 % with 8 (horizon 4.19 %)
/// and 18 % with 4. The error follows the number of slices, not their fraction: the lower
/// atmosphere's scale heights need that many.
pub const GROUND_BOUND_MIN_R_SLICES: u32 = 16;

/// The r slices of the scattering tables a bake keeps for a camera that stays on the ground:
/// half of `r_slices`, but never fewer than [`GROUND_BOUND_MIN_R_SLICES`] (nor more than
/// `r_slices`): the default 32 become 16, and `fast`'s 16 stay.
pub fn ground_bound_r_slices(r_slices: u32) -> u32 {
    (r_slices / 2).max(GROUND_BOUND_MIN_R_SLICES).min(r_slices)
}

/// `[sun]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Sun {
    /// Angle of the sun from the zenith, degrees, in [0, 180].
    pub zenith_deg: f64,
    /// Azimuth of the sun, degrees.
    pub azimuth_deg: f64,
    /// Draw a marker where the sun is, even when it is hidden (the seed's dummy sun).
    pub marker: bool,
    /// Animate a sunrise and sunset (the seed's "rise automatically").
    pub animate: bool,
    /// Speed of that animation, degrees of zenith angle per second.
    pub animation_speed_deg_per_s: f64,
}

impl Default for Sun {
    fn default() -> Self {
        Sun {
            zenith_deg: 75.0,
            azimuth_deg: 0.0,
            marker: false,
            animate: false,
            animation_speed_deg_per_s: 2.0,
        }
    }
}

/// The kinds of noise the terrain can be made of.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum NoiseKind {
    /// Simplex noise (the seed's).
    Simplex,
    /// Value noise with a quintic fade.
    Value,
    /// Ridged simplex (Musgrave's ridged multifractal): sharp crests and eroded-looking valleys.
    Ridged,
    /// Simplex over a domain warped by two more simplex fields (Quilez): folded, flowing forms.
    Warped,
}

/// `[terrain]`: a heightmap of fractal noise.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Terrain {
    /// The noise the heightmap sums octaves of.
    pub noise: NoiseKind,
    /// Number of noise octaves, 1–16.
    pub octaves: u32,
    /// Frequency of the first octave, cycles per kilometre.
    pub frequency_per_km: f64,
    /// Height of the first octave, metres.
    pub amplitude_m: f64,
    /// Frequency ratio between octaves.
    pub lacunarity: f64,
    /// Amplitude ratio between octaves.
    pub gain: f64,
    /// Seed of the noise's permutation (the same seed, the same terrain).
    pub seed: u32,
    /// Side of the square terrain, metres.
    pub extent_m: f64,
    /// Speed of the noise's animation offset, cycles per second (0: still; the seed's animated
    /// landscape).
    pub animation_speed: f64,
    /// Draw a grid helper over the ground.
    pub grid: bool,
}

impl Default for Terrain {
    fn default() -> Self {
        Terrain {
            noise: NoiseKind::Simplex,
            octaves: 8,
            frequency_per_km: 0.08,
            amplitude_m: 1200.0,
            lacunarity: 2.0,
            gain: 0.5,
            seed: 1,
            extent_m: 80_000.0,
            animation_speed: 0.0,
            grid: false,
        }
    }
}

/// The shapes a cloud layer can take.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CloudKind {
    /// Cumulus-like heaps: a Perlin–Worley shape volume thresholded by the coverage and a 2D
    /// weather field, rounded by a height profile and eroded by Worley detail.
    Cumulus,
    /// A homogeneous slab: `extinction_per_m` everywhere between `bottom_m` and `top_m` (the
    /// closed forms' cloud, for tests and references).
    Slab,
}

/// `[clouds]`: a volumetric cloud layer between two altitudes, marched per pixel and lit by the
/// tables (docs/clouds.md). Off while `coverage` is 0, and then no cloud pass or buffer exists.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Clouds {
    /// Fraction of the sky the layer covers, 0–1 (0: no clouds).
    pub coverage: f64,
    /// The layer's shape.
    pub kind: CloudKind,
    /// Altitude of the layer's base above the planet's ground sphere, metres.
    pub bottom_m: f64,
    /// Altitude of the layer's top, metres.
    pub top_m: f64,
    /// Extinction coefficient of the cloud at full density, per metre (cumulus: about 0.02–0.1).
    pub extinction_per_m: f64,
    /// Scattering over extinction, 0–1 (water droplets in visible light: about 1).
    pub single_scattering_albedo: f64,
    /// Side of one tile of the shape noise, metres.
    pub shape_scale_m: f64,
    /// Side of one tile of the detail noise that erodes the shapes' edges, metres.
    pub detail_scale_m: f64,
    /// How much the detail noise erodes, 0–1.
    pub detail_strength: f64,
    /// Wavelength of the weather map's first octave, which gathers the layer into fields of
    /// cloud and clear sky, metres.
    pub weather_scale_m: f64,
    /// Horizontal offset of the whole cloud field (wind), metres east and north.
    pub wind_offset_m: [f64; 2],
    /// Seed of the weather map's placement (which fields of cloud and clear sky are where).
    pub seed: u32,
    /// Asymmetry of the phase function's forward Henyey–Greenstein lobe, 0 ≤ g < 1.
    pub forward_g: f64,
    /// Asymmetry of its backward lobe, −1 < g ≤ 0.
    pub backward_g: f64,
    /// Weight of the forward lobe, 0–1 (the backward one has the rest).
    pub forward_weight: f64,
    /// Samples along each view ray through the layer.
    pub march_steps: u32,
    /// Samples along the sun ray from each view sample.
    pub light_steps: u32,
    /// How far the sun ray is marched through the layer, metres.
    pub light_distance_m: f64,
    /// Octaves of the multiple-scattering approximation (1: single scattering only).
    pub octaves: u32,
    /// Each octave's factor of the scattering (Wrenninge et al. 2013's a), 0–1.
    pub octave_scattering: f64,
    /// Each octave's factor of the optical depth toward the sun (b), 0–1.
    pub octave_extinction: f64,
    /// Each octave's factor of the phase's asymmetry (c), 0–1.
    pub octave_asymmetry: f64,
    /// Light from the sky (the irradiance table) scattered in the cloud.
    pub ambient: bool,
    /// The farthest distance from the camera at which the layer is marched, metres.
    pub max_distance_m: f64,
    /// Texels per side of the 3D shape and detail noise volume.
    pub noise_resolution: u32,
    /// Pixels per side of a block that one view ray is marched for (1: every pixel; 2: one ray
    /// per 2 × 2 block, the layer put over each pixel from the four nearest rays weighted by
    /// how near their distance is to the pixel's).
    pub march_scale: u32,
}

impl Default for Clouds {
    fn default() -> Self {
        Clouds {
            coverage: 0.0,
            kind: CloudKind::Cumulus,
            bottom_m: 1500.0,
            top_m: 4000.0,
            extinction_per_m: 0.04,
            single_scattering_albedo: 0.999,
            shape_scale_m: 12_000.0,
            detail_scale_m: 2_000.0,
            detail_strength: 0.35,
            weather_scale_m: 40_000.0,
            wind_offset_m: [0.0, 0.0],
            seed: 7,
            forward_g: 0.8,
            backward_g: -0.3,
            forward_weight: 0.7,
            march_steps: 64,
            light_steps: 6,
            light_distance_m: 6_000.0,
            // The octaves of the bench's fit (docs/clouds.md, "Accuracy against cost").
            octaves: 8,
            octave_scattering: 0.5,
            octave_extinction: 0.15,
            octave_asymmetry: 0.6,
            ambient: true,
            max_distance_m: 150_000.0,
            noise_resolution: 64,
            march_scale: 1,
        }
    }
}

impl Clouds {
    /// Whether the scene has a cloud layer.
    pub fn on(&self) -> bool {
        self.coverage > 0.0
    }
}

/// How `[fog]` is drawn (`fog::plan` resolves `auto`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FogMethod {
    /// In the tables where their rows resolve the fog's scale height, else in the light pass.
    Auto,
    /// A constituent of the atmosphere: the bake carries it with every order of scattering.
    Tables,
    /// Marched in the shading pass over the tables (single scattering of the sun and of the
    /// sky's and ground's light).
    LightPass,
}

/// `[fog]`: height fog, full density up to `base_m` and falling exponentially above it
/// (docs/fog.md). Off while `visibility_m` is 0.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Fog {
    /// Meteorological visibility in the dense part, metres (extinction 3.912 / V, Koschmieder);
    /// 0: no fog.
    pub visibility_m: f64,
    /// Altitude up to which the fog is dense, metres above the planet's ground sphere.
    pub base_m: f64,
    /// Scale height of the fall above the base, metres.
    pub height_m: f64,
    /// Asymmetry g of its Cornette–Shanks phase function, 0 ≤ g < 1 (droplets: about 0.8; at
    /// the Mie constituent's g the tables hold the fog with it, `fog::FogMedium::phase`).
    pub phase_g: f64,
    /// Scattering over extinction, 0–1.
    pub single_scattering_albedo: f64,
    /// `auto`, `tables` or `light-pass`.
    pub method: FogMethod,
    /// Samples of the light pass's march through the fog's shell.
    pub march_steps: u32,
    /// Octaves of the light pass's multiple-scattering approximation (1: single scattering of
    /// the sun only).
    pub octaves: u32,
    /// Each octave's factor of the scattering (Wrenninge et al. 2013's a), 0–1.
    pub octave_scattering: f64,
    /// Each octave's factor of the optical depth toward the sun (b), 0–1.
    pub octave_extinction: f64,
    /// Each octave's factor of the phase's asymmetry (c), 0–1.
    pub octave_asymmetry: f64,
}

impl Default for Fog {
    fn default() -> Self {
        Fog {
            visibility_m: 0.0,
            base_m: 0.0,
            height_m: 100.0,
            phase_g: 0.8,
            single_scattering_albedo: 0.999,
            method: FogMethod::Auto,
            march_steps: 24,
            // The best of `skylut bench --only fog`'s grid over both of its fogs
            // (docs/bench/fog/fog.md).
            octaves: 8,
            octave_scattering: 0.6,
            octave_extinction: 0.7,
            octave_asymmetry: 0.8,
        }
    }
}

impl Fog {
    /// Whether the scene has fog.
    pub fn on(&self) -> bool {
        self.visibility_m > 0.0
    }
}

/// Tone mapping operators.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Tonemap {
    /// Hable's filmic curve (Uncharted 2), the seed's choice.
    Hable,
    /// Narkowicz's fit of ACES.
    Aces,
    /// Exposure and clamp only.
    Linear,
}

/// `[render]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Render {
    /// Frame width, pixels.
    pub width: u32,
    /// Frame height, pixels.
    pub height: u32,
    /// Exposure, multiplied into radiance before tone mapping (the seed's "luminance").
    pub exposure: f64,
    /// The tone mapping operator of the 8-bit picture (the EXR stays linear).
    pub tonemap: Tonemap,
    /// Dither after tone mapping, against banding.
    pub dither: bool,
    /// How the light pass computes the aerial perspective (`effects.aerial_perspective`).
    pub aerial_perspective: AerialPerspectiveMethod,
}

impl Default for Render {
    fn default() -> Self {
        Render {
            width: 1280,
            height: 720,
            exposure: 10.0,
            tonemap: Tonemap::Hable,
            dither: true,
            aerial_perspective: AerialPerspectiveMethod::Volume,
        }
    }
}

/// `render.aerial_perspective`: how the light between the camera and a surface is computed
/// (docs/rendering.md, "Aerial perspective"; both are rows of the bench's aerial section).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AerialPerspectiveMethod {
    /// Marched to the point: each constituent's single scattering, and the higher orders from
    /// the orders' scattering density, which the bake then adds up and publishes
    /// (`multiple_density`, one more 4D table).
    March,
    /// From the tables at the stretch's two ends, S(camera) − T·S(point) (Bruneton 2017's
    /// GetSkyRadianceToPoint): no table more and fewer lookups, but the difference cancels
    /// near the horizon and over short stretches.
    TableEnds,
    /// The march's integrals made once per camera altitude and sun on a grid of view
    /// directions and distances around the camera (shaders/common/aerial_volume.wgsl), which
    /// each pixel reads with one filtered lookup per integral; per pixel, as `march`, for a
    /// camera in space. Needs the orders' density as `march` does. The default.
    #[default]
    Volume,
}

impl AerialPerspectiveMethod {
    /// Whether the method reads the orders' scattering density (`multiple_density`).
    pub fn needs_multiple_density(&self) -> bool {
        matches!(
            self,
            AerialPerspectiveMethod::March | AerialPerspectiveMethod::Volume
        )
    }
}

/// Storage precision of a table, as the frame reads it (the bake works in f32 either way).
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize,
)]
#[serde(rename_all = "kebab-case")]
pub enum Precision {
    /// 32-bit floats (rgba32float).
    #[default]
    F32,
    /// Half floats (rgba16float): half the memory, 11 significant bits.
    F16,
}

impl Precision {
    /// Its name in scene files, `f32` or `f16`.
    pub fn name(&self) -> &'static str {
        match self {
            Precision::F32 => "f32",
            Precision::F16 => "f16",
        }
    }
}

/// `bake.orders_tolerance` by default: orders stop where the last one, and the estimated rest,
/// change the sky by at most this fraction.
pub const DEFAULT_ORDERS_TOLERANCE: f64 = 0.005;

/// `bake.scattering_orders`: a fixed count of orders, or `"auto"`, orders added until they
/// converge to `bake.orders_tolerance` (`bake::convergence`), at most
/// `bake.max_scattering_orders`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ScatteringOrders {
    /// Until converged (the default).
    #[default]
    Auto,
    /// Exactly this many (1: single scattering only).
    Fixed(u32),
}

impl std::fmt::Display for ScatteringOrders {
    fn fmt(&self, formatter: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ScatteringOrders::Auto => formatter.write_str("\"auto\""),
            ScatteringOrders::Fixed(orders) => write!(formatter, "{orders}"),
        }
    }
}

impl Serialize for ScatteringOrders {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        match self {
            ScatteringOrders::Auto => serializer.serialize_str("auto"),
            ScatteringOrders::Fixed(orders) => serializer.serialize_u32(*orders),
        }
    }
}

impl<'de> Deserialize<'de> for ScatteringOrders {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl serde::de::Visitor<'_> for Visitor {
            type Value = ScatteringOrders;
            fn expecting(&self, formatter: &mut std::fmt::Formatter) -> std::fmt::Result {
                formatter.write_str("bake.scattering_orders = \"auto\" or a whole number of orders")
            }
            fn visit_str<E: serde::de::Error>(self, value: &str) -> Result<Self::Value, E> {
                if value == "auto" {
                    Ok(ScatteringOrders::Auto)
                } else {
                    Err(E::invalid_value(serde::de::Unexpected::Str(value), &self))
                }
            }
            fn visit_i64<E: serde::de::Error>(self, value: i64) -> Result<Self::Value, E> {
                u32::try_from(value)
                    .map(ScatteringOrders::Fixed)
                    .map_err(|_| E::invalid_value(serde::de::Unexpected::Signed(value), &self))
            }
            fn visit_u64<E: serde::de::Error>(self, value: u64) -> Result<Self::Value, E> {
                u32::try_from(value)
                    .map(ScatteringOrders::Fixed)
                    .map_err(|_| E::invalid_value(serde::de::Unexpected::Unsigned(value), &self))
            }
        }
        deserializer.deserialize_any(Visitor)
    }
}

/// `[bake]`: table sizes, sample counts, orders and precisions.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Bake {
    /// Scattering orders computed explicitly: `"auto"` (until they converge) or a count, 1–256
    /// (1: single scattering only).
    pub scattering_orders: ScatteringOrders,
    /// With `scattering_orders = "auto"`: the largest change of the sky the last order, and the
    /// orders beyond it estimated as a geometric series, may make, as a fraction of the sky's
    /// radiance summed over the table (`bake::convergence`), 1e-5–0.2.
    pub orders_tolerance: f64,
    /// With `scattering_orders = "auto"`: the most orders, 3–256; reaching it unconverged is an
    /// error that says how far the orders were.
    pub max_scattering_orders: u32,
    /// Transmittance table (μ, r) size.
    pub transmittance_size: [u32; 2],
    /// Scattering table (ν, μs, μ, r) size.
    pub scattering_size: [u32; 4],
    /// Ground irradiance table (μs, r) size.
    pub irradiance_size: [u32; 2],
    /// Samples along a ray for transmittance.
    pub transmittance_samples: u32,
    /// Samples along a ray for single scattering and each multiple-scattering order.
    pub scattering_samples: u32,
    /// Directions per hemisphere side for the scattering density (Bruneton uses 16 × 16 per
    /// sphere in angle steps).
    pub density_directions: u32,
    /// Storage of the transmittance table that frames read and sets export.
    pub transmittance_precision: Precision,
    /// Storage of the irradiance and the three scattering tables that frames read and sets
    /// export (Hillaire's Ψ, read by no frame pass, stays f32).
    pub scattering_precision: Precision,
    /// Add the orders beyond `scattering_orders` as a geometric series of the last two (from 3
    /// orders on; the successive-orders acceleration of radiative-transfer codes).
    pub geometric_tail: bool,
    /// Fold single Mie into the alpha channel of the scattering table (Bruneton's
    /// "combined" textures) instead of a table of its own.
    pub mie_in_alpha: bool,
    /// Largest sun zenith angle the scattering table covers, degrees (Bruneton 2017: 102°).
    pub max_sun_zenith_deg: f64,
    /// Bake Hillaire 2020's multiple-scattering transfer table Ψ too (no frame pass reads it:
    /// the bench's march does, and sets export it for engines that use it).
    pub multiple_scattering_transfer: bool,
    /// Hillaire 2020's multiple-scattering transfer table Ψ (μs, r) size.
    pub transfer_size: [u32; 2],
    /// Strength of the logarithmic warp of the scattering table's μ rows, 0–1000 (0:
    /// Bruneton's rows, linear in distance). For shells much thinner than their planet, such
    /// as the plane-parallel slab, where Bruneton's rows crowd every μ ∈ [0.5, 1] into one or
    /// two rows (`lut::mapping::Mapping::mu_row_unit`).
    pub mu_warp: f64,
}

impl Default for Bake {
    fn default() -> Self {
        Bake {
            scattering_orders: ScatteringOrders::Auto,
            orders_tolerance: DEFAULT_ORDERS_TOLERANCE,
            max_scattering_orders: 64,
            transmittance_size: [256, 64],
            scattering_size: [8, 32, 128, 32],
            irradiance_size: [64, 16],
            transmittance_samples: 500,
            scattering_samples: 50,
            density_directions: 16,
            transmittance_precision: Precision::F32,
            scattering_precision: Precision::F32,
            geometric_tail: true,
            mie_in_alpha: false,
            max_sun_zenith_deg: 102.0,
            multiple_scattering_transfer: false,
            transfer_size: [32, 32],
            mu_warp: 0.0,
        }
    }
}

/// The scene file as written: every section optional.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// `[atmosphere]`: the preset and what overrides it.
    #[serde(default)]
    pub atmosphere: AtmosphereSection,
    /// `[effects]`.
    #[serde(default)]
    pub effects: Effects,
    /// `[camera]`.
    #[serde(default)]
    pub camera: Camera,
    /// `[sun]`.
    #[serde(default)]
    pub sun: Sun,
    /// `[terrain]`.
    #[serde(default)]
    pub terrain: Terrain,
    /// `[clouds]`.
    #[serde(default)]
    pub clouds: Clouds,
    /// `[fog]`.
    #[serde(default)]
    pub fog: Fog,
    /// `[render]`.
    #[serde(default)]
    pub render: Render,
    /// `[bake]`.
    #[serde(default)]
    pub bake: Bake,
}

/// A parsed, resolved and validated scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// The file as written, kept so a saved scene reproduces the same preset and overrides.
    pub file: SceneFile,
    /// The atmosphere after preset and overrides, with every effect applied (a constituent that
    /// an effect turns off is absent).
    pub atmosphere: Atmosphere,
    /// What to simulate and draw.
    pub effects: Effects,
    /// Where the camera is and where it looks.
    pub camera: Camera,
    /// Where the sun is.
    pub sun: Sun,
    /// The heightmap's noise.
    pub terrain: Terrain,
    /// The cloud layer (off at coverage 0).
    pub clouds: Clouds,
    /// The height fog (off at visibility 0).
    pub fog: Fog,
    /// How the fog is drawn and why (None without fog); with [`FogMethod::Tables`] the fog is a
    /// constituent of `atmosphere`.
    pub fog_plan: Option<crate::fog::FogPlan>,
    /// The frame's size and tone mapping.
    pub render: Render,
    /// The tables' sizes, samples and orders.
    pub bake: Bake,
}

/// Why a scene could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The file could not be read.
    #[error("cannot read scene file {path}: {source}")]
    Io {
        /// The scene file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The file is not valid TOML, or names an unknown key.
    #[error("{file}:{line}:{column}: {message}")]
    Syntax {
        /// The scene file.
        file: String,
        /// Line, from 1.
        line: usize,
        /// Column, from 1.
        column: usize,
        /// The parser's message.
        message: String,
    },
    #[error("{file}{}: invalid {error}", line.map(|line| format!(":{line}")).unwrap_or_default())]
    /// A field's value is outside its range.
    Invalid {
        /// The scene file.
        file: String,
        /// The field's line, where the file has it.
        line: Option<usize>,
        /// The field, its value and what it accepts.
        error: FieldError,
    },
}

impl SceneError {
    /// The field an `Invalid` error names.
    pub fn field(&self) -> Option<&str> {
        match self {
            SceneError::Invalid { error, .. } => Some(&error.field),
            _ => None,
        }
    }
}

/// Name used in messages for a scene that came from a string, not a file.
pub const INLINE_SCENE_NAME: &str = "<scene>";

impl Scene {
    /// The default scene: what an empty file gives.
    pub fn default_scene() -> Scene {
        Scene::resolve(SceneFile::default()).expect("the default scene is valid (tested)")
    }

    /// Reads and validates a scene file.
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io {
            path: path.to_owned(),
            source,
        })?;
        Scene::parse(&text, &path.display().to_string())
    }

    /// Parses and validates scene text; `file_name` is used in messages.
    pub fn parse(text: &str, file_name: &str) -> Result<Scene, SceneError> {
        let file: SceneFile = toml::from_str(text).map_err(|error| {
            let start = error.span().map(|span| span.start);
            let (line, column) = start
                .map(|start| locate::line_and_column(text, start))
                .unwrap_or((1, 1));
            let message = error.message().trim();
            // A value the scene's types refuse is named by its field.
            let message = match start.and_then(|start| locate::field_at(text, start)) {
                Some(field) => format!("{field}: {message}"),
                None => message.to_owned(),
            };
            SceneError::Syntax {
                file: file_name.to_owned(),
                line,
                column,
                message,
            }
        })?;
        Scene::resolve(file).map_err(|error| SceneError::Invalid {
            file: file_name.to_owned(),
            line: locate::line_of_field(text, &error.field),
            error,
        })
    }

    /// Applies preset, overrides and effects, and validates every section.
    pub fn resolve(file: SceneFile) -> Result<Scene, FieldError> {
        let section = &file.atmosphere;
        let preset = section.preset.unwrap_or(Preset::Earth);
        let turbidity = section.turbidity.unwrap_or(2.0);
        check_range("atmosphere.turbidity", turbidity, 1.0, 64.0)?;
        let mut atmosphere = preset.atmosphere(turbidity);
        if let Some(value) = section.bottom_radius_m {
            atmosphere.bottom_radius_m = value;
        }
        if let Some(value) = section.top_radius_m {
            atmosphere.top_radius_m = value;
        }
        if let Some(value) = &section.ground_albedo {
            atmosphere.ground_albedo = value.clone();
        }
        if let Some(value) = &section.solar_irradiance {
            atmosphere.solar_irradiance = value.clone();
        }
        if let Some(value) = section.sun_angular_radius_rad {
            atmosphere.sun_angular_radius_rad = value;
        }
        if let Some(value) = &section.wavelengths_nm {
            atmosphere.wavelengths_nm = value.clone();
        }
        let channels = atmosphere.channel_count();
        if let Some(constituents) = &section.constituents {
            atmosphere.constituents = constituents
                .iter()
                .map(|entry| Constituent {
                    name: entry.name.clone(),
                    scattering_per_m: entry
                        .scattering_per_m
                        .clone()
                        .unwrap_or_else(|| vec![0.0; channels]),
                    absorption_per_m: entry
                        .absorption_per_m
                        .clone()
                        .unwrap_or_else(|| vec![0.0; channels]),
                    profile: entry.profile.clone(),
                    phase: entry.phase.unwrap_or(PhaseFunction::Isotropic),
                })
                .collect();
        }
        for (field, scale, name) in [
            (
                "atmosphere.rayleigh_scale",
                section.rayleigh_scale,
                "rayleigh",
            ),
            ("atmosphere.mie_scale", section.mie_scale, "mie"),
            ("atmosphere.ozone_scale", section.ozone_scale, "ozone"),
        ] {
            if let Some(scale) = scale {
                check_range(field, scale, 0.0, 1.0e6)?;
                for constituent in atmosphere
                    .constituents
                    .iter_mut()
                    .filter(|constituent| constituent.name == name)
                {
                    constituent
                        .scattering_per_m
                        .iter_mut()
                        .chain(constituent.absorption_per_m.iter_mut())
                        .for_each(|value| *value *= scale);
                }
            }
        }
        if let Some(g) = section.mie_g {
            if !(g.is_finite() && g > -1.0 && g < 1.0) {
                return Err(FieldError::new(
                    "atmosphere.mie_g",
                    g,
                    "accepted: -1 < g < 1",
                ));
            }
            for constituent in atmosphere
                .constituents
                .iter_mut()
                .filter(|constituent| constituent.name == "mie")
            {
                constituent.phase = match constituent.phase {
                    PhaseFunction::HenyeyGreenstein { .. } => PhaseFunction::HenyeyGreenstein { g },
                    _ => PhaseFunction::CornetteShanks { g },
                };
            }
        }
        atmosphere.validate()?;
        let effects = file.effects.clone();
        atmosphere
            .constituents
            .retain(|constituent| match constituent.name.as_str() {
                "rayleigh" => effects.rayleigh,
                "mie" => effects.mie,
                "ozone" => effects.ozone,
                _ => true,
            });
        validate_camera(&file.camera)?;
        validate_sun(&file.sun)?;
        validate_terrain(&file.terrain)?;
        validate_clouds(&file.clouds, &atmosphere)?;
        validate_fog(&file.fog, &atmosphere)?;
        validate_render(&file.render)?;
        validate_bake(&file.bake)?;
        let fog_plan = file.fog.on().then(|| {
            let mut r_rows = file.bake.scattering_size[3];
            if file.camera.ground_bound {
                r_rows = ground_bound_r_slices(r_rows);
            }
            crate::fog::plan(&file.fog, &atmosphere, r_rows)
        });
        if let (Some(plan), Some(medium)) = (&fog_plan, crate::fog::FogMedium::of(&file.fog)) {
            if plan.method == FogMethod::Tables {
                if atmosphere.constituents.len() >= crate::atmosphere::MAX_CONSTITUENTS {
                    return Err(FieldError::new(
                        "fog.method",
                        "tables",
                        format!(
                            "the atmosphere already has {} constituents, the most it may have; accepted: \"light-pass\"",
                            atmosphere.constituents.len()
                        ),
                    ));
                }
                let channels = atmosphere.channel_count();
                atmosphere.constituents.push(medium.constituent(channels));
            }
        }
        Ok(Scene {
            atmosphere,
            effects,
            camera: file.camera.clone(),
            sun: file.sun.clone(),
            terrain: file.terrain.clone(),
            clouds: file.clouds.clone(),
            fog: file.fog.clone(),
            fog_plan,
            render: file.render.clone(),
            bake: file.bake.clone(),
            file,
        })
    }

    /// The scene as a file: its atmosphere section as written, every other section as it is
    /// now; it resolves back to this scene.
    pub fn to_file(&self) -> SceneFile {
        let mut file = self.file.clone();
        file.effects = self.effects.clone();
        file.camera = self.camera.clone();
        file.sun = self.sun.clone();
        file.terrain = self.terrain.clone();
        file.clouds = self.clouds.clone();
        file.fog = self.fog.clone();
        file.render = self.render.clone();
        file.bake = self.bake.clone();
        file
    }

    /// The scene as a TOML file that parses back to this scene.
    pub fn to_toml(&self) -> String {
        toml::to_string(&self.to_file()).expect("a scene always serialises")
    }

    /// The resolved atmosphere written out in full (every constituent, every layer), as TOML.
    pub fn resolved_atmosphere_toml(&self) -> String {
        toml::to_string(&self.atmosphere).expect("an atmosphere always serialises")
    }
}

fn validate_camera(camera: &Camera) -> Result<(), FieldError> {
    if camera.ground_bound && camera.altitude_m > GROUND_BOUND_MAX_ALTITUDE_M {
        return Err(FieldError::new("camera.altitude_m", camera.altitude_m, format!("accepted: at most {GROUND_BOUND_MAX_ALTITUDE_M} m while camera.ground_bound = true (a ground-bound camera's tables keep fewer r slices)")));
    }
    check_range("camera.altitude_m", camera.altitude_m, -1.0e6, 1.0e12)?;
    check_range("camera.view_zenith_deg", camera.view_zenith_deg, 0.0, 180.0)?;
    check_range(
        "camera.view_azimuth_deg",
        camera.view_azimuth_deg,
        -360.0,
        360.0,
    )?;
    check_range("camera.fov_deg", camera.fov_deg, 0.01, 179.0)
}

fn validate_sun(sun: &Sun) -> Result<(), FieldError> {
    check_range("sun.zenith_deg", sun.zenith_deg, 0.0, 180.0)?;
    check_range("sun.azimuth_deg", sun.azimuth_deg, -360.0, 360.0)?;
    check_range(
        "sun.animation_speed_deg_per_s",
        sun.animation_speed_deg_per_s,
        -3600.0,
        3600.0,
    )
}

fn validate_terrain(terrain: &Terrain) -> Result<(), FieldError> {
    check_count("terrain.octaves", terrain.octaves as u64, 1, 16)?;
    check_range(
        "terrain.frequency_per_km",
        terrain.frequency_per_km,
        1.0e-6,
        1.0e3,
    )?;
    check_range("terrain.amplitude_m", terrain.amplitude_m, 0.0, 20_000.0)?;
    check_range("terrain.lacunarity", terrain.lacunarity, 1.0, 8.0)?;
    check_range("terrain.gain", terrain.gain, 0.0, 1.0)?;
    check_range("terrain.extent_m", terrain.extent_m, 1.0, 1.0e7)?;
    check_range(
        "terrain.animation_speed",
        terrain.animation_speed,
        -100.0,
        100.0,
    )
}

fn validate_clouds(clouds: &Clouds, atmosphere: &Atmosphere) -> Result<(), FieldError> {
    check_range("clouds.coverage", clouds.coverage, 0.0, 1.0)?;
    let thickness_m = atmosphere.top_radius_m - atmosphere.bottom_radius_m;
    check_range("clouds.bottom_m", clouds.bottom_m, 0.0, thickness_m)?;
    if !(clouds.top_m > clouds.bottom_m && clouds.top_m <= thickness_m) {
        return Err(FieldError::new(
            "clouds.top_m",
            clouds.top_m,
            format!(
                "accepted: above clouds.bottom_m ({} m) and at most the atmosphere's thickness ({thickness_m} m)",
                clouds.bottom_m
            ),
        ));
    }
    for (field, value, min, max) in [
        (
            "clouds.extinction_per_m",
            clouds.extinction_per_m,
            1e-9,
            10.0,
        ),
        (
            "clouds.single_scattering_albedo",
            clouds.single_scattering_albedo,
            0.0,
            1.0,
        ),
        ("clouds.shape_scale_m", clouds.shape_scale_m, 10.0, 1.0e7),
        ("clouds.detail_scale_m", clouds.detail_scale_m, 1.0, 1.0e7),
        ("clouds.detail_strength", clouds.detail_strength, 0.0, 1.0),
        (
            "clouds.weather_scale_m",
            clouds.weather_scale_m,
            10.0,
            1.0e8,
        ),
        (
            "clouds.wind_offset_m[0]",
            clouds.wind_offset_m[0],
            -1.0e8,
            1.0e8,
        ),
        (
            "clouds.wind_offset_m[1]",
            clouds.wind_offset_m[1],
            -1.0e8,
            1.0e8,
        ),
        ("clouds.forward_g", clouds.forward_g, 0.0, 0.99),
        ("clouds.backward_g", clouds.backward_g, -0.99, 0.0),
        ("clouds.forward_weight", clouds.forward_weight, 0.0, 1.0),
        (
            "clouds.light_distance_m",
            clouds.light_distance_m,
            1.0,
            1.0e6,
        ),
        (
            "clouds.octave_scattering",
            clouds.octave_scattering,
            0.0,
            1.0,
        ),
        (
            "clouds.octave_extinction",
            clouds.octave_extinction,
            0.0,
            1.0,
        ),
        ("clouds.octave_asymmetry", clouds.octave_asymmetry, 0.0, 1.0),
        ("clouds.max_distance_m", clouds.max_distance_m, 1.0, 1.0e8),
    ] {
        check_range(field, value, min, max)?;
    }
    for (field, value, min, max) in [
        ("clouds.march_steps", clouds.march_steps, 1, 4096),
        ("clouds.light_steps", clouds.light_steps, 1, 256),
        ("clouds.octaves", clouds.octaves, 1, 16),
        ("clouds.noise_resolution", clouds.noise_resolution, 8, 256),
        ("clouds.march_scale", clouds.march_scale, 1, 4),
    ] {
        check_count(field, value as u64, min, max)?;
    }
    Ok(())
}

fn validate_fog(fog: &Fog, atmosphere: &Atmosphere) -> Result<(), FieldError> {
    if fog.visibility_m != 0.0 {
        check_range("fog.visibility_m", fog.visibility_m, 1.0, 1.0e7).map_err(|error| {
            FieldError::new(
                "fog.visibility_m",
                fog.visibility_m,
                format!("{} (or 0: no fog)", error.accepted),
            )
        })?;
    }
    let thickness_m = atmosphere.thickness_m();
    check_range("fog.base_m", fog.base_m, 0.0, thickness_m)?;
    for (field, value, min, max) in [
        ("fog.height_m", fog.height_m, 1.0, thickness_m),
        ("fog.phase_g", fog.phase_g, 0.0, 0.99),
        (
            "fog.single_scattering_albedo",
            fog.single_scattering_albedo,
            0.0,
            1.0,
        ),
        ("fog.octave_scattering", fog.octave_scattering, 0.0, 1.0),
        ("fog.octave_extinction", fog.octave_extinction, 0.0, 1.0),
        ("fog.octave_asymmetry", fog.octave_asymmetry, 0.0, 1.0),
    ] {
        check_range(field, value, min, max)?;
    }
    check_count(
        "fog.octaves",
        fog.octaves as u64,
        1,
        crate::fog::FOG_MAX_OCTAVES as u64,
    )?;
    check_count("fog.march_steps", fog.march_steps as u64, 1, 1024)
}

fn validate_render(render: &Render) -> Result<(), FieldError> {
    check_count("render.width", render.width as u64, 1, 16384)?;
    check_count("render.height", render.height as u64, 1, 16384)?;
    check_range("render.exposure", render.exposure, 0.0, 1.0e9)
}

fn validate_bake(bake: &Bake) -> Result<(), FieldError> {
    let most = crate::bake::convergence::MAX_SCATTERING_ORDERS as u64;
    if let ScatteringOrders::Fixed(orders) = bake.scattering_orders {
        check_count("bake.scattering_orders", orders as u64, 1, most).map_err(|error| {
            FieldError {
                accepted: format!("accepted: \"auto\" or an integer in [1, {most}]"),
                ..error
            }
        })?;
    }
    check_range("bake.orders_tolerance", bake.orders_tolerance, 1e-5, 0.2)?;
    check_count(
        "bake.max_scattering_orders",
        bake.max_scattering_orders as u64,
        3,
        most,
    )?;
    for (index, &size) in bake.transmittance_size.iter().enumerate() {
        check_count(
            &format!("bake.transmittance_size[{index}]"),
            size as u64,
            2,
            8192,
        )?;
    }
    for (index, &size) in bake.scattering_size.iter().enumerate() {
        check_count(
            &format!("bake.scattering_size[{index}]"),
            size as u64,
            2,
            4096,
        )?;
    }
    for (index, &size) in bake.irradiance_size.iter().enumerate() {
        check_count(
            &format!("bake.irradiance_size[{index}]"),
            size as u64,
            2,
            8192,
        )?;
    }
    check_count(
        "bake.transmittance_samples",
        bake.transmittance_samples as u64,
        1,
        100_000,
    )?;
    check_count(
        "bake.scattering_samples",
        bake.scattering_samples as u64,
        1,
        100_000,
    )?;
    check_count(
        "bake.density_directions",
        bake.density_directions as u64,
        2,
        1024,
    )?;
    if bake.scattering_size[2] % 2 != 0 {
        return Err(FieldError::new(
            "bake.scattering_size[2]",
            bake.scattering_size[2],
            "accepted: an even μ size (half the rows are rays that hit the ground)",
        ));
    }
    for (index, &size) in bake.transfer_size.iter().enumerate() {
        check_count(
            &format!("bake.transfer_size[{index}]"),
            size as u64,
            2,
            4096,
        )?;
    }
    check_range(
        "bake.max_sun_zenith_deg",
        bake.max_sun_zenith_deg,
        90.0,
        180.0,
    )?;
    check_range("bake.mu_warp", bake.mu_warp, 0.0, 1000.0)
}

/// Loads the scene at `path`, or the default scene when `path` is `None`.
pub fn load_or_default(path: Option<&Path>) -> Result<Scene, SceneError> {
    match path {
        Some(path) => Scene::load(path),
        None => Ok(Scene::default_scene()),
    }
}

/// [`load_or_default`], then the `[bake]` of a quality preset when one is given.
pub fn load_with_quality(
    path: Option<&Path>,
    quality: Option<Quality>,
) -> Result<Scene, SceneError> {
    let mut scene = load_or_default(path)?;
    if let Some(quality) = quality {
        scene.bake = quality.apply(&scene.bake);
    }
    Ok(scene)
}
