//! Height fog: a grey layer of droplets near the ground, dense up to a base altitude and thinning
//! exponentially above it (`[fog]` of the scene, docs/fog.md). Two ways to draw it, chosen per
//! scene ([`FogMethod`], said by `skylut explain`):
//! - as a constituent of the atmosphere ([`FogMedium::constituent`]), which the tables then carry
//!   with every order of scattering, where their rows resolve its scale height;
//! - in the light pass over the tables (shaders/common/fog.wgsl), where they cannot: a march of
//!   the fog's own shell with each step's optical depth integrated in closed form, lit by the sun
//!   through the transmittance table and the fog above the sample (a Chapman function), its
//!   higher orders by Wrenninge's octaves, and by the sky and the ground from the irradiance
//!   table. [`FogMedium::light_pass`] is its CPU twin.
//!
//! Lengths in metres at this API, kilometres on the GPU ([`FogLayerGpu`]).

use crate::atmosphere::{Atmosphere, Constituent, DensityLayer, DensityProfile, PhaseFunction};
use crate::lut::LutData;
use crate::scene::{Fog, FogMethod};
use crate::units::{km_from_m, km_from_m_vector, m_from_km};
use bytemuck::{Pod, Zeroable};
use glam::DVec3;
use std::f64::consts::PI;

/// The contrast at which a dark object is just seen against the horizon sky, defining the
/// meteorological visibility V (Koschmieder 1924, with the WMO's threshold of 2 %): a medium of
/// extinction β lets an object at distance V show contrast e^(−βV) = 0.02, so β = −ln 0.02 / V
/// ≈ 3.912 / V.
pub const VISIBILITY_CONTRAST_THRESHOLD: f64 = 0.02;

/// The fog's shell reaches this many scale heights above its base: the density there,
/// e^(−16) ≈ 10⁻⁷ of the base's, leaves an optical depth below 10⁻⁵ even for a visibility of
/// 1 m and a scale height of 100 m.
pub const FOG_TOP_SCALE_HEIGHTS: f64 = 16.0;

/// A scale height the tables resolve must span at least the altitude of this many of the
/// scattering table's r rows above the ground (the rows are spaced evenly in ρ = √(r² − R²), so
/// row k lies at ≈ ρ_k² / 2R: k = 3 is 9 times row 1's altitude).
pub const TABLE_ROWS_PER_SCALE_HEIGHT: u32 = 3;

/// Extinction coefficient (per metre) of a medium of meteorological visibility `visibility_m`
/// (Koschmieder: β = −ln(contrast threshold) / V).
pub fn extinction_from_visibility_per_m(visibility_m: f64) -> f64 {
    -VISIBILITY_CONTRAST_THRESHOLD.ln() / visibility_m
}

/// The fog as physics: extinction at the base, what share of it scatters, the phase function,
/// where the dense part ends and how fast the density falls above it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FogMedium {
    /// Extinction at full density (at and below the base), per metre.
    pub extinction_per_m: f64,
    /// Scattering over extinction.
    pub single_scattering_albedo: f64,
    /// Asymmetry g of the phase function ([`FogMedium::phase`]).
    pub phase_g: f64,
    /// Altitude up to which the density is full, metres above the ground sphere.
    pub base_m: f64,
    /// Scale height of the exponential fall above the base, metres.
    pub scale_height_m: f64,
    /// Samples of the light pass's march along the part of a view ray in the fog's shell.
    pub march_steps: u32,
    /// The light pass's multiple-scattering octaves and their factors a, b, c (Wrenninge et
    /// al. 2013): octave i scatters aⁱ of the sun's light, through bⁱ of the fog's optical depth
    /// toward the sun, with the asymmetry cⁱ g.
    pub octaves: u32,
    /// The octaves' factors a, b, c.
    pub octave_factors: [f64; 3],
}

/// What the light pass's march of the fog gives for one view ray (CPU twin of
/// `fog_along_ray`, shaders/common/fog.wgsl).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FogSample {
    /// Light the fog scatters toward the camera, not yet dimmed by the air in front of it (the
    /// atmosphere's solar irradiance unit per steradian).
    pub radiance: [f64; 4],
    /// Transmittance of the fog along the ray (grey).
    pub transmittance: f64,
    /// Mean distance of the fog's scattering from the camera, weighted by what of it reaches the
    /// camera, metres (0 where the ray meets no fog).
    pub mean_distance_m: f64,
}

impl FogMedium {
    /// The medium of a scene's `[fog]` (None when the fog is off).
    pub fn of(fog: &Fog) -> Option<FogMedium> {
        fog.on().then(|| FogMedium {
            extinction_per_m: extinction_from_visibility_per_m(fog.visibility_m),
            single_scattering_albedo: fog.single_scattering_albedo,
            phase_g: fog.phase_g,
            base_m: fog.base_m,
            scale_height_m: fog.height_m,
            march_steps: fog.march_steps,
            octaves: fog.octaves,
            octave_factors: [
                fog.octave_scattering,
                fog.octave_extinction,
                fog.octave_asymmetry,
            ],
        })
    }

    /// Relative density at `altitude_m` (metres above the ground sphere): 1 up to the base,
    /// exp(−(h − base) / H) above it.
    pub fn density_at(&self, altitude_m: f64) -> f64 {
        (-(altitude_m - self.base_m).max(0.0) / self.scale_height_m).exp()
    }

    /// Altitude of the top of the fog's shell, metres: [`FOG_TOP_SCALE_HEIGHTS`] above the base,
    /// at most the atmosphere's thickness.
    pub fn top_m(&self, atmosphere: &Atmosphere) -> f64 {
        (self.base_m + FOG_TOP_SCALE_HEIGHTS * self.scale_height_m).min(atmosphere.thickness_m())
    }

    /// The fog as a constituent of the atmosphere: grey scattering and absorption, the profile
    /// min(1, exp(−(h − base)/H)) as one layer of Bruneton's form (exp term e^(base/H), rate
    /// −1/H, clamped to 1 below the base), a Cornette–Shanks phase ([`FogMedium::phase`]).
    pub fn constituent(&self, channels: usize) -> Constituent {
        let scattering = self.extinction_per_m * self.single_scattering_albedo;
        let absorption = self.extinction_per_m - scattering;
        Constituent {
            name: "fog".to_string(),
            scattering_per_m: vec![scattering; channels],
            absorption_per_m: vec![absorption; channels],
            profile: DensityProfile {
                layers: vec![DensityLayer {
                    width_m: 0.0,
                    exp_term: (self.base_m / self.scale_height_m).exp(),
                    exp_scale_per_m: -1.0 / self.scale_height_m,
                    linear_term_per_m: 0.0,
                    constant_term: 0.0,
                }],
            },
            phase: self.phase(),
        }
    }

    /// The fog's phase function: Cornette and Shanks' (1992), the Mie-like one of the presets'
    /// aerosols, so that at the same g the tables store the fog's single scattering with theirs
    /// in table B, phase applied per pixel, and not as a ratio on the table's coarse ν axis.
    pub fn phase(&self) -> PhaseFunction {
        PhaseFunction::CornetteShanks { g: self.phase_g }
    }

    /// Steps of the light pass's march over a span of optical depth `span_depth`: one per
    /// [`FOG_STEP_OPTICAL_DEPTH`], at least [`FOG_MIN_STEPS`], at most `march_steps`
    /// (`fog_march_steps` in shaders/common/fog.wgsl).
    pub fn march_steps(&self, span_depth: f64) -> u32 {
        let most = self.march_steps.max(1);
        ((span_depth / FOG_STEP_OPTICAL_DEPTH).ceil() as u32).clamp(FOG_MIN_STEPS.min(most), most)
    }

    /// The GPU form; `atmosphere` places the shell's top.
    pub fn to_gpu(&self, atmosphere: &Atmosphere) -> FogLayerGpu {
        FogLayerGpu {
            extinction_per_km: crate::units::per_km_from_per_m(self.extinction_per_m) as f32,
            single_scattering_albedo: self.single_scattering_albedo as f32,
            phase_g: self.phase_g as f32,
            march_steps: self.march_steps,
            base_km: km_from_m(self.base_m) as f32,
            scale_height_km: km_from_m(self.scale_height_m) as f32,
            top_radius_km: km_from_m(atmosphere.bottom_radius_m + self.top_m(atmosphere)) as f32,
            octaves: self.octaves,
            octave_scattering: self.octave_factors[0] as f32,
            octave_extinction: self.octave_factors[1] as f32,
            octave_asymmetry: self.octave_factors[2] as f32,
            _pad: 0,
        }
    }

    /// The light pass's fog along a view ray from `camera_m` (metres from the planet's centre)
    /// along the unit `view` up to `distance_m` (a surface, or infinity for the sky), the sun
    /// toward `sun`, the air's light from `lut` (the tables of `atmosphere` without the fog). The
    /// twin of `fog_along_ray` (shaders/common/fog.wgsl), step for step, in f64.
    pub fn light_pass(
        &self,
        lut: &LutData,
        atmosphere: &Atmosphere,
        camera_m: DVec3,
        view: DVec3,
        sun: DVec3,
        distance_m: f64,
    ) -> FogSample {
        let none = FogSample {
            radiance: [0.0; 4],
            transmittance: 1.0,
            mean_distance_m: 0.0,
        };
        let bottom_km = km_from_m(atmosphere.bottom_radius_m);
        let camera = km_from_m_vector(camera_m);
        let top_radius_km = km_from_m(atmosphere.bottom_radius_m + self.top_m(atmosphere));
        let Some((near, far)) =
            crate::reference::geometry::sphere_intersections(camera, view, top_radius_km)
        else {
            return none;
        };
        let near = near.max(0.0);
        let far = far.min(km_from_m(distance_m));
        if !(near < far) {
            return none;
        }
        let sigma = crate::units::per_km_from_per_m(self.extinction_per_m);
        let base_km = km_from_m(self.base_m);
        let height_km = km_from_m(self.scale_height_m);
        let camera_radius = camera.length();
        let camera_altitude = camera_radius - bottom_km;
        let r_mu = camera.dot(view);
        // Altitude at distance t, as h₀ + (2 r₀ μ t + t²) / (r(t) + r₀) (no difference of two
        // radii near 6360 km).
        let altitude_at = |t: f64| {
            let increase = 2.0 * r_mu * t + t * t;
            let radius = (camera_radius * camera_radius + increase).max(0.0).sqrt();
            camera_altitude + increase / (radius + camera_radius).max(1e-9)
        };
        let mean_density = |a: f64, b: f64| mean_density_between(a, b, base_km, height_km);
        let albedo = atmosphere.ground_albedo.clone();
        let nu = view.dot(sun).clamp(-1.0, 1.0);
        let [a, b, c] = self.octave_factors;
        // Octave i's weight aⁱ, optical-depth factor bⁱ and phase (asymmetry cⁱ g) at ν.
        let octaves: Vec<(f64, f64, f64)> = (0..self.octaves.clamp(1, FOG_MAX_OCTAVES))
            .map(|i| {
                let i = i as i32;
                let phase = PhaseFunction::CornetteShanks {
                    g: self.phase_g * c.powi(i),
                };
                (a.powi(i), b.powi(i), phase.evaluate(nu))
            })
            .collect();
        let depth_over = |t0: f64, t1: f64| {
            let (h0, h_mid, h1) = (
                altitude_at(t0),
                altitude_at(0.5 * (t0 + t1)),
                altitude_at(t1),
            );
            sigma * (t1 - t0) * 0.5 * (mean_density(h0, h_mid) + mean_density(h_mid, h1))
        };
        let segment = (far - near) / FOG_SPAN_SEGMENTS as f64;
        let span_depth: f64 = (0..FOG_SPAN_SEGMENTS)
            .map(|index| {
                let t = near + index as f64 * segment;
                depth_over(t, t + segment)
            })
            .sum();
        let steps = self.march_steps(span_depth);
        let dt = (far - near) / steps as f64;
        let mut radiance = [0.0; 4];
        let mut transmittance = 1.0;
        let mut weight_sum = 0.0;
        let mut weighted_distance = 0.0;
        for step in 0..steps {
            let t_a = near + step as f64 * dt;
            let step_depth = depth_over(t_a, t_a + dt);
            let substeps = fog_substeps(step_depth, transmittance);
            let sub_dt = dt / substeps as f64;
            for substep in 0..substeps {
                let t_0 = t_a + substep as f64 * sub_dt;
                let t_m = t_0 + 0.5 * sub_dt;
                // An unsplit step keeps the depth it was sized by.
                let depth = if substeps > 1 {
                    depth_over(t_0, t_0 + sub_dt)
                } else {
                    step_depth
                };
                let step_transmittance = (-depth).exp();
                let weight = transmittance * (1.0 - step_transmittance);
                if weight > 0.0 && transmittance > FOG_VISIBLE_TRANSMITTANCE {
                    let point = camera + view * t_m;
                    let r = lut.mapping.clamp_radius(point.length());
                    let mu_s = (point.dot(sun) / point.length()).clamp(-1.0, 1.0);
                    let air_to_sun = if lut.mapping.ray_intersects_ground(r, mu_s) {
                        [0.0; 4]
                    } else {
                        lut.transmittance_to_top(r, mu_s)
                    };
                    let fog_depth_to_sun =
                        sigma * column_toward(point.length(), mu_s, bottom_km, base_km, height_km);
                    let fog_to_sun = (-fog_depth_to_sun).exp();
                    let sun_octaves: f64 = octaves
                        .iter()
                        .map(|(weight, depth_factor, phase)| {
                            weight * phase * (-depth_factor * fog_depth_to_sun).exp()
                        })
                        .sum();
                    let sky = lut.irradiance(r, mu_s);
                    for channel in 0..lut.channels {
                        let sun_light = air_to_sun[channel] * fog_to_sun;
                        let ground = albedo.get(channel).copied().unwrap_or(0.0);
                        let ambient = (sky[channel] * (1.0 + ground)
                            + ground * mu_s.max(0.0) * sun_light)
                            / (2.0 * PI);
                        let source = self.single_scattering_albedo
                            * lut.solar_irradiance[channel]
                            * (air_to_sun[channel] * sun_octaves + ambient);
                        radiance[channel] += weight * source;
                    }
                    weight_sum += weight;
                    weighted_distance += weight * t_m;
                }
                transmittance *= step_transmittance;
            }
        }
        FogSample {
            radiance,
            transmittance,
            mean_distance_m: if weight_sum > 0.0 {
                m_from_km(weighted_distance / weight_sum)
            } else {
                0.0
            },
        }
    }
}

/// Largest optical depth of one sample of the light pass's march: a step of the march deeper than
/// this is split into sub-steps (at most [`FOG_MAX_SUBSTEPS`]), each lit at its own midpoint, so
/// that the light of a dense stretch comes from where it is scattered and not from the middle
/// of a long step (a step of 1.4 km from inside a 60 m deep fog toward the horizon has τ ≈ 3 in
/// its first 400 m).
pub const FOG_SUBSTEP_OPTICAL_DEPTH: f64 = 0.25;

/// Most sub-steps of one step of the light pass's march.
pub const FOG_MAX_SUBSTEPS: u32 = 16;

/// Below this transmittance from the camera the march no longer splits its steps: what lies
/// behind sends under 10⁻⁴ of its light.
pub const FOG_VISIBLE_TRANSMITTANCE: f64 = 1e-4;

/// The light pass's march takes one step per this much of the span's optical depth, between
/// [`FOG_MIN_STEPS`] and the scene's `march_steps`: a ray that only grazes the fog's thin top
/// takes few.
pub const FOG_STEP_OPTICAL_DEPTH: f64 = 0.25;

/// The fewest steps of the light pass's march (fewer when `march_steps` asks for fewer).
pub const FOG_MIN_STEPS: u32 = 4;

/// Equal segments over which the march's span's optical depth is taken to choose its steps.
pub const FOG_SPAN_SEGMENTS: u32 = 8;

/// Most octaves of the light pass's multiple-scattering approximation (`fog.octaves`).
pub const FOG_MAX_OCTAVES: u32 = 16;

/// Sub-steps of a march step of optical depth `depth` reached through `transmittance`
/// (`fog_substeps` in shaders/common/fog.wgsl).
pub fn fog_substeps(depth: f64, transmittance: f64) -> u32 {
    if transmittance <= FOG_VISIBLE_TRANSMITTANCE {
        return 1;
    }
    ((depth / FOG_SUBSTEP_OPTICAL_DEPTH).ceil() as u32).clamp(1, FOG_MAX_SUBSTEPS)
}

/// The light pass's fog put over what lies behind it (`over_medium` in shaders/render.wgsl):
/// `behind` dimmed by the fog, the fog's light through the air in front of it (the air up to its
/// mean distance: transmittance `air_transmittance`, in-scattering `air_radiance`, which `behind`
/// already holds in full and of which only the fog's transmittance now survives behind the fog).
pub fn over_fog(
    behind: [f64; 4],
    fog: &FogSample,
    air_radiance: [f64; 4],
    air_transmittance: [f64; 4],
) -> [f64; 4] {
    std::array::from_fn(|i| {
        behind[i] * fog.transmittance
            + fog.radiance[i] * air_transmittance[i]
            + air_radiance[i] * (1.0 - fog.transmittance)
    })
}

/// Mean relative density of the fog over a straight stretch whose altitude runs linearly from
/// `a` to `b` (km), base `base` and scale height `height` (km): the density's integral over
/// the altitudes, closed form (∫ min(1, e^(−(h − base)/H)) dh), over their difference; the
/// density itself where they (nearly) agree.
pub fn mean_density_between(a: f64, b: f64, base: f64, height: f64) -> f64 {
    let (low, high) = if a <= b { (a, b) } else { (b, a) };
    if high <= base {
        return 1.0;
    }
    let falloff = |h: f64| (-(h - base) / height).exp();
    if low >= base {
        let span = (high - low) / height;
        if span < 1e-3 {
            return falloff(0.5 * (low + high));
        }
        return falloff(low) * -(-span).exp_m1() / span;
    }
    ((base - low) + height * -(-(high - base) / height).exp_m1()) / (high - low)
}

/// The fog's column (km at unit density) from radius `r` (km) along zenith cosine `mu` to
/// infinity, for a ground sphere of radius `bottom`: above the base, H·d(h)·Ch(r/H, μ) with
/// Chapman's grazing-incidence function; below it, the chord through the dense part plus the
/// column above the base where the ray leaves it. A downward ray (μ < 0) as twice the
/// horizontal column at its lowest point less the upward column from where it starts; one that
/// meets the ground never reaches the sun (a column of 10⁹ km).
pub fn column_toward(r: f64, mu: f64, bottom: f64, base: f64, height: f64) -> f64 {
    if mu >= 0.0 {
        return column_upward(r, mu, bottom, base, height);
    }
    let lowest = r * (1.0 - mu * mu).max(0.0).sqrt();
    if lowest <= bottom {
        return 1e9;
    }
    (2.0 * column_upward(lowest, 0.0, bottom, base, height)
        - column_upward(r, -mu, bottom, base, height))
    .max(0.0)
}

fn column_upward(r: f64, mu: f64, bottom: f64, base: f64, height: f64) -> f64 {
    let base_radius = bottom + base;
    if r >= base_radius {
        let density = (-(r - base_radius) / height).exp();
        return height * density * chapman(r / height, mu);
    }
    // r_b² − r²(1 − μ²), written so that no two numbers near r² are subtracted.
    let across = (base_radius - r) * (base_radius + r) + r * r * mu * mu;
    let chord = across.max(0.0).sqrt() - r * mu;
    let mu_base = (across.max(0.0) / (base_radius * base_radius)).sqrt();
    chord + height * chapman(base_radius / height, mu_base)
}

/// Chapman's grazing-incidence function Ch(x, μ) for an exponential medium, x the radius in
/// scale heights and μ ≥ 0 the zenith cosine: the slant column over the vertical one. For
/// large x the ray's altitude is parabolic in distance (h ≈ μs + s²/2r), which gives
/// Ch ≈ √(πx/2) · erfcx(μ √(x/2)) with erfcx(y) = e^(y²) erfc(y) (Chapman 1931; the parabolic
/// form's error is of order 1/x, 10⁻⁵ for a 600 m fog on the Earth). erfcx by
/// [`scaled_complementary_error_function`].
pub fn chapman(x: f64, mu: f64) -> f64 {
    (0.5 * PI * x).sqrt() * scaled_complementary_error_function(mu * (0.5 * x).sqrt())
}

/// erfcx(y) = e^(y²) erfc(y) for y ≥ 0, within 0.54 % on [0, 20] (tests/suite/fog.rs holds it to
/// tabulated values): Abramowitz and Stegun's bounds 7.1.13, 2 / (√π (y + √(y² + k))), are
/// exact at 0 for k = 4/π and at infinity for k = 2; k is blended between them as
/// k(y) = 2 − (2 − 4/π)·0.9 / (0.9 + y), 0.9 fitted on [0, 20] for the least largest error.
pub fn scaled_complementary_error_function(y: f64) -> f64 {
    let k = 2.0 - (2.0 - 4.0 / PI) * 0.9 / (0.9 + y);
    2.0 / (PI.sqrt() * (y + (y * y + k).sqrt()))
}

/// How a scene's fog is drawn, and why ([`FogMethod::Auto`] chooses).
#[derive(Clone, Debug, PartialEq)]
pub struct FogPlan {
    /// [`FogMethod::Tables`] or [`FogMethod::LightPass`] (never `Auto`).
    pub method: FogMethod,
    /// Why, for `skylut explain`.
    pub reason: String,
}

/// The altitude (m) of the scattering table's r row `row` for a table of `rows` rows over
/// `atmosphere` ([`crate::lut::mapping::Mapping::scattering_slice_radius`]: row k at
/// ρ = k·H / (rows − 1)). Only the r axis of the mapping matters; the other sizes are the
/// defaults'.
pub fn table_row_altitude_m(atmosphere: &Atmosphere, row: u32, rows: u32) -> f64 {
    let bake = crate::scene::Bake::default();
    let mapping = crate::lut::mapping::Mapping {
        bottom_radius_km: km_from_m(atmosphere.bottom_radius_m),
        top_radius_km: km_from_m(atmosphere.top_radius_m),
        transmittance_size: bake.transmittance_size,
        irradiance_size: bake.irradiance_size,
        scattering_size: [
            bake.scattering_size[0],
            bake.scattering_size[1],
            bake.scattering_size[2],
            rows,
        ],
        mu_s_min: bake.max_sun_zenith_deg.to_radians().cos(),
        mu_warp: 0.0,
    };
    m_from_km(mapping.scattering_slice_radius(row) - mapping.bottom_radius_km)
}

/// How `fog` is drawn for a bake whose scattering table has `r_rows` rows: as asked, or with
/// `auto` in the tables when its scale height reaches [`TABLE_ROWS_PER_SCALE_HEIGHT`] rows'
/// altitude (and its base lies below row 1), else in the light pass.
pub fn plan(fog: &Fog, atmosphere: &Atmosphere, r_rows: u32) -> FogPlan {
    let needed_m = table_row_altitude_m(atmosphere, TABLE_ROWS_PER_SCALE_HEIGHT, r_rows);
    let resolved = fog.height_m >= needed_m;
    match fog.method {
        FogMethod::Tables => FogPlan {
            method: FogMethod::Tables,
            reason: format!(
                "as asked (fog.method = \"tables\"): a constituent of the atmosphere, every order in the tables{}",
                if resolved { String::new() } else {
                    format!("; its scale height {:.0} m is below the {needed_m:.0} m of the {TABLE_ROWS_PER_SCALE_HEIGHT} lowest r rows, which cannot resolve it", fog.height_m)
                }
            ),
        },
        FogMethod::LightPass => FogPlan {
            method: FogMethod::LightPass,
            reason: "as asked (fog.method = \"light-pass\"): marched in the shading pass over the tables".to_string(),
        },
        FogMethod::Auto if resolved => FogPlan {
            method: FogMethod::Tables,
            reason: format!(
                "its scale height {:.0} m spans the {needed_m:.0} m of the scattering table's {TABLE_ROWS_PER_SCALE_HEIGHT} lowest r rows (of {r_rows}): a constituent of the atmosphere, every order in the tables",
                fog.height_m
            ),
        },
        FogMethod::Auto => FogPlan {
            method: FogMethod::LightPass,
            reason: format!(
                "its scale height {:.0} m is below the {needed_m:.0} m of the scattering table's {TABLE_ROWS_PER_SCALE_HEIGHT} lowest r rows (of {r_rows}), which cannot resolve it: marched in the shading pass over the tables",
                fog.height_m
            ),
        },
    }
}

/// The fog on the GPU, a member of the frame's uniform (`FrameGpu::fog`). WGSL: `FogLayer`
/// (shaders/common/frame.wgsl).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct FogLayerGpu {
    /// Extinction at full density, per km.
    pub extinction_per_km: f32,
    /// Scattering over extinction.
    pub single_scattering_albedo: f32,
    /// Asymmetry g of the Cornette–Shanks phase function.
    pub phase_g: f32,
    /// Samples of the march through the fog's shell.
    pub march_steps: u32,
    /// Altitude of the base, km.
    pub base_km: f32,
    /// Scale height above the base, km.
    pub scale_height_km: f32,
    /// Radius of the top of the fog's shell, km.
    pub top_radius_km: f32,
    /// Multiple-scattering octaves (1: single scattering).
    pub octaves: u32,
    /// Octave factor a of the scattering.
    pub octave_scattering: f32,
    /// Octave factor b of the optical depth toward the sun.
    pub octave_extinction: f32,
    /// Octave factor c of the asymmetry.
    pub octave_asymmetry: f32,
    /// Padding to 16 bytes.
    pub _pad: u32,
}

/// Member offsets of [`FogLayerGpu`], for the layout test against naga.
pub fn mirrored_layout() -> (&'static str, usize, Vec<(&'static str, usize)>) {
    use std::mem::{offset_of, size_of};
    (
        "FogLayer",
        size_of::<FogLayerGpu>(),
        vec![
            (
                "extinction_per_km",
                offset_of!(FogLayerGpu, extinction_per_km),
            ),
            (
                "single_scattering_albedo",
                offset_of!(FogLayerGpu, single_scattering_albedo),
            ),
            ("phase_g", offset_of!(FogLayerGpu, phase_g)),
            ("march_steps", offset_of!(FogLayerGpu, march_steps)),
            ("base_km", offset_of!(FogLayerGpu, base_km)),
            ("scale_height_km", offset_of!(FogLayerGpu, scale_height_km)),
            ("top_radius_km", offset_of!(FogLayerGpu, top_radius_km)),
            ("octaves", offset_of!(FogLayerGpu, octaves)),
            (
                "octave_scattering",
                offset_of!(FogLayerGpu, octave_scattering),
            ),
            (
                "octave_extinction",
                offset_of!(FogLayerGpu, octave_extinction),
            ),
            (
                "octave_asymmetry",
                offset_of!(FogLayerGpu, octave_asymmetry),
            ),
        ],
    )
}
