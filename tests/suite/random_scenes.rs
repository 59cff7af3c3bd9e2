//! Random scenes at scale (tests/HARD_CASES.md, "Random scenes"): random atmospheres within the
//! accepted ranges, their corners weighted (`common::atmosphere_strategy`), each baked once at
//! tiny sizes with every texel scanned; then random cameras and suns over each, every one a valid
//! scene file, through the tables' CPU sampler (the shaders' twin), the reference's cheap parts
//! (transmittance both ways, optical depth, single scattering at a loose tolerance) and a small
//! frame on the GPU, terrain and its shadows on in half of them, light shafts in some: radiance finite and non-negative, transmittance
//! in [0, 1], every HDR pixel finite and non-negative.
//!
//! The default suite runs 12 atmospheres × 24 scenes (288); `tools/test.sh --full` runs
//! 1,000 × 100 (10⁵). `SKYLUT_RANDOM_ATMOSPHERES` and `SKYLUT_RANDOM_SCENES` set the two counts,
//! `SKYLUT_STRESS_SEED` the seed; a failure names the atmosphere's and the scene's index, which
//! with the seed replays it.

use crate::common;
use crate::hard_cases::check_reference_ray;

use glam::DVec3;
use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use rayon::prelude::*;
use skylut::atmosphere::Atmosphere;
use skylut::bake::BakeSettings;
use skylut::gpu::uniforms::table_scattering;
use skylut::lut::LutData;
use skylut::render::frame::FrameSettings;
use skylut::render::GpuTables;
use skylut::scene::Scene;

/// `name` from the environment as a count, else `default`.
fn count_from_env(name: &str, default: usize) -> usize {
    std::env::var(name)
        .ok()
        .and_then(|text| text.parse().ok())
        .unwrap_or(default)
}

/// One random camera and sun over an atmosphere, as scene fields.
#[derive(Clone, Debug)]
struct RandomView {
    altitude_m: f64,
    view_zenith_deg: f64,
    view_azimuth_deg: f64,
    fov_deg: f64,
    sun_zenith_deg: f64,
    sun_azimuth_deg: f64,
    terrain: bool,
    light_shafts: bool,
}

/// Altitudes from 1 km below the ground to three thicknesses up, or one of the hard ones (on the
/// ground, 1 mm above, on the top, 1 mm over it, 10⁵ km away); view zeniths uniform or within
/// 10⁻⁶…1° of the ground's horizon on either side; the sun anywhere, twilight weighted; a field of
/// view from 0.01° to 179°, its ends weighted; terrain and its shadows in half the scenes, light
/// shafts in one in sixteen of those (its shadow map, made anew for every sun, costs ten frames).
fn view_strategy(atmosphere: &Atmosphere) -> impl Strategy<Value = RandomView> {
    let thickness_m = atmosphere.thickness_m();
    let bottom_m = atmosphere.bottom_radius_m;
    (
        prop_oneof![
            3 => (-0.2f64..3.0).prop_map(move |fraction| (fraction * thickness_m).max(-1000.0)),
            1 => prop::sample::select(vec![0.0, 1e-3, -1000.0, thickness_m, thickness_m + 1e-3, 1.0e8]),
        ],
        prop_oneof![1 => common::corner_weighted(0.0, 180.0).prop_map(|zenith| (zenith, false)), 1 => (-6.0f64..0.0, any::<bool>()).prop_map(|(exponent, above)| (if above { -10f64.powf(exponent) } else { 10f64.powf(exponent) }, true))],
        0.0f64..360.0,
        common::corner_weighted(0.01, 179.0),
        prop_oneof![2 => common::corner_weighted(0.0, 180.0), 1 => 85.0f64..110.0],
        -360.0f64..360.0,
        any::<bool>(),
        prop::bool::weighted(1.0 / 16.0),
    )
        .prop_map(
            move |(altitude_m, (zenith, near_horizon), view_azimuth_deg, fov_deg, sun_zenith_deg, sun_azimuth_deg, terrain, light_shafts)| {
                let view_zenith_deg = if near_horizon {
                    // The ground's horizon from this altitude (90° where there is none), then the
                    // drawn offset of `zenith` degrees.
                    let r = (bottom_m + altitude_m).max(bottom_m);
                    let horizon_deg = 180.0 - (bottom_m / r).asin().to_degrees();
                    (horizon_deg + zenith).clamp(0.0, 180.0)
                } else {
                    zenith
                };
                RandomView {
                    altitude_m,
                    view_zenith_deg,
                    view_azimuth_deg,
                    fov_deg,
                    sun_zenith_deg,
                    sun_azimuth_deg,
                    terrain,
                    light_shafts: terrain && light_shafts,
                }
            },
        )
}

/// A direction of zenith angle `zenith_deg` and azimuth `azimuth_deg` (from +x toward +y).
fn direction(zenith_deg: f64, azimuth_deg: f64) -> DVec3 {
    let (zenith, azimuth) = (zenith_deg.to_radians(), azimuth_deg.to_radians());
    DVec3::new(
        zenith.sin() * azimuth.cos(),
        zenith.sin() * azimuth.sin(),
        zenith.cos(),
    )
}

/// The small bake every random atmosphere gets.
fn tiny_settings() -> BakeSettings {
    BakeSettings {
        transmittance_size: [32, 8],
        irradiance_size: [8, 4],
        scattering_size: [4, 8, 16, 4],
        density_directions: 4,
        scattering_orders: 3,
        ..common::small_bake_settings()
    }
}

/// The CPU checks of one scene over one atmosphere's tables: the sampler over the view, its
/// reverse, straight up and down; the reference's cheap parts over the view.
fn check_on_the_cpu(atmosphere: &Atmosphere, data: &LutData, view: &RandomView, what: &str) {
    let camera = DVec3::new(0.0, 0.0, atmosphere.bottom_radius_m + view.altitude_m);
    let sun = direction(view.sun_zenith_deg, view.sun_azimuth_deg);
    let look = direction(view.view_zenith_deg, view.view_azimuth_deg);
    for ray in [look, -look, DVec3::Z, -DVec3::Z] {
        let (radiance, transmittance) = data.sky_radiance(camera, ray, sun);
        assert!(
            radiance
                .iter()
                .chain(&transmittance)
                .all(|value| value.is_finite() && *value >= 0.0)
                && transmittance.iter().all(|&value| value <= 1.0),
            "{what}: tables along {ray}: radiance {radiance:?}, transmittance {transmittance:?}"
        );
    }
    check_reference_ray(atmosphere, camera, look, sun, what);
}

/// Random atmospheres × random cameras and suns through the tables, the reference and the frame.
#[test]
fn random_scenes_give_finite_non_negative_radiance_everywhere() {
    let Some(context) = common::gpu_context() else {
        return;
    };
    let (atmospheres, scenes) = if common::full_tests() {
        (1000, 100)
    } else {
        (12, 24)
    };
    let atmospheres = count_from_env("SKYLUT_RANDOM_ATMOSPHERES", atmospheres);
    let scenes = count_from_env("SKYLUT_RANDOM_SCENES", scenes);
    let seed = count_from_env("SKYLUT_STRESS_SEED", 0x5CE7E) as u64;
    let (mut baker, mut renderer, surface, base) = common::frame_rig(&context, 64);
    let settings = tiny_settings();
    let (mut frames, mut pixels) = (0usize, 0usize);
    for atmosphere_index in 0..atmospheres {
        // One generator per atmosphere, so that any one replays alone.
        let mut seed_bytes = [0u8; 16];
        seed_bytes[..8].copy_from_slice(&seed.to_le_bytes());
        seed_bytes[8..].copy_from_slice(&(atmosphere_index as u64).to_le_bytes());
        let mut runner = TestRunner::new_with_rng(
            Config::default(),
            TestRng::from_seed(RngAlgorithm::XorShift, &seed_bytes),
        );
        let atmosphere = common::atmosphere_strategy()
            .new_tree(&mut runner)
            .unwrap()
            .current();
        let views: Vec<RandomView> = (0..scenes)
            .map(|_| {
                view_strategy(&atmosphere)
                    .new_tree(&mut runner)
                    .unwrap()
                    .current()
            })
            .collect();
        let name = format!("seed {seed:#x}, atmosphere {atmosphere_index}");
        baker
            .bake(&context, &atmosphere, &settings)
            .unwrap_or_else(|error| panic!("{name}: {error:#}\n{atmosphere:?}"));
        let data = LutData::read_back(&context, &baker, &atmosphere).unwrap();
        data.all_finite_and_non_negative()
            .unwrap_or_else(|texel| panic!("{name}: {texel}\n{atmosphere:?}"));
        views
            .par_iter()
            .enumerate()
            .for_each(|(scene_index, view)| {
                check_on_the_cpu(
                    &atmosphere,
                    &data,
                    view,
                    &format!("{name}, scene {scene_index} {view:?}\n{atmosphere:?}"),
                )
            });

        let (a, b) = table_scattering(&atmosphere);
        let tables = GpuTables::from_baker(&baker).unwrap();
        for (scene_index, view) in views.iter().enumerate() {
            let mut scene = base.clone();
            scene.atmosphere = atmosphere.clone();
            scene.render.width = 8;
            scene.render.height = 6;
            scene.camera.altitude_m = view.altitude_m;
            scene.camera.view_zenith_deg = view.view_zenith_deg;
            scene.camera.view_azimuth_deg = view.view_azimuth_deg;
            scene.camera.fov_deg = view.fov_deg;
            scene.sun.zenith_deg = view.sun_zenith_deg;
            scene.sun.azimuth_deg = view.sun_azimuth_deg;
            scene.effects.terrain = view.terrain;
            scene.effects.shadows = view.terrain;
            scene.effects.light_shafts = view.light_shafts;
            let what = format!("{name}, scene {scene_index} {view:?}");
            // Within the accepted ranges: the scene as a file parses.
            if let Err(error) = Scene::parse(&scene.to_toml(), "random.toml") {
                panic!("{what}: not a valid scene: {error}");
            }
            let frame_settings = FrameSettings::from_scene(&scene, Some(&surface.params));
            let frame = renderer
                .render_and_read(&context, &tables, Some(&surface), &frame_settings, a, b)
                .unwrap_or_else(|error| panic!("{what}: {error}"));
            if let Some((index, pixel)) = common::first_bad_pixel(&frame.hdr) {
                panic!("{what}: pixel {index} = {pixel:?}\n{atmosphere:?}");
            }
            frames += 1;
            pixels += frame.hdr.len();
        }
        if (atmosphere_index + 1) % 50 == 0 {
            eprintln!(
                "random scenes: {} of {atmospheres} atmospheres",
                atmosphere_index + 1
            );
        }
    }
    assert_eq!(frames, atmospheres * scenes);
    println!(
        "{atmospheres} random atmospheres × {scenes} scenes: {frames} frames ({pixels} pixels), \
         tables and reference checked, no NaN, Inf or negative value"
    );
}
