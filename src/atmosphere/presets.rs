//! Named atmospheres. Each constant is quoted with its source; derived values say how they were
//! derived.

use super::{Atmosphere, Constituent, DensityProfile, PhaseFunction};
use serde::{Deserialize, Serialize};

/// The channel (index into the RGB wavelengths 680, 550, 440 nm) at which turbidity is defined:
/// 550 nm.
pub const TURBIDITY_REFERENCE_CHANNEL: usize = 1;

/// The wavelengths of the RGB presets, nanometres, in channel order R, G, B.
pub const RGB_WAVELENGTHS_NM: [f64; 3] = [680.0, 550.0, 440.0];

/// A named starting point for an atmosphere.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Preset {
    /// Earth with the constants of Bruneton 2017's demo and Hillaire 2020.
    Earth,
    /// Earth with its aerosol density set by a turbidity (see [`earth_hazy`]).
    EarthHazy,
    /// An illustrative Mars: thin CO₂ air and a dusty, absorbing aerosol.
    Mars,
    /// A near plane-parallel slab of constant density over a very large planet.
    Slab,
}

impl Preset {
    /// Every preset.
    pub const ALL: [Preset; 4] = [Preset::Earth, Preset::EarthHazy, Preset::Mars, Preset::Slab];

    /// Name as the scene file spells it.
    pub fn name(&self) -> &'static str {
        match self {
            Preset::Earth => "earth",
            Preset::EarthHazy => "earth-hazy",
            Preset::Mars => "mars",
            Preset::Slab => "slab",
        }
    }

    /// The preset's atmosphere; `turbidity` only matters for `earth-hazy`.
    pub fn atmosphere(&self, turbidity: f64) -> Atmosphere {
        match self {
            Preset::Earth => earth(),
            Preset::EarthHazy => earth_hazy(turbidity),
            Preset::Mars => mars(),
            Preset::Slab => slab(1.0, 1.0, PhaseFunction::Isotropic, 0.0),
        }
    }
}

/// Earth after Bruneton 2017 (`demo.cc`, RGB constants) and Hillaire 2020:
/// radii 6360 / 6420 km; Rayleigh β_s = (5.802, 13.558, 33.1)·10⁻⁶ m⁻¹ at (680, 550, 440) nm
/// with an 8 km scale height; Mie β_s = 3.996·10⁻⁶ m⁻¹, β_ext = 4.44·10⁻⁶ m⁻¹ (so absorption
/// 0.444·10⁻⁶), 1.2 km scale height, Cornette–Shanks g = 0.8; ozone absorption
/// (0.650, 1.881, 0.085)·10⁻⁶ m⁻¹ in a tent from 10 to 40 km peaking at 25 km; ground albedo 0.1;
/// sun angular radius 0.004675 rad; solar irradiance (1.474, 1.8504, 1.91198) W m⁻² nm⁻¹, the
/// ASTM G173 extraterrestrial spectrum averaged over 10 nm bins.
pub fn earth() -> Atmosphere {
    Atmosphere {
        bottom_radius_m: 6_360_000.0,
        top_radius_m: 6_420_000.0,
        constituents: vec![
            Constituent {
                name: "rayleigh".into(),
                scattering_per_m: vec![5.802e-6, 13.558e-6, 33.1e-6],
                absorption_per_m: vec![0.0; 3],
                profile: DensityProfile::exponential(8_000.0),
                phase: PhaseFunction::Rayleigh,
            },
            Constituent {
                name: "mie".into(),
                scattering_per_m: vec![3.996e-6; 3],
                absorption_per_m: vec![4.44e-6 - 3.996e-6; 3],
                profile: DensityProfile::exponential(1_200.0),
                phase: PhaseFunction::CornetteShanks { g: 0.8 },
            },
            Constituent {
                name: "ozone".into(),
                scattering_per_m: vec![0.0; 3],
                absorption_per_m: vec![0.650e-6, 1.881e-6, 0.085e-6],
                profile: DensityProfile::tent(25_000.0, 15_000.0),
                phase: PhaseFunction::Isotropic,
            },
        ],
        ground_albedo: vec![0.1; 3],
        sun_angular_radius_rad: 0.004675,
        solar_irradiance: vec![1.474, 1.8504, 1.91198],
        wavelengths_nm: RGB_WAVELENGTHS_NM.to_vec(),
    }
}

/// Vertical optical depth from the ground to the top of an exponential layer,
/// `β · H · (1 − exp(−Z / H))` (dimensionless), for a coefficient β per metre, scale height H and
/// thickness Z in metres.
pub fn exponential_column_optical_depth(
    coefficient_per_m: f64,
    scale_height_m: f64,
    thickness_m: f64,
) -> f64 {
    coefficient_per_m * scale_height_m * (1.0 - (-thickness_m / scale_height_m).exp())
}

/// Earth with aerosols set by Linke-style turbidity T, the seed report's haze knob:
/// `T = (τ_Rayleigh + τ_aerosol) / τ_Rayleigh`, vertical optical depths at 550 nm. T = 1 is a
/// pure molecular sky; the `earth` preset has T ≈ 1.049; T = 2 doubles the zenith extinction of
/// clean air. The aerosol keeps the `earth` preset's Mie spectrum, scale height, single
/// scattering albedo and phase function; only its density is scaled, by
/// `(T − 1) · τ_Rayleigh / τ_Mie,earth`. Turbidity below 1 is clamped to 1.
pub fn earth_hazy(turbidity: f64) -> Atmosphere {
    let mut atmosphere = earth();
    let thickness_m = atmosphere.thickness_m();
    let channel = TURBIDITY_REFERENCE_CHANNEL;
    let rayleigh_depth = exponential_column_optical_depth(
        atmosphere.constituents[0].scattering_per_m[channel],
        8_000.0,
        thickness_m,
    );
    let mie_extinction = atmosphere.constituents[1].extinction_per_m()[channel];
    let mie_depth = exponential_column_optical_depth(mie_extinction, 1_200.0, thickness_m);
    let scale = (turbidity.max(1.0) - 1.0) * rayleigh_depth / mie_depth;
    let mie = &mut atmosphere.constituents[1];
    mie.scattering_per_m
        .iter_mut()
        .chain(mie.absorption_per_m.iter_mut())
        .for_each(|value| *value *= scale);
    atmosphere
}

/// An illustrative Mars, derived rather than measured:
/// - radii 3389.5 km (mean radius) and 3469.5 km (80 km of atmosphere, 7 scale heights);
/// - CO₂ Rayleigh scattering: Earth's Rayleigh coefficients × 0.0202, the ratio of surface number
///   densities (610 Pa at 210 K against 101325 Pa at 288.15 K: 0.00826) times the ratio of the
///   Rayleigh cross-sections of CO₂ and air (about 2.45); scale height 11.1 km;
/// - dust (the constituent named "mie", the aerosol): a grey extinction giving a zenith optical depth of 0.5 (a clear-season value) with an
///   11.1 km scale height; single-scattering albedo 0.97, 0.92, 0.74 (R, G, B: the dust absorbs
///   blue, which makes the butterscotch sky and the blue sunset); Henyey–Greenstein g = 0.65;
/// - ground albedo (0.30, 0.20, 0.12); solar irradiance Earth's × (1 / 1.524)² for the mean
///   orbit.
pub fn mars() -> Atmosphere {
    let earth = earth();
    let scale_height_m: f64 = 11_100.0;
    let thickness_m: f64 = 80_000.0;
    let dust_extinction_per_m =
        0.5 / (scale_height_m * (1.0 - (-thickness_m / scale_height_m).exp()));
    let dust_albedo = [0.97, 0.92, 0.74];
    let orbit_factor = 1.0 / (1.524 * 1.524);
    Atmosphere {
        bottom_radius_m: 3_389_500.0,
        top_radius_m: 3_389_500.0 + thickness_m,
        constituents: vec![
            Constituent {
                name: "rayleigh".into(),
                scattering_per_m: earth.constituents[0]
                    .scattering_per_m
                    .iter()
                    .map(|beta| beta * 0.0202)
                    .collect(),
                absorption_per_m: vec![0.0; 3],
                profile: DensityProfile::exponential(scale_height_m),
                phase: PhaseFunction::Rayleigh,
            },
            Constituent {
                name: "mie".into(),
                scattering_per_m: dust_albedo
                    .iter()
                    .map(|albedo| dust_extinction_per_m * albedo)
                    .collect(),
                absorption_per_m: dust_albedo
                    .iter()
                    .map(|albedo| dust_extinction_per_m * (1.0 - albedo))
                    .collect(),
                profile: DensityProfile::exponential(scale_height_m),
                phase: PhaseFunction::HenyeyGreenstein { g: 0.65 },
            },
        ],
        ground_albedo: vec![0.30, 0.20, 0.12],
        sun_angular_radius_rad: earth.sun_angular_radius_rad * 1.0 / 1.524,
        solar_irradiance: earth
            .solar_irradiance
            .iter()
            .map(|irradiance| irradiance * orbit_factor)
            .collect(),
        wavelengths_nm: RGB_WAVELENGTHS_NM.to_vec(),
    }
}

/// Radius of the slab preset's planet, metres: 10¹¹ m. A ray at cos θ = 0.1 crosses 100 km of a
/// 10 km slab, over which the local zenith turns by 10⁻⁶ rad: the slant optical depth then
/// differs from the plane-parallel one by about 10⁻⁵ relative (at 10⁹ m it was 10⁻³, visible
/// against the published answers). f64 positions keep 10⁻⁵ m resolution there.
pub const SLAB_BOTTOM_RADIUS_M: f64 = 1.0e11;
/// Thickness of the slab preset's layer, metres.
pub const SLAB_THICKNESS_M: f64 = 10_000.0;

/// A near plane-parallel slab for published benchmarks (van de Hulst 1980, DISORT's test
/// problems): one constituent of constant density over a planet of radius 10¹¹ m, of total
/// vertical optical depth `optical_depth`, single-scattering albedo `single_scattering_albedo`
/// and the given phase function, over a Lambertian ground of albedo `ground_albedo`. Three
/// identical channels; solar irradiance 1 so that radiance reads as `L / E_sun`.
pub fn slab(
    optical_depth: f64,
    single_scattering_albedo: f64,
    phase: PhaseFunction,
    ground_albedo: f64,
) -> Atmosphere {
    let extinction_per_m = optical_depth / SLAB_THICKNESS_M;
    Atmosphere {
        bottom_radius_m: SLAB_BOTTOM_RADIUS_M,
        top_radius_m: SLAB_BOTTOM_RADIUS_M + SLAB_THICKNESS_M,
        constituents: vec![Constituent {
            name: "slab".into(),
            scattering_per_m: vec![extinction_per_m * single_scattering_albedo; 3],
            absorption_per_m: vec![extinction_per_m * (1.0 - single_scattering_albedo); 3],
            profile: DensityProfile::constant(),
            phase,
        }],
        ground_albedo: vec![ground_albedo; 3],
        sun_angular_radius_rad: 0.004675,
        solar_irradiance: vec![1.0; 3],
        wavelengths_nm: RGB_WAVELENGTHS_NM.to_vec(),
    }
}
