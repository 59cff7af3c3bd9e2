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
