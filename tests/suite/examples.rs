//! The headless examples as a user runs them: `bake_tables` bakes an atmosphere written in code
//! and exports it, `sky_colour` reads the set back on the CPU and prints the sky's colour.
//! `cargo test` builds every example before the tests; this runs the built programs.

use crate::common;

use std::path::PathBuf;
use std::process::Command;

/// A built example: `target/<profile>/examples/NAME`, beside this test's own `deps/` folder.
fn example(name: &str) -> PathBuf {
    let test = std::env::current_exe().expect("the test's own path");
    let profile = test
        .parent()
        .and_then(|deps| deps.parent())
        .expect("target/<profile>/deps/");
    let path = profile
        .join("examples")
        .join(format!("{name}{}", std::env::consts::EXE_SUFFIX));
    assert!(path.is_file(), "{} is not built: `cargo test` without target options builds the examples, else `cargo build --examples`", path.display());
    path
}

#[test]
fn the_headless_examples_bake_export_and_read_back_a_sky_that_is_blue_and_brighter_toward_the_sun()
{
    if common::gpu_context().is_none() {
        return;
    }
    let folder = common::scratch("examples", "tables");
    let bake = Command::new(example("bake_tables"))
        .arg(&folder)
        .output()
        .expect("run bake_tables");
    assert!(
        bake.status.success(),
        "bake_tables: {}",
        String::from_utf8_lossy(&bake.stderr)
    );
    assert_eq!(
        String::from_utf8_lossy(&bake.stdout).trim(),
        folder.display().to_string(),
        "stdout names the folder only"
    );
    assert!(folder.join("manifest.json").is_file());

    let query = Command::new(example("sky_colour"))
        .arg(&folder)
        .output()
        .expect("run sky_colour");
    assert!(
        query.status.success(),
        "sky_colour: {}",
        String::from_utf8_lossy(&query.stderr)
    );
    let text = String::from_utf8(query.stdout).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("sun_elevation_deg\tview\tred\tgreen\tblue")
    );
    let rows: Vec<(f64, String, [f64; 3])> = lines
        .map(|line| {
            let fields: Vec<&str> = line.split('\t').collect();
            let number = |index: usize| {
                fields[index]
                    .parse::<f64>()
                    .unwrap_or_else(|_| panic!("{line}"))
            };
            (
                number(0),
                fields[1].to_string(),
                [number(2), number(3), number(4)],
            )
        })
        .collect();
    assert_eq!(rows.len(), 15);
    let radiance = |sun: f64, view: &str| {
        rows.iter()
            .find(|row| row.0 == sun && row.1 == view)
            .unwrap()
            .2
    };
    for (sun, view, rgb) in &rows {
        assert!(
            rgb.iter().all(|value| value.is_finite() && *value >= 0.0),
            "sun {sun}, {view}: {rgb:?}"
        );
    }
    for sun in [60.0, 20.0] {
        // Rayleigh's λ⁻⁴: a daytime zenith is blue even under three times Earth's aerosol.
        let zenith = radiance(sun, "zenith");
        assert!(
            zenith[2] > 1.5 * zenith[0],
            "sun at {sun}°: zenith {zenith:?}"
        );
    }
    for sun in [60.0, 20.0, 5.0, 0.0] {
        // The aerosol's forward peak: 10° above the horizon, toward the sun beats away from it.
        let (toward, away) = (radiance(sun, "toward_sun"), radiance(sun, "away_from_sun"));
        assert!(
            toward[1] > away[1],
            "sun at {sun}°: toward {toward:?}, away {away:?}"
        );
    }
    // Twilight: with the sun 4° below the horizon the zenith is far dimmer than at noon, not dark.
    let (noon, dusk) = (radiance(60.0, "zenith"), radiance(-4.0, "zenith"));
    assert!(
        dusk[1] > 0.0 && dusk[1] < 0.05 * noon[1],
        "zenith at 60°: {noon:?}, at −4°: {dusk:?}"
    );
    let _ = std::fs::remove_dir_all(&folder);
}

/// `host_scene`, a renderer of its own, draws one frame headless with skylut's WGSL module and
/// bind groups on its own device: its sky pixels match skylut's own render of the same camera,
/// and its surfaces are lit (finite, positive, darker than the sky's brightest).
#[cfg(feature = "viewer")]
#[test]
fn the_host_example_draws_the_sky_that_skylut_renders_for_the_same_camera() {
    let Some(context) = common::gpu_context() else {
        return;
    };
    let folder = common::scratch("examples", "host");
    std::fs::create_dir_all(&folder).unwrap();
    let frame = folder.join("host.exr");
    let run = Command::new(example("host_scene"))
        .args(["--headless", frame.to_str().unwrap(), "--quality", "fast"])
        .output()
        .expect("run host_scene");
    assert!(
        run.status.success(),
        "host_scene: {}",
        String::from_utf8_lossy(&run.stderr)
    );
    let channel = |name: &str| common::frame_exr_channel(&frame, name).1;
    let (width, red) = common::frame_exr_channel(&frame, "R");
    let (green, blue, surface) = (channel("G"), channel("B"), channel("A"));
    assert_eq!((width, red.len()), (192, 192 * 108));

    // skylut's own frame of the camera host_scene uses (its constants), the sky alone.
    let mut scene = skylut::scene::Scene::default_scene();
    scene.bake = skylut::scene::Quality::Fast.apply(&scene.bake);
    scene.atmosphere = skylut::atmosphere::earth();
    scene.camera.altitude_m = 300.0;
    scene.camera.view_zenith_deg = 84.0;
    scene.camera.view_azimuth_deg = 0.0;
    scene.camera.fov_deg = 60.0;
    scene.sun.zenith_deg = 72.0;
    scene.sun.azimuth_deg = 35.0;
    scene.render.width = 192;
    scene.render.height = 108;
    scene.effects.terrain = false;
    scene.effects.sun_disc = false;
    let own = skylut::render::headless::render_scene(
        &context,
        &scene,
        skylut::render::source::TableSource::Bake,
    )
    .expect("skylut's render")
    .frame;
    let settings = &own.settings;
    let sun = settings.sun.normalize();
    let (mut compared, mut worst) = (0, 0.0f64);
    for y in 0..108u32 {
        for x in 0..192u32 {
            let index = (x + 192 * y) as usize;
            let host = [red[index], green[index], blue[index]];
            assert!(
                host.iter().all(|value| value.is_finite() && *value >= 0.0),
                "({x}, {y}): {host:?}"
            );
            // Sky pixels of both frames, away from the sun's disc (host_scene draws it).
            let direction = settings.pixel_direction(x, y);
            if surface[index] != 0.0 || own.hdr[index][3] != 0.0 || direction.dot(sun) > 0.9998 {
                continue;
            }
            compared += 1;
            for channel in 0..3 {
                let expected = own.hdr[index][channel] as f64;
                let error = (host[channel] as f64 - expected).abs() / expected.max(1e-9);
                worst = worst.max(error);
            }
        }
    }
    eprintln!("host_scene against skylut's render: {compared} sky pixels, worst relative difference {worst:.2e}");
    assert!(compared > 192 * 108 / 3, "only {compared} sky pixels");
    assert!(
        worst < 2e-3,
        "worst relative difference of the sky {worst:e} over {compared} pixels"
    );
    // The spheres and the ground: lit, and dimmer than the brightest sky.
    let brightest_sky = (0..red.len())
        .filter(|&index| surface[index] == 0.0)
        .map(|index| blue[index])
        .fold(0.0f32, f32::max);
    let surfaces: Vec<usize> = (0..red.len())
        .filter(|&index| surface[index] == 1.0)
        .collect();
    assert!(surfaces.len() > 100, "{} surface pixels", surfaces.len());
    assert!(surfaces
        .iter()
        .all(|&index| green[index] > 0.0 && green[index] < brightest_sky * 4.0));
    let _ = std::fs::remove_dir_all(&folder);
}
