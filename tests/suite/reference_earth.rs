//! The f64 reference on the earth preset: transmittance properties, the planet's shadow,
//! convergence of the quadrature, consistency of the Monte Carlo, order by order.

use crate::common;

use glam::DVec3;
use skylut::atmosphere::earth;
use skylut::reference::geometry::{atmosphere_segment, direction_from_angles};
use skylut::reference::monte_carlo::{scattered_radiance, MonteCarloSettings};
use skylut::reference::{
    single_scattering, transmittance_along, transmittance_between, SingleScatteringSettings,
};

fn at_altitude(altitude_m: f64) -> DVec3 {
    DVec3::new(0.0, 0.0, 6_360_000.0 + altitude_m)
}

#[test]
fn transmittance_is_reciprocal_bounded_and_monotone_along_a_ray() {
    let atmosphere = earth();
    let camera = at_altitude(500.0);
    for zenith_deg in [0.0, 45.0, 80.0, 89.5, 90.0, 91.0, 120.0] {
        let direction = direction_from_angles(f64::to_radians(zenith_deg), 0.3);
        let segment = atmosphere_segment(&atmosphere, camera, direction).unwrap();
        let mut previous = vec![1.0; 3];
        for step in 1..=20 {
            let point = camera + direction * (segment.end_m * step as f64 / 20.0);
            let forward = transmittance_between(&atmosphere, camera, point);
            let backward = transmittance_between(&atmosphere, point, camera);
            for channel in 0..3 {
                assert!(
                    (forward[channel] - backward[channel]).abs()
                        <= 1e-12 * forward[channel].max(1e-300),
                    "zenith {zenith_deg}: T(a→b) ≠ T(b→a)"
                );
                assert!((0.0..=1.0).contains(&forward[channel]));
                assert!(
                    forward[channel] <= previous[channel] + 1e-15,
                    "zenith {zenith_deg}: T rose along the ray"
                );
            }
            previous = forward;
        }
        // Composition: T(a→c) = T(a→b) T(b→c).
        let middle = camera + direction * (0.4 * segment.end_m);
        let end = camera + direction * segment.end_m;
        let whole = transmittance_between(&atmosphere, camera, end);
        let first = transmittance_between(&atmosphere, camera, middle);
        let second = transmittance_between(&atmosphere, middle, end);
        for channel in 0..3 {
            assert!(
                (whole[channel] - first[channel] * second[channel]).abs() <= 1e-9 * whole[channel],
                "zenith {zenith_deg}: {} vs {} × {}",
                whole[channel],
                first[channel],
                second[channel]
            );
        }
    }
    // Looking straight up from the ground: exp(−τ_zenith) of all three constituents.
    let up = transmittance_along(&atmosphere, at_altitude(0.0), DVec3::Z);
    let zenith_depth_blue = 33.1e-6 * 8000.0 * (1.0 - (-7.5f64).exp())
        + 4.44e-6 * 1200.0 * (1.0 - (-50.0f64).exp())
        + 0.085e-6 * 15_000.0;
    assert!((up[2] - (-zenith_depth_blue).exp()).abs() < 1e-9);
}

#[test]
fn the_planets_shadow_darkens_single_scattering() {
    let atmosphere = earth();
    let camera = at_altitude(1_000.0);
    let horizontal = direction_from_angles(f64::to_radians(90.0), 0.0);
    // Sun at the nadir: every point of a horizontal view ray from 1 km lies in the shadow
    // cylinder (its far end is 900 km away, far less than the planet's radius).
    let night = single_scattering(
        &atmosphere,
        camera,
        horizontal,
        -DVec3::Z,
        SingleScatteringSettings::default(),
    );
    assert!(
        night.iter().all(|estimate| estimate.value == 0.0),
        "{night:?}"
    );
    // Sun just below the horizon: the upper part of a zenith ray is lit, the ground is not.
    let twilight = single_scattering(
        &atmosphere,
        camera,
        DVec3::Z,
        direction_from_angles(f64::to_radians(95.0), 0.0),
        SingleScatteringSettings::default(),
    );
    let day = single_scattering(
        &atmosphere,
        camera,
        DVec3::Z,
        direction_from_angles(f64::to_radians(60.0), 0.0),
        SingleScatteringSettings::default(),
    );
    for channel in 0..3 {
        assert!(twilight[channel].value > 0.0);
        assert!(
            twilight[channel].value < 0.2 * day[channel].value,
            "channel {channel}"
        );
    }
}

#[test]
fn single_scattering_converges_as_the_tolerance_tightens() {
    let atmosphere = earth();
    let coarse = SingleScatteringSettings {
        relative_tolerance: 1e-5,
        optical_depth_tolerance: 1e-7,
    };
    let fine = SingleScatteringSettings {
        relative_tolerance: 1e-9,
        optical_depth_tolerance: 1e-11,
    };
    let mut worst: f64 = 0.0;
    for altitude in [0.0, 10_000.0, 100_000.0] {
        for sun_zenith_deg in [0.0, 30.0, 60.0, 85.0, 90.0] {
            let sun = direction_from_angles(f64::to_radians(sun_zenith_deg), 0.0);
            for (view_zenith_deg, view_azimuth_deg) in [
                (0.0, 0.0),
                (45.0, 0.0),
                (80.0, 180.0),
                (89.0, 0.0),
                (100.0, 90.0),
                (150.0, 0.0),
            ] {
                let view = direction_from_angles(
                    f64::to_radians(view_zenith_deg),
                    f64::to_radians(view_azimuth_deg),
                );
                let a = single_scattering(&atmosphere, at_altitude(altitude), view, sun, coarse);
                let b = single_scattering(&atmosphere, at_altitude(altitude), view, sun, fine);
                for channel in 0..3 {
                    if b[channel].value > 0.0 {
                        let change = (a[channel].value - b[channel].value).abs() / b[channel].value;
                        assert!(a[channel].value.is_finite() && a[channel].value >= 0.0);
                        assert!(
                            b[channel].error <= 1e-8 * b[channel].value + 1e-30,
                            "error estimate {:e}",
                            b[channel].error
                        );
                        worst = worst.max(change);
                    }
                }
            }
        }
    }
    assert!(
        worst < 1e-4,
        "single scattering moved by {worst:e} between tolerances 1e-5 and 1e-9"
    );
}

#[test]
fn monte_carlo_is_consistent_across_seeds_and_orders_add_up() {
    let atmosphere = earth();
    let camera = at_altitude(0.0);
    let sun = direction_from_angles(f64::to_radians(60.0), 0.0);
    let view = direction_from_angles(f64::to_radians(70.0), f64::to_radians(120.0));
    let settings = |seed: u64, max_order: Option<u32>| MonteCarloSettings {
        paths: 40_000,
        target_relative_error: None,
        max_paths: 40_000,
        max_order,
        seed,
    };
    let a = scattered_radiance(&atmosphere, camera, view, sun, 2, settings(1, None));
    let b = scattered_radiance(&atmosphere, camera, view, sun, 2, settings(2, None));
    for channel in 0..3 {
        let combined = a.standard_error[channel].hypot(b.standard_error[channel]);
        assert!(
            (a.mean[channel] - b.mean[channel]).abs() < 4.0 * combined,
            "channel {channel}: {} vs {} (σ {combined})",
            a.mean[channel],
            b.mean[channel]
        );
        assert!(a.standard_error[channel] < 0.05 * a.mean[channel]);
    }
    // Orders 2 only, 2–3, 2–∞ grow, and the second order carries most of it.
    let second = scattered_radiance(&atmosphere, camera, view, sun, 2, settings(3, Some(2)));
    let up_to_third = scattered_radiance(&atmosphere, camera, view, sun, 2, settings(3, Some(3)));
    for channel in 0..3 {
        assert!(second.mean[channel] > 0.0);
        assert!(second.mean[channel] <= up_to_third.mean[channel] + 1e-12);
        assert!(
            up_to_third.mean[channel]
                <= a.mean[channel]
                    + 4.0 * a.standard_error[channel].hypot(up_to_third.standard_error[channel])
        );
        assert!(
            second.mean[channel] > 0.5 * a.mean[channel],
            "channel {channel}"
        );
    }
    // Blue light scatters more: its multiple scattering is the largest.
    assert!(a.mean[2] > a.mean[1] && a.mean[1] > a.mean[0]);
}

#[test]
fn sky_radiance_shows_the_physics_of_a_clear_day() {
    let atmosphere = earth();
    let camera = at_altitude(0.0);
    let sun = direction_from_angles(f64::to_radians(30.0), 0.0);
    let settings = SingleScatteringSettings::default();
    let zenith = single_scattering(&atmosphere, camera, DVec3::Z, sun, settings);
    let near_sun = single_scattering(
        &atmosphere,
        camera,
        direction_from_angles(f64::to_radians(35.0), 0.0),
        sun,
        settings,
    );
    // Blue dominates the zenith; the aerosol's forward peak brightens the sky near the sun.
    assert!(zenith[2].value > zenith[1].value && zenith[1].value > zenith[0].value);
    assert!(
        near_sun[1].value > 2.0 * zenith[1].value,
        "{} vs {}",
        near_sun[1].value,
        zenith[1].value
    );
    // A camera in space looking at empty space sees nothing; a camera below the ground is
    // moved onto it.
    let space = single_scattering(&atmosphere, at_altitude(1.0e8), DVec3::Z, sun, settings);
    assert!(space.iter().all(|estimate| estimate.value == 0.0));
    let below = single_scattering(&atmosphere, at_altitude(-1_000.0), DVec3::Z, sun, settings);
    for channel in 0..3 {
        assert!(
            (below[channel].value - zenith[channel].value).abs() <= 1e-9 * zenith[channel].value
        );
    }
}

#[test]
fn horizontal_chords_of_a_constant_layer_and_ground_irradiance_match_closed_forms() {
    use skylut::atmosphere::{slab, PhaseFunction, SLAB_BOTTOM_RADIUS_M};
    use skylut::reference::optical_depth;
    // A horizontal chord through a constant layer: τ = β · length, whatever the curvature.
    let atmosphere = slab(1.0, 1.0, PhaseFunction::Isotropic, 0.0);
    let start = DVec3::new(0.0, 0.0, SLAB_BOTTOM_RADIUS_M + 5_000.0);
    let depth = optical_depth(&atmosphere, start, DVec3::X, 250_000.0);
    assert!((depth[0].value - 1.0e-4 * 250_000.0).abs() < 1e-9 * 25.0);

    // Ground irradiance: the direct part is E μs T_sun; the sky part is positive and, at a
    // high sun on a clear day, a small fraction of the direct part, bluer than it is red.
    let earth = earth();
    let sun = direction_from_angles(f64::to_radians(30.0), 0.0);
    let ground = at_altitude(0.0);
    let settings = MonteCarloSettings {
        paths: 20_000,
        target_relative_error: None,
        max_paths: 20_000,
        max_order: None,
        seed: 11,
    };
    let (direct, sky) = skylut::reference::ground_irradiance(&earth, ground, sun, settings);
    let to_sun = transmittance_along(&earth, ground, sun);
    for channel in 0..3 {
        let expected =
            earth.solar_irradiance[channel] * f64::to_radians(30.0).cos() * to_sun[channel];
        assert!((direct[channel] - expected).abs() < 1e-12 * expected);
        assert!(
            sky.mean[channel] > 0.0 && sky.mean[channel] < 0.5 * direct[channel],
            "channel {channel}"
        );
        assert!(sky.standard_error[channel] < 0.05 * sky.mean[channel]);
    }
    assert!(
        sky.mean[2] / direct[2] > sky.mean[0] / direct[0],
        "the sky's share of the light is larger in blue"
    );
}

/// The reference's two finest settings (standard error under 0.2 % and 0.1 % of the radiance)
/// agree within their stated errors on the earth preset for sun zenith 0–90°, away from the
/// horizon, and the finest one states an error under 0.1 %. A Monte Carlo answer converges in
/// distribution: this asserts the agreement the standard errors promise, and prints the change.
#[test]
fn the_two_finest_reference_settings_agree_on_the_earth_preset() {
    use skylut::reference::{radiance, ReferenceSettings};
    let atmosphere = earth();
    let mut report = Vec::new();
    // Five rays with `tools/test.sh --full`; else the first two (sun at the zenith and at 45°).
    let rays = [
        (0.0, 0.0, 45.0, 90.0),
        (0.0, 45.0, 60.0, 180.0),
        (1_000.0, 80.0, 75.0, 0.0),
        (0.0, 90.0, 30.0, 0.0),
        (10_000.0, 60.0, 120.0, 45.0),
    ];
    let count = if common::full_tests() { rays.len() } else { 2 };
    for &(altitude, sun_zenith_deg, view_zenith_deg, view_azimuth_deg) in &rays[..count] {
        let camera = at_altitude(altitude);
        let view = direction_from_angles(
            f64::to_radians(view_zenith_deg),
            f64::to_radians(view_azimuth_deg),
        );
        let sun = direction_from_angles(f64::to_radians(sun_zenith_deg), 0.0);
        let fine = radiance(
            &atmosphere,
            camera,
            view,
            sun,
            ReferenceSettings::with_accuracy(2, None),
        );
        let mut finest_settings = ReferenceSettings::with_accuracy(3, None);
        finest_settings.monte_carlo.seed ^= 0xABCDEF;
        let finest = radiance(&atmosphere, camera, view, sun, finest_settings);
        for channel in 0..3 {
            let change =
                (fine.radiance[channel] - finest.radiance[channel]) / finest.radiance[channel];
            let combined = fine.radiance_error[channel].hypot(finest.radiance_error[channel])
                / finest.radiance[channel];
            report.push(format!("alt {altitude} m, sun {sun_zenith_deg}°, view {view_zenith_deg}°/{view_azimuth_deg}°, channel {channel}: change {:+.3} % (combined σ {:.3} %, finest σ {:.3} %)", change * 100.0, combined * 100.0, finest.radiance_error[channel] / finest.radiance[channel] * 100.0));
            assert!(
                finest.radiance_error[channel] <= 0.001 * finest.radiance[channel] * 1.0001,
                "{}",
                report.last().unwrap()
            );
            assert!(change.abs() < 4.0 * combined, "{}", report.last().unwrap());
        }
    }
    println!("{}", report.join("\n"));
}

/// The aerial perspective toward a point is what the whole ray gathers less what the point's own
/// onward ray gathers, dimmed by the transmittance between: I(x→p) = L(x) − T(x, p) · L(p).
/// Single scattering by quadrature must obey it to the quadrature's tolerance; the higher orders
/// (Monte Carlo paths whose first event lies before p) within their standard errors.
#[test]
fn radiance_toward_a_point_is_the_whole_ray_less_the_points_onward_ray() {
    use skylut::reference::monte_carlo::scattered_radiance_within;
    use skylut::reference::single_scattering_within;
    let atmosphere = earth();
    let tight = SingleScatteringSettings {
        relative_tolerance: 1e-9,
        optical_depth_tolerance: 1e-11,
    };
    for (altitude_m, view_zenith, sun_zenith, distance_m) in [
        (0.0, 80.0_f64, 60.0_f64, 12_000.0),
        (1_000.0, 90.0, 85.0, 30_000.0),
        (1_000.0, 60.0, 30.0, 4_000.0),
    ] {
        let camera = at_altitude(altitude_m);
        let view = direction_from_angles(view_zenith.to_radians(), 0.4);
        let sun = direction_from_angles(sun_zenith.to_radians(), 0.0);
        let point = camera + view * distance_m;
        let between = transmittance_between(&atmosphere, camera, point);
        let whole = single_scattering(&atmosphere, camera, view, sun, tight);
        let onward = single_scattering(&atmosphere, point, view, sun, tight);
        let within = single_scattering_within(&atmosphere, camera, view, sun, distance_m, tight);
        for channel in 0..3 {
            let expected = whole[channel].value - between[channel] * onward[channel].value;
            let error = (within[channel].value - expected).abs() / expected;
            assert!(expected > 0.0 && error < 1e-6, "single scattering, {view_zenith}° to {distance_m} m, channel {channel}: {} against {expected} ({error:e})", within[channel].value);
            // The stretch holds a part of the whole ray's light, not all of it.
            assert!(within[channel].value < whole[channel].value);
        }
        let paths = MonteCarloSettings {
            paths: 40_000,
            target_relative_error: None,
            max_paths: 40_000,
            max_order: None,
            seed: 3,
        };
        let no_part = [0.0; 4];
        let whole = scattered_radiance(&atmosphere, camera, view, sun, 2, paths);
        let onward = scattered_radiance(
            &atmosphere,
            point,
            view,
            sun,
            2,
            MonteCarloSettings { seed: 4, ..paths },
        );
        let within = scattered_radiance_within(
            &atmosphere,
            camera,
            view,
            sun,
            2,
            distance_m,
            MonteCarloSettings { seed: 5, ..paths },
            &no_part,
        );
        for channel in 0..3 {
            let expected = whole.mean[channel] - between[channel] * onward.mean[channel];
            let sigma = (whole.standard_error[channel].powi(2)
                + (between[channel] * onward.standard_error[channel]).powi(2)
                + within.standard_error[channel].powi(2))
            .sqrt();
            assert!((within.mean[channel] - expected).abs() < 4.0 * sigma, "orders ≥ 2, {view_zenith}° to {distance_m} m, channel {channel}: {} against {expected} ± {sigma}", within.mean[channel]);
            assert!(within.mean[channel] > 0.0 && within.mean[channel] < whole.mean[channel]);
        }
    }
}
