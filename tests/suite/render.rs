//! The render pass: sky pixels are the CPU sampler's answer, the physics shows (blue zenith at
//! noon, red horizon at sunset, a sun that dims as transmittance says, far mountains fading into
//! the sky), hard cameras stay finite, tone mapping is its CPU twin, and a golden frame holds.

use crate::common;

use skylut::bake::{BakeSettings, Baker};
use skylut::gpu::uniforms::table_scattering;
use skylut::gpu::GpuContext;
use skylut::lut::LutData;
use skylut::render::frame::{FrameSettings, FLAG_DITHER, FLAG_SUN_DISC};
use skylut::render::{tonemap, GpuTables, RenderedFrame, Renderer};
use skylut::scene::{Scene, Tonemap};
use skylut::terrain::{TerrainGenerator, TerrainParamsGpu, TerrainSurface};
use std::path::Path;

/// The golden scene's small tables, baked once per test, with a renderer and the terrain.
struct Bench {
    context: GpuContext,
    scene: Scene,
    baker: Baker,
    data: LutData,
    renderer: Renderer,
    terrain: TerrainSurface,
}

impl Bench {
    fn new() -> Option<Bench> {
        let context = common::gpu_context()?;
        let scene = Scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("luts/earth.toml"))
            .expect("scene");
        let mut baker = Baker::new(&context).expect("baker");
        baker
            .bake(
                &context,
                &scene.atmosphere,
                &BakeSettings::from_scene(&scene),
            )
            .expect("bake");
        let data = LutData::read_back(&context, &baker, &scene.atmosphere).expect("read back");
        let renderer = Renderer::new(&context).expect("renderer");
        let generator = TerrainGenerator::new(&context).expect("terrain");
        let (terrain, _) = generator
            .generate(
                &context,
                TerrainParamsGpu::new(&scene.terrain, 0.0, 512),
                None,
            )
            .expect("terrain");
        Some(Bench {
            context,
            scene,
            baker,
            data,
            renderer,
            terrain,
        })
    }

    /// A frame of the scene after `adjust`; `terrain` says whether the terrain is drawn.
    fn frame(&mut self, terrain: bool, adjust: impl FnOnce(&mut Scene)) -> RenderedFrame {
        let mut scene = self.scene.clone();
        scene.render.width = 64;
        scene.render.height = 36;
        scene.render.dither = false;
        scene.effects.terrain = terrain;
        adjust(&mut scene);
        let surface = if terrain { Some(&self.terrain) } else { None };
        let settings = FrameSettings::from_scene(&scene, surface.map(|surface| &surface.params));
        let (a, b) = table_scattering(&scene.atmosphere);
        let tables = GpuTables::from_baker(&self.baker).expect("tables");
        self.renderer
            .render_and_read(&self.context, &tables, surface, &settings, a, b)
            .expect("render")
    }
}

fn centre(frame: &RenderedFrame) -> [f32; 4] {
    frame.hdr_at(frame.width / 2, frame.height / 2)
}

#[test]
fn sky_pixels_are_the_cpu_samplers_answer() {
    let Some(mut bench) = Bench::new() else {
        return;
    };
    let mut worst = (0.0f64, String::new());
    let mut compared = 0;
    for (altitude_m, view_zenith_deg, sun_zenith_deg) in [
        (1000.0, 70.0, 60.0),
        (10.0, 85.0, 89.0),
        (30000.0, 100.0, 20.0),
        (2.0e7, 180.0, 45.0),
    ] {
        let frame = bench.frame(false, |scene| {
            scene.camera.altitude_m = altitude_m;
            scene.camera.view_zenith_deg = view_zenith_deg;
            scene.camera.fov_deg = 90.0;
            scene.sun.zenith_deg = sun_zenith_deg;
            scene.effects.sun_disc = false;
        });
        let settings = &frame.settings;
        for y in 0..frame.height {
            for x in 0..frame.width {
                let pixel = frame.hdr_at(x, y);
                if pixel[3] != 0.0 {
                    continue; // a surface, not the sky
                }
                let (radiance, _) = bench.data.sky_radiance(
                    settings.camera_km * 1000.0,
                    settings.pixel_direction(x, y),
                    settings.sun,
                );
                for channel in 0..3 {
                    let expected = radiance[channel];
                    let got = pixel[channel] as f64;
                    if expected < 1e-6 {
                        assert!(got < 1e-5, "pixel ({x}, {y}) channel {channel}: {got} where the CPU says {expected}");
                        continue;
                    }
                    compared += 1;
                    let error = (got - expected).abs() / expected;
                    if error > worst.0 {
                        worst = (error, format!("altitude {altitude_m} m, view zenith {view_zenith_deg}°, sun {sun_zenith_deg}°, pixel ({x}, {y}) channel {channel}: GPU {got}, CPU {expected}"));
                    }
                }
            }
        }
    }
    assert!(compared > 5000, "only {compared} sky values compared");
    eprintln!(
        "{compared} sky values compared; worst relative difference {:.4} %: {}",
        worst.0 * 100.0,
        worst.1
    );
    assert!(
        worst.0 < 0.005,
        "worst relative difference {:.4} %: {}",
        worst.0 * 100.0,
        worst.1
    );
}

/// Blue over red of a pixel.
fn blueness(pixel: [f32; 4]) -> f32 {
    pixel[2] / pixel[0].max(1e-12)
}

#[test]
fn the_physics_shows_in_the_frame() {
    let Some(mut bench) = Bench::new() else {
        return;
    };
    let look = |zenith: f64, azimuth: f64, sun_zenith: f64| {
        move |scene: &mut Scene| {
            scene.camera.altitude_m = 2.0;
            scene.camera.view_zenith_deg = zenith;
            scene.camera.view_azimuth_deg = azimuth;
            scene.camera.fov_deg = 5.0;
            scene.sun.zenith_deg = sun_zenith;
            scene.sun.azimuth_deg = 0.0;
            scene.effects.sun_disc = false;
        }
    };
    // Noon-ish: the zenith is bluer than the horizon.
    let zenith = centre(&bench.frame(false, look(0.0, 0.0, 30.0)));
    let horizon = centre(&bench.frame(false, look(88.0, 90.0, 30.0)));
    assert!(
        blueness(zenith) > 1.2 * blueness(horizon),
        "sun at 30°: zenith {zenith:?}, horizon {horizon:?}"
    );
    // Sunset: the sky near the sun's horizon is redder than the zenith.
    let zenith = centre(&bench.frame(false, look(0.0, 0.0, 88.0)));
    let toward_sun = centre(&bench.frame(false, look(88.0, 0.0, 88.0)));
    assert!(
        1.0 / blueness(toward_sun) > 2.0 / blueness(zenith),
        "sun at 88°: toward the sun {toward_sun:?}, zenith {zenith:?}"
    );

    // The sun's disc: radiance above the sky's drops as the transmittance toward it.
    let mut disc = |sun_zenith: f64| {
        let adjust = |with_disc: bool| {
            move |scene: &mut Scene| {
                look(sun_zenith, 0.0, sun_zenith)(scene);
                scene.camera.fov_deg = 0.2;
                scene.effects.sun_disc = with_disc;
            }
        };
        let with = centre(&bench.frame(false, adjust(true)));
        let without = centre(&bench.frame(false, adjust(false)));
        [0, 1, 2].map(|channel| (with[channel] - without[channel]) as f64)
    };
    let (high, low) = (disc(30.0), disc(80.0));
    let r = bench.data.mapping.bottom_radius_km + 0.002;
    let (t_high, t_low) = (
        bench.data.transmittance_to_top(r, 30f64.to_radians().cos()),
        bench.data.transmittance_to_top(r, 80f64.to_radians().cos()),
    );
    for channel in 0..3 {
        let measured = low[channel] / high[channel];
        let expected = t_low[channel] / t_high[channel];
        assert!(
            high[channel] > 0.0 && (measured / expected - 1.0).abs() < 0.01,
            "channel {channel}: disc ratio {measured}, transmittance ratio {expected}"
        );
    }
    // The disc itself is E / Ω · T: at 30° within 1 % (the pixel sees the disc's centre).
    let solid_angle =
        2.0 * std::f64::consts::PI * (1.0 - bench.scene.atmosphere.sun_angular_radius_rad.cos());
    let expected = bench.scene.atmosphere.solar_irradiance[1] / solid_angle * t_high[1];
    assert!(
        (high[1] / expected - 1.0).abs() < 0.01,
        "disc radiance {} against E/Ω·T = {expected}",
        high[1]
    );

    // Aerial perspective: far terrain is closer to the sky's colour than near terrain.
    let frame = bench.frame(true, |scene| {
        scene.camera.altitude_m = 300.0;
        scene.camera.view_zenith_deg = 91.0;
        scene.camera.view_azimuth_deg = 60.0;
        scene.camera.fov_deg = 60.0;
        scene.sun.zenith_deg = 50.0;
    });
    let chromaticity = |pixel: [f32; 4]| {
        let sum = (pixel[0] + pixel[1] + pixel[2]).max(1e-12);
        [pixel[0] / sum, pixel[2] / sum]
    };
    let mean = |filter: &dyn Fn([f32; 4]) -> bool| {
        let selected: Vec<[f32; 2]> = frame
            .hdr
            .iter()
            .copied()
            .filter(|pixel| filter(*pixel))
            .map(chromaticity)
            .collect();
        assert!(
            selected.len() > 20,
            "too few pixels selected ({})",
            selected.len()
        );
        let n = selected.len() as f32;
        [
            selected.iter().map(|c| c[0]).sum::<f32>() / n,
            selected.iter().map(|c| c[1]).sum::<f32>() / n,
        ]
    };
    let sky = mean(&|pixel| pixel[3] == 0.0);
    let near = mean(&|pixel| pixel[3] > 0.0 && pixel[3] < 3.0);
    let far = mean(&|pixel| pixel[3] > 15.0);
    let distance =
        |a: [f32; 2], b: [f32; 2]| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
    assert!(
        distance(far, sky) < 0.75 * distance(near, sky),
        "chromaticity: sky {sky:?}, near {near:?}, far {far:?}"
    );
}

#[test]
fn hard_cameras_give_finite_non_negative_frames() {
    let Some(mut bench) = Bench::new() else {
        return;
    };
    for altitude_m in [0.0, -100.0, 60000.0, 1.0e8] {
        for sun_zenith_deg in [30.0, 92.0, 180.0] {
            for view_zenith_deg in [0.0, 90.0, 180.0] {
                let frame = bench.frame(true, |scene| {
                    common::aim_hard_camera(scene, altitude_m, view_zenith_deg, sun_zenith_deg)
                });
                let bad = frame
                    .hdr
                    .iter()
                    .position(|pixel| pixel.iter().any(|value| !value.is_finite() || *value < 0.0));
                assert!(bad.is_none(), "altitude {altitude_m} m, sun {sun_zenith_deg}°, view {view_zenith_deg}°: pixel {:?} = {:?}", bad, bad.map(|index| frame.hdr[index]));
                let above_ground_m = (frame.settings.camera_km.length()
                    - bench.data.mapping.bottom_radius_km)
                    * 1000.0;
                assert!(
                    above_ground_m >= 1.0 - 1e-6,
                    "the camera is lifted onto the surface: {above_ground_m} m"
                );
            }
        }
    }
    // From 10⁵ km the planet is a small lit disc on black: the corner is black, the centre lit.
    let frame = bench.frame(false, |scene| {
        scene.camera.altitude_m = 1.0e8;
        scene.camera.view_zenith_deg = 180.0;
        scene.camera.fov_deg = 10.0;
        scene.sun.zenith_deg = 150.0;
    });
    assert_eq!(frame.hdr_at(0, 0), [0.0; 4]);
    assert!(
        centre(&frame)[1] > 0.0 && centre(&frame)[3] > 0.0,
        "the planet's lit side: {:?}",
        centre(&frame)
    );
}

#[test]
fn tone_mapping_is_its_cpu_twin() {
    let Some(mut bench) = Bench::new() else {
        return;
    };
    for curve in [Tonemap::Hable, Tonemap::Aces, Tonemap::Linear] {
        let frame = bench.frame(true, |scene| scene.render.tonemap = curve);
        assert_eq!(frame.settings.flags & FLAG_DITHER, 0);
        assert_ne!(frame.settings.flags & FLAG_SUN_DISC, 0);
        let exposure = frame.settings.exposure as f32;
        for (index, pixel) in frame.hdr.iter().enumerate() {
            for channel in 0..3 {
                let expected = tonemap::tone_map(pixel[channel], exposure, curve).round();
                let got = frame.ldr[4 * index + channel] as f32;
                assert!(
                    (got - expected).abs() <= 1.0,
                    "{curve:?} pixel {index} channel {channel}: GPU {got}, CPU {expected} from {}",
                    pixel[channel]
                );
            }
            assert_eq!(frame.ldr[4 * index + 3], 255);
        }
    }
    assert!(
        tonemap::hable(11.2 / 2.0) > 0.999 && tonemap::hable(0.0).abs() < 1e-6,
        "Hable maps 0 to 0 and the white point to 1"
    );
    assert!((tonemap::srgb_encode(0.5) - 0.735357).abs() < 1e-5);
    // With dither on, code values move by at most one and not all the same way.
    let plain = bench.frame(true, |_| {});
    let dithered = bench.frame(true, |scene| scene.render.dither = true);
    let differences: Vec<i32> = plain
        .ldr
        .iter()
        .zip(&dithered.ldr)
        .map(|(a, b)| *b as i32 - *a as i32)
        .collect();
    assert!(
        differences.iter().all(|d| d.abs() <= 1),
        "dither moves by at most one code value"
    );
    assert!(
        differences.contains(&1) && differences.contains(&-1),
        "dither goes both ways"
    );
}

/// Golden frames: small tone-mapped frames in tests/golden/, compared per pixel; regenerate with
/// `tools/bless-frames.sh` (SKYLUT_BLESS_FRAMES=1), never as a side effect.
#[test]
fn frames_match_their_goldens() {
    let Some(mut bench) = Bench::new() else {
        return;
    };
    let folder = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden");
    let bless = std::env::var("SKYLUT_BLESS_FRAMES").as_deref() == Ok("1");
    let cases: [(&str, fn(&mut Scene)); 3] = [
        ("noon-mountains", |scene| {
            scene.sun.zenith_deg = 30.0;
            scene.camera.altitude_m = 300.0;
            scene.camera.view_azimuth_deg = 60.0;
        }),
        ("sunrise-mountains", |scene| {
            scene.sun.zenith_deg = 88.0;
            scene.camera.altitude_m = 300.0;
            scene.camera.view_azimuth_deg = 20.0;
            scene.sun.marker = true;
        }),
        ("space", |scene| {
            scene.camera.altitude_m = 4.0e6;
            scene.camera.view_zenith_deg = 160.0;
            scene.camera.fov_deg = 90.0;
            scene.sun.zenith_deg = 60.0;
        }),
    ];
    let mut failures = Vec::new();
    for (name, adjust) in cases {
        let frame = bench.frame(true, adjust);
        let path = folder.join(format!("{name}.png"));
        let png = skylut::render::headless::png_bytes(&frame).unwrap();
        if bless {
            std::fs::create_dir_all(&folder).unwrap();
            std::fs::write(&path, &png).unwrap();
            continue;
        }
        let golden = common::Picture::open(&path).unwrap_or_else(|error| {
            panic!("{}: {error} (run tools/bless-frames.sh)", path.display())
        });
        assert_eq!(
            (golden.width(), golden.height()),
            (frame.width, frame.height)
        );
        let differences: Vec<u8> = golden
            .as_raw()
            .iter()
            .zip(&frame.ldr)
            .map(|(a, b)| a.abs_diff(*b))
            .collect();
        let worst = differences.iter().copied().max().unwrap_or(0);
        let over = differences
            .chunks(4)
            .filter(|pixel| pixel.iter().any(|&d| d > 3))
            .count();
        // Another adapter's f32 functions may move a few pixels by a few code values.
        if over > (frame.width * frame.height / 100) as usize || worst > 40 {
            let actual = std::env::temp_dir().join(format!("skylut-{name}-actual.png"));
            std::fs::write(&actual, &png).unwrap();
            failures.push(format!(
                "{name}: {over} pixels differ by more than 3, worst {worst} (actual frame: {})",
                actual.display()
            ));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn untimed_frames_are_the_same_frames() {
    let Some(mut bench) = Bench::new() else {
        return;
    };
    let first = bench.frame(true, |_| {});
    assert_eq!(
        first.timings.len(),
        4,
        "march, the aerial-perspective volume, shade and tone mapping: {:?}",
        first.timings
    );
    // The same camera and sun again: the volume is the last frame's.
    let timed = bench.frame(true, |_| {});
    assert_eq!(
        timed.timings.len(),
        3,
        "march, shade and tone mapping: {:?}",
        timed.timings
    );
    bench.renderer.set_timed(false);
    let untimed = bench.frame(true, |_| {});
    assert!(untimed.timings.is_empty());
    assert_eq!(untimed.hdr, timed.hdr);
    assert_eq!(untimed.ldr, timed.ldr);
}

/// The shading pass compiled with effects out (one variant per effect set, WGSL overrides) draws
/// the frame the all-effects variant draws with the same flags at run time: the variant is an
/// optimisation, not a different picture. Each variant is built once and then reused.
#[test]
fn shading_variants_draw_the_frames_of_runtime_flags() {
    let Some(mut bench) = Bench::new() else {
        return;
    };
    let cases: [(&str, fn(&mut Scene)); 9] = [
        ("everything", |_| {}),
        ("no terrain", |scene| scene.effects.terrain = false),
        ("no sky", |scene| scene.effects.sky = false),
        ("no sun disc", |scene| scene.effects.sun_disc = false),
        ("no aerial perspective", |scene| {
            scene.effects.aerial_perspective = false
        }),
        ("limb darkening and grid", |scene| {
            scene.effects.limb_darkening = true;
            scene.terrain.grid = true;
        }),
        ("sky only", |scene| {
            scene.effects.sun_disc = false;
            scene.effects.aerial_perspective = false;
        }),
        ("light shafts", |scene| {
            scene.effects.light_shafts = true;
            scene.sun.zenith_deg = 85.0;
        }),
        ("clouds", |scene| scene.clouds.coverage = 0.6),
    ];
    let mut generic = Renderer::new(&bench.context).unwrap();
    generic.set_specialised(false);
    for (name, adjust) in cases {
        let specialised = bench.frame(true, |scene| {
            scene.sun.zenith_deg = 60.0;
            scene.camera.view_zenith_deg = 80.0;
            scene.camera.fov_deg = 90.0;
            adjust(scene);
        });
        if name == "light shafts" {
            // The shadow map the generic renderer reads is its own: it makes it in its frame.
            assert!(bench
                .renderer
                .pipelines_created()
                .contains(&"render_shaft_map"));
        }
        let settings = specialised.settings.clone();
        let (a, b) = table_scattering(&bench.scene.atmosphere);
        let tables = GpuTables::from_baker(&bench.baker).unwrap();
        let reference = generic
            .render_and_read(
                &bench.context,
                &tables,
                Some(&bench.terrain),
                &settings,
                a,
                b,
            )
            .unwrap();
        let worst = specialised
            .hdr
            .iter()
            .zip(&reference.hdr)
            .flat_map(|(x, y)| {
                x.iter()
                    .zip(y.iter())
                    .map(|(p, q)| (p - q).abs() / q.abs().max(1e-6))
            })
            .fold(0.0f32, f32::max);
        assert!(
            worst < 1e-5,
            "{name}: the specialised variant differs from runtime flags by {worst:e} relative"
        );
    }
    assert_eq!(
        generic.shade_variants(),
        vec![skylut::render::SHADE_VARIANT_FLAGS],
        "the generic renderer builds one variant"
    );
    let variants = bench.renderer.shade_variants();
    assert!(
        variants.len() >= 5,
        "one variant per effect set: {variants:?}"
    );
    let before = variants.len();
    bench.frame(true, |scene| scene.effects.sky = false);
    assert_eq!(
        bench.renderer.shade_variants().len(),
        before,
        "a variant built once is reused"
    );
}

/// A low sun behind the mountains: a frame from the valley floor toward it, with and without
/// light shafts (the camera lifted so the view ray runs through the mountains' shadow).
fn shaft_scene(sun_zenith_deg: f64, light_shafts: bool) -> impl FnOnce(&mut Scene) {
    move |scene: &mut Scene| {
        scene.camera.altitude_m = 400.0;
        scene.camera.view_zenith_deg = 88.0;
        scene.camera.view_azimuth_deg = 20.0;
        scene.camera.fov_deg = 70.0;
        scene.sun.zenith_deg = sun_zenith_deg;
        scene.sun.azimuth_deg = 0.0;
        scene.effects.sun_disc = false;
        scene.effects.light_shafts = light_shafts;
    }
}

/// Per pixel and channel, (shafted − plain) / plain: the relative change light shafts make.
fn relative_changes(shafted: &RenderedFrame, plain: &RenderedFrame) -> Vec<f32> {
    shafted
        .hdr
        .iter()
        .zip(&plain.hdr)
        .flat_map(|(with, without)| {
            (0..3).map(move |c| (with[c] - without[c]) / without[c].max(1e-12))
        })
        .collect()
}

/// Light shafts only take light away (the shadowed segments' single scattering), and at a low
/// sun behind mountains they take a visible share; at a high sun, whose shadows are short, far
/// less; over a flat terrain, nothing: the frame is the frame without them.
#[test]
fn light_shafts_take_away_the_light_the_terrain_hides() {
    let Some(mut bench) = Bench::new() else {
        return;
    };
    let low = (
        bench.frame(true, shaft_scene(86.0, true)),
        bench.frame(true, shaft_scene(86.0, false)),
    );
    // The map is made once per sun and terrain: the same frame again reuses it.
    let made = |frame: &RenderedFrame| {
        frame
            .timings
            .iter()
            .any(|timing| timing.label == "render_shaft_map")
    };
    let again = bench.frame(true, shaft_scene(86.0, true));
    assert!(
        made(&low.0) && !made(&again),
        "{:?} then {:?}",
        low.0.timings,
        again.timings
    );
    assert_eq!(again.hdr, low.0.hdr, "the reused map draws the same frame");
    let high = (
        bench.frame(true, shaft_scene(30.0, true)),
        bench.frame(true, shaft_scene(30.0, false)),
    );
    assert!(made(&high.0), "a new sun makes the map again");
    for (name, (with, without)) in [("sun at 86°", &low), ("sun at 30°", &high)] {
        assert!(
            with.hdr
                .iter()
                .all(|pixel| pixel.iter().all(|value| value.is_finite() && *value >= 0.0)),
            "{name}: finite and non-negative"
        );
        let brightest = relative_changes(with, without)
            .into_iter()
            .fold(f32::MIN, f32::max);
        assert!(
            brightest <= 1e-5,
            "{name}: a shaft brightened a pixel by {brightest:e} relative"
        );
        // Distances (alpha) are the march's: the same surfaces are hit.
        assert!(
            with.hdr.iter().zip(&without.hdr).all(|(a, b)| a[3] == b[3]),
            "{name}: the surfaces hit moved"
        );
    }
    let darkened = |(with, without): &(RenderedFrame, RenderedFrame), by: f32| {
        relative_changes(with, without)
            .iter()
            .filter(|&&change| change < -by)
            .count() as f64
            / (3 * with.hdr.len()) as f64
    };
    let mean_loss = |(with, without): &(RenderedFrame, RenderedFrame)| {
        -relative_changes(with, without)
            .iter()
            .map(|&change| change as f64)
            .sum::<f64>()
            / (3 * with.hdr.len()) as f64
    };
    println!("light shafts: sun at 86°, {:.3} of the channels darkened by more than 1 %, mean loss {:.4}; sun at 30°, {:.3}, mean loss {:.4}", darkened(&low, 0.01), mean_loss(&low), darkened(&high, 0.01), mean_loss(&high));
    assert!(
        darkened(&low, 0.01) > 0.05,
        "sun at 86°: only {:.3} of the channels darkened by more than 1 %",
        darkened(&low, 0.01)
    );
    assert!(
        mean_loss(&high) < 0.3 * mean_loss(&low),
        "a high sun's shadows are short: mean loss {:.4} at 30°, {:.4} at 86°",
        mean_loss(&high),
        mean_loss(&low)
    );

    // A flat terrain casts no shadow: the shafted frame is the plain one.
    let mut flat_terrain = bench.scene.terrain.clone();
    flat_terrain.amplitude_m = 0.0;
    let generator = TerrainGenerator::new(&bench.context).unwrap();
    let (flat, _) = generator
        .generate(
            &bench.context,
            TerrainParamsGpu::new(&flat_terrain, 0.0, 64),
            None,
        )
        .unwrap();
    let mut flat_frame = |light_shafts: bool| {
        let mut scene = bench.scene.clone();
        scene.render.width = 64;
        scene.render.height = 36;
        scene.render.dither = false;
        shaft_scene(86.0, light_shafts)(&mut scene);
        scene.camera.view_zenith_deg = 92.0;
        let settings = FrameSettings::from_scene(&scene, Some(&flat.params));
        let (a, b) = table_scattering(&scene.atmosphere);
        let tables = GpuTables::from_baker(&bench.baker).unwrap();
        bench
            .renderer
            .render_and_read(&bench.context, &tables, Some(&flat), &settings, a, b)
            .unwrap()
    };
    let (with, without) = (flat_frame(true), flat_frame(false));
    assert!(
        without.hdr.iter().any(|pixel| pixel[3] > 0.0),
        "the flat frame shows ground"
    );
    let worst = relative_changes(&with, &without)
        .into_iter()
        .map(f32::abs)
        .fold(0.0, f32::max);
    assert!(
        worst < 1e-6,
        "over a flat terrain the shafts changed a pixel by {worst:e} relative"
    );
}

/// The shaft map is the terrain's shadow: at texels spread over the extent, its altitude is
/// where a point above the texel starts to see the sun, found on the CPU by bisection, marching
/// the exact (spherical) sun ray over the CPU twin of the surface.
#[test]
fn the_shaft_map_is_the_altitude_where_the_sun_appears() {
    let Some(mut bench) = Bench::new() else {
        return;
    };
    let (sun_zenith_deg, sun_azimuth_deg) = (80.0f64, 30.0f64);
    let frame = bench.frame(true, |scene| {
        shaft_scene(sun_zenith_deg, true)(scene);
        scene.sun.azimuth_deg = sun_azimuth_deg;
    });
    let map = bench
        .renderer
        .read_shaft_map(&bench.context)
        .unwrap()
        .expect("a frame with light shafts made the map");
    let size = skylut::render::SHAFT_MAP_SIZE as usize;
    assert_eq!(map.len(), size * size);
    let params = bench.terrain.params;
    let radius = bench.data.mapping.bottom_radius_km;
    let sun = frame.settings.sun;
    let height =
        |x: f64, y: f64| skylut::terrain::surface_height_km(&params, [x as f32, y as f32]) as f64;
    let half = 0.5 * params.extent_km as f64;
    // Whether the point at altitude a above (x, y) sees the sun past the terrain: 25 m steps
    // along the sun ray until it leaves the extent or climbs above the highest terrain.
    let lit = |x: f64, y: f64, altitude: f64| {
        let start = glam::DVec3::new(x, y, ((radius + altitude).powi(2) - x * x - y * y).sqrt());
        let mut t = 0.025;
        loop {
            let point = start + sun * t;
            let above_ground = point.length() - radius;
            if point.x.abs() >= half
                || point.y.abs() >= half
                || above_ground > params.max_height_km as f64
            {
                return true;
            }
            if above_ground < height(point.x, point.y) {
                return false;
            }
            t += 0.025;
        }
    };
    let spacing = 2.0 * half / size as f64;
    let mut errors = Vec::new();
    let mut shadowed_texels = 0;
    for j in (8..size).step_by(24) {
        for i in (8..size).step_by(24) {
            let (x, y) = (
                (i as f64 + 0.5) * spacing - half,
                (j as f64 + 0.5) * spacing - half,
            );
            let ground = height(x, y);
            let (mut below, mut above) = (ground, params.max_height_km as f64 + 0.01);
            if lit(x, y, ground + 1e-4) {
                above = ground;
            } else {
                shadowed_texels += 1;
                for _ in 0..14 {
                    let middle = 0.5 * (below + above);
                    if lit(x, y, middle) {
                        above = middle;
                    } else {
                        below = middle;
                    }
                }
            }
            errors.push((map[i + size * j] as f64 - above).abs());
        }
    }
    errors.sort_by(f64::total_cmp);
    let median = errors[errors.len() / 2];
    let worst = errors[errors.len() - 1];
    println!("shaft map against the CPU's bisection: {} texels ({shadowed_texels} in shadow), median {:.1} m, worst {:.1} m", errors.len(), 1000.0 * median, 1000.0 * worst);
    assert!(
        shadowed_texels >= 10,
        "the sun at {sun_zenith_deg}° should shadow some texels ({shadowed_texels})"
    );
    assert!(
        median < 0.005 && worst < 0.03,
        "median {:.1} m, worst {:.1} m",
        1000.0 * median,
        1000.0 * worst
    );
}
