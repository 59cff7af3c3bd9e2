//! Where a scene's atmosphere lies beyond what the chosen table sizes can represent, estimated
//! before baking from the atmosphere and the settings alone ([`table_limits`]), each with how
//! far and what would do: `skylut explain` lists them in the plan, `skylut bake` warns of them on
//! stderr, so that a wrong sky is not baked quietly. And which quadrature the scattering passes
//! take, and why ([`quadrature`]).
//!
//! The estimates:
//! - **radii in f32**: the passes hold radii in f32 kilometres, whose spacing at the planet's
//!   radius R is 2^(⌊log₂ R⌋ − 23) km; against the shell's thickness it is the geometry's
//!   resolution. On a 10⁶ km planet under a 10 km layer it is 62 m, 1/160 of the layer, and the
//!   tables' single scattering at the ground came out 14 times the reference (tests/HARD_CASES.md,
//!   "Known limits"). Over [`RADIUS_RESOLUTION_LIMIT`] of the thickness it is a limit.
//! - **the upper sky's μ rows**: the scattering table's rows between view zenith 0° and 60° seen
//!   from the ground. Bruneton's rows are linear in the distance to the top, so on a shell thin
//!   against its planet they crowd every μ ∈ [0.5, 1] into a row or two (van de Hulst's 3a at
//!   μ = 0.5: +131 % with them, `bake.mu_warp` docs/bake.md "Thin shells"). Under
//!   [`UPPER_SKY_ROWS_LIMIT`] rows it is a limit; the suggestion is the smallest `mu_warp` of 1,
//!   10, 100 and 1000 that gives twice as many.
//! - **optical depth between r slices**: the largest vertical optical depth between two
//!   neighbouring r slices of the scattering table, in the most opaque channel. The tables
//!   interpolate linearly in r, so where the light falls by more than a factor e from one slice to
//!   the next (a dense low fog, a thick slab), over [`SLICE_OPTICAL_DEPTH_LIMIT`], it is a limit;
//!   the suggestion is the r slices that bring it to half that.

use super::BakeSettings;
use crate::atmosphere::Atmosphere;
use crate::lut::mapping::Mapping;
use crate::units::{km_from_m, m_from_km};
use glam::DVec3;

/// The largest f32 spacing of the planet's radius, as a fraction of the shell's thickness, that
/// the tables' geometry resolves.
pub const RADIUS_RESOLUTION_LIMIT: f64 = 1e-3;

/// The fewest scattering-table rows between view zenith 0° and 60° from the ground.
pub const UPPER_SKY_ROWS_LIMIT: f64 = 2.0;

/// The largest vertical optical depth between two neighbouring r slices.
pub const SLICE_OPTICAL_DEPTH_LIMIT: f64 = 1.0;

/// One way the tables cannot represent the scene's atmosphere.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct TableLimit {
    /// What is estimated: "radius resolution", "upper-sky rows", "optical depth between r slices".
    pub estimate: &'static str,
    /// Its value for this scene.
    pub value: f64,
    /// The limit it passes.
    pub limit: f64,
    /// What it means, with the numbers.
    pub message: String,
    /// The sizes, warp or geometry that would do.
    pub suggestion: String,
}

/// The mapping of the scattering table of `settings` for `atmosphere`.
fn mapping_of(atmosphere: &Atmosphere, settings: &BakeSettings) -> Mapping {
    Mapping {
        bottom_radius_km: km_from_m(atmosphere.bottom_radius_m),
        top_radius_km: km_from_m(atmosphere.top_radius_m),
        transmittance_size: settings.transmittance_size,
        irradiance_size: settings.irradiance_size,
        scattering_size: settings.scattering_size,
        mu_s_min: settings.max_sun_zenith_deg.to_radians().cos(),
        mu_warp: settings.mu_warp,
    }
}

/// The spacing of f32 numbers at `value` (its unit in the last place).
pub fn f32_spacing(value: f64) -> f64 {
    let value = value.abs().max(f64::MIN_POSITIVE);
    2f64.powi(value.log2().floor() as i32 - 23)
}

/// Rows of the scattering table between view zenith 0° and 60° (μ from 1 to 0.5) seen from the
/// ground, with `mapping`.
pub fn upper_sky_rows(mapping: &Mapping) -> f64 {
    let bottom = mapping.bottom_radius_km;
    let rows = mapping.scattering_size[2] as f64;
    let u = |mu: f64| mapping.scattering_uvwz(bottom, mu, 1.0, mu, false)[2];
    (u(1.0) - u(0.5)).abs() * rows
}

/// The largest vertical optical depth between neighbouring r slices of the scattering table,
/// in the most opaque channel.
pub fn slice_optical_depth(atmosphere: &Atmosphere, mapping: &Mapping) -> f64 {
    let slices = mapping.scattering_size[3];
    let radius_km = |slice: u32| mapping.scattering_slice_radius(slice);
    (0..slices.saturating_sub(1))
        .map(|slice| {
            let (low, high) = (m_from_km(radius_km(slice)), m_from_km(radius_km(slice + 1)));
            crate::reference::optical_depth(
                atmosphere,
                DVec3::new(0.0, 0.0, low),
                DVec3::Z,
                (high - low).max(0.0),
            )
            .iter()
            .map(|estimate| estimate.value)
            .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max)
}

/// Every limit of the tables of `settings` for `atmosphere` that the atmosphere passes, with how
/// far and what would do (none for the presets at the default sizes).
pub fn table_limits(atmosphere: &Atmosphere, settings: &BakeSettings) -> Vec<TableLimit> {
    let mut limits = Vec::new();
    let mapping = mapping_of(atmosphere, settings);
    let thickness_km = mapping.top_radius_km - mapping.bottom_radius_km;
    let spacing_km = f32_spacing(mapping.bottom_radius_km);
    let resolution = spacing_km / thickness_km.max(1e-12);
    if resolution > RADIUS_RESOLUTION_LIMIT {
        // The largest radius whose spacing keeps to the limit.
        let largest_km = 2f64.powf((RADIUS_RESOLUTION_LIMIT * thickness_km).log2() + 23.0);
        limits.push(TableLimit {
            estimate: "radius resolution",
            value: resolution,
            limit: RADIUS_RESOLUTION_LIMIT,
            message: format!(
                "the passes hold radii in f32 kilometres, {:.3} m apart at the planet's {:.4e} km: {:.2e} of the {:.3} km shell (the limit is {:e}), so the tables' geometry cannot resolve the layer",
                m_from_km(spacing_km),
                mapping.bottom_radius_km,
                resolution,
                thickness_km,
                RADIUS_RESOLUTION_LIMIT
            ),
            suggestion: format!(
                "a planet of at most {:.3e} km (atmosphere.bottom_radius_m ≤ {:.3e}) with the same shell; a shell this thin is plane-parallel long before that",
                largest_km,
                m_from_km(largest_km)
            ),
        });
    }
    let rows = upper_sky_rows(&mapping);
    if rows < UPPER_SKY_ROWS_LIMIT {
        let warped = [1.0, 10.0, 100.0, 1000.0].into_iter().find(|&warp| {
            upper_sky_rows(&Mapping {
                mu_warp: warp,
                ..mapping
            }) >= 2.0 * UPPER_SKY_ROWS_LIMIT
        });
        limits.push(TableLimit {
            estimate: "upper-sky rows",
            value: rows,
            limit: UPPER_SKY_ROWS_LIMIT,
            message: format!(
                "{rows:.2} of the scattering table's {} μ rows lie between view zenith 0° and 60° from the ground (the limit is {UPPER_SKY_ROWS_LIMIT}): the shell, {thickness_km:.3} km on a {:.4e} km planet, is thin against it, and the upper sky is interpolated across a row or two",
                mapping.scattering_size[2],
                mapping.bottom_radius_km
            ),
            suggestion: match warped {
                Some(warp) if warp > settings.mu_warp => format!(
                    "bake.mu_warp = {warp} ({:.1} rows)",
                    upper_sky_rows(&Mapping {
                        mu_warp: warp,
                        ..mapping
                    })
                ),
                _ => format!(
                    "more μ rows (bake.scattering_size[2] = {})",
                    (mapping.scattering_size[2] as f64 * 2.0 * UPPER_SKY_ROWS_LIMIT / rows.max(1e-3)).ceil() as u64
                ),
            },
        });
    }
    let depth = slice_optical_depth(atmosphere, &mapping);
    if depth > SLICE_OPTICAL_DEPTH_LIMIT {
        let slices = mapping.scattering_size[3];
        let needed = (slices as f64 * depth / (0.5 * SLICE_OPTICAL_DEPTH_LIMIT)).ceil() as u64;
        limits.push(TableLimit {
            estimate: "optical depth between r slices",
            value: depth,
            limit: SLICE_OPTICAL_DEPTH_LIMIT,
            message: format!(
                "the light falls by e^{depth:.2} from one r slice of the scattering table to the next, vertically (the limit is e^{SLICE_OPTICAL_DEPTH_LIMIT}), and the tables interpolate linearly in r: a layer this dense is sampled too coarsely in altitude"
            ),
            suggestion: format!(
                "about {needed} r slices (bake.scattering_size[3]), for half the limit; or a thinner medium"
            ),
        });
    }
    limits
}

/// Which rule the single- and multiple-scattering passes integrate their view rays by, and why
/// (`BakeSettings::exponential_quadrature_for`), as the plan says it.
pub fn quadrature(atmosphere: &Atmosphere, settings: &BakeSettings) -> String {
    let step = settings.largest_step_optical_depth(atmosphere);
    let change = settings.largest_step_extinction_change(atmosphere);
    let limit = super::EXPONENTIAL_QUADRATURE_STEP_DEPTH;
    let change_limit = super::EXPONENTIAL_QUADRATURE_LOG_CHANGE;
    let samples = settings.scattering_samples;
    let measured = format!("the thickest of the view rays' {samples} steps is {step:.3} optical depths (limit {limit}), and the extinction changes by at most e^{change:.2} over a vertical step (limit e^{change_limit})");
    if settings.exponential_quadrature_for(atmosphere) {
        format!("in optical depth, with sub-steps across thin layers: {measured}; Simpson's rule overestimates such steps' light and the orders amplify it")
    } else {
        format!("Simpson's rule: {measured}")
    }
}
