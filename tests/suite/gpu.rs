//! The GPU path end to end: a compute pass against closed forms. Without an adapter these tests
//! skip with a message, except under CI=true, where a missing driver fails them.

use crate::common;
use skylut::atmosphere::{exponential_column_optical_depth, Atmosphere, Preset};

use skylut::gpu::GpuContext;

fn context() -> Option<GpuContext> {
    common::gpu_context()
}

#[test]
fn column_optical_depths_on_the_gpu_match_closed_forms() {
    let Some(context) = context() else { return };
    for preset in Preset::ALL {
        let atmosphere = preset.atmosphere(2.0);
        let thickness = atmosphere.thickness_m();
        let tops: Vec<f64> = [0.05, 0.2, 0.5, 1.0]
            .iter()
            .map(|fraction| fraction * thickness)
            .collect();
        let result =
            skylut::gpu::selftest::column_optical_depths(&context, &atmosphere, &tops, 512)
                .unwrap();
        assert_eq!(result.optical_depth.len(), tops.len());
        for (column, &top) in result.optical_depth.iter().zip(&tops) {
            for (index, constituent) in atmosphere.constituents.iter().enumerate() {
                for channel in 0..3 {
                    let extinction = constituent.scattering_per_m[channel]
                        + constituent.absorption_per_m[channel];
                    let closed_form = match constituent.name.as_str() {
                        "rayleigh" | "mie" if preset != Preset::Slab => {
                            let scale_height = -1.0 / constituent.profile.layers[0].exp_scale_per_m;
                            exponential_column_optical_depth(extinction, scale_height, top)
                        }
                        // The 10–40 km tent of ozone, peak 25 km: area under it up to `top`.
                        "ozone" => {
                            let rising = |h: f64| (h.min(25_000.0) - 10_000.0).max(0.0) / 15_000.0;
                            let falling = |h: f64| (h.min(40_000.0) - 25_000.0).max(0.0) / 15_000.0;
                            let area = 0.5 * rising(top) * rising(top) * 15_000.0
                                + if top > 25_000.0 {
                                    15_000.0 * (falling(top) - 0.5 * falling(top) * falling(top))
                                } else {
                                    0.0
                                };
                            extinction * area
                        }
                        _ => extinction * top,
                    };
                    let got = column[index][channel] as f64;
                    if closed_form == 0.0 {
                        assert_eq!(got, 0.0);
                        continue;
                    }
                    let relative = (got - closed_form).abs() / closed_form;
                    assert!(relative < 1e-4, "{} {} channel {channel} to {top} m: GPU {got}, closed form {closed_form} ({relative:e})", preset.name(), constituent.name);
                }
            }
        }
        assert!(result
            .timings
            .iter()
            .all(|timing| timing.milliseconds >= 0.0 && timing.milliseconds.is_finite()));
    }
}

#[test]
fn an_atmosphere_without_constituents_is_a_vacuum_on_the_gpu() {
    let Some(context) = context() else { return };
    let vacuum = Atmosphere {
        constituents: Vec::new(),
        ..skylut::atmosphere::earth()
    };
    let result =
        skylut::gpu::selftest::column_optical_depths(&context, &vacuum, &[10_000.0, 60_000.0], 8)
            .unwrap();
    assert_eq!(result.optical_depth, vec![Vec::<[f32; 4]>::new(); 2]);
}

#[test]
fn a_callers_own_device_is_accepted() {
    let Some(owned) = context() else { return };
    let adapter = owned.adapter.clone();
    let borrowed = GpuContext::from_device(owned.device.clone(), owned.queue.clone(), adapter);
    assert_eq!(
        borrowed.capabilities.timestamp_queries,
        owned.capabilities.timestamp_queries
    );
    let atmosphere = skylut::atmosphere::earth();
    let result =
        skylut::gpu::selftest::column_optical_depths(&borrowed, &atmosphere, &[60_000.0], 256)
            .unwrap();
    let expected = exponential_column_optical_depth(
        atmosphere.constituents[0].scattering_per_m[2],
        8_000.0,
        60_000.0,
    );
    assert!(((result.optical_depth[0][0][2] as f64) - expected).abs() / expected < 1e-4);
}

#[test]
fn a_destroyed_device_is_an_error_and_a_new_context_recovers() {
    use skylut::bake::Baker;
    use skylut::gpu::{GpuContext, GpuError};
    let Some(context) = crate::common::gpu_context() else {
        return;
    };
    let atmosphere = skylut::atmosphere::earth();
    let settings = crate::common::small_bake_settings();
    let mut baker = Baker::new(&context).unwrap();
    baker.prepare(&context, &atmosphere, &settings).unwrap();
    // Mid-bake: one step run, then the device goes.
    baker.step(&context).unwrap();
    context.device.destroy();
    let lost = |error: &GpuError| matches!(error, GpuError::DeviceLost(_) | GpuError::Device(_));
    let mut failed = None;
    for _ in 0..200 {
        match baker.step(&context) {
            Ok(Some(_)) => continue,
            Ok(None) => break,
            Err(error) => {
                failed = Some(error);
                break;
            }
        }
    }
    let error = failed.expect("the bake on a destroyed device reports an error");
    assert!(lost(&error), "{error}");
    assert!(error.to_string().contains("GPU device"), "{error}");
    // A renderer, a new bake or a wait on the destroyed device is an error too, not a panic.
    assert!(matches!(
        skylut::render::Renderer::new(&context),
        Err(GpuError::DeviceLost(_))
    ));
    assert!(matches!(context.wait_idle(), Err(GpuError::DeviceLost(_))));
    let refused = baker.prepare(&context, &atmosphere, &settings).unwrap_err();
    assert!(refused.to_string().contains("GPU device"), "{refused}");
    // A new context bakes and reads back as if nothing happened.
    let fresh = GpuContext::new().unwrap();
    let mut baker = Baker::new(&fresh).unwrap();
    baker.bake(&fresh, &atmosphere, &settings).unwrap();
    let tables = skylut::lut::LutData::read_back(&fresh, &baker, &atmosphere).unwrap();
    assert!(tables.all_finite_and_non_negative().is_ok());
    assert!(fresh.check().is_ok());
}

#[test]
fn tables_of_another_device_are_an_error_not_a_panic() {
    use skylut::bake::Baker;
    use skylut::gpu::{GpuContext, GpuError};
    use skylut::render::frame::FrameSettings;
    use skylut::render::{GpuTables, Renderer};
    let Some(first) = crate::common::gpu_context() else {
        return;
    };
    let second = GpuContext::new().unwrap();
    let atmosphere = skylut::atmosphere::earth();
    let mut baker = Baker::new(&first).unwrap();
    baker
        .bake(&first, &atmosphere, &crate::common::small_bake_settings())
        .unwrap();
    let tables = GpuTables::from_baker(&baker).unwrap();
    let mut scene = skylut::scene::Scene::default_scene();
    scene.render.width = 16;
    scene.render.height = 16;
    let settings = FrameSettings::from_scene(&scene, None);
    let (a, b) = skylut::gpu::uniforms::table_scattering(&atmosphere);
    // The first device's tables drawn by a renderer of the second: wgpu refuses the bind
    // groups, and the frame's wait says so.
    let mut renderer = Renderer::new(&second).unwrap();
    let drawn = renderer
        .render(&second, &tables, None, &settings, a, b)
        .and_then(|_| second.wait_idle());
    match drawn {
        Err(GpuError::Device(message)) => assert!(!message.is_empty()),
        other => panic!("expected a device error, got {other:?}"),
    }
    // The error is taken: the second device is still good for its own tables.
    assert!(second.check().is_ok());
    let mut own = Baker::new(&second).unwrap();
    own.bake(&second, &atmosphere, &crate::common::small_bake_settings())
        .unwrap();
    let frame = renderer
        .render_and_read(
            &second,
            &GpuTables::from_baker(&own).unwrap(),
            None,
            &settings,
            a,
            b,
        )
        .unwrap();
    assert!(frame
        .hdr
        .iter()
        .all(|pixel| pixel.iter().all(|v| v.is_finite())));
}

/// A table the device refuses to make (an irradiance table of 16384² texels, 4 GiB, over the
/// largest allocation lavapipe makes) is an error from `prepare` naming the setting that sizes
/// it, the table and its size, not a fault the device hears of: the same context stays usable,
/// the baker bakes smaller tables at once, and a frame over them is finite.
#[test]
fn a_refused_table_is_an_error_naming_it_and_the_same_device_bakes_on() {
    use skylut::bake::{BakeSettings, Baker};
    let Some(context) = crate::common::gpu_context() else {
        return;
    };
    let atmosphere = skylut::atmosphere::earth();
    let settings = crate::common::small_bake_settings();
    let huge = BakeSettings {
        irradiance_size: [16384, 16384],
        ..settings.clone()
    };
    let mut baker = Baker::new(&context).unwrap();
    // A bake first, so that the refusal also has tables of its own to give up.
    baker.bake(&context, &atmosphere, &settings).unwrap();
    match baker.prepare(&context, &atmosphere, &huge) {
        Err(error) => {
            let message = error.to_string();
            println!("{message}");
            assert_eq!(error.field, "bake.irradiance_size", "{message}");
            for needle in ["irradiance", "4096.0 MiB", "refused"] {
                assert!(message.contains(needle), "{needle} missing: {message}");
            }
        }
        Ok(_) => assert!(
            !context.adapter.is_software(),
            "lavapipe makes no allocation of 4 GiB: the refusal was expected"
        ),
    }
    context
        .check()
        .expect("a refusal in skylut's scope is not a device fault");
    baker.bake(&context, &atmosphere, &settings).unwrap();
    let tables = skylut::lut::LutData::read_back(&context, &baker, &atmosphere).unwrap();
    assert!(tables.all_finite_and_non_negative().is_ok());
}

/// The device destroyed between two frames: the next frame is an error, not a panic; a new
/// context's renderer draws the same frame as one that never saw a fault.
#[test]
fn a_device_destroyed_mid_frame_is_an_error_and_a_new_context_renders() {
    use skylut::bake::Baker;
    use skylut::gpu::uniforms::table_scattering;
    use skylut::gpu::{GpuContext, GpuError};
    use skylut::render::frame::FrameSettings;
    use skylut::render::{GpuTables, Renderer};
    let Some(context) = crate::common::gpu_context() else {
        return;
    };
    let atmosphere = skylut::atmosphere::earth();
    let settings = crate::common::small_bake_settings();
    let mut scene = skylut::scene::Scene::default_scene();
    scene.render.width = 32;
    scene.render.height = 18;
    let frame_settings = FrameSettings::from_scene(&scene, None);
    let (a, b) = table_scattering(&atmosphere);
    let draw = |context: &GpuContext| {
        let mut baker = Baker::new(context)?;
        baker
            .bake(context, &atmosphere, &settings)
            .map_err(|error| GpuError::Device(error.to_string()))?;
        let mut renderer = Renderer::new(context)?;
        let tables = GpuTables::from_baker(&baker)?;
        let first = renderer.render_and_read(context, &tables, None, &frame_settings, a, b)?;
        Ok::<_, GpuError>((baker, renderer, first))
    };
    let (baker, mut renderer, before) = draw(&context).unwrap();
    let tables = GpuTables::from_baker(&baker).unwrap();
    // Submitted, then the device goes before it is read.
    renderer
        .render(&context, &tables, None, &frame_settings, a, b)
        .unwrap();
    context.device.destroy();
    let error = renderer
        .render_and_read(&context, &tables, None, &frame_settings, a, b)
        .unwrap_err();
    assert!(
        matches!(error, GpuError::DeviceLost(_) | GpuError::Device(_)),
        "{error}"
    );
    let fresh = GpuContext::new().unwrap();
    let (_, _, after) = draw(&fresh).unwrap();
    assert_eq!(after.hdr, before.hdr, "the recovered frame differs");
}
