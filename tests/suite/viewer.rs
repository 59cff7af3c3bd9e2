//! The viewer in a real window: the scripted mode under Xvfb (on lavapipe here) renders a few
//! frames and writes the scene's frame, the window with its panel, and the scene as TOML; and,
//! with `tools/test.sh --full`, draws its first frames from the fast preset's tables on a cold
//! cache.
#![cfg(feature = "cli")]

use crate::common;
use std::path::Path;
use std::process::Command;

fn xvfb_run() -> Option<&'static str> {
    let found = Command::new("xvfb-run").arg("--help").output().is_ok();
    match (found, std::env::var("CI").as_deref() == Ok("true")) {
        (true, _) => Some("xvfb-run"),
        (false, false) => {
            eprintln!(
                "skipping the viewer test: xvfb-run is not installed (tools/test.sh installs it)"
            );
            None
        }
        (false, true) => panic!("CI=true and no xvfb-run: the viewer test cannot run"),
    }
}

/// Runs `skylut view SCENE --frames FRAMES --screenshot SHOT` under `xvfb` (from the repository,
/// with the table cache CACHE) and returns its standard output, after checking it succeeded.
fn scripted_viewer(xvfb: &str, scene: &str, frames: u32, shot: &Path, cache: &Path) -> String {
    scripted_viewer_with(xvfb, scene, frames, shot, cache, &[]).0
}

/// [`scripted_viewer`] with environment variables `env`; returns standard output and error.
fn scripted_viewer_with(
    xvfb: &str,
    scene: &str,
    frames: u32,
    shot: &Path,
    cache: &Path,
    env: &[(&str, &str)],
) -> (String, String) {
    let output = Command::new(xvfb)
        .args([
            "-a",
            "-s",
            "-screen 0 1280x800x24",
            env!("CARGO_BIN_EXE_skylut"),
            "view",
        ])
        .arg(scene)
        .args(["--frames", &frames.to_string(), "--screenshot"])
        .arg(shot)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("SKYLUT_CACHE_DIR", cache)
        .envs(env.iter().copied())
        .output()
        .expect("run xvfb-run");
    let stdout = String::from_utf8_lossy(&output.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert!(
        output.status.success(),
        "exit {:?}\n{stdout}\n{stderr}",
        output.status,
    );
    (stdout, stderr)
}

#[test]
fn scripted_viewer_writes_the_scene_and_the_window() {
    let Some(xvfb) = xvfb_run() else { return };
    let folder = std::env::temp_dir().join(format!("skylut-viewer-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&folder);
    std::fs::create_dir_all(&folder).unwrap();
    let shot = folder.join("shot.png");
    let stdout = scripted_viewer(xvfb, "luts/earth.toml", 3, &shot, &folder.join("cache"));
    assert!(stdout.contains("after 3 frames"), "{stdout}");
    // The frame times of the scripted frames, each positive.
    let times = stdout
        .lines()
        .find_map(|line| line.strip_prefix("frame times over "))
        .unwrap_or_else(|| panic!("no frame times: {stdout}"));
    let median: f64 = times
        .split("median ")
        .nth(1)
        .and_then(|rest| rest.split_whitespace().next())
        .and_then(|value| value.parse().ok())
        .unwrap_or_else(|| panic!("no median in {times:?}"));
    assert!(median > 0.0, "{times}");
    // The scene's frame: sky above (blue over red), the terrain below (a finite distance in the EXR's Z).
    let frame = common::Picture::open(&shot).expect("the frame");
    let (width, height) = frame.dimensions();
    assert!(width >= 320 && height >= 180, "{width} × {height}");
    let sky = frame.get_pixel(width / 2, 2);
    assert!(sky[2] > sky[0] + 30, "sky at the top: {sky:?}");
    let (w, distances) = common::frame_exr_channel(&shot.with_extension("exr"), "Z");
    assert_eq!(distances[w / 2], f32::INFINITY, "sky at the top");
    assert!(
        distances[distances.len() - w / 2].is_finite(),
        "terrain at the bottom"
    );
    // The scene beside it reproduces the picture.
    let scene =
        skylut::scene::Scene::load(&shot.with_extension("toml")).expect("the scene as TOML");
    assert_eq!((scene.render.width, scene.render.height), (width, height));
    // The window, panel included: the panel's dark background on the left, the scene on the right.
    let window = common::Picture::open(folder.join("shot-window.png")).expect("the window");
    let panel = window.get_pixel(5, window.height() - 5);
    assert!(
        panel[0] < 60 && panel[0].abs_diff(panel[2]) < 8,
        "panel background: {panel:?}"
    );
    let right_sky = window.get_pixel(window.width() - 20, 5);
    assert!(
        right_sky[2] > right_sky[0] + 30,
        "the scene's sky on the right: {right_sky:?}"
    );
    let _ = std::fs::remove_dir_all(&folder);
}

#[test]
fn on_a_cold_cache_the_viewer_draws_its_first_frames_from_the_fast_tables() {
    // 140 s here (the viewer bakes a step a frame, and a 1280 × 720 frame takes seconds on
    // lavapipe), so only with tools/test.sh --full.
    if !common::full_tests() {
        eprintln!("skipping the viewer's first-frame test: tools/test.sh --full runs it");
        return;
    }
    let Some(xvfb) = xvfb_run() else { return };
    let folder = common::scratch("viewer", "first-frame");
    std::fs::create_dir_all(&folder).unwrap();
    // Tables twice the fast preset's texels, so that the viewer shows the fast preset's tables
    // while they bake, as it does for the default scene.
    let scene_path = folder.join("scene.toml");
    std::fs::write(
        &scene_path,
        "[atmosphere]\npreset = \"earth\"\n\n[bake]\nscattering_size = [8, 32, 64, 16]\n\
         transmittance_size = [64, 16]\nirradiance_size = [32, 8]\nscattering_samples = 20\n",
    )
    .unwrap();
    let shot = folder.join("shot.png");
    let stdout = scripted_viewer(
        xvfb,
        scene_path.to_str().unwrap(),
        1,
        &shot,
        &folder.join("cache"),
    );
    // The first frame came from the fast preset's tables, before the scene's own were baked
    // and its frame was counted.
    let first = stdout
        .find("from the fast preset's tables")
        .unwrap_or_else(|| panic!("no first frame from the fast tables: {stdout}"));
    let done = stdout.find("after 1 frames").expect(&stdout);
    assert!(first < done, "{stdout}");
    let _ = std::fs::remove_dir_all(&folder);
}

/// The device destroyed under the viewer at its third frame (the test hook
/// `SKYLUT_TEST_DESTROY_DEVICE_AT_FRAME`, as a driver reset would): the viewer says so, makes its
/// GPU state again on a new device in the same window, bakes the scene again and finishes its
/// scripted frames, exiting 0 with the scene's sky in the picture.
#[test]
fn the_viewer_recovers_from_a_lost_device_by_itself() {
    let Some(xvfb) = xvfb_run() else { return };
    let folder = common::scratch("viewer", "lost-device");
    std::fs::create_dir_all(&folder).unwrap();
    let shot = folder.join("shot.png");
    let (stdout, stderr) = scripted_viewer_with(
        xvfb,
        "luts/earth.toml",
        4,
        &shot,
        &folder.join("cache"),
        &[(skylut::viewer::DESTROY_DEVICE_ENV, "2")],
    );
    let destroyed = stderr
        .find("destroying the device at frame 2")
        .unwrap_or_else(|| panic!("the hook did not fire: {stderr}"));
    let recovered = stderr
        .find("recovered: a new device")
        .unwrap_or_else(|| panic!("no recovery: {stderr}"));
    assert!(destroyed < recovered, "{stderr}");
    assert!(stderr.contains("recovery 1 of 3"), "{stderr}");
    assert!(stdout.contains("after 4 frames"), "{stdout}");
    let frame = common::Picture::open(&shot).expect("the frame after the recovery");
    let (width, _) = frame.dimensions();
    let sky = frame.get_pixel(width / 2, 2);
    assert!(
        sky[2] > sky[0] + 30,
        "sky at the top after the recovery: {sky:?}"
    );
    let _ = std::fs::remove_dir_all(&folder);
}
