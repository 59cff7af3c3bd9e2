//! The physical model against closed forms: phase functions, profiles, columns, presets and
//! validation.

use skylut::atmosphere::{
    earth, earth_hazy, exponential_column_optical_depth, DensityProfile, PhaseFunction, Preset,
    TURBIDITY_REFERENCE_CHANNEL,
};
use skylut::reference::{quadrature, vertical_optical_depth};
use std::f64::consts::PI;

/// ∫ p dω over the sphere = 2π ∫₋₁¹ p(μ) dμ, adaptively, with a breakpoint near μ = 1 where
/// strongly forward phase functions peak.
fn sphere_integral(phase: PhaseFunction) -> f64 {
    2.0 * PI
        * quadrature::integrate(
            |mu| phase.evaluate(mu),
            -1.0,
            1.0,
            &[0.9, 0.99, 0.999],
            1e-12,
            1e-15,
            100_000,
        )
        .value
}

#[test]
fn every_phase_function_integrates_to_one_over_the_sphere() {
    let mut phases = vec![PhaseFunction::Rayleigh, PhaseFunction::Isotropic];
    for g in [-0.9, -0.5, 0.0, 0.3, 0.76, 0.8, 0.9, 0.99] {
        phases.push(PhaseFunction::CornetteShanks { g });
        phases.push(PhaseFunction::HenyeyGreenstein { g });
    }
    for phase in phases {
        let integral = sphere_integral(phase);
        assert!(
            (integral - 1.0).abs() < 1e-6,
            "{phase:?} integrates to {integral}"
        );
    }
}

#[test]
fn henyey_greenstein_mean_cosine_is_g() {
    for g in [-0.7, 0.2, 0.8] {
        let phase = PhaseFunction::HenyeyGreenstein { g };
        let mean_cosine = 2.0
            * PI
            * quadrature::integrate(
                |mu| mu * phase.evaluate(mu),
                -1.0,
                1.0,
                &[0.9, 0.99],
                1e-12,
                1e-15,
                100_000,
            )
            .value;
        assert!(
            (mean_cosine - g).abs() < 1e-9,
            "g = {g}: mean cosine {mean_cosine}"
        );
    }
}

#[test]
fn phase_functions_reduce_as_published() {
    // Cornette–Shanks at g = 0 is Rayleigh; HG at g = 0 is isotropic.
    for mu in [-1.0, -0.3, 0.0, 0.5, 1.0] {
        assert!(
            (PhaseFunction::CornetteShanks { g: 0.0 }.evaluate(mu)
                - PhaseFunction::Rayleigh.evaluate(mu))
            .abs()
                < 1e-15
        );
        assert!(
            (PhaseFunction::HenyeyGreenstein { g: 0.0 }.evaluate(mu) - 1.0 / (4.0 * PI)).abs()
                < 1e-15
        );
    }
    // Rayleigh forward/side ratio is 2.
    assert!(
        (PhaseFunction::Rayleigh.evaluate(1.0) / PhaseFunction::Rayleigh.evaluate(0.0) - 2.0).abs()
            < 1e-15
    );
}

#[test]
fn tent_profile_peaks_at_its_centre_and_vanishes_outside() {
    let tent = DensityProfile::tent(25_000.0, 15_000.0);
    assert_eq!(tent.density_at(25_000.0), 1.0);
    assert!((tent.density_at(17_500.0) - 0.5).abs() < 1e-12);
    assert!((tent.density_at(32_500.0) - 0.5).abs() < 1e-12);
    for altitude in [0.0, 5_000.0, 10_000.0, 40_000.0, 55_000.0] {
        assert_eq!(tent.density_at(altitude), 0.0, "at {altitude} m");
    }
    assert_eq!(tent.layer_boundaries_m(), vec![25_000.0]);
    // Where the clamp takes over the density has kinks too: 10, 25 and 40 km.
    let kinks = tent.kink_altitudes_m();
    assert_eq!(kinks.len(), 3, "{kinks:?}");
    for (kink, expected) in kinks.iter().zip([10_000.0, 25_000.0, 40_000.0]) {
        assert!((kink - expected).abs() < 1e-9, "{kinks:?}");
    }
    assert!(DensityProfile::exponential(8_000.0)
        .kink_altitudes_m()
        .is_empty());
}

#[test]
fn rayleigh_column_of_every_preset_matches_its_closed_form() {
    for preset in Preset::ALL {
        let atmosphere = preset.atmosphere(3.0);
        let thickness = atmosphere.thickness_m();
        for constituent in atmosphere
            .constituents
            .iter()
            .filter(|constituent| constituent.name == "rayleigh")
        {
            let scale_height = -1.0 / constituent.profile.layers[0].exp_scale_per_m;
            let single = skylut::atmosphere::Atmosphere {
                constituents: vec![constituent.clone()],
                ..atmosphere.clone()
            };
            let column = vertical_optical_depth(&single, 0.0, thickness);
            for channel in 0..3 {
                let closed_form = exponential_column_optical_depth(
                    constituent.scattering_per_m[channel],
                    scale_height,
                    thickness,
                );
                let relative = (column[channel].value - closed_form).abs() / closed_form;
                assert!(
                    relative < 1e-9,
                    "{}: channel {channel}: {} vs {closed_form} ({relative:e})",
                    preset.name(),
                    column[channel].value
                );
            }
        }
    }
}

#[test]
fn earth_rayleigh_zenith_optical_depths_are_the_published_values() {
    // DESIGN data README: with an 8 km scale height, the RGB constants give zenith optical depths
    // 0.0464, 0.1085, 0.2648 at 680, 550, 440 nm.
    let column = vertical_optical_depth(
        &skylut::atmosphere::Atmosphere {
            constituents: vec![earth().constituents[0].clone()],
            ..earth()
        },
        0.0,
        60_000.0,
    );
    for (channel, published) in [0.0464, 0.1085, 0.2648].into_iter().enumerate() {
        assert!(
            (column[channel].value - published).abs() < 5e-4,
            "channel {channel}: {}",
            column[channel].value
        );
    }
}

#[test]
fn tent_column_is_its_triangle_area_and_constant_column_its_thickness() {
    let earth = earth();
    let ozone = earth
        .constituents
        .iter()
        .find(|constituent| constituent.name == "ozone")
        .unwrap()
        .clone();
    let single = skylut::atmosphere::Atmosphere {
        constituents: vec![ozone.clone()],
        ..earth.clone()
    };
    let column = vertical_optical_depth(&single, 0.0, 60_000.0);
    for channel in 0..3 {
        // Area of a triangle of height 1 and half width 15 km: 15 km.
        let closed_form = ozone.absorption_per_m[channel] * 15_000.0;
        assert!(
            (column[channel].value - closed_form).abs() / closed_form < 1e-10,
            "channel {channel}"
        );
    }
    // Part of the tent: from 0 to 17.5 km holds a quarter of its area... (7.5 km × 0.5 / 2).
    let partial = vertical_optical_depth(&single, 0.0, 17_500.0);
    let closed_form = ozone.absorption_per_m[1] * 7_500.0 * 0.5 / 2.0;
    assert!((partial[1].value - closed_form).abs() / closed_form < 1e-10);
    let slab = skylut::atmosphere::slab(2.5, 1.0, PhaseFunction::Isotropic, 0.0);
    let column = vertical_optical_depth(&slab, 0.0, slab.thickness_m());
    assert!((column[0].value - 2.5).abs() < 1e-10);
}

#[test]
fn turbidity_sets_the_ratio_of_total_to_molecular_optical_depth() {
    for turbidity in [1.0, 2.0, 3.5, 8.0] {
        let atmosphere = earth_hazy(turbidity);
        let depth = |name: &str| {
            let constituent = atmosphere
                .constituents
                .iter()
                .find(|constituent| constituent.name == name)
                .unwrap()
                .clone();
            vertical_optical_depth(
                &skylut::atmosphere::Atmosphere {
                    constituents: vec![constituent],
                    ..atmosphere.clone()
                },
                0.0,
                60_000.0,
            )[TURBIDITY_REFERENCE_CHANNEL]
                .value
        };
        let measured = (depth("rayleigh") + depth("mie")) / depth("rayleigh");
        assert!(
            (measured - turbidity).abs() < 1e-6,
            "asked {turbidity}, got {measured}"
        );
    }
}

#[test]
fn presets_are_valid_and_bad_fields_are_named() {
    for preset in Preset::ALL {
        preset
            .atmosphere(2.0)
            .validate()
            .unwrap_or_else(|error| panic!("{}: {error}", preset.name()));
    }
    let cases: Vec<(&str, Box<dyn Fn(&mut skylut::atmosphere::Atmosphere)>)> = vec![
        (
            "atmosphere.bottom_radius_m",
            Box::new(|a| a.bottom_radius_m = -1.0),
        ),
        (
            "atmosphere.top_radius_m",
            Box::new(|a| a.top_radius_m = a.bottom_radius_m),
        ),
        (
            "atmosphere.top_radius_m",
            Box::new(|a| a.top_radius_m = f64::NAN),
        ),
        (
            "atmosphere.ground_albedo[1]",
            Box::new(|a| a.ground_albedo[1] = 1.5),
        ),
        (
            "atmosphere.ground_albedo",
            Box::new(|a| a.ground_albedo.pop().map(|_| ()).unwrap_or(())),
        ),
        (
            "atmosphere.solar_irradiance[0]",
            Box::new(|a| a.solar_irradiance[0] = f64::INFINITY),
        ),
        (
            "atmosphere.sun_angular_radius_rad",
            Box::new(|a| a.sun_angular_radius_rad = 0.0),
        ),
        (
            "atmosphere.constituents[0].scattering_per_m[2]",
            Box::new(|a| a.constituents[0].scattering_per_m[2] = -1e-6),
        ),
        (
            "atmosphere.constituents[1].absorption_per_m[0]",
            Box::new(|a| a.constituents[1].absorption_per_m[0] = f64::NAN),
        ),
        (
            "atmosphere.constituents[1].phase.g",
            Box::new(|a| a.constituents[1].phase = PhaseFunction::CornetteShanks { g: 1.0 }),
        ),
        (
            "atmosphere.constituents[2].profile.layers",
            Box::new(|a| a.constituents[2].profile.layers.clear()),
        ),
        (
            "atmosphere.constituents[2].profile.layers[0].width_m",
            Box::new(|a| a.constituents[2].profile.layers[0].width_m = -5.0),
        ),
        (
            "atmosphere.wavelengths_nm[0]",
            Box::new(|a| a.wavelengths_nm[0] = 0.0),
        ),
        // The GPU's atmosphere uniform holds 16 constituents and 64 layers.
        (
            "atmosphere.constituents",
            Box::new(|a| {
                a.constituents =
                    vec![a.constituents[0].clone(); skylut::atmosphere::MAX_CONSTITUENTS + 1]
            }),
        ),
        (
            "atmosphere.constituents[].profile.layers",
            Box::new(|a| {
                a.constituents[2].profile.layers = vec![
                    a.constituents[2].profile.layers[0].clone();
                    skylut::atmosphere::MAX_DENSITY_LAYERS
                ]
            }),
        ),
    ];
    for (field, break_it) in cases {
        let mut atmosphere = earth();
        break_it(&mut atmosphere);
        let error = atmosphere.validate().expect_err(field);
        assert_eq!(error.field, field, "{error}");
        assert!(error.accepted.starts_with("accepted"), "{error}");
    }
}
