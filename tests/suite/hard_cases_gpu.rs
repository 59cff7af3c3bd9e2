//! Hard cases through the GPU (tests/HARD_CASES.md): every extreme atmosphere baked and every
//! texel scanned; its transmittance table against the reference; frames of every hard camera
//! rendered over it, terrain and shadows on, and every HDR pixel scanned; and the tables at the
//! horizon from both sides against the reference.

use crate::common;

use glam::DVec3;
use skylut::bake::{BakeSettings, Baker};
use skylut::gpu::uniforms::table_scattering;
use skylut::lut::LutData;
use skylut::reference::{radiance, transmittance_along, ReferenceSettings};
use skylut::render::frame::FrameSettings;
use skylut::render::GpuTables;

/// A bake small enough to run thirteen times in a test on a software adapter.
fn tiny_settings() -> BakeSettings {
    BakeSettings {
        scattering_size: [4, 8, 16, 4],
        density_directions: 4,
        scattering_orders: 3,
        ..common::small_bake_settings()
    }
}

fn direction(mu: f64) -> DVec3 {
    DVec3::new((1.0 - mu * mu).max(0.0).sqrt(), 0.0, mu)
}

/// Bakes every extreme atmosphere: every texel of every table finite and non-negative (the
/// transmittance table holds optical depths); the tables' optical depth along rays from the
/// ground, half-way up and the top, up and down, within 2 % (+0.01) of the reference's up to
/// τ = 50, rays toward the ground of a thick atmosphere included (a ratio of two transmittances
/// to the top would underflow there); and the CPU sampler (the shaders' twin) finite, with
/// transmittance in [0, 1], over hard rays.
#[test]
fn every_extreme_atmosphere_bakes_finite_tables_that_follow_the_reference() {
    let Some(context) = common::gpu_context() else {
        return;
    };
    let mut baker = Baker::new(&context).unwrap();
    let settings = tiny_settings();
    for (name, atmosphere) in common::extreme_atmospheres() {
        baker
            .bake(&context, &atmosphere, &settings)
            .unwrap_or_else(|error| panic!("{name}: {error:#}"));
        let data = LutData::read_back(&context, &baker, &atmosphere).unwrap();
        data.all_finite_and_non_negative()
            .unwrap_or_else(|texel| panic!("{name}: {texel}"));

        let bottom = atmosphere.bottom_radius_m;
        let mut worst = (0.0f64, String::new());
        // A shell 1 m thick at 6360 km is below the GPU's resolution of radii (f32 kilometres:
        // 0.49 m there): its tables are checked for finite, bounded values only.
        let resolvable = atmosphere.thickness_m()
            > 4.0 * (atmosphere.top_radius_m / 1000.0) as f32 as f64 * f32::EPSILON as f64 * 1000.0;
        for fraction in if resolvable {
            vec![0.0, 0.5, 1.0]
        } else {
            Vec::new()
        } {
            let camera = DVec3::new(0.0, 0.0, bottom + fraction * atmosphere.thickness_m());
            for mu in [1.0, 0.5, 0.1, 0.0, -0.1] {
                let truth = transmittance_along(&atmosphere, camera, direction(mu));
                let (_, table) = data.sky_radiance(camera, direction(mu), DVec3::Z);
                for channel in 0..3 {
                    let (expected, got) = (
                        -truth[channel].max(1e-30).ln(),
                        -table[channel].max(1e-30).ln(),
                    );
                    // Past τ = 50 both are "black" (the sampler's T is f64 of an f32 depth).
                    if expected > 50.0 {
                        continue;
                    }
                    let error = (got - expected).abs();
                    if error > worst.0 {
                        worst = (error, format!("altitude fraction {fraction}, μ {mu}, channel {channel}: τ {got} against {expected}"));
                    }
                    assert!(error <= 0.02 * expected + 0.01, "{name}: altitude fraction {fraction}, μ {mu}, channel {channel}: optical depth {got} from the table, {expected} from the reference");
                }
            }
        }
        println!(
            "{name}: worst transmittance-table optical depth error {:.2e} ({})",
            worst.0, worst.1
        );
        for altitude in [
            -1000.0,
            0.0,
            1e-3,
            atmosphere.thickness_m(),
            atmosphere.thickness_m() + 1e-3,
            1.0e8,
        ] {
            let camera = DVec3::new(0.0, 0.0, bottom + altitude);
            for mu in [1.0, 0.0, -1e-7, -0.3, -1.0] {
                for sun in [
                    DVec3::Z,
                    DVec3::X,
                    DVec3::new(0.0, 0.6, -0.8),
                    -DVec3::Z,
                    direction(mu),
                ] {
                    let (radiance, transmittance) = data.sky_radiance(camera, direction(mu), sun);
                    assert!(radiance.iter().chain(&transmittance).all(|value| value.is_finite() && *value >= 0.0) && transmittance.iter().all(|&value| value <= 1.0), "{name}: altitude {altitude}, μ {mu}, sun {sun}: {radiance:?} {transmittance:?}");
                }
            }
        }
    }
}

/// Renders every extreme atmosphere from every hard camera (on the ground, 1 mm above, 1 km
/// below, on the top, 1 mm over it, 10⁵ km away) looking up, level and down, with the sun high,
/// in twilight and at the nadir, terrain and shadows on: every HDR pixel finite and
/// non-negative.
#[test]
fn every_hard_camera_over_every_extreme_atmosphere_renders_finite_pixels() {
    let Some(context) = common::gpu_context() else {
        return;
    };
    let (mut baker, mut renderer, surface, base) = common::frame_rig(&context, 256);
    let settings = tiny_settings();
    let mut frames = 0;
    for (name, atmosphere) in common::extreme_atmospheres() {
        baker.bake(&context, &atmosphere, &settings).unwrap();
        let (a, b) = table_scattering(&atmosphere);
        let tables = GpuTables::from_baker(&baker).unwrap();
        let thickness = atmosphere.thickness_m();
        // The sun outermost: the light shafts' shadow map depends on the sun alone (and the
        // terrain), so the renderer makes it once per sun instead of once per frame.
        for sun_zenith_deg in [30.0, 93.0, 180.0] {
            for altitude_m in [0.0, 1e-3, -1000.0, thickness, thickness + 1e-3, 1.0e8] {
                for view_zenith_deg in [0.0, 90.0, 180.0] {
                    let mut scene = base.clone();
                    scene.atmosphere = atmosphere.clone();
                    scene.render.width = 24;
                    scene.render.height = 16;
                    common::aim_hard_camera(
                        &mut scene,
                        altitude_m,
                        view_zenith_deg,
                        sun_zenith_deg,
                    );
                    scene.effects.terrain = true;
                    let frame_settings = FrameSettings::from_scene(&scene, Some(&surface.params));
                    let frame = renderer
                        .render_and_read(&context, &tables, Some(&surface), &frame_settings, a, b)
                        .unwrap();
                    if let Some((index, pixel)) = common::first_bad_pixel(&frame.hdr) {
                        panic!("{name}: altitude {altitude_m} m, view {view_zenith_deg}°, sun {sun_zenith_deg}°: pixel {index} = {pixel:?}");
                    }
                    frames += 1;
                }
            }
        }
    }
    println!("{frames} frames scanned");
}

/// The tables just above and just below the horizon (10⁻⁷ of its cosine either side) against
/// the reference, from 1 km and 10 km with the sun at 30° and 85°: each side within 15 % of the
/// reference in every channel, which the reduced bake (64 μ rows) meets; the ground's jump
/// between the two sides is the reference's.
#[test]
fn the_tables_follow_the_reference_on_both_sides_of_the_horizon() {
    let Some(context) = common::gpu_context() else {
        return;
    };
    let atmosphere = skylut::atmosphere::earth();
    let mut baker = Baker::new(&context).unwrap();
    baker
        .bake(&context, &atmosphere, &common::small_bake_settings())
        .unwrap();
    let data = LutData::read_back(&context, &baker, &atmosphere).unwrap();
    let bottom = atmosphere.bottom_radius_m;
    let mut worst = (0.0f64, String::new());
    for altitude_m in [1000.0, 10_000.0] {
        for sun_zenith_deg in [30.0f64, 85.0] {
            let sun = DVec3::new(
                sun_zenith_deg.to_radians().sin(),
                0.0,
                sun_zenith_deg.to_radians().cos(),
            );
            let camera = DVec3::new(0.0, 0.0, bottom + altitude_m);
            let horizon =
                -(altitude_m * (2.0 * bottom + altitude_m)).sqrt() / (bottom + altitude_m);
            for offset in [1e-7, -1e-7] {
                let view = direction(horizon + offset);
                let truth = radiance(
                    &atmosphere,
                    camera,
                    view,
                    sun,
                    ReferenceSettings::with_accuracy(1, None),
                );
                let (table, _) = data.sky_radiance(camera, view, sun);
                for channel in 0..3 {
                    let error =
                        (table[channel] - truth.radiance[channel]).abs() / truth.radiance[channel];
                    let ray = format!("altitude {altitude_m} m, sun {sun_zenith_deg}°, {} the horizon, channel {channel}: table {} against {} ± {}", if offset > 0.0 { "above" } else { "below" }, table[channel], truth.radiance[channel], truth.radiance_error[channel]);
                    if error > worst.0 {
                        worst = (error, ray.clone());
                    }
                    assert!(error < 0.15, "{ray}");
                }
            }
        }
    }
    println!(
        "worst relative error at the horizon: {:.2} % ({})",
        worst.0 * 100.0,
        worst.1
    );
}
