//! The GPU bake: every texel finite and non-negative for every preset, the tables against the
//! f64 reference, and the bake graph re-baking exactly what changed.

use crate::common;
use glam::DVec3;
use skylut::atmosphere::{earth, Preset};
use skylut::bake::{Advance, BakeSettings, Baker, Step};

use skylut::gpu::GpuContext;
use skylut::lut::LutData;
use skylut::reference::geometry::direction_from_angles;
use skylut::reference::transmittance_along;
#[cfg(feature = "bench")]
use skylut::reference::{radiance, ReferenceSettings};

fn context() -> Option<GpuContext> {
    common::gpu_context()
}

/// The scene of the golden Earth tables (`luts/earth.toml`): small tables, every pass.
fn golden_earth_scene() -> skylut::scene::Scene {
    skylut::scene::Scene::load(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("luts/earth.toml"),
    )
    .unwrap()
}

#[test]
fn every_texel_is_finite_and_non_negative_for_every_preset() {
    let Some(context) = context() else { return };
    let mut baker = Baker::new(&context).unwrap();
    let mut settings = common::small_bake_settings();
    settings.scattering_size = [4, 8, 16, 4];
    settings.density_directions = 4;
    for preset in Preset::ALL {
        let atmosphere = preset.atmosphere(3.0);
        baker.bake(&context, &atmosphere, &settings).unwrap();
        let data = LutData::read_back(&context, &baker, &atmosphere).unwrap();
        data.all_finite_and_non_negative()
            .unwrap_or_else(|texel| panic!("{}: {texel}", preset.name()));
        let [width, height] = settings.transmittance_size;
        let top_looking_up = data.transmittance[(width * (height - 1)) as usize];
        assert!(
            top_looking_up.iter().all(|&depth| depth.abs() < 1e-6),
            "{}: the optical depth to the top from the top looking up is {top_looking_up:?}",
            preset.name()
        );
    }
}

#[test]
fn transmittance_table_matches_the_reference_at_texel_centres() {
    let Some(context) = context() else { return };
    let atmosphere = earth();
    let mut baker = Baker::new(&context).unwrap();
    let mut settings = common::small_bake_settings();
    settings.scattering_orders = 1;
    baker.bake(&context, &atmosphere, &settings).unwrap();
    let data = LutData::read_back(&context, &baker, &atmosphere).unwrap();
    let [width, height] = settings.transmittance_size;
    let mut worst: f64 = 0.0;
    for y in (0..height).step_by(3) {
        for x in (0..width).step_by(5) {
            let uv = [
                (x as f64 + 0.5) / width as f64,
                (y as f64 + 0.5) / height as f64,
            ];
            let (r_km, mu) = data.mapping.transmittance_r_mu(uv);
            // The table's μ range ends at the horizon: rays that meet the ground are looked up
            // reversed, upward, by the transmittance ratios.
            if data.mapping.ray_intersects_ground(r_km, mu) {
                continue;
            }
            let camera = DVec3::new(0.0, 0.0, r_km * 1000.0);
            let direction = DVec3::new((1.0 - mu * mu).max(0.0).sqrt(), 0.0, mu);
            let expected = transmittance_along(&atmosphere, camera, direction);
            let texel = data.transmittance[(x + width * y) as usize];
            for channel in 0..3 {
                // Relative error on the optical depth the table stores (f32 keeps τ to 1e-7 of
                // itself at any depth; the trapezoid rule is what limits it).
                let depth_expected = -expected[channel].ln();
                let depth_got = texel[channel] as f64;
                if depth_expected > 1e-6 && depth_expected < 1e4 {
                    worst = worst.max((depth_got - depth_expected).abs() / depth_expected);
                }
            }
        }
    }
    assert!(
        worst < 1e-3,
        "optical depth from the table off by {worst:e}"
    );
}

#[cfg(feature = "bench")]
/// Rays of the accuracy measurement: cameras at 0, 1, 10 and 50 km and 100 km above the top,
/// sun zenith 0–95°, view zenith angles over the sphere at three azimuths.
pub fn accuracy_rays() -> Vec<(f64, f64, f64, f64)> {
    let mut rays = Vec::new();
    for altitude in [0.0, 1_000.0, 10_000.0, 50_000.0, 160_000.0] {
        for sun_zenith in [0.0, 30.0, 60.0, 80.0, 90.0, 95.0] {
            for view_zenith in [0.0, 30.0, 60.0, 80.0, 88.0, 95.0, 120.0, 170.0] {
                for view_azimuth in [0.0, 90.0, 180.0] {
                    rays.push((altitude, view_zenith, view_azimuth, sun_zenith));
                }
            }
        }
    }
    rays
}

#[cfg(feature = "bench")]
/// Errors of one class of rays: RMS and maximum relative radiance error per channel, and the
/// worst ray.
#[derive(Default)]
struct Errors {
    squares: [f64; 3],
    worst: [f64; 3],
    /// The ray of each channel's worst error.
    worst_rays: [String; 3],
    count: usize,
}

#[cfg(feature = "bench")]
impl Errors {
    fn add(&mut self, table: [f64; 4], truth: &[f64], ray: &str) {
        for channel in 0..3 {
            let error = (table[channel] - truth[channel]).abs() / truth[channel];
            self.squares[channel] += error * error;
            if error > self.worst[channel] {
                self.worst[channel] = error;
                self.worst_rays[channel] = ray.to_string();
            }
        }
        self.count += 1;
    }

    fn rms(&self) -> [f64; 3] {
        self.squares
            .map(|sum| (sum / self.count.max(1) as f64).sqrt())
    }

    fn line(&self, name: &str) -> String {
        let rms = self.rms();
        format!(
            "{name}: {} rays, RMS R {:.2} % G {:.2} % B {:.2} %, max R {:.1} % G {:.1} % B {:.1} % (worst R: {}; G: {}; B: {})",
            self.count, rms[0] * 100.0, rms[1] * 100.0, rms[2] * 100.0, self.worst[0] * 100.0, self.worst[1] * 100.0, self.worst[2] * 100.0, self.worst_rays[0], self.worst_rays[1], self.worst_rays[2]
        )
    }
}

#[cfg(feature = "bench")]
/// The tables against the reference over [`accuracy_rays`]: day (sun zenith ≤ 90°) and twilight
/// (95°) apart, rays within 0.5° of the horizon left out, and rays whose reference standard error
/// stays above 1 % (3 % for the reduced bake's quicker reference) counted apart;
/// transmittance RMS and maximum over rays with T > 1e-3.
fn measure(context: &GpuContext, settings: &BakeSettings) -> (Errors, Errors, f64, f64, usize) {
    let atmosphere = earth();
    let mut baker = Baker::new(context).unwrap();
    baker.bake(context, &atmosphere, settings).unwrap();
    let data = LutData::read_back(context, &baker, &atmosphere).unwrap();
    let bottom = atmosphere.bottom_radius_m;
    let (mut day, mut twilight) = (Errors::default(), Errors::default());
    let mut transmittance_errors = skylut::bench::errors::TransmittanceErrors::default();
    // The default bake is measured against a quieter reference than the reduced one.
    let full = std::env::var("SKYLUT_FULL_ACCURACY").is_ok();
    let reference_settings = ReferenceSettings::with_accuracy(if full { 1 } else { 0 }, None);
    let mut noisy = 0;
    for (altitude, view_zenith, view_azimuth, sun_zenith) in accuracy_rays() {
        let camera = DVec3::new(0.0, 0.0, bottom + altitude);
        let horizon_zenith = 90.0 + (bottom / (bottom + altitude)).acos().to_degrees();
        if (view_zenith - horizon_zenith).abs() < 0.5 {
            continue;
        }
        let view =
            direction_from_angles(f64::to_radians(view_zenith), f64::to_radians(view_azimuth));
        let sun = direction_from_angles(f64::to_radians(sun_zenith), 0.0);
        let truth = radiance(&atmosphere, camera, view, sun, reference_settings);
        let (table, transmittance) = data.sky_radiance(camera, view, sun);
        transmittance_errors.add(transmittance, &truth.transmittance);
        // Rays darker than 1e-6 of the solar irradiance per steradian (the night side) are
        // left out of relative errors.
        let noise_limit = if full { 0.01 } else { 0.03 };
        if (0..3).any(|channel| {
            !(truth.radiance_error[channel] <= noise_limit * truth.radiance[channel])
        }) {
            noisy += 1;
            continue;
        }
        if truth.radiance.iter().take(3).all(|&value| value > 1e-6) {
            let ray = format!(
                "altitude {altitude} m, view {view_zenith}°/{view_azimuth}°, sun {sun_zenith}°"
            );
            if sun_zenith <= 90.0 {
                day.add(table, &truth.radiance, &ray)
            } else {
                twilight.add(table, &truth.radiance, &ray)
            }
        }
    }
    (
        day,
        twilight,
        transmittance_errors.rms(),
        transmittance_errors.max,
        noisy,
    )
}

#[cfg(feature = "bench")]
/// Run with SKYLUT_FULL_ACCURACY=1 for the default bake (minutes on a software adapter);
/// SKYLUT_ACCURACY_SCATTERING_SIZE=ν,μs,μ,r and SKYLUT_ACCURACY_MU_WARP=s change its
/// scattering table.
#[test]
fn tables_agree_with_the_reference() {
    let Some(context) = context() else { return };
    let full = std::env::var("SKYLUT_FULL_ACCURACY").is_ok();
    let mut settings = if full {
        BakeSettings::default()
    } else {
        common::small_bake_settings()
    };
    // The default bake with another scattering size or μ warp, to see what either buys.
    if let Ok(size) = std::env::var("SKYLUT_ACCURACY_SCATTERING_SIZE") {
        let sizes: Vec<u32> = size
            .split(',')
            .map(|value| {
                value
                    .trim()
                    .parse()
                    .expect("SKYLUT_ACCURACY_SCATTERING_SIZE: four integers, ν,μs,μ,r")
            })
            .collect();
        settings.scattering_size = sizes
            .try_into()
            .expect("SKYLUT_ACCURACY_SCATTERING_SIZE: four integers, ν,μs,μ,r");
    }
    if let Ok(warp) = std::env::var("SKYLUT_ACCURACY_MU_WARP") {
        settings.mu_warp = warp.parse().expect("SKYLUT_ACCURACY_MU_WARP: a number");
    }
    let (day, twilight, transmittance_rms, transmittance_worst, noisy) =
        measure(&context, &settings);
    let size = format!(
        "{} (scattering {:?}, mu_warp {})",
        if full { "default bake" } else { "reduced bake" },
        settings.scattering_size,
        settings.mu_warp
    );
    println!("{size}: {noisy} rays left out where the reference's own standard error stays above its limit");
    println!("{size}, {}", day.line("sun zenith 0–90°"));
    println!("{size}, {}", twilight.line("sun zenith 95°"));
    println!(
        "{size}, transmittance RMS {:.3} %, max {:.2} %",
        transmittance_rms * 100.0,
        transmittance_worst * 100.0
    );
    // The reduced bake is held to looser bounds than the default one's targets.
    let rms = day.rms();
    for channel in 0..3 {
        assert!(rms[channel] < 0.05, "{}", day.line("day"));
    }
    assert!(transmittance_rms < 0.002 && transmittance_worst < 0.02);
}

#[test]
fn the_bake_graph_rebakes_exactly_what_changed() {
    let Some(context) = context() else { return };
    let mut baker = Baker::new(&context).unwrap();
    let mut settings = common::small_bake_settings();
    settings.scattering_size = [4, 8, 16, 4];
    settings.density_directions = 4;
    settings.scattering_orders = 3;
    let atmosphere = earth();
    let first = baker.bake(&context, &atmosphere, &settings).unwrap();
    // Seven bake passes and the two f32 publish passes (2D and 3D).
    assert_eq!(baker.pipelines_created(), 9);
    assert_eq!(
        first.nodes(),
        [
            "transmittance",
            "multiple_scattering_transfer",
            "single_scattering",
            "multiple_scattering",
            "publish"
        ]
    );
    assert!(first.runs.iter().all(|run| matches!(
        run.reason,
        skylut::bake::StepReason::FirstBake | skylut::bake::StepReason::Rebaked(_)
    )));

    let again = baker.bake(&context, &atmosphere, &settings).unwrap();
    assert!(
        again.runs.is_empty(),
        "nothing changed, yet {:?} ran",
        again.nodes()
    );

    // The sun's size, the solar irradiance: tables are per unit irradiance, nothing re-bakes.
    let mut sun = atmosphere.clone();
    sun.sun_angular_radius_rad *= 2.0;
    sun.solar_irradiance = vec![2.0; 3];
    assert!(baker
        .bake(&context, &sun, &settings)
        .unwrap()
        .runs
        .is_empty());

    let mut albedo = atmosphere.clone();
    albedo.ground_albedo = vec![0.3; 3];
    assert_eq!(
        baker.bake(&context, &albedo, &settings).unwrap().nodes(),
        [
            "multiple_scattering_transfer",
            "multiple_scattering",
            "publish"
        ]
    );

    let mut mie_g = albedo.clone();
    mie_g.constituents[1].phase = skylut::atmosphere::PhaseFunction::CornetteShanks { g: 0.7 };
    assert_eq!(
        baker.bake(&context, &mie_g, &settings).unwrap().nodes(),
        ["multiple_scattering", "publish"]
    );

    let mut mie_amount = mie_g.clone();
    mie_amount.constituents[1].scattering_per_m = vec![8e-6; 3];
    assert_eq!(
        baker
            .bake(&context, &mie_amount, &settings)
            .unwrap()
            .nodes(),
        [
            "transmittance",
            "multiple_scattering_transfer",
            "single_scattering",
            "multiple_scattering",
            "publish"
        ]
    );

    // Removing the ozone absorber changes the extinction: everything re-bakes, transmittance first.
    let mut orders = mie_amount.clone();
    orders
        .constituents
        .retain(|constituent| constituent.name != "ozone");
    let report = baker.bake(&context, &orders, &settings).unwrap();
    assert_eq!(report.nodes()[0], "transmittance");

    // One pass per step: an interactive caller sees the bake advance.
    let mut settings_more = settings.clone();
    settings_more.scattering_orders = 5;
    let plan = baker.prepare(&context, &orders, &settings_more).unwrap();
    // Only the orders change: reset, then for orders 2 to 5 the incident radiance, the density,
    // the irradiance and the radiance, then the three tables the orders publish.
    let expected = 1 + 4 * 4 + 3;
    assert_eq!(plan.len(), expected, "{plan:?}");
    let mut steps = 0;
    while let Some(run) = baker.step(&context).unwrap() {
        steps += 1;
        // The clear that begins the orders records no pass.
        let passes = usize::from(run.step != Step::BeginOrders);
        assert_eq!(run.passes.len(), passes, "{}: one pass a step", run.node);
        if steps < expected {
            assert!(baker.is_baking());
        }
    }
    assert_eq!(steps, expected);
    assert!(!baker.is_baking());
    // Seven bake passes and the two f32 publish passes (2D and 3D), then a variant of each pass
    // composed with a module of the atmosphere that changed (the Mie amount's).
    let compiled = baker.pipelines_created();
    assert!(compiled > 9, "{compiled}");
    // Variants are cached by what they are composed with: the earlier atmosphere again compiles
    // nothing.
    baker.bake(&context, &mie_g, &settings).unwrap();
    assert_eq!(baker.pipelines_created(), compiled);
}

#[test]
fn more_orders_add_light_and_single_scattering_alone_is_darker() {
    let Some(context) = context() else { return };
    let atmosphere = earth();
    let mut settings = common::small_bake_settings();
    settings.scattering_size = [8, 16, 32, 8];
    let camera = DVec3::new(0.0, 0.0, atmosphere.bottom_radius_m + 10.0);
    let sun = direction_from_angles(f64::to_radians(60.0), 0.0);
    let view = direction_from_angles(f64::to_radians(45.0), f64::to_radians(180.0));
    let mut previous = [0.0; 4];
    for orders in [1, 2, 4] {
        settings.scattering_orders = orders;
        let mut baker = Baker::new(&context).unwrap();
        baker.bake(&context, &atmosphere, &settings).unwrap();
        let data = LutData::read_back(&context, &baker, &atmosphere).unwrap();
        let (radiance, _) = data.sky_radiance(camera, view, sun);
        for channel in 0..3 {
            assert!(
                radiance[channel] > previous[channel],
                "orders {orders}, channel {channel}"
            );
        }
        previous = radiance;
    }
    // Irradiance on the ground with a high sun is positive once sky light is baked.
    let mut baker = Baker::new(&context).unwrap();
    baker.bake(&context, &atmosphere, &settings).unwrap();
    let data = LutData::read_back(&context, &baker, &atmosphere).unwrap();
    let irradiance = data.irradiance(6360.0, 0.8);
    assert!(irradiance[2] > irradiance[0] && irradiance[0] > 0.0);
}

/// Hillaire's Ψ: marching a view ray and adding σ_s(x) Ψ(r, μs) at each step approximates every
/// order ≥ 2; held against the reference's Monte Carlo orders ≥ 2 in daylight.
#[test]
fn hillaire_transfer_table_approximates_multiple_scattering() {
    use skylut::reference::monte_carlo::{scattered_radiance, MonteCarloSettings};
    let Some(context) = context() else { return };
    let atmosphere = earth();
    let mut settings = common::small_bake_settings();
    settings.scattering_size = [4, 8, 16, 4];
    settings.density_directions = 4;
    settings.scattering_orders = 1;
    let mut baker = Baker::new(&context).unwrap();
    baker.bake(&context, &atmosphere, &settings).unwrap();
    let data = LutData::read_back(&context, &baker, &atmosphere).unwrap();
    let bottom = atmosphere.bottom_radius_m;
    let mut report = Vec::new();
    for (altitude, view_zenith, view_azimuth, sun_zenith) in [
        (0.0, 45.0, 180.0, 30.0),
        (0.0, 0.0, 0.0, 60.0),
        (1000.0, 80.0, 90.0, 45.0),
        (10_000.0, 60.0, 0.0, 70.0),
    ] {
        let camera = DVec3::new(0.0, 0.0, bottom + altitude);
        let view =
            direction_from_angles(f64::to_radians(view_zenith), f64::to_radians(view_azimuth));
        let sun = direction_from_angles(f64::to_radians(sun_zenith), 0.0);
        let segment =
            skylut::reference::geometry::atmosphere_segment(&atmosphere, camera, view).unwrap();
        let steps = 400;
        let dt = (segment.end_m - segment.start_m) / steps as f64;
        let mut approximation = [0.0; 3];
        for step in 0..steps {
            let point = camera + view * (segment.start_m + (step as f64 + 0.5) * dt);
            let transmittance =
                skylut::reference::transmittance_between(&atmosphere, camera, point);
            let r_km = point.length() / 1000.0;
            let mu_s = point.normalize().dot(sun);
            let psi = data.transfer(r_km, mu_s);
            let altitude_m = point.length() - bottom;
            for channel in 0..3 {
                let scattering: f64 = atmosphere
                    .constituents
                    .iter()
                    .map(|constituent| {
                        constituent.scattering_per_m[channel]
                            * constituent.profile.density_at(altitude_m)
                    })
                    .sum();
                approximation[channel] += transmittance[channel]
                    * scattering
                    * psi[channel]
                    * atmosphere.solar_irradiance[channel]
                    * dt;
            }
        }
        let truth = scattered_radiance(
            &atmosphere,
            camera,
            view,
            sun,
            2,
            MonteCarloSettings {
                paths: 20_000,
                target_relative_error: None,
                max_paths: 20_000,
                max_order: None,
                seed: 5,
            },
        );
        for channel in 0..3 {
            let error = (approximation[channel] - truth.mean[channel]) / truth.mean[channel];
            report.push(format!("altitude {altitude} m, view {view_zenith}°/{view_azimuth}°, sun {sun_zenith}°, channel {channel}: Ψ {:.4e}, Monte Carlo {:.4e} ({:+.1} %)", approximation[channel], truth.mean[channel], error * 100.0));
            assert!(error.abs() < 0.25, "{}", report.last().unwrap());
        }
    }
    println!("{}", report.join("\n"));
}

#[test]
fn tables_too_large_for_the_device_are_refused_before_any_allocation() {
    let Some(context) = context() else { return };
    let mut baker = Baker::new(&context).unwrap();
    let mut settings = common::small_bake_settings();
    settings.scattering_size = [64, 256, 1024, 256];
    let error = baker
        .prepare(&context, &earth(), &settings)
        .expect_err("a 1 TiB table");
    assert_eq!(error.field, "bake.scattering_size");
    assert!(
        error.accepted.contains("max_storage_buffer_binding_size"),
        "{error}"
    );
    assert!(baker.tables().is_none(), "nothing was allocated");
    // The incident field's rows hold the density grid's N × N directions of one (r, μs).
    let mut settings = common::small_bake_settings();
    let limit = context.capabilities.max_texture_dimension_3d;
    let largest = (limit as f64).sqrt().floor() as u32;
    settings.density_directions = largest + 1;
    let error = baker
        .prepare(&context, &earth(), &settings)
        .expect_err("a row wider than the adapter's 3D textures");
    assert_eq!(error.field, "bake.density_directions");
    assert!(
        error.accepted.contains(&format!("at most {largest} ")),
        "{error}"
    );
    settings.density_directions = largest;
    settings.scattering_size = [2, 4, 8, 2];
    settings.scattering_orders = 2;
    baker
        .prepare(&context, &earth(), &settings)
        .unwrap_or_else(|error| panic!("{largest} directions: {error}"));
}

/// The tables of a plane-parallel slab against the published answers (van de Hulst 1980 via DISORT,
/// `../shared/data/slab_benchmarks_intensity.csv`), away from grazing views: 1a and 1b (τ = 1/32,
/// isotropic, single-scattering albedo 0.2 and 1, the sun at μ₀ = 0.1), held to 3 %, and 3a
/// (τ = 1, the sun at the zenith, conservative, Henyey–Greenstein g = 0.75), all over a black
/// ground. (1d and 1e, τ = 32 under a grazing sun, are left out: the sunlit skin is some 30 m deep
/// (one e-fold: 10 km × 0.1 / 32), and 40 samples along a 20 km ray put 1d's reflected radiance
/// +260 % high; 400 samples +12 to +17 %, 2000 +9.5 to +13.6 %.) The f32 tables cannot hold the
/// slab preset's 10¹¹ m planet; a 10⁴ km planet under a 10 km slab keeps the curvature over the
/// few tens of km these rays cross below 0.2 % of the slab. On so thin a shell Bruneton's μ rows
/// crowd μ ∈ [0.5, 1] into about one row in 64 (measured without the warp, 16 × 16 × 64 × 16
/// texels and 12 directions: 3a at the ground, μ = 0.5, +131 %), so the bake warps them
/// (`mu_warp` 10). With the sun at the zenith (3a) every lookup is at μs = 1, where all ν slices
/// hold the same texel, so two ν slices and four μs rows keep the bake to seconds (against
/// 16 × 16, at 24 directions, no answer moved by more than 0.4 %). 3a's orders are chosen by
/// convergence (8 with the tail) and held to 7 %: what is left is the density's 24 directions
/// against the peaked phase (48 directions: 4.2 % at worst). 3b (τ = 8) is left out: its orders
/// converge (29 with the tail, the same answers as 120 orders without), but to +3 to +26 % of
/// the published answers at 24 directions and −2 to +15 % at 48, the density's direction grid
/// against the peaked phase over some 30 orders (docs/bake.md, "Orders chosen by
/// convergence"). Published figures are read from the shared data; the test skips with a
/// message without them.
#[test]
fn slab_tables_against_the_published_answers() {
    use skylut::atmosphere::{slab, PhaseFunction};
    let Some(context) = context() else { return };
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/data/slab_benchmarks_intensity.csv");
    let Ok(text) = std::fs::read_to_string(&path) else {
        eprintln!("skipping: {} is absent", path.display());
        return;
    };
    let mut report = Vec::new();
    let mut failures = Vec::new();
    let henyey_greenstein = PhaseFunction::HenyeyGreenstein { g: 0.75 };
    // (problem, τ, single-scattering albedo, phase, μs rows, directions, orders, tolerance).
    let problems = [
        (
            "1a",
            0.03125,
            0.2,
            PhaseFunction::Isotropic,
            32,
            16,
            Some(4),
            0.03,
        ),
        (
            "1b",
            0.03125,
            1.0,
            PhaseFunction::Isotropic,
            32,
            16,
            Some(4),
            0.03,
        ),
        ("3a", 1.0, 1.0, henyey_greenstein, 4, 24, None, 0.07),
    ];
    for (problem, tau, albedo, phase, mu_s_rows, directions, orders, tolerance) in problems {
        let mut atmosphere = slab(tau, albedo, phase, 0.0);
        atmosphere.bottom_radius_m = 1.0e7;
        atmosphere.top_radius_m = 1.0e7 + 10_000.0;
        let mut settings = common::small_bake_settings();
        settings.scattering_size = [2, mu_s_rows, 64, 16];
        settings.density_directions = directions;
        // None: orders chosen by convergence, with the tail.
        settings.scattering_orders = orders.unwrap_or(256);
        settings.orders_tolerance = orders
            .is_none()
            .then_some(skylut::scene::DEFAULT_ORDERS_TOLERANCE);
        settings.geometric_tail = orders.is_none();
        settings.mu_warp = 10.0;
        let mut baker = Baker::new(&context).unwrap();
        let bake = baker.bake(&context, &atmosphere, &settings).unwrap();
        if let Some(orders) = bake.orders.filter(|orders| orders.tolerance.is_some()) {
            println!("{problem}: {}", orders.summary());
        }
        let data = LutData::read_back(&context, &baker, &atmosphere).unwrap();
        data.all_finite_and_non_negative().unwrap();
        for line in text
            .lines()
            .skip(1)
            .filter(|line| line.starts_with(&format!("{problem},")))
        {
            let fields: Vec<&str> = line.split(',').collect();
            let (sun_mu, utau, umu, intensity, fbeam): (f64, f64, f64, f64, f64) = (
                fields[6].parse().unwrap(),
                fields[10].parse().unwrap(),
                fields[11].parse().unwrap(),
                fields[13].parse().unwrap(),
                fields[7].parse().unwrap(),
            );
            if intensity == 0.0 || umu.abs() < 0.2 {
                continue;
            }
            let altitude = if utau == 0.0 { 10_000.0 - 1e-3 } else { 0.0 };
            let camera = DVec3::new(0.0, 0.0, 1.0e7 + altitude);
            let view = direction_from_angles((-umu).acos(), 0.0);
            let sun = direction_from_angles(sun_mu.acos(), 0.0);
            let (radiance, _) = data.sky_radiance(camera, view, sun);
            let expected = intensity / fbeam;
            let error = (radiance[0] - expected) / expected;
            report.push(format!(
                "{problem} utau={utau} umu={umu}: published {expected:.5}, tables {:.5} ({:+.1} %)",
                radiance[0],
                error * 100.0
            ));
            if error.abs() > tolerance {
                failures.push(report.last().unwrap().clone());
            }
        }
    }
    println!("{}", report.join("\n"));
    assert_eq!(report.len(), 12, "{}", report.join("\n"));
    assert!(
        failures.is_empty(),
        "beyond tolerance: {}\n{}",
        failures.join("; "),
        report.join("\n")
    );
}

/// Mie folded into the alpha channel (Bruneton's combined tables) against Mie in a table of its
/// own: the extrapolation from alpha keeps sky radiance within a few per cent.
#[test]
fn mie_in_alpha_agrees_with_mie_apart() {
    let Some(context) = context() else { return };
    let atmosphere = earth();
    let mut settings = common::small_bake_settings();
    settings.scattering_size = [8, 16, 32, 8];
    settings.density_directions = 4;
    settings.scattering_orders = 2;
    let mut answers = Vec::new();
    for in_alpha in [false, true] {
        settings.mie_in_alpha = in_alpha;
        let mut baker = Baker::new(&context).unwrap();
        baker.bake(&context, &atmosphere, &settings).unwrap();
        let data = LutData::read_back(&context, &baker, &atmosphere).unwrap();
        assert_eq!(data.mie_in_alpha, in_alpha);
        let camera = DVec3::new(0.0, 0.0, atmosphere.bottom_radius_m + 100.0);
        let sun = direction_from_angles(f64::to_radians(40.0), 0.0);
        answers.push(
            [(10.0, 0.0), (45.0, 0.0), (80.0, 180.0), (120.0, 90.0)].map(
                |(zenith, azimuth): (f64, f64)| {
                    data.sky_radiance(
                        camera,
                        direction_from_angles(zenith.to_radians(), azimuth.to_radians()),
                        sun,
                    )
                    .0
                },
            ),
        );
    }
    for (apart, folded) in answers[0].iter().zip(&answers[1]) {
        for channel in 0..3 {
            let difference = (folded[channel] - apart[channel]).abs() / apart[channel];
            eprintln!(
                "channel {channel}: folded {:.4e} apart {:.4e} ({:+.1} %)",
                folded[channel],
                apart[channel],
                difference * 100.0
            );
            assert!(
                difference < 0.05,
                "channel {channel}: {} vs {}",
                folded[channel],
                apart[channel]
            );
        }
    }
}

#[test]
fn orders_split_into_r_slices_bake_the_same_tables() {
    let Some(context) = context() else { return };
    let scene = golden_earth_scene();
    let settings = BakeSettings::from_scene(&scene);
    let mut whole = Baker::new(&context).unwrap();
    whole.bake(&context, &scene.atmosphere, &settings).unwrap();
    let mut sliced = Baker::new(&context).unwrap();
    sliced.set_slices_per_step(Some(3));
    let plan = sliced
        .prepare(&context, &scene.atmosphere, &settings)
        .unwrap();
    // The transmittance's 16 rows in 3 steps (6 rows for 3 of 8 slices), Ψ, single scattering
    // in 3 (r slices 0–2, 3–5, 6–7) and the clear that begins the orders; per order 3 incident and 3
    // density steps, the irradiance's 8 rows in 3 (rows 0–2, 3–5, 6–7), 3 radiance steps; the
    // geometric tail in one; the two 2D tables published in one step each, the four 4D tables
    // in 3.
    let orders = settings.scattering_orders as usize - 1;
    assert!(settings.geometric_tail && settings.orders_tolerance.is_none());
    assert_eq!(
        plan.len(),
        3 + 1 + 3 + 1 + orders * 12 + 1 + 2 + 4 * 3,
        "{plan:#?}"
    );
    let mut longest_z = 0;
    while let Some(run) = sliced.step(&context).unwrap() {
        if run.node.contains("slices 6–7") {
            longest_z += 1;
        }
    }
    // Single scattering, each order's incident, density and radiance, the four 4D publishes.
    assert_eq!(
        longest_z,
        1 + 3 * orders + 4,
        "the last range is the short one"
    );
    let irradiance_steps = |rows: &str| {
        plan.iter()
            .filter(|step| {
                step.to_string()
                    .contains(&format!("indirect irradiance of rows {rows}"))
            })
            .count()
    };
    assert_eq!(
        (irradiance_steps("0–2"), irradiance_steps("6–7")),
        (orders, orders),
        "{plan:#?}"
    );
    let (a, b) = (
        LutData::read_back(&context, &whole, &scene.atmosphere).unwrap(),
        LutData::read_back(&context, &sliced, &scene.atmosphere).unwrap(),
    );
    assert!(
        a.multiple == b.multiple && a.irradiance == b.irradiance && a.scattering == b.scattering,
        "slicing changed the tables"
    );
    assert!(a.multiple.iter().any(|texel| texel[1] > 0.0));
}

/// Relative L2 difference of `table` from `truth`, ‖table − truth‖ / ‖truth‖ over the first
/// three channels: weighted by radiance, so the dark texels (the sun below the horizon, where
/// the shadow edge crosses a ray) count as little as they light.
fn relative_rms(table: &[[f32; 4]], truth: &[[f32; 4]]) -> f64 {
    let (mut difference, mut norm) = (0.0, 0.0);
    for (value, exact) in table.iter().zip(truth) {
        for channel in 0..3 {
            difference += (value[channel] as f64 - exact[channel] as f64).powi(2);
            norm += (exact[channel] as f64).powi(2);
        }
    }
    (difference / norm.max(1e-300)).sqrt()
}

/// RMS relative difference of the sky radiance of `data` from `truth`'s over a set of sky rays:
/// cameras on the ground and at 1 and 10 km, the sun at 30°, 60° and 85°, views from the zenith
/// to just above the horizon and down to the ground from altitude, three azimuths.
fn sky_difference(data: &LutData, truth: &LutData) -> f64 {
    let bottom = earth().bottom_radius_m;
    let (mut sum, mut count) = (0.0, 0usize);
    for altitude in [0.0, 1000.0, 10_000.0] {
        for sun_zenith in [30.0f64, 60.0, 85.0] {
            for view_zenith in [0.0f64, 45.0, 80.0, 88.0, 100.0, 150.0] {
                if altitude == 0.0 && view_zenith > 90.0 {
                    continue;
                }
                for azimuth in [0.0f64, 90.0, 180.0] {
                    let camera = DVec3::new(0.0, 0.0, bottom + altitude);
                    let view =
                        direction_from_angles(view_zenith.to_radians(), azimuth.to_radians());
                    let sun = direction_from_angles(sun_zenith.to_radians(), 0.0);
                    let (value, _) = data.sky_radiance(camera, view, sun);
                    let (exact, _) = truth.sky_radiance(camera, view, sun);
                    for channel in 0..3 {
                        sum += ((value[channel] - exact[channel]) / exact[channel]).powi(2);
                        count += 1;
                    }
                }
            }
        }
    }
    (sum / count as f64).sqrt()
}

/// The warp on the Earth: against the same bake at four times the μ rows (Bruneton's), 64
/// warped rows come closer than Bruneton's 64 (sky RMS over [`sky_difference`]'s rays, printed;
/// 0.17 % with a warp of 1 or 10 against 0.44 % without, reduced bake). The default stays 0, the
/// mapping every figure of `docs/bench` was measured with. The warp changes only what its
/// parameter reaches: transmittance and Ψ do not re-bake.
#[test]
fn the_mu_warp_brings_64_rows_closer_to_256_on_the_earth_too() {
    let Some(context) = context() else { return };
    let atmosphere = earth();
    let mut settings = common::small_bake_settings();
    settings.density_directions = 4;
    settings.scattering_orders = 2;
    let mut baker = Baker::new(&context).unwrap();
    let mut bake = |scattering_size: [u32; 4], mu_warp: f64| {
        let settings = BakeSettings {
            scattering_size,
            mu_warp,
            ..settings.clone()
        };
        let report = baker.bake(&context, &atmosphere, &settings).unwrap();
        (
            report.nodes(),
            LutData::read_back(&context, &baker, &atmosphere).unwrap(),
        )
    };
    let (_, fine) = bake([8, 16, 256, 16], 0.0);
    let mut differences = Vec::new();
    for mu_warp in [0.0, 1.0, 10.0] {
        let (nodes, data) = bake([8, 16, 64, 16], mu_warp);
        if mu_warp > 0.0 {
            // (The first bake at 64 rows allocated new tables and baked them all.)
            assert_eq!(
                nodes,
                ["single_scattering", "multiple_scattering", "publish"],
                "mu_warp {mu_warp}"
            );
        }
        assert_eq!(data.mapping.mu_warp, mu_warp);
        differences.push(sky_difference(&data, &fine));
        println!(
            "Earth, 64 μ rows, mu_warp {mu_warp}: sky RMS {:.2} % from 256 rows without the warp",
            differences.last().unwrap() * 100.0
        );
    }
    assert!(
        differences[1] < differences[0] && differences[2] < differences[0],
        "{differences:?}"
    );
}

/// The geometric tail (orders beyond the last as a geometric series of the last two) brings a
/// 3-order bake's sky closer to a 12-order bake's than a 4-order bake (0.54 % against 0.99 %
/// here), and far closer than the 3 orders alone (2.9 %); it adds nothing to a 2-order bake (no order before the last to take a ratio
/// from), and switching it re-bakes only the orders.
#[test]
fn the_geometric_tail_stands_in_for_the_orders_left_out() {
    let Some(context) = context() else { return };
    let atmosphere = earth();
    let mut settings = common::small_bake_settings();
    settings.scattering_size = [4, 8, 32, 8];
    settings.density_directions = 16;
    let bake = |orders: u32, tail: bool, baker: &mut Baker| {
        let settings = BakeSettings {
            scattering_orders: orders,
            geometric_tail: tail,
            ..settings.clone()
        };
        let report = baker.bake(&context, &atmosphere, &settings).unwrap();
        (
            report,
            LutData::read_back(&context, baker, &atmosphere).unwrap(),
        )
    };
    let mut baker = Baker::new(&context).unwrap();
    let (_, converged) = bake(12, false, &mut baker);
    let (_, three) = bake(3, false, &mut baker);
    let (_, four) = bake(4, false, &mut baker);
    let (report, three_with_tail) = bake(3, true, &mut baker);
    assert_eq!(
        report.nodes(),
        ["multiple_scattering", "publish"],
        "the tail re-bakes only the orders"
    );
    three_with_tail.all_finite_and_non_negative().unwrap();
    let [three_error, four_error, tail_error] =
        [&three, &four, &three_with_tail].map(|data| sky_difference(data, &converged));
    println!("sky radiance against 12 orders: 3 orders {:.3} %, 4 orders {:.3} %, 3 orders + tail {:.3} %", three_error * 100.0, four_error * 100.0, tail_error * 100.0);
    assert!(
        tail_error < 0.75 * four_error && tail_error < 0.3 * three_error,
        "3 orders + tail {tail_error}, 4 orders {four_error}, 3 orders {three_error}"
    );
    let (irradiance_without, irradiance_with) = (
        relative_rms(&three.irradiance, &converged.irradiance),
        relative_rms(&three_with_tail.irradiance, &converged.irradiance),
    );
    println!(
        "ground irradiance against 12 orders: 3 orders {:.2} %, with the tail {:.2} %",
        irradiance_without * 100.0,
        irradiance_with * 100.0
    );
    assert!(
        irradiance_with < 0.3 * irradiance_without,
        "irradiance: {irradiance_with} with the tail against {irradiance_without} without"
    );
    // With two orders the delta table holds no earlier order to take a ratio from.
    let (_, two) = bake(2, false, &mut baker);
    let (_, two_with_tail) = bake(2, true, &mut baker);
    assert_eq!(
        two.multiple, two_with_tail.multiple,
        "two orders have no ratio to extrapolate"
    );
}

/// A bake that re-bakes only the orders (here: fewer of them, then a new ground albedo and back)
/// gives the tables of a fresh bake, bit for bit: nothing an order reads may be left over from
/// the last bake's orders (order 2's ground light, when it was a table the orders overwrote with
/// their indirect irradiance, made such a re-bake 10 % off in the sky until the orders' first
/// step made it again; it now comes from the transmittance table).
#[test]
fn a_rebake_of_the_orders_alone_gives_the_tables_of_a_fresh_bake() {
    let Some(context) = context() else { return };
    let atmosphere = earth();
    let mut settings = common::small_bake_settings();
    settings.scattering_size = [4, 8, 16, 4];
    settings.density_directions = 4;
    let with_orders = |orders: u32| BakeSettings {
        scattering_orders: orders,
        ..settings.clone()
    };
    let mut fresh = Baker::new(&context).unwrap();
    fresh.bake(&context, &atmosphere, &with_orders(3)).unwrap();
    let expected = LutData::read_back(&context, &fresh, &atmosphere).unwrap();
    let mut reused = Baker::new(&context).unwrap();
    reused.bake(&context, &atmosphere, &with_orders(6)).unwrap();
    let mut brighter = atmosphere.clone();
    brighter.ground_albedo = vec![0.5; 3];
    reused.bake(&context, &brighter, &with_orders(6)).unwrap();
    let report = reused.bake(&context, &atmosphere, &with_orders(3)).unwrap();
    assert_eq!(
        report.nodes(),
        [
            "multiple_scattering_transfer",
            "multiple_scattering",
            "publish"
        ]
    );
    let again = LutData::read_back(&context, &reused, &atmosphere).unwrap();
    assert!(
        again.multiple == expected.multiple && again.irradiance == expected.irradiance,
        "the re-baked orders differ from a fresh bake's"
    );
}

/// Simpson's rule along the view ray: single scattering from 16 samples is within 1 % (Rayleigh)
/// and 4 % (the aerosols, 1.2 km scale height) of 512 samples, in relative L2 over the tables;
/// the trapezoid of the same samples measured 3.5 % and 10 %.
#[test]
fn single_scattering_from_few_samples_is_close_to_many() {
    let Some(context) = context() else { return };
    let atmosphere = earth();
    let mut settings = common::small_bake_settings();
    settings.scattering_size = [4, 8, 32, 8];
    settings.scattering_orders = 1;
    let mut baker = Baker::new(&context).unwrap();
    let mut single = |samples: u32| {
        baker
            .bake(
                &context,
                &atmosphere,
                &BakeSettings {
                    scattering_samples: samples,
                    ..settings.clone()
                },
            )
            .unwrap();
        LutData::read_back(&context, &baker, &atmosphere).unwrap()
    };
    let (few, many) = (single(16), single(512));
    let (rayleigh, mie) = (
        relative_rms(&few.scattering, &many.scattering),
        relative_rms(&few.single_mie, &many.single_mie),
    );
    println!(
        "16 against 512 samples: Rayleigh {:.3} %, Mie {:.3} %",
        rayleigh * 100.0,
        mie * 100.0
    );
    assert!(
        rayleigh < 0.01 && mie < 0.04,
        "Rayleigh {rayleigh}, Mie {mie}"
    );
}

/// The scattering density's direction grid at radius r (shaders/common/density_grid.wgsl), in
/// f64: for each of N zenith steps split at the horizon, cos θ, sin θ and dθ · dφ · sin θ.
fn density_grid_zeniths(bottom_km: f64, r: f64, steps: u32) -> Vec<(f64, f64, f64)> {
    use std::f64::consts::PI;
    let d_phi = PI / steps as f64;
    let horizon = PI - (bottom_km / r).clamp(0.0, 1.0).asin();
    let (above, below) = (steps / 2, steps - steps / 2);
    (0..steps)
        .map(|l| {
            let (theta, d_theta) = if l < above {
                let u = (l as f64 + 0.5) / above as f64;
                (
                    horizon * (1.0 - (1.0 - u) * (1.0 - u)),
                    2.0 * horizon * (1.0 - u) / above as f64,
                )
            } else {
                let u = ((l - above) as f64 + 0.5) / below as f64;
                (
                    horizon + (PI - horizon) * u * u,
                    2.0 * (PI - horizon) * u / below as f64,
                )
            };
            (theta.cos(), theta.sin(), d_theta * d_phi * theta.sin())
        })
        .collect()
}

/// The scattering density of order 2 at (r, μ, μs, ν), by the grid of the shaders on the CPU
/// from the tables read back: incident radiance (single scattering with its phase functions,
/// and the sunlit ground) times Σ_c β_c d_c P_c(ω·ω_i) / Σ_i P_c dω_i, the grid's azimuth
/// measured from the sun (`sun_aligned`, today's pass) or from the view (the pass before it).
#[allow(clippy::too_many_arguments)]
fn cpu_density(
    data: &LutData,
    atmosphere: &skylut::atmosphere::Atmosphere,
    r: f64,
    mu: f64,
    mu_s: f64,
    nu: f64,
    steps: u32,
    sun_aligned: bool,
) -> [f64; 4] {
    use skylut::lut::mapping::ScatteringCoordinates;
    use std::f64::consts::PI;
    let mapping = &data.mapping;
    let view_sin = (1.0 - mu * mu).max(0.0).sqrt();
    let sun_sin = (1.0 - mu_s * mu_s).max(0.0).sqrt();
    // Both directions in the frame of the grid: its azimuth origin at the sun or at the view.
    let (view, sun) = if sun_aligned {
        let across = view_sin * sun_sin;
        let cos_phi = if across > 0.0 {
            ((nu - mu * mu_s) / across).clamp(-1.0, 1.0)
        } else {
            1.0
        };
        (
            DVec3::new(
                view_sin * cos_phi,
                view_sin * (1.0 - cos_phi * cos_phi).max(0.0).sqrt(),
                mu,
            ),
            DVec3::new(sun_sin, 0.0, mu_s),
        )
    } else {
        let sun_x = if view_sin > 0.0 {
            (nu - mu * mu_s) / view_sin
        } else {
            0.0
        };
        (
            DVec3::new(view_sin, 0.0, mu),
            DVec3::new(
                sun_x,
                (1.0 - sun_x * sun_x - mu_s * mu_s).max(0.0).sqrt(),
                mu_s,
            ),
        )
    };
    let mut weighted = vec![[0.0f64; 4]; atmosphere.constituents.len()];
    let mut weights = vec![0.0f64; atmosphere.constituents.len()];
    for (cos_theta, sin_theta, d_omega) in density_grid_zeniths(mapping.bottom_radius_km, r, steps)
    {
        for m in 0..2 * steps {
            let phi = (m as f64 + 0.5) * PI / steps as f64;
            let omega_i = DVec3::new(sin_theta * phi.cos(), sin_theta * phi.sin(), cos_theta);
            let nu_i = sun.dot(omega_i).clamp(-1.0, 1.0);
            let ground = mapping.ray_intersects_ground(r, cos_theta);
            let at = ScatteringCoordinates {
                r,
                mu: cos_theta,
                mu_s,
                nu: nu_i,
                intersects_ground: ground,
            };
            let (a, b) = (
                data.sample_scattering(&data.scattering, at),
                data.sample_scattering(&data.single_mie, at),
            );
            let (rayleigh, mie) = (
                skylut::atmosphere::PhaseFunction::Rayleigh.evaluate(nu_i),
                data.phase_b.evaluate(nu_i),
            );
            let mut incident: [f64; 4] = std::array::from_fn(|c| a[c] * rayleigh + b[c] * mie);
            if ground {
                let distance = mapping.distance_to_bottom(r, cos_theta);
                let to_ground = data.transmittance_along(r, cos_theta, distance, true);
                let normal = (DVec3::new(0.0, 0.0, r) + omega_i * distance).normalize();
                let mu_s_ground = normal.dot(sun);
                // Order 2's ground light: the direct sun on the ground, T(R, μs) · max(μs, 0)
                // from the transmittance table at the ground point's own μs, as the pass
                // evaluates it.
                let bottom = mapping.bottom_radius_km;
                let direct = if mapping.ray_intersects_ground(bottom, mu_s_ground) {
                    [0.0; 4]
                } else {
                    data.transmittance_to_top(bottom, mu_s_ground)
                        .map(|t| t * mu_s_ground.max(0.0))
                };
                for c in 0..4 {
                    incident[c] +=
                        to_ground[c] * atmosphere.ground_albedo.get(c).copied().unwrap_or(0.0) / PI
                            * direct[c];
                }
            }
            for (index, constituent) in atmosphere.constituents.iter().enumerate() {
                let phase = constituent.phase.evaluate(view.dot(omega_i)) * d_omega;
                weights[index] += phase;
                for c in 0..4 {
                    weighted[index][c] += phase * incident[c];
                }
            }
        }
    }
    let altitude_m = (r - mapping.bottom_radius_km) * 1000.0;
    let mut density = [0.0; 4];
    for (index, constituent) in atmosphere.constituents.iter().enumerate() {
        let d = constituent.profile.density_at(altitude_m);
        for c in 0..3 {
            density[c] += constituent.scattering_per_m[c] * 1000.0 * d * weighted[index][c]
                / weights[index].max(1e-6);
        }
    }
    density
}

/// The scattering density pass sums the incident radiance of each (r, μs) on a grid whose
/// azimuth is measured from the sun, shared by every (μ, ν) of it. Held here on small tables:
/// it computes what its CPU twin computes from the same tables, and against a converged grid
/// (64 zenith steps) it is no further than the view-aligned grid it replaced, at the default 16
/// steps and at 8.
#[test]
fn the_sun_aligned_density_is_as_close_to_a_converged_grid_as_the_view_aligned_one() {
    let Some(context) = context() else { return };
    let atmosphere = earth();
    for steps in [8u32, 16] {
        let settings = BakeSettings {
            scattering_size: [4, 8, 16, 4],
            density_directions: steps,
            scattering_orders: 2,
            geometric_tail: false,
            multiple_scattering_transfer: false,
            ..common::small_bake_settings()
        };
        let mut baker = Baker::new(&context).unwrap();
        baker.bake(&context, &atmosphere, &settings).unwrap();
        let data = LutData::read_bake(&context, &baker, &atmosphere).unwrap();
        let density = skylut::gpu::readback::read_texture(
            &context,
            baker
                .tables()
                .unwrap()
                .texture(skylut::bake::tables::TableId::Density)
                .unwrap(),
        )
        .unwrap();
        let mapping = data.mapping;
        let [nu_size, mu_s_size, mu_size, r_size] = mapping.scattering_size;
        let (mut gpu_twin, mut new_error, mut old_error, mut norm) = (0.0, 0.0, 0.0, 0.0);
        for texel in (0..density.len()).step_by(3) {
            let x = texel as u32 % (nu_size * mu_s_size);
            let (y, z) = (
                (texel as u32 / (nu_size * mu_s_size)) % mu_size,
                texel as u32 / (nu_size * mu_s_size * mu_size),
            );
            let uvwz = [
                (x / mu_s_size) as f64 / (nu_size - 1) as f64,
                ((x % mu_s_size) as f64 + 0.5) / mu_s_size as f64,
                (y as f64 + 0.5) / mu_size as f64,
                (z as f64 + 0.5) / r_size as f64,
            ];
            let c = mapping.scattering_r_mu_mu_s_nu(uvwz);
            let spread = ((1.0 - c.mu * c.mu) * (1.0 - c.mu_s * c.mu_s))
                .max(0.0)
                .sqrt();
            let nu = c.nu.clamp(c.mu * c.mu_s - spread, c.mu * c.mu_s + spread);
            let converged = cpu_density(&data, &atmosphere, c.r, c.mu, c.mu_s, nu, 64, true);
            let twin = cpu_density(&data, &atmosphere, c.r, c.mu, c.mu_s, nu, steps, true);
            let old = cpu_density(&data, &atmosphere, c.r, c.mu, c.mu_s, nu, steps, false);
            for channel in 0..3 {
                let gpu = density[texel][channel] as f64;
                gpu_twin += (gpu - twin[channel]).powi(2);
                new_error += (gpu - converged[channel]).powi(2);
                old_error += (old[channel] - converged[channel]).powi(2);
                norm += converged[channel].powi(2);
            }
        }
        let [gpu_twin, new_error, old_error] =
            [gpu_twin, new_error, old_error].map(|sum: f64| (sum / norm).sqrt());
        println!("{steps} zenith steps: the pass against its CPU twin {:.4} %; against 64 steps: sun-aligned {:.3} %, view-aligned {:.3} %", gpu_twin * 100.0, new_error * 100.0, old_error * 100.0);
        assert!(
            gpu_twin < 2e-4,
            "{steps} steps: the pass is {:.4} % from its CPU twin",
            gpu_twin * 100.0
        );
        assert!(new_error <= 1.05 * old_error + 1e-4, "{steps} steps: sun-aligned grid {:.3} % from the converged density, view-aligned {:.3} %", new_error * 100.0, old_error * 100.0);
    }
}

#[test]
fn the_passes_compiled_for_their_atmosphere_bake_the_general_passes_tables() {
    // skylut::bake::specialise writes each profile's layers as literals in the transmittance
    // and single-scattering passes. The transmittance sums one column density per constituent,
    // where the general pass reads the profiles from the uniform and sums the extinction: the
    // same densities, added up in another order, so the depths differ by f32 rounding alone (a
    // few units in the sixth digit over 500 samples). Single scattering adds the same terms in
    // the same order either way, so it differs by what the transmittance does. The presets and
    // the hard cases' atmospheres, one bake each way.
    let Some(context) = context() else { return };
    let settings = BakeSettings {
        scattering_size: [2, 4, 8, 4],
        irradiance_size: [8, 4],
        scattering_orders: 1,
        mie_in_alpha: false,
        ..common::small_bake_settings()
    };
    let mut atmospheres: Vec<(String, skylut::atmosphere::Atmosphere)> = Preset::ALL
        .iter()
        .map(|preset| (preset.name().to_string(), preset.atmosphere(3.0)))
        .collect();
    atmospheres.extend(
        common::extreme_atmospheres()
            .into_iter()
            .map(|(name, atmosphere)| (name.to_string(), atmosphere)),
    );
    let (mut specialised, mut general) =
        (Baker::new(&context).unwrap(), Baker::new(&context).unwrap());
    general.set_specialised(false);
    let mut worst = [0.0f64; 3];
    for (name, atmosphere) in &atmospheres {
        specialised
            .bake(&context, atmosphere, &settings)
            .unwrap_or_else(|error| panic!("{name}: {error}"));
        general
            .bake(&context, atmosphere, &settings)
            .unwrap_or_else(|error| panic!("{name}: {error}"));
        let a = LutData::read_back(&context, &specialised, atmosphere).unwrap();
        let b = LutData::read_back(&context, &general, atmosphere).unwrap();
        // The optical depths: relative, f32 rounding of the two orders of summation.
        let mut depth_difference = 0.0f64;
        assert_eq!(a.transmittance.len(), b.transmittance.len());
        for (x, y) in a.transmittance.iter().zip(&b.transmittance) {
            for channel in 0..4 {
                let difference = (x[channel] as f64 - y[channel] as f64).abs();
                assert!(
                    x[channel].is_finite()
                        && difference <= 1e-5 * (y[channel] as f64).abs().max(1e-30),
                    "{name}: optical depth: channel {channel}: {} against the general {}",
                    x[channel],
                    y[channel]
                );
                depth_difference = depth_difference.max(difference);
                worst[0] = worst[0].max(difference / (y[channel] as f64).abs().max(1e-30));
            }
        }
        // Single scattering: the same terms in the same order, so what differs is the
        // transmittance it reads, exp(−τ) of the depths: along the view ray a difference of two
        // depths, to the sun one, a relative difference of at most three times the depths' worst
        // absolute one (and f32 rounding of the sum).
        let bound = 3.0 * depth_difference + 1e-6;
        // For the presets the bound stays far below one, so it catches a constituent the
        // module left out or put in the wrong table (a relative difference of order one); the
        // slab's depths of up to ~10 make its bound the widest of them (4·10⁻²).
        if Preset::ALL.iter().any(|preset| preset.name() == name) {
            assert!(bound < 0.1, "{name}: bound {bound:e}");
        }
        let mut single_worst = 0.0f64;
        for (table, label, x_table, y_table) in [
            (1, "single scattering A", &a.scattering, &b.scattering),
            (2, "single scattering B", &a.single_mie, &b.single_mie),
        ] {
            assert_eq!(x_table.len(), y_table.len(), "{name}: {label}");
            // Table B is empty where no constituent of it scatters.
            assert!(
                table == 2 || !x_table.is_empty(),
                "{name}: {label} is empty"
            );
            for (x, y) in x_table.iter().zip(y_table) {
                for channel in 0..4 {
                    let difference = (x[channel] as f64 - y[channel] as f64).abs()
                        / (y[channel] as f64).abs().max(1e-30);
                    assert!(
                        x[channel].is_finite() && difference <= bound,
                        "{name}: {label}: channel {channel}: {} against the general {} (bound {bound:e})",
                        x[channel],
                        y[channel]
                    );
                    worst[table] = worst[table].max(difference);
                    single_worst = single_worst.max(difference);
                }
            }
        }
        println!("{name}: single scattering at most {single_worst:e} from the general pass's (bound {bound:e})");
    }
    println!(
        "{} atmospheres, worst relative difference: transmittance {:e}, single scattering A {:e}, B {:e}",
        atmospheres.len(),
        worst[0],
        worst[1],
        worst[2]
    );
}

#[test]
fn single_and_multiple_scattering_cover_every_texel_of_rows_of_any_width() {
    // The two passes give each invocation up to four texels of a ν·μs row, as many as the row's
    // width needs (bake::specialise::RowSplit: 32 → 1 × 1, 128 → 1 × 2, 320 → 2 × 3, 512 → 2 × 4,
    // 576 → 3 × 3 workgroups × texels). A texel no invocation covered would stay zero: every
    // sky texel with the sun above the horizon must hold some single and some second-order
    // radiance (but on the top r slice, the top of the atmosphere, where a sky ray has no length).
    let Some(context) = context() else { return };
    let mut baker = Baker::new(&context).unwrap();
    for [nu, mu_s] in [[4, 8], [8, 16], [4, 80], [8, 64], [8, 72]] {
        let settings = BakeSettings {
            scattering_size: [nu, mu_s, 8, 4],
            scattering_orders: 2,
            multiple_scattering_transfer: false,
            ..common::small_bake_settings()
        };
        let atmosphere = earth();
        baker.bake(&context, &atmosphere, &settings).unwrap();
        let data = LutData::read_back(&context, &baker, &atmosphere).unwrap();
        let size = data.mapping.scattering_size;
        let mut checked = 0;
        for z in 0..size[3] - 1 {
            for y in 0..size[2] {
                for nu_index in 0..size[0] {
                    for mu_s_index in 0..size[1] {
                        let uvwz = [
                            data.mapping.nu_unit_of_column(nu_index),
                            (mu_s_index as f64 + 0.5) / size[1] as f64,
                            (y as f64 + 0.5) / size[2] as f64,
                            (z as f64 + 0.5) / size[3] as f64,
                        ];
                        let c = data.mapping.scattering_r_mu_mu_s_nu(uvwz);
                        if c.intersects_ground || c.mu_s < 0.1 {
                            continue;
                        }
                        let x = nu_index * size[1] + mu_s_index;
                        let index = (x + size[0] * size[1] * (y + size[2] * z)) as usize;
                        assert!(
                            data.scattering[index][0] > 0.0 && data.multiple[index][0] > 0.0,
                            "row {}: texel ({x}, {y}, {z}) (μs {:.3}, ν {:.3}) single {} multiple {}",
                            nu * mu_s,
                            c.mu_s,
                            c.nu,
                            data.scattering[index][0],
                            data.multiple[index][0]
                        );
                        checked += 1;
                    }
                }
            }
        }
        assert!(
            checked > (nu * mu_s) as usize,
            "row {}: {checked} texels checked",
            nu * mu_s
        );
    }
}

/// The published orders' density is the source of the published multiple scattering: along each
/// texel's ray, ∫₀ᵈ T(0, t) J≥2(t) dt of `multiple_density` (400 midpoint steps, the table's
/// transmittance) gives `multiple` at the ray's start (Bruneton 2017, eq. 7 summed over the
/// orders). Rays up, level-ish and down, from the ground to 30 km, the sun at 60°, the default
/// scene's table sizes (at the small test sizes, 16 r slices, J's interpolation in r over the
/// upper air is 6 % off at 30 km). Measured worst: Earth with 4 orders 1.3 %; three times Earth's
/// optical depth 1.3 % without the geometric tail and 2.9 % with it (the density's tail takes
/// the radiance's ratio of its texel, J_N · tail / Δ_N, which the density's own orders only
/// approximately follow). The tail adds more than the bound there, so a density without its tail
/// would fail.
#[test]
fn the_orders_density_integrates_to_the_multiple_scattering_table() {
    use skylut::lut::mapping::ScatteringCoordinates;
    let Some(context) = context() else { return };
    let thick =
        common::with_zenith_optical_depth(earth(), 3.0 * common::zenith_optical_depth(&earth()));
    let untailed = BakeSettings {
        scattering_orders: 4,
        orders_tolerance: None,
        geometric_tail: false,
        ..BakeSettings::from_scene(&skylut::scene::Scene::default_scene())
    };
    let tailed = BakeSettings {
        geometric_tail: true,
        ..untailed.clone()
    };
    let baked = |atmosphere: &skylut::atmosphere::Atmosphere, settings: &BakeSettings| {
        let mut baker = Baker::new(&context).unwrap();
        baker.bake(&context, atmosphere, settings).unwrap();
        LutData::read_back(&context, &baker, atmosphere).unwrap()
    };
    // The test's rays: (r, μ, μs, ν, meets the ground), the view 90° in azimuth from the sun.
    let mu_s: f64 = 0.5;
    let bottom = earth().bottom_radius_m / 1000.0;
    let mut rays = Vec::new();
    for altitude_km in [0.0, 2.0, 10.0, 30.0] {
        for mu in [1.0f64, 0.6, 0.2, 0.05, -0.3, -0.7] {
            if altitude_km > 0.0 || mu > 0.0 {
                rays.push((bottom + altitude_km, mu, mu * mu_s));
            }
        }
    }
    let at = |r: f64, mu: f64, mu_s: f64, nu: f64, ground: bool| ScatteringCoordinates {
        r,
        mu: mu.clamp(-1.0, 1.0),
        mu_s: mu_s.clamp(-1.0, 1.0),
        nu,
        intersects_ground: ground,
    };
    // Per ray and channel, the multiple table at the start and ∫ T J≥2 along the ray.
    let integrals = |tables: &LutData| -> Vec<([f64; 4], [f64; 4])> {
        let mapping = tables.mapping;
        rays.iter()
            .map(|&(r, mu, nu)| {
                let ground = mapping.ray_intersects_ground(r, mu);
                let steps = 400;
                let dt = mapping.distance_to_nearest_boundary(r, mu, ground) / steps as f64;
                let mut integral = [0.0f64; 4];
                for step in 0..steps {
                    let t = (step as f64 + 0.5) * dt;
                    let r_t = mapping.clamp_radius((t * t + 2.0 * r * mu * t + r * r).sqrt());
                    let density = tables.sample_scattering(
                        &tables.multiple_density,
                        at(
                            r_t,
                            (r * mu + t) / r_t,
                            (r * mu_s + t * nu) / r_t,
                            nu,
                            ground,
                        ),
                    );
                    let transmittance = tables.transmittance_along(r, mu, t, ground);
                    for channel in 0..3 {
                        integral[channel] += transmittance[channel] * density[channel] * dt;
                    }
                }
                let table = tables.sample_scattering(&tables.multiple, at(r, mu, mu_s, nu, ground));
                (table, integral)
            })
            .collect()
    };
    let worst_of = |pairs: &[([f64; 4], [f64; 4])]| {
        pairs
            .iter()
            .flat_map(|(table, integral)| {
                (0..3).map(move |channel| {
                    assert!(table[channel] > 0.0);
                    (integral[channel] / table[channel] - 1.0).abs()
                })
            })
            .fold(0.0f64, f64::max)
    };
    let earth_tables = baked(&earth(), &untailed);
    let thick_tables = baked(&thick, &untailed);
    let thick_tailed = baked(&thick, &tailed);
    for tables in [&earth_tables, &thick_tables, &thick_tailed] {
        assert!(
            !tables.multiple_density.is_empty(),
            "the density is published"
        );
    }
    let thick_pairs = integrals(&thick_tables);
    let tailed_pairs = integrals(&thick_tailed);
    let (earth_worst, thick_worst, tailed_worst) = (
        worst_of(&integrals(&earth_tables)),
        worst_of(&thick_pairs),
        worst_of(&tailed_pairs),
    );
    // What the tail adds to the multiple table at these rays.
    let tail_share = thick_pairs
        .iter()
        .zip(&tailed_pairs)
        .flat_map(|((without, _), (with, _))| (0..3).map(move |c| with[c] / without[c] - 1.0))
        .fold(0.0f64, f64::max);
    println!(
        "∫ T J≥2 against the multiple table over {} rays, worst: Earth {:.2} %, 3× depth {:.2} %, \
         3× depth with the tail {:.2} % (the tail adds up to {:.1} %)",
        rays.len(),
        100.0 * earth_worst,
        100.0 * thick_worst,
        100.0 * tailed_worst,
        100.0 * tail_share
    );
    assert!(earth_worst < 0.02, "{earth_worst}");
    assert!(thick_worst < 0.02, "{thick_worst}");
    assert!(tailed_worst < 0.04, "{tailed_worst}");
    assert!(tail_share > 0.04, "the tail is visible here: {tail_share}");
}

/// The page's bake (`Baker::advance`, which never waits for the device) makes the tables of a
/// blocking bake, texel for texel, with the same orders: where the orders stop by convergence,
/// each order's sums are read back without a wait, and the bake says it is waiting until the
/// device has mapped them (a native device maps when it is polled).
#[test]
fn a_bake_advanced_without_waiting_gives_the_tables_of_a_blocking_bake() {
    let Some(context) = context() else { return };
    let scene = golden_earth_scene();
    let mut settings = BakeSettings::from_scene(&scene);
    settings.scattering_orders = 12;
    settings.orders_tolerance = Some(0.02);
    let mut blocking = Baker::new(&context).unwrap();
    let report = blocking
        .bake(&context, &scene.atmosphere, &settings)
        .unwrap();
    let measured = report.orders.as_ref().unwrap().measures.len();
    assert!(
        (2..12).contains(&measured),
        "convergence stops the orders before their ceiling: {measured} measured"
    );
    let mut advancing = Baker::new(&context).unwrap();
    advancing
        .prepare(&context, &scene.atmosphere, &settings)
        .unwrap();
    let (mut stepped, mut waits) = (Vec::new(), 0);
    loop {
        match advancing.advance(&context).unwrap() {
            Advance::Stepped(node) => stepped.push(node),
            Advance::Waiting => {
                waits += 1;
                assert!(advancing.is_baking(), "waiting is part of the bake");
                // Nothing maps the sums until the device is polled: still waiting.
                assert_eq!(advancing.advance(&context).unwrap(), Advance::Waiting);
                context.wait_idle().unwrap();
            }
            Advance::Done => break,
        }
    }
    assert!(!advancing.is_baking());
    assert_eq!(waits, measured, "one wait for each order measured");
    let blocking_steps: Vec<String> = report.runs.iter().map(|run| run.node.clone()).collect();
    assert_eq!(stepped, blocking_steps, "the same steps in the same order");
    assert_eq!(
        advancing.convergence().unwrap().measures.len(),
        measured,
        "the same orders"
    );
    let (a, b) = (
        LutData::read_back(&context, &blocking, &scene.atmosphere).unwrap(),
        LutData::read_back(&context, &advancing, &scene.atmosphere).unwrap(),
    );
    assert!(
        a.multiple == b.multiple
            && a.irradiance == b.irradiance
            && a.scattering == b.scattering
            && a.transmittance == b.transmittance,
        "the advanced bake's tables differ from the blocking bake's"
    );
}
