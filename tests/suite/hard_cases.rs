//! Hard cases on the CPU (tests/HARD_CASES.md lists each with what is asserted): the f64
//! reference over extreme atmospheres and hard rays, fixed and property-based, and the table path
//! (the CPU twin of the shaders' sampling) on the golden Earth tables at the horizon, at the
//! nadir sun, at ν's limits and for cameras below the ground, on the top of the atmosphere and
//! in space.
//!
//! Property-based cases: `SKYLUT_STRESS_CASES` sets how many random cases each property runs
//! (default 48; the closing note's full run used 2000).

use crate::common;

use glam::DVec3;
use proptest::prelude::*;
use rayon::prelude::*;
use skylut::atmosphere::{earth, Atmosphere, Constituent, DensityProfile, PhaseFunction};
use skylut::lut::files;
use skylut::lut::LutData;
use skylut::reference::geometry::{atmosphere_segment, clamp_above_ground, sphere_intersections};
use skylut::reference::{
    optical_depth, single_scattering, transmittance_along, transmittance_between,
    SingleScatteringSettings,
};
use std::path::Path;

/// Cases per property: `SKYLUT_STRESS_CASES`, else 48.
fn stress_cases() -> u32 {
    std::env::var("SKYLUT_STRESS_CASES")
        .ok()
        .and_then(|text| text.parse().ok())
        .unwrap_or(48)
}

/// The random seed of the property tests: `SKYLUT_STRESS_SEED`, else a fixed one, so a test run
/// is repeatable and a failure can be replayed.
fn stress_seed() -> proptest::test_runner::RngSeed {
    proptest::test_runner::RngSeed::Fixed(
        std::env::var("SKYLUT_STRESS_SEED")
            .ok()
            .and_then(|text| text.parse().ok())
            .unwrap_or(0x5EED),
    )
}

/// Loose quadrature: these tests assert bounds and signs, not digits.
const LOOSE: SingleScatteringSettings = SingleScatteringSettings {
    relative_tolerance: 1e-4,
    optical_depth_tolerance: 1e-6,
};

/// The hard camera altitudes (metres above the ground) of an atmosphere: on the ground, 1 mm
/// above it, 1 km below it, on the top, 1 mm under and over it, and 10⁵ km away.
fn hard_altitudes_m(atmosphere: &Atmosphere) -> Vec<(&'static str, f64)> {
    let top = atmosphere.thickness_m();
    vec![
        ("on the ground", 0.0),
        ("1 mm above the ground", 1e-3),
        ("1 km below the ground", -1000.0),
        ("1 mm under the top", top - 1e-3),
        ("on the top", top),
        ("1 mm over the top", top + 1e-3),
        ("10^5 km away", 1.0e8),
    ]
}

/// Cosines of the hard view zenith angles from radius `r_m`: straight up and down, level, the
/// tangents to the ground and to the top (where they exist) and 10⁻⁷ either side of each.
fn hard_view_cosines(atmosphere: &Atmosphere, r_m: f64) -> Vec<f64> {
    let mut cosines = vec![1.0, -1.0, 0.0];
    for radius in [atmosphere.bottom_radius_m, atmosphere.top_radius_m] {
        if r_m > radius {
            let tangent = -(1.0 - (radius / r_m).powi(2)).sqrt();
            cosines.extend([tangent, tangent + 1e-7, tangent - 1e-7]);
        }
    }
    cosines
        .into_iter()
        .map(|mu: f64| mu.clamp(-1.0, 1.0))
        .collect()
}

/// The direction of zenith cosine `mu` in the x–z plane at a point on the +z axis.
fn direction(mu: f64) -> DVec3 {
    DVec3::new((1.0 - mu * mu).max(0.0).sqrt(), 0.0, mu)
}

/// Sun directions: zenith, 60°, horizon, 95° (twilight), the bake's 102°, the nadir, with an
/// azimuth that keeps ν off its limits.
fn hard_suns() -> Vec<DVec3> {
    [0.0f64, 60.0, 90.0, 95.0, 102.0, 180.0]
        .iter()
        .map(|zenith_deg| {
            let zenith = zenith_deg.to_radians();
            DVec3::new(zenith.sin() * 0.6, zenith.sin() * 0.8, zenith.cos()).normalize()
        })
        .collect()
}

/// Largest phase function value at `nu` among the constituents that scatter.
fn max_phase(atmosphere: &Atmosphere, nu: f64) -> f64 {
    atmosphere
        .constituents
        .iter()
        .filter(|constituent| {
            constituent
                .scattering_per_m
                .iter()
                .any(|&value| value > 0.0)
        })
        .map(|constituent| constituent.phase.evaluate(nu))
        .fold(0.0, f64::max)
}

/// Asserts the reference's physics for one ray; `what` names it in the message.
/// - transmittance finite, in [0, 1], equal both ways between the camera and where the ray
///   leaves, and non-increasing along the ray;
/// - single scattering finite, ≥ 0 and at most `E · max_i P_i(ν) · (1 − T)`, since β_s ≤ β_ext
///   and T_sun ≤ 1 in `L₁ = ∫ T β_s P T_sun E ds ≤ E P_max ∫ T β_ext ds`.
pub(crate) fn check_reference_ray(
    atmosphere: &Atmosphere,
    camera: DVec3,
    view: DVec3,
    sun: DVec3,
    what: &str,
) {
    let transmittance = transmittance_along(atmosphere, camera, view);
    assert!(
        transmittance
            .iter()
            .all(|&value| value.is_finite() && (0.0..=1.0).contains(&value)),
        "{what}: transmittance {transmittance:?}"
    );
    let start = clamp_above_ground(atmosphere, camera);
    if let Some(segment) = atmosphere_segment(atmosphere, start, view) {
        let (entry, exit) = (start + view * segment.start_m, start + view * segment.end_m);
        // Optical depths both ways agree to 10⁻⁹ relative (the quadrature's tolerance is 10⁻¹¹),
        // plus twice what moving both ends out by 4 ulp of their radius changes: positions far
        // from the centre carry that much rounding, which matters for layers centimetres thick.
        let depth = |a: DVec3, b: DVec3| {
            transmittance_between(atmosphere, a, b)
                .iter()
                .map(|value| -value.ln())
                .collect::<Vec<f64>>()
        };
        let outward = |point: DVec3| point * (1.0 + 4.0 * f64::EPSILON);
        let (forward, backward, moved) = (
            depth(entry, exit),
            depth(exit, entry),
            depth(outward(entry), outward(exit)),
        );
        for channel in 0..forward.len() {
            let (a, b) = (forward[channel], backward[channel]);
            if a.is_infinite() && b.is_infinite() {
                continue; // both underflow to T = 0
            }
            let allowed = 1e-9 * a.max(1.0) + 2.0 * (moved[channel] - a).abs();
            assert!((a - b).abs() <= allowed, "{what}: optical depth {a} from a to b but {b} from b to a in channel {channel} (allowed {allowed:e})");
        }
        // Optical depth from the entry along the view never falls as the far end moves along
        // it (to the quadrature's 10⁻⁹ relative). The same origin and direction each time: a
        // direction recomputed from two far-off points differs by 10⁻¹¹ rad, which on a grazing
        // ray through a centimetre-thin layer moves τ by 10⁻⁷.
        let mut previous = vec![0.0f64; atmosphere.channel_count()];
        for step in 1..=8 {
            let length = (segment.end_m - segment.start_m) * step as f64 / 8.0;
            let partial: Vec<f64> = optical_depth(atmosphere, entry, view, length)
                .iter()
                .map(|estimate| estimate.value)
                .collect();
            for (channel, (now, before)) in partial.iter().zip(&previous).enumerate() {
                assert!(*now >= before - 1e-9 * before.max(1.0) || now.is_infinite(), "{what}: transmittance rises along the ray in channel {channel}: optical depth {before} then {now}");
            }
            previous = partial;
        }
    }
    let single = single_scattering(atmosphere, camera, view, sun, LOOSE);
    let bound = max_phase(atmosphere, view.dot(sun));
    for (channel, estimate) in single.iter().enumerate() {
        let limit = atmosphere.solar_irradiance[channel] * bound * (1.0 - transmittance[channel]);
        assert!(
            estimate.value.is_finite() && estimate.value >= 0.0,
            "{what}: single scattering {:?} in channel {channel}",
            estimate
        );
        assert!(
            estimate.value <= limit * (1.0 + 1e-3) + 1e-12,
            "{what}: single scattering {} over its energy bound {limit} in channel {channel}",
            estimate.value
        );
    }
}

#[test]
fn extreme_atmospheres_are_valid() {
    for (name, atmosphere) in common::extreme_atmospheres() {
        atmosphere
            .validate()
            .unwrap_or_else(|error| panic!("{name}: {error}"));
    }
    let thick = common::extreme_atmospheres()
        .into_iter()
        .find(|(name, _)| *name == "zenith optical depth 50")
        .unwrap()
        .1;
    assert!((common::zenith_optical_depth(&thick) - 50.0).abs() < 1e-6);
}

/// Every extreme atmosphere × every hard camera × every hard view × every hard sun.
#[test]
fn the_reference_is_finite_and_bounded_for_extreme_atmospheres_and_hard_rays() {
    let cases = common::extreme_atmospheres();
    cases.par_iter().for_each(|(name, atmosphere)| {
        for (camera_name, altitude_m) in hard_altitudes_m(atmosphere) {
            let r_m = (atmosphere.bottom_radius_m + altitude_m).max(0.0);
            let camera = DVec3::new(0.0, 0.0, r_m);
            for mu in hard_view_cosines(atmosphere, r_m.max(atmosphere.bottom_radius_m)) {
                for sun in hard_suns() {
                    check_reference_ray(
                        atmosphere,
                        camera,
                        direction(mu),
                        sun,
                        &format!("{name}, camera {camera_name}, view μ = {mu}, sun {sun}"),
                    );
                }
            }
        }
    });
}

#[test]
fn vacuum_and_zero_coefficients_transmit_everything_and_scatter_nothing() {
    for (name, atmosphere) in common::extreme_atmospheres()
        .into_iter()
        .filter(|(name, _)| {
            name.starts_with("zero everything") || name.starts_with("no constituents")
        })
    {
        let camera = DVec3::new(0.0, 0.0, atmosphere.bottom_radius_m + 10.0);
        for mu in [1.0, 0.0, -0.01, -1.0] {
            assert_eq!(
                transmittance_along(&atmosphere, camera, direction(mu)),
                vec![1.0; 3],
                "{name}"
            );
            let single = single_scattering(&atmosphere, camera, direction(mu), DVec3::Z, LOOSE);
            assert!(
                single.iter().all(|estimate| estimate.value == 0.0),
                "{name}: {single:?}"
            );
        }
    }
}

#[test]
fn the_sun_at_the_nadir_leaves_a_ground_camera_in_the_planets_shadow() {
    let atmosphere = earth();
    let camera = DVec3::new(0.0, 0.0, atmosphere.bottom_radius_m + 1.0);
    for mu in [1.0, 0.5, 0.0, -1e-7, -0.5] {
        let single = single_scattering(&atmosphere, camera, direction(mu), -DVec3::Z, LOOSE);
        assert!(
            single.iter().all(|estimate| estimate.value == 0.0),
            "view μ = {mu}: {single:?}"
        );
    }
}

/// Rays grazing a sphere, from 1 mm to 10⁵ km above it, for spheres of 1 km to 10¹¹ m: 10⁻⁹
/// inside the tangent cosine the ray meets the sphere with both roots bracketing the tangent
/// point's distance, 10⁻⁶ outside it misses; no NaN either way.
#[test]
fn rays_grazing_a_sphere_meet_it_at_the_tangent_point_or_miss() {
    for radius_m in [1_000.0f64, 6_360_000.0, 1.0e9, 1.0e11] {
        for height_m in [1e-3f64, 1.0, 1.0e3, 1.0e8] {
            let r = radius_m + height_m;
            // −√(h (2R + h)) / r, free of the cancellation in √(1 − (R/r)²).
            let tangent = -(height_m * (2.0 * radius_m + height_m)).sqrt() / r;
            let tangent_distance = (height_m * (2.0 * radius_m + height_m)).sqrt();
            let origin = DVec3::new(0.0, 0.0, r);
            let what = format!("radius {radius_m} m, height {height_m} m");
            let (near, far) = sphere_intersections(origin, direction(tangent - 1e-9), radius_m)
                .unwrap_or_else(|| panic!("{what}: 1e-9 inside the tangent misses"));
            assert!(
                near.is_finite() && far.is_finite() && near <= far,
                "{what}: {near} {far}"
            );
            assert!(near <= tangent_distance * (1.0 + 1e-9) && far >= tangent_distance * (1.0 - 1e-9), "{what}: roots {near}, {far} do not bracket the tangent point at {tangent_distance}");
            if let Some((near, far)) =
                sphere_intersections(origin, direction(tangent + 1e-6), radius_m)
            {
                assert!(
                    far < 0.0,
                    "{what}: 1e-6 outside the tangent meets the sphere ahead, at {near} and {far}"
                );
            }
        }
    }
}

#[test]
fn a_camera_below_the_ground_sees_what_it_sees_from_the_ground() {
    let atmosphere = earth();
    let ground = DVec3::new(0.0, 0.0, atmosphere.bottom_radius_m);
    let below = DVec3::new(0.0, 0.0, atmosphere.bottom_radius_m - 1000.0);
    let centre = DVec3::ZERO;
    for mu in [1.0, 0.1, 0.0, -0.2] {
        let sun = DVec3::new(0.6, 0.0, 0.8);
        let from_ground = single_scattering(&atmosphere, ground, direction(mu), sun, LOOSE);
        for camera in [below, centre] {
            let clamped = single_scattering(&atmosphere, camera, direction(mu), sun, LOOSE);
            assert_eq!(from_ground, clamped, "view μ = {mu}, camera {camera}");
            assert_eq!(
                transmittance_along(&atmosphere, ground, direction(mu)),
                transmittance_along(&atmosphere, camera, direction(mu))
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Property-based: random atmospheres and rays.

/// A random ray: altitude from 1 km below the ground to 3 thicknesses up (or one of the hard
/// altitudes), direction uniform on the sphere or within 10⁻⁹…10⁻² of the ground's tangent on
/// either side; sun uniform on the sphere.
fn ray_strategy() -> impl Strategy<Value = (f64, f64, f64, f64, f64)> {
    (
        prop_oneof![3 => (-0.2f64..3.0).prop_map(|fraction| fraction), 1 => prop::sample::select(vec![0.0, 1e-9, 1.0, 1.0 + 1e-9, 1.0e3]).prop_map(|fraction| fraction)],
        prop_oneof![1 => (-1.0f64..=1.0).prop_map(|mu| (mu, false)), 1 => (-9.0f64..-2.0, any::<bool>()).prop_map(|(exponent, above)| (if above { 10f64.powf(exponent) } else { -10f64.powf(exponent) }, true))],
        -1.0f64..=1.0,
        0.0f64..std::f64::consts::TAU,
    )
        .prop_map(|(altitude_fraction, (mu, near_horizon), sun_mu, sun_azimuth)| (altitude_fraction, mu, if near_horizon { 1.0 } else { 0.0 }, sun_mu, sun_azimuth))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: stress_cases(), failure_persistence: None, max_shrink_iters: 64, rng_seed: stress_seed(), ..ProptestConfig::default() })]

    /// Transmittance bounded, symmetric and monotone, single scattering non-negative and under
    /// its energy bound, for random atmospheres and rays.
    #[test]
    fn the_reference_holds_its_bounds_for_random_atmospheres_and_rays(atmosphere in common::atmosphere_strategy(), ray in ray_strategy()) {
        let (altitude_fraction, mu_or_offset, near_horizon, sun_mu, sun_azimuth) = ray;
        let thickness = atmosphere.thickness_m();
        let r = (atmosphere.bottom_radius_m + altitude_fraction * thickness).max(0.0);
        let mu = if near_horizon > 0.0 && r > atmosphere.bottom_radius_m {
            (-(1.0 - (atmosphere.bottom_radius_m / r).powi(2)).sqrt() + mu_or_offset).clamp(-1.0, 1.0)
        } else {
            mu_or_offset.clamp(-1.0, 1.0)
        };
        let sun_sin = (1.0 - sun_mu * sun_mu).max(0.0).sqrt();
        let sun = DVec3::new(sun_sin * sun_azimuth.cos(), sun_sin * sun_azimuth.sin(), sun_mu);
        check_reference_ray(&atmosphere, DVec3::new(0.0, 0.0, r), direction(mu), sun, &format!("{atmosphere:?}, r = {r} m, μ = {mu}, sun {sun}"));
    }
}

// ---------------------------------------------------------------------------------------------
// The table path on the golden Earth tables (no GPU needed: the tables are files).

fn golden_earth() -> LutData {
    files::import(&Path::new(env!("CARGO_MANIFEST_DIR")).join("luts/earth"))
        .expect("luts/earth imports")
        .data
}

fn camera_at(data: &LutData, altitude_m: f64) -> DVec3 {
    DVec3::new(
        0.0,
        0.0,
        data.mapping.bottom_radius_km * 1000.0 + altitude_m,
    )
}

fn check_table_ray(
    data: &LutData,
    camera: DVec3,
    view: DVec3,
    sun: DVec3,
    what: &str,
) -> ([f64; 4], [f64; 4]) {
    let (radiance, transmittance) = data.sky_radiance(camera, view, sun);
    assert!(
        radiance
            .iter()
            .all(|value| value.is_finite() && *value >= 0.0),
        "{what}: radiance {radiance:?}"
    );
    assert!(
        transmittance
            .iter()
            .all(|value| value.is_finite() && (0.0..=1.0).contains(value)),
        "{what}: transmittance {transmittance:?}"
    );
    (radiance, transmittance)
}

#[test]
fn the_table_path_is_finite_for_every_hard_camera_view_and_sun() {
    let data = golden_earth();
    let atmosphere = earth();
    for (camera_name, altitude_m) in hard_altitudes_m(&atmosphere) {
        let camera = camera_at(&data, altitude_m);
        for mu in hard_view_cosines(&atmosphere, camera.length().max(atmosphere.bottom_radius_m)) {
            for sun in hard_suns() {
                check_table_ray(
                    &data,
                    camera,
                    direction(mu),
                    sun,
                    &format!("camera {camera_name}, μ = {mu}, sun {sun}"),
                );
            }
            // ν at its limits: looking straight at the sun and straight away from it, with
            // vectors whose dot product rounds past ±1.
            let view = direction(mu);
            let almost = (view * (1.0 + 1e-15)).normalize() * (1.0 + 1e-16);
            check_table_ray(
                &data,
                camera,
                view,
                almost,
                &format!("camera {camera_name}, μ = {mu}, ν = 1"),
            );
            check_table_ray(
                &data,
                camera,
                view,
                -almost,
                &format!("camera {camera_name}, μ = {mu}, ν = -1"),
            );
        }
    }
}

#[test]
fn the_table_path_clamps_a_camera_below_the_ground_onto_it() {
    let data = golden_earth();
    let sun = DVec3::new(0.6, 0.0, 0.8).normalize();
    for mu in [1.0, 0.3, 0.0, -0.3] {
        let on_ground = data.sky_radiance(camera_at(&data, 0.0), direction(mu), sun);
        let close = |a: ([f64; 4], [f64; 4]), what: String| {
            for (x, y) in
                a.0.iter()
                    .chain(&a.1)
                    .zip(on_ground.0.iter().chain(&on_ground.1))
            {
                assert!(
                    (x - y).abs() <= 1e-12 * y.abs(),
                    "{what}: {a:?} against {on_ground:?} on the ground"
                );
            }
        };
        for altitude_m in [-1e-3, -1000.0, -6.0e6] {
            close(
                data.sky_radiance(camera_at(&data, altitude_m), direction(mu), sun),
                format!("altitude {altitude_m} m, μ = {mu}"),
            );
        }
        close(
            data.sky_radiance(DVec3::ZERO, direction(mu), sun),
            format!("the centre, μ = {mu}"),
        );
    }
}

/// Approaching the horizon from above and from below, from 10⁻⁴ to 10⁻⁹ of its cosine, the
/// table path's radiance converges: the change over each decade of the offset is no larger
/// than over the decade before (no band, no spike; below the horizon the ground distance goes
/// as the square root of the offset, so the changes shrink by about √10 a decade), and the last
/// decade moves it by under 1 %. The two limits differ by the jump the ground makes: the ray
/// below ends on it, the ray above goes on through the whole atmosphere, so the limit below is
/// the smaller (from 1 m up the jump is 50-fold). At 10 km with the sun at 30° the reference
/// (`skylut query --reference`) gives below/above ratios of 0.88, 0.98 and 1.000 (blue is
/// saturated: the far part of the ray above is 10⁻⁸ transmitted); the golden tables, 32 μ rows,
/// give 1.03 in blue, so 5 % is allowed. `tests/suite/hard_cases_gpu.rs` holds both limits against
/// the reference.
#[test]
fn the_table_path_converges_at_the_horizon_from_both_sides() {
    let data = golden_earth();
    let bottom_m = data.mapping.bottom_radius_km * 1000.0;
    let offsets = [1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9];
    for altitude_m in [1.0, 1000.0, 10_000.0] {
        for sun_zenith_deg in [30.0f64, 85.0, 93.0] {
            let zenith = sun_zenith_deg.to_radians();
            let sun = DVec3::new(zenith.sin(), 0.0, zenith.cos());
            let camera = camera_at(&data, altitude_m);
            let horizon =
                -(altitude_m * (2.0 * bottom_m + altitude_m)).sqrt() / (bottom_m + altitude_m);
            let side = |sign: f64| -> Vec<[f64; 4]> {
                offsets
                    .iter()
                    .map(|offset| {
                        check_table_ray(
                            &data,
                            camera,
                            direction(horizon + sign * offset),
                            sun,
                            &format!(
                                "altitude {altitude_m} m, sun {sun_zenith_deg}°, offset {}",
                                sign * offset
                            ),
                        )
                        .0
                    })
                    .collect()
            };
            let (above, below) = (side(1.0), side(-1.0));
            for (name, values) in [("above", &above), ("below", &below)] {
                for channel in 0..3 {
                    let what = format!("altitude {altitude_m} m, sun {sun_zenith_deg}°, {name} the horizon, channel {channel}: {:?}", values.iter().map(|value| value[channel]).collect::<Vec<_>>());
                    let scale = values
                        .iter()
                        .map(|value| value[channel])
                        .fold(0.0, f64::max);
                    let changes: Vec<f64> = values
                        .windows(2)
                        .map(|pair| (pair[1][channel] - pair[0][channel]).abs())
                        .collect();
                    for pair in changes.windows(2) {
                        assert!(
                            pair[1] <= pair[0] * 1.05 + 1e-9 * scale,
                            "{what}: the change grows from {} to {} as the horizon nears",
                            pair[0],
                            pair[1]
                        );
                    }
                    assert!(*changes.last().unwrap() <= 0.01 * scale, "{what}");
                }
            }
            for channel in 0..3 {
                let (limit_above, limit_below) = (above[5][channel], below[5][channel]);
                assert!(limit_below <= 1.05 * limit_above, "altitude {altitude_m} m, sun {sun_zenith_deg}°: channel {channel} is {limit_below} below the horizon, more than {limit_above} above it");
            }
        }
    }
}

/// With the sun at the nadir a ground camera is in the planet's shadow: the reference's single
/// scattering is exactly 0 (above), and the tables' sky is at least 10⁴ times darker than at
/// sunset.
#[test]
fn the_table_path_is_dark_with_the_sun_at_the_nadir() {
    let data = golden_earth();
    let camera = camera_at(&data, 1.0);
    let sunset = DVec3::new(1.0, 0.0, 0.0);
    for mu in [1.0, 0.3, 0.01, -0.3] {
        let (night, _) =
            check_table_ray(&data, camera, direction(mu), -DVec3::Z, "sun at the nadir");
        let (dusk, _) = data.sky_radiance(camera, direction(mu), sunset);
        for channel in 0..3 {
            assert!(
                night[channel] <= 1e-4 * dusk[channel],
                "μ = {mu}, channel {channel}: nadir sun {} against sunset {}",
                night[channel],
                dusk[channel]
            );
        }
    }
}

/// Regression for two reference bugs this suite found (tests/HARD_CASES.md, "Found"):
/// - a layer of 1–100 m scale height under a 600 km column was stepped over entirely (every
///   node of the first Gauss–Kronrod interval saw zero density, τ came out 0): the column now
///   matches its closed form `β H (1 − e^(−Z/H))` to 10⁻⁹;
/// - on a 7·10⁸ m planet a centimetre-thin layer made the integrand noisy (`|p| − R` rounds to
///   10⁻⁷ m there) and the quadrature stopped at its interval limit with an error estimate of
///   4·10⁻⁷ of the value: it now converges, its estimate under 10⁻¹⁰ of the value.
#[test]
fn thin_layers_are_resolved_on_long_rays_and_far_from_the_centre() {
    for scale_height_m in [1.0, 10.0, 100.0] {
        let thickness_m = 600_000.0;
        let atmosphere = Atmosphere {
            top_radius_m: earth().bottom_radius_m + thickness_m,
            constituents: vec![Constituent {
                name: "thin".into(),
                scattering_per_m: vec![1e-3; 3],
                absorption_per_m: vec![0.0; 3],
                profile: DensityProfile::exponential(scale_height_m),
                phase: PhaseFunction::Isotropic,
            }],
            ..earth()
        };
        let column =
            skylut::reference::vertical_optical_depth(&atmosphere, 0.0, thickness_m)[0].value;
        let expected =
            skylut::atmosphere::exponential_column_optical_depth(1e-3, scale_height_m, thickness_m);
        assert!(
            (column - expected).abs() <= 1e-9 * expected,
            "scale height {scale_height_m} m: column {column}, closed form {expected}"
        );
    }
    let bottom = 710_167_538.941_276_2;
    let tent = DensityProfile::tent(0.0, 1.0 / 65.342_533_698_482_11);
    let atmosphere = Atmosphere {
        bottom_radius_m: bottom,
        top_radius_m: bottom + 1.530_396_7,
        constituents: vec![Constituent {
            name: "thin".into(),
            scattering_per_m: vec![0.0; 3],
            absorption_per_m: vec![65.34, 130.68, 65.34],
            profile: tent,
            phase: PhaseFunction::Isotropic,
        }],
        ..earth()
    };
    let camera = DVec3::new(0.0, 0.0, atmosphere.top_radius_m);
    let tangent = -(1.0 - (bottom / camera.length()).powi(2)).sqrt();
    let view = direction(tangent - 0.007_665_871_634_995_066);
    let segment = atmosphere_segment(&atmosphere, camera, view).expect("the ray meets the ground");
    let depth = optical_depth(&atmosphere, camera, view, segment.end_m);
    assert!(
        depth[1].value > 100.0 && depth[1].error <= 1e-10 * depth[1].value,
        "optical depth {:?}",
        depth[1]
    );
}

/// Regression for a reference bug the random scenes found (tests/HARD_CASES.md, "Found"): a
/// camera below the ground of an 82,066 km planet, clamped onto it, came out an ulp under the
/// ground's radius, so its ray straight down met the ground sphere at −10⁻⁸ m, was taken to miss
/// it and ran on through the planet; the optical depth along it then fell as the ray grew. The
/// clamp now lands on or above the ground, and a ray already under it moving inward ends at
/// once: for cameras 1 mm to 1000 km under planets of 1 km to 10⁹ m, looking down or at random.
#[test]
fn a_camera_clamped_onto_the_ground_looking_down_meets_it_at_once() {
    let mut rng = skylut::reference::rng::Rng::new(0x6E0, 0);
    let mut cases = vec![(82_065_697.777_122_41, 1000.0, -DVec3::Z)];
    for _ in 0..2000 {
        let radius_m = 10f64.powf(3.0 + 6.0 * rng.uniform());
        let depth_m = 10f64.powf(-3.0 + 9.0 * rng.uniform()).min(radius_m * 0.5);
        let view = DVec3::new(
            rng.uniform() - 0.5,
            rng.uniform() - 0.5,
            -rng.uniform() - 0.01,
        )
        .normalize();
        cases.push((radius_m, depth_m, view));
    }
    for (radius_m, depth_m, view) in cases {
        let atmosphere = Atmosphere {
            bottom_radius_m: radius_m,
            top_radius_m: radius_m * 1.01,
            ..earth()
        };
        let below = DVec3::new(0.3, -0.4, 0.866).normalize() * (radius_m - depth_m);
        let camera = clamp_above_ground(&atmosphere, below);
        let what = format!("radius {radius_m} m, {depth_m} m under the ground, view {view}");
        assert!(
            camera.length() >= radius_m,
            "{what}: clamped to {}",
            camera.length()
        );
        // Inward: the ray goes into the ground at once (an outward view is the sky's).
        if camera.dot(view) < 0.0 {
            let segment = atmosphere_segment(&atmosphere, camera, view)
                .unwrap_or_else(|| panic!("{what}: no segment"));
            assert!(segment.hits_ground, "{what}: {segment:?}");
            assert!(
                segment.end_m - segment.start_m < 1e-6 * radius_m.max(1.0),
                "{what}: the ray runs {} m before meeting the ground",
                segment.end_m - segment.start_m
            );
        }
    }
}
