//! The `skylut` binary: exit statuses and messages, never a panic.
#![cfg(feature = "cli")]

use crate::common;
use std::path::Path;
use std::process::Command;

fn skylut(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_skylut"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run skylut")
}

/// The count of the last plain progress line of `what` on `stderr` ("export: 6/6 tables, …"):
/// (done, total); panics naming the output when there is none.
fn final_count(stderr: &str, what: &str) -> (usize, usize) {
    let prefix = format!("{what}: ");
    let line = stderr
        .lines()
        .rfind(|line| line.starts_with(&prefix))
        .unwrap_or_else(|| panic!("no {what} progress line on stderr: {stderr}"));
    let counts = line[prefix.len()..].split(' ').next().unwrap();
    let (done, total) = counts
        .split_once('/')
        .unwrap_or_else(|| panic!("{line}: no done/total"));
    (done.parse().unwrap(), total.parse().unwrap())
}

#[test]
fn explain_prints_the_parsed_scene() {
    let output = skylut(&["explain", "tests/scenes/sunset-hazy.toml"]);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let text = String::from_utf8(output.stdout).unwrap();
    assert!(text.contains("preset earth-hazy"), "{text}");
    assert!(text.contains("scattering_orders = 6"), "{text}");
    assert!(text.contains("name = \"ozone\""), "{text}");
}

#[test]
fn bad_scenes_exit_non_zero_with_a_message_and_no_panic() {
    for (file, needle) in [
        ("malformed.toml", "malformed.toml:3"),
        ("negative-radius.toml", "atmosphere.bottom_radius_m"),
        ("mie-g-one.toml", "atmosphere.mie_g"),
        ("phase-g-one.toml", "phase.g"),
        ("unknown-key.toml", "brightness"),
        ("ground-bound-too-high.toml", "camera.altitude_m"),
    ] {
        let path = Path::new("tests/scenes/invalid").join(file);
        let output = skylut(&["explain", path.to_str().unwrap()]);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(1), "{file}: {stderr}");
        assert!(stderr.contains(needle), "{file}: {stderr}");
        assert!(!stderr.contains("panicked"), "{file}: {stderr}");
    }
    // A ground-bound camera cannot be lifted above its ceiling from the command line either.
    let bound = std::env::temp_dir().join(format!(
        "skylut-cli-ground-bound-{}.toml",
        std::process::id()
    ));
    std::fs::write(
        &bound,
        "[camera]\nground_bound = true\naltitude_m = 500.0\n",
    )
    .unwrap();
    let out = std::env::temp_dir().join(format!(
        "skylut-cli-ground-bound-{}.png",
        std::process::id()
    ));
    let output = skylut(&[
        "render",
        bound.to_str().unwrap(),
        "--camera-altitude-m",
        "5000",
        "--out",
        out.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("--camera-altitude-m 5000") && stderr.contains("ground_bound"),
        "{stderr}"
    );
    assert!(!out.exists(), "no image is written");
    let _ = std::fs::remove_file(&bound);
    let output = skylut(&["explain", "tests/scenes/no-such-file.toml"]);
    assert_eq!(output.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&output.stderr).contains("no-such-file.toml"));
}

#[test]
fn every_subcommand_has_help() {
    for subcommand in [
        "view", "render", "bake", "diff", "query", "bench", "explain", "adapter",
    ] {
        let output = skylut(&[subcommand, "--help"]);
        assert!(output.status.success(), "{subcommand}");
        assert!(!output.stdout.is_empty());
        // The short help: every positional argument and option says what it is (its text
        // beside it, two spaces after the name), no bare `[SCENE]` or `--out <OUT>` lines.
        let short = String::from_utf8_lossy(&skylut(&[subcommand, "-h"]).stdout).to_string();
        let (head, options) = short.split_once("Options:").expect("an options section");
        let arguments = head
            .split_once("Arguments:")
            .map_or("", |(_, arguments)| arguments);
        let listed = format!("{arguments}{options}");
        // clap puts the text beside the name, or on the next line, further indented.
        let lines: Vec<&str> = listed
            .lines()
            .filter(|line| !line.trim().is_empty())
            .collect();
        for (index, line) in lines.iter().enumerate() {
            let name = line.trim_start();
            if line.len() - name.len() > 6 && !name.starts_with("--") {
                continue; // a help line under its name
            }
            let beside = name.contains("  ");
            let below = lines.get(index + 1).is_some_and(|next| {
                next.len() - next.trim_start().len() > line.len() - name.len()
                    && !next.trim_start().starts_with('-')
            });
            assert!(
                beside || below,
                "{subcommand}: `{line}` has no help\n{short}"
            );
        }
    }
    // The command list: one line per subcommand, the detail in `skylut help COMMAND`.
    let top = String::from_utf8_lossy(&skylut(&["--help"]).stdout).to_string();
    let commands = top
        .split("Commands:")
        .nth(1)
        .unwrap()
        .split("Options:")
        .next()
        .unwrap();
    for line in commands.lines().filter(|line| !line.trim().is_empty()) {
        assert!(
            line.starts_with("  ") && !line.starts_with("   "),
            "a continuation line in the command list: `{line}`\n{top}"
        );
    }
    // --only names every value it takes.
    let bench = String::from_utf8_lossy(&skylut(&["bench", "--help"]).stdout).to_string();
    for knob in ["precision", "tail", "presets", "ground", "speed"] {
        assert!(bench.contains(knob), "--only's help lacks {knob}");
    }
}

#[test]
fn query_reference_answers_a_rays_file_as_csv() {
    let folder = std::env::temp_dir().join(format!("skylut-query-{}", std::process::id()));
    std::fs::create_dir_all(&folder).unwrap();
    let rays = folder.join("rays.csv");
    std::fs::write(&rays, "altitude_m,view_zenith_deg,view_azimuth_deg,sun_zenith_deg,sun_azimuth_deg\n0,0,0,30,0\n1000,85,180,60,0\n100000,120,0,88,90\n").unwrap();
    let out = folder.join("answers.csv");
    let output = skylut(&[
        "query",
        "--reference",
        "--accuracy",
        "0",
        "--rays",
        rays.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next().unwrap(), "altitude_m,view_zenith_deg,view_azimuth_deg,sun_zenith_deg,sun_azimuth_deg,channel,wavelength_nm,radiance,radiance_error,transmittance");
    let rows: Vec<Vec<f64>> = lines
        .map(|line| {
            line.split(',')
                .map(|field| field.parse().unwrap())
                .collect()
        })
        .collect();
    assert_eq!(rows.len(), 9, "three rays × three channels");
    for row in &rows {
        assert_eq!(row.len(), 10);
        let (radiance, error, transmittance) = (row[7], row[8], row[9]);
        assert!(radiance > 0.0 && radiance.is_finite(), "{row:?}");
        assert!(error >= 0.0 && error < 0.05 * radiance, "{row:?}");
        assert!((0.0..=1.0).contains(&transmittance), "{row:?}");
    }
    // The zenith on a clear day is bluer than it is red.
    assert!(rows[2][7] > rows[0][7]);
    // Single scattering alone is less than every order together.
    let single = skylut(&[
        "query",
        "--reference",
        "--orders",
        "1",
        "--altitude-m",
        "0",
        "--view-zenith-deg",
        "0",
        "--view-azimuth-deg",
        "0",
        "--sun-zenith-deg",
        "30",
        "--sun-azimuth-deg",
        "0",
    ]);
    let text = String::from_utf8(single.stdout).unwrap();
    let single_blue: f64 = text
        .lines()
        .nth(3)
        .unwrap()
        .split(',')
        .nth(7)
        .unwrap()
        .parse()
        .unwrap();
    assert!(single_blue < rows[2][7]);
    // Without --reference the answer comes from tables baked for the scene: a small bake here.
    let scene = folder.join("small.toml");
    std::fs::write(&scene, "[bake]\ntransmittance_size = [64, 16]\nscattering_size = [4, 16, 32, 8]\nirradiance_size = [16, 8]\ndensity_directions = 4\n").unwrap();
    let tables = skylut(&[
        "query",
        scene.to_str().unwrap(),
        "--rays",
        rays.to_str().unwrap(),
    ]);
    assert!(
        tables.status.success(),
        "{}",
        String::from_utf8_lossy(&tables.stderr)
    );
    let text = String::from_utf8(tables.stdout).unwrap();
    let table_rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|line| {
            line.split(',')
                .map(|field| field.parse().unwrap())
                .collect()
        })
        .collect();
    assert_eq!(table_rows.len(), 9);
    for (table_row, reference_row) in table_rows.iter().zip(&rows) {
        assert!(table_row[8].is_nan(), "tables carry no error estimate");
        // Transmittance from the tables within 1 % of the reference's.
        assert!(
            (table_row[9] - reference_row[9]).abs() < 0.01 * reference_row[9],
            "{table_row:?} vs {reference_row:?}"
        );
        // Radiance within a factor that even this tiny bake keeps.
        assert!(
            table_row[7] > 0.5 * reference_row[7] && table_row[7] < 2.0 * reference_row[7],
            "{table_row:?} vs {reference_row:?}"
        );
    }
    // A malformed rays file names its line and column.
    std::fs::write(&rays, "altitude_m,view_zenith_deg,view_azimuth_deg,sun_zenith_deg,sun_azimuth_deg\n0,0,0,30,0\n0,abc,0,30,0\n").unwrap();
    let bad = skylut(&["query", "--reference", "--rays", rays.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&bad.stderr);
    assert_eq!(bad.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("rays.csv:3") && stderr.contains("view_zenith_deg"),
        "{stderr}"
    );
    std::fs::write(&rays, "altitude_m,view_zenith_deg,view_azimuth_deg,sun_zenith_deg,sun_azimuth_deg\n0,200,0,30,0\n").unwrap();
    let bad = skylut(&["query", "--reference", "--rays", rays.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&bad.stderr).contains("view_zenith_deg = 200"));
    std::fs::remove_dir_all(&folder).ok();
}

/// Parses a query's CSV answer into rows of numbers (an empty field as NaN).
fn query_rows(text: &str) -> (String, Vec<Vec<f64>>) {
    let mut lines = text.lines();
    let header = lines.next().expect("a header").to_string();
    let rows = lines
        .map(|line| {
            line.split(',')
                .map(|field| field.parse().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    (header, rows)
}

/// `distance_m` rows answer aerial perspective: the light of the air between the camera and the
/// point, and that stretch's transmittance, from the reference and from the tables (the frame's
/// method, `LutData::radiance_to_point`); rows without a distance answer the sky as before.
#[test]
fn query_answers_aerial_perspective_rows_with_distance_m() {
    let folder = common::scratch("cli", "query-aerial");
    std::fs::create_dir_all(&folder).unwrap();
    let rays = folder.join("rays.csv");
    std::fs::write(
        &rays,
        "altitude_m,view_zenith_deg,view_azimuth_deg,sun_zenith_deg,sun_azimuth_deg,distance_m\n\
         1000,80,0,45,0,5000\n1000,80,0,45,0,\n0,90,0,60,0,20000\n",
    )
    .unwrap();
    let query = |extra: &[&str]| {
        let mut args = vec!["query", "--rays", rays.to_str().unwrap()];
        args.extend_from_slice(extra);
        let output = skylut(&args);
        assert!(
            output.status.success(),
            "{}",
            String::from_utf8_lossy(&output.stderr)
        );
        query_rows(&String::from_utf8(output.stdout).unwrap())
    };
    let (header, reference) = query(&["--reference", "--accuracy", "0"]);
    assert_eq!(header, "altitude_m,view_zenith_deg,view_azimuth_deg,sun_zenith_deg,sun_azimuth_deg,distance_m,channel,wavelength_nm,radiance,radiance_error,transmittance");
    assert_eq!(reference.len(), 9, "three rays × three channels");
    for channel in 0..3 {
        let (aerial, sky, level) = (
            &reference[channel],
            &reference[3 + channel],
            &reference[6 + channel],
        );
        assert!(sky[5].is_nan(), "the sky row has no distance: {sky:?}");
        // 5 km of air scatter less than the whole ray and let more through.
        assert!(
            aerial[8] > 0.0 && aerial[8] < sky[8],
            "{aerial:?} against {sky:?}"
        );
        assert!(
            aerial[10] > sky[10] && aerial[10] < 1.0,
            "{aerial:?} against {sky:?}"
        );
        // 20 km level from the ground: T = exp(−τ) of that stretch, bluer light dimmed more.
        assert!(level[10] > 0.3 && level[10] < 0.95, "{level:?}");
    }
    assert!(
        reference[8][10] < reference[6][10],
        "blue is dimmed more than red"
    );
    // The sky row is what a query without the column answers.
    std::fs::write(
        folder.join("sky.csv"),
        "altitude_m,view_zenith_deg,view_azimuth_deg,sun_zenith_deg,sun_azimuth_deg\n1000,80,0,45,0\n",
    )
    .unwrap();
    let plain = skylut(&[
        "query",
        "--reference",
        "--accuracy",
        "0",
        "--rays",
        folder.join("sky.csv").to_str().unwrap(),
    ]);
    let (_, plain) = query_rows(&String::from_utf8(plain.stdout).unwrap());
    for channel in 0..3 {
        assert_eq!(
            plain[channel][7],
            reference[3 + channel][8],
            "channel {channel}"
        );
    }
    // From the golden scene's tables, by the frame's method: within 10 % of the reference's
    // light (these small tables) and 1 % of its transmittance, 10° under level. The level ray
    // from the ground is the method's known weak spot (issue 33: S(camera) − T·S(point) cancels
    // at the horizon; 45 % low here): finite and bounded only.
    let (_, tables) = query(&["luts/earth.toml"]);
    for (index, (table, truth)) in tables.iter().zip(&reference).enumerate() {
        assert!(table[9].is_nan(), "tables carry no error estimate");
        assert!(
            table[8] >= 0.0 && (0.0..=1.0).contains(&table[10]),
            "{table:?}"
        );
        if index < 6 {
            assert!(
                (table[8] - truth[8]).abs() < 0.1 * truth[8],
                "{table:?} against {truth:?}"
            );
            assert!(
                (table[10] - truth[10]).abs() < 0.01 * truth[10],
                "{table:?} against {truth:?}"
            );
        }
    }
    // One ray with --distance-m; a negative distance is refused naming the field.
    let single = |distance: &str| {
        skylut(&[
            "query",
            "luts/earth.toml",
            "--altitude-m",
            "1000",
            "--view-zenith-deg",
            "80",
            "--view-azimuth-deg",
            "0",
            "--sun-zenith-deg",
            "45",
            "--sun-azimuth-deg",
            "0",
            "--distance-m",
            distance,
        ])
    };
    let one = single("5000");
    let (header, rows) = query_rows(&String::from_utf8(one.stdout).unwrap());
    assert!(header.contains(",distance_m,"), "{header}");
    assert_eq!(rows[0][8], tables[0][8]);
    let bad = single("-5");
    assert_eq!(bad.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&bad.stderr).contains("distance_m = -5"),
        "{}",
        String::from_utf8_lossy(&bad.stderr)
    );
    let _ = std::fs::remove_dir_all(&folder);
}

#[test]
fn bake_out_exports_a_set_that_diffs_to_zero_against_itself_and_answers_queries() {
    let folder = std::env::temp_dir().join(format!("skylut-cli-bake-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&folder);
    let tables = folder.join("tables");
    let output = skylut(&["bake", "luts/earth.toml", "--out", tables.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(
        stdout.contains("scattering.exr") && stdout.contains("manifest.json"),
        "{stdout}"
    );
    // Progress goes to stderr (plain lines, stderr being a pipe here), ending with every step
    // done; stdout keeps the report alone.
    let stderr = String::from_utf8_lossy(&output.stderr);
    let last = stderr
        .lines()
        .rfind(|line| line.starts_with("bake: "))
        .unwrap_or_else(|| panic!("no progress line on stderr: {stderr}"));
    let counts = last["bake: ".len()..].split(" steps").next().unwrap();
    let (done, total) = counts.split_once('/').expect("done/total");
    assert_eq!(done, total, "{last}");
    assert!(total.parse::<usize>().unwrap() > 5, "{last}");
    let progress_line = |line: &str| {
        line.strip_prefix("bake: ")
            .is_some_and(|rest| rest.starts_with(|c: char| c.is_ascii_digit()))
    };
    assert!(!stdout.lines().any(progress_line), "{stdout}");
    // The export's progress: every table file the report lists, written.
    let written = stdout
        .lines()
        .filter(|line| line.starts_with("wrote ") && line.contains(".exr"))
        .count();
    assert!(written >= 5, "{stdout}");
    assert_eq!(
        final_count(&stderr, "export"),
        (written, written),
        "{stderr}"
    );
    // The fresh bake against itself, and against the golden of the same scene (lavapipe bakes
    // bit-identically; another adapter stays within the regression tolerance).
    let same = skylut(&[
        "diff",
        tables.to_str().unwrap(),
        tables.to_str().unwrap(),
        "--tolerance",
        "0",
        "--json",
    ]);
    assert!(
        same.status.success(),
        "{}",
        String::from_utf8_lossy(&same.stderr)
    );
    let report: serde_json::Value =
        serde_json::from_slice(&same.stdout).expect("--json prints JSON");
    assert_eq!(report["tables"].as_array().unwrap().len(), 7);
    for table in report["tables"].as_array().unwrap() {
        for channel in table["channels"].as_array().unwrap() {
            assert_eq!(channel["max_rel"].as_f64(), Some(0.0), "{table}");
        }
    }
    let golden = skylut(&[
        "diff",
        tables.to_str().unwrap(),
        "luts/earth",
        "--tolerance",
        "2e-3",
    ]);
    assert!(
        golden.status.success(),
        "{}{}",
        String::from_utf8_lossy(&golden.stdout),
        String::from_utf8_lossy(&golden.stderr)
    );
    // Earth against Mars (same sizes) is far over any tolerance: exit 1, and heat maps on request.
    let heatmaps = folder.join("heatmaps");
    let far = skylut(&[
        "diff",
        tables.to_str().unwrap(),
        "luts/mars",
        "--tolerance",
        "0.01",
        "--heatmap",
        heatmaps.to_str().unwrap(),
    ]);
    assert_eq!(
        far.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&far.stderr)
    );
    assert!(String::from_utf8_lossy(&far.stderr).contains("over tolerance"));
    // Mars folds Mie into alpha, so its set leaves single Mie out: not compared, and said why.
    assert!(
        String::from_utf8_lossy(&far.stdout)
            .contains("not compared: single_mie: only in A; B it leaves it out: Mie is folded"),
        "{}",
        String::from_utf8_lossy(&far.stdout)
    );
    assert!(
        heatmaps.join("transmittance.png").is_file()
            && heatmaps.join("multiple_slice000.png").is_file()
    );
    // Two single files compare too; a table set against a file is refused with a reason.
    let files = skylut(&[
        "diff",
        tables.join("transmittance.exr").to_str().unwrap(),
        "luts/earth/transmittance.exr",
    ]);
    assert!(
        files.status.success() && String::from_utf8_lossy(&files.stdout).contains("transmittance")
    );
    // A call that cannot compare exits 2, apart from "over tolerance" (1).
    let mixed = skylut(&[
        "diff",
        tables.to_str().unwrap(),
        "luts/earth/transmittance.exr",
    ]);
    assert_eq!(mixed.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&mixed.stderr).contains("two table-set folders or two .exr"));
    let missing = skylut(&[
        "diff",
        tables.to_str().unwrap(),
        "luts/no-such-set",
        "--tolerance",
        "0",
    ]);
    assert_eq!(
        missing.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&missing.stderr)
    );
    // `query --tables` answers from the exported set exactly as from the bake.
    let ray = [
        "--altitude-m",
        "500",
        "--view-zenith-deg",
        "80",
        "--view-azimuth-deg",
        "10",
        "--sun-zenith-deg",
        "60",
        "--sun-azimuth-deg",
        "0",
    ];
    let from_set = skylut(
        &[
            &["query", "--tables", tables.to_str().unwrap()][..],
            &ray[..],
        ]
        .concat(),
    );
    let from_bake = skylut(&[&["query", "luts/earth.toml"][..], &ray[..]].concat());
    assert!(
        from_set.status.success(),
        "{}",
        String::from_utf8_lossy(&from_set.stderr)
    );
    assert_eq!(
        String::from_utf8_lossy(&from_set.stdout),
        String::from_utf8_lossy(&from_bake.stdout)
    );
    // Its import's progress on stderr: every table file read.
    assert_eq!(
        final_count(&String::from_utf8_lossy(&from_set.stderr), "import"),
        (written, written)
    );
    // The query's bake showed its progress on stderr; its stdout is the CSV alone.
    assert!(String::from_utf8_lossy(&from_bake.stderr).contains("bake: "));
    let csv = String::from_utf8_lossy(&from_bake.stdout);
    assert!(
        csv.lines().skip(1).all(|row| row.split(',').count() == 10),
        "{csv}"
    );
    let _ = std::fs::remove_dir_all(&folder);
}

#[test]
fn adapter_json_describes_the_adapter_and_its_self_test() {
    let output = skylut(&["adapter", "--json"]);
    if !output.status.success() {
        assert!(
            std::env::var("CI").as_deref() != Ok("true"),
            "no adapter under CI: {}",
            String::from_utf8_lossy(&output.stderr)
        );
        return;
    }
    let json: serde_json::Value =
        serde_json::from_slice(&output.stdout).expect("adapter --json prints JSON alone");
    assert!(json["adapter"]["name"]
        .as_str()
        .is_some_and(|name| !name.is_empty()));
    assert!(json["adapter"]["backend"].is_string());
    assert!(
        json["capabilities"]["max_texture_dimension_3d"]
            .as_u64()
            .unwrap()
            >= 256
    );
    assert!(json["capabilities"]["timestamp_queries"].is_boolean());
    let worst = json["self_test"]["worst_relative_error"].as_f64().unwrap();
    assert!((0.0..1e-4).contains(&worst), "self-test error {worst}");
}

#[test]
fn bake_without_out_stores_the_set_in_the_table_cache_where_render_finds_it() {
    let folder = std::env::temp_dir().join(format!("skylut-cli-bake-cache-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&folder);
    let cache = folder.join("cache");
    let run = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_skylut"))
            .args(args)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .env("SKYLUT_CACHE_DIR", &cache)
            .output()
            .expect("run skylut")
    };
    let bake = run(&["bake", "luts/earth.toml"]);
    let stdout = String::from_utf8_lossy(&bake.stdout);
    assert!(
        bake.status.success(),
        "{}",
        String::from_utf8_lossy(&bake.stderr)
    );
    let entry = stdout
        .lines()
        .find_map(|line| line.strip_prefix("stored in the table cache: "))
        .unwrap_or_else(|| panic!("says where: {stdout}"));
    assert!(
        std::path::Path::new(entry).starts_with(&cache)
            && std::path::Path::new(entry).join("manifest.json").is_file(),
        "{entry}"
    );
    let png = folder.join("frame.png");
    let render = run(&[
        "render",
        "luts/earth.toml",
        "--out",
        png.to_str().unwrap(),
        "--width",
        "32",
        "--height",
        "18",
    ]);
    assert!(
        String::from_utf8_lossy(&render.stdout).contains("tables: from the cache"),
        "{}",
        String::from_utf8_lossy(&render.stdout)
    );
    // The store and the load each show every table file on stderr.
    let (stored, _) = final_count(&String::from_utf8_lossy(&bake.stderr), "cache");
    assert!(stored >= 5, "{}", String::from_utf8_lossy(&bake.stderr));
    assert_eq!(
        final_count(&String::from_utf8_lossy(&bake.stderr), "cache"),
        (stored, stored)
    );
    assert_eq!(
        final_count(&String::from_utf8_lossy(&render.stderr), "cache"),
        (stored, stored)
    );
    // --no-cache: the render bakes on the device itself (its bake steps among its passes, its
    // progress on stderr), stores nothing, and draws the same frame.
    let untouched = folder.join("untouched-cache");
    let fresh = folder.join("fresh.png");
    let no_cache = Command::new(env!("CARGO_BIN_EXE_skylut"))
        .args([
            "render",
            "luts/earth.toml",
            "--no-cache",
            "--width",
            "32",
            "--height",
            "18",
            "--out",
        ])
        .arg(&fresh)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("SKYLUT_CACHE_DIR", &untouched)
        .output()
        .expect("run skylut");
    let stdout = String::from_utf8_lossy(&no_cache.stdout);
    assert!(
        no_cache.status.success(),
        "{}",
        String::from_utf8_lossy(&no_cache.stderr)
    );
    assert!(
        stdout.contains("--no-cache: not stored") && stdout.contains("single_scattering"),
        "{stdout}"
    );
    assert!(String::from_utf8_lossy(&no_cache.stderr).contains("bake: "));
    assert!(!untouched.exists(), "--no-cache wrote the cache");
    assert_eq!(
        common::Picture::open(&fresh).unwrap(),
        common::Picture::open(&png).unwrap(),
        "the frame from the device's own tables and from the cached set"
    );
    let _ = std::fs::remove_dir_all(&folder);
}

#[test]
fn bake_rebake_runs_every_step_twice_and_reports_each_bake() {
    let folder = std::env::temp_dir().join(format!("skylut-cli-rebake-{}", std::process::id()));
    let output = Command::new(env!("CARGO_BIN_EXE_skylut"))
        .args([
            "bake",
            "luts/earth.toml",
            "--slices-per-step",
            "2",
            "--rebake",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("SKYLUT_CACHE_DIR", &folder)
        .output()
        .expect("run skylut");
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    // Two bakes, the second after "re-bake:", each with every step (the aerosol moved re-bakes
    // the transmittance and all after it), each summed up with its step count and longest step.
    let counts: Vec<&str> = stdout
        .lines()
        .filter_map(|line| {
            line.split_once(" steps, the longest ")
                .map(|(count, _)| count)
        })
        .collect();
    assert_eq!(counts.len(), 2, "{stdout}");
    assert_eq!(counts[0], counts[1], "{stdout}");
    let rebake = stdout
        .find("re-bake: the scene's own atmosphere")
        .unwrap_or_else(|| panic!("{stdout}"));
    assert!(
        stdout[rebake..].contains("transmittance (rows 0–")
            && stdout[rebake..].contains("every texel finite and non-negative"),
        "{stdout}"
    );
    let _ = std::fs::remove_dir_all(&folder);
}

/// `render --frames N` draws the frame N times and prints the steady frames' medians: one line
/// per pass of the frame in the first frame's layout (what `frames_side_by_side.sh` of
/// shared/peers/bruneton parses) and the frame's sum, every time positive; the sum is the
/// passes' (the medians of a sum and of its parts need not add up, so within a factor); 0
/// frames refused.
#[test]
fn render_frames_prints_the_steady_frames_medians() {
    if common::gpu_context().is_none() {
        return;
    }
    let folder = common::scratch("cli", "render-frames");
    std::fs::create_dir_all(&folder).unwrap();
    let out = folder.join("frame.png");
    let render = |frames: &str| {
        skylut(&[
            "render",
            "luts/earth.toml",
            "--width",
            "48",
            "--height",
            "27",
            "--frames",
            frames,
            "--out",
            out.to_str().unwrap(),
        ])
    };
    let output = render("4");
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let steady = stdout
        .split("steady frames: 3 after the first")
        .nth(1)
        .unwrap_or_else(|| panic!("no steady frames: {stdout}"));
    // "  steady (median of 3)  PASS  12.34 ms  [source]", as the first frame's pass lines.
    let milliseconds = |label: &str| -> f64 {
        let line = steady
            .lines()
            .find(|line| line.contains("steady (median of 3)") && line.contains(label))
            .unwrap_or_else(|| panic!("no {label}: {steady}"));
        assert!(line.trim_end().ends_with(']'), "{line}");
        let fields: Vec<&str> = line.split_whitespace().collect();
        let at = fields.iter().position(|field| *field == label).unwrap();
        fields[at + 1].parse().unwrap()
    };
    let passes: Vec<f64> = ["render_march", "render_shade", "tonemap"]
        .iter()
        .map(|label| milliseconds(label))
        .collect();
    let frame: f64 = steady
        .split("steady frame: median ")
        .nth(1)
        .and_then(|rest| rest.split_whitespace().next())
        .unwrap_or_else(|| panic!("no steady frame line: {steady}"))
        .parse()
        .unwrap();
    assert!(passes.iter().all(|&ms| ms > 0.0) && frame > 0.0, "{steady}");
    let sum: f64 = passes.iter().sum();
    assert!(
        frame > 0.5 * sum && frame < 2.0 * sum,
        "{frame} against {sum}: {steady}"
    );
    assert!(out.exists());
    let refused = render("0");
    assert_eq!(refused.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&refused.stderr).contains("--frames 0"));
    let _ = std::fs::remove_dir_all(&folder);
}

/// `bench --only frame` runs the shared Bruneton frame harness (too slow and too dependent on his
/// build for the suite; docs/bench/frame/ holds a run): zero rounds are refused naming --runs,
/// before any harness or GPU is looked for.
#[test]
fn bench_only_frame_refuses_zero_rounds() {
    let output = skylut(&["bench", "--only", "frame", "--runs", "0"]);
    assert_eq!(output.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&output.stderr).contains("--runs 0"),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
}

#[test]
fn render_writes_png_and_exr_and_reuses_cached_tables() {
    let folder = std::env::temp_dir().join(format!("skylut-cli-render-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&folder);
    std::fs::create_dir_all(&folder).unwrap();
    let cache = folder.join("cache");
    let render = |out: &std::path::Path, extra: &[&str]| {
        let mut args = vec![
            "render",
            "luts/earth.toml",
            "--out",
            out.to_str().unwrap(),
            "--width",
            "64",
            "--height",
            "36",
            "--sun-zenith-deg",
            "80",
        ];
        args.extend_from_slice(extra);
        Command::new(env!("CARGO_BIN_EXE_skylut"))
            .args(&args)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .env("SKYLUT_CACHE_DIR", &cache)
            .output()
            .expect("run skylut")
    };
    let png = folder.join("frame.png");
    let first = render(&png, &[]);
    let stdout = String::from_utf8_lossy(&first.stdout);
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    assert!(
        stdout.contains("tables: baked")
            && stdout.contains("render_shade")
            && stdout.contains("tonemap"),
        "prints the passes: {stdout}"
    );
    let image = common::Picture::open(&png).expect("a PNG");
    assert_eq!((image.width(), image.height()), (64, 36));
    // The same scene again: tables from the cache, and the same frame.
    let again = folder.join("again.png");
    let second = render(&again, &[]);
    assert!(
        String::from_utf8_lossy(&second.stdout).contains("tables: from the cache"),
        "{}",
        String::from_utf8_lossy(&second.stdout)
    );
    assert_eq!(common::Picture::open(&again).unwrap(), image);
    // Linear EXR: radiance in RGB, coverage in A (opaque), the distance in Z (metres, +∞ for
    // the sky); the top row is sky, the bottom terrain.
    let exr_path = folder.join("frame.exr");
    assert!(render(&exr_path, &["--view-zenith-deg", "90"])
        .status
        .success());
    let channel = |name: &str| common::frame_exr_channel(&exr_path, name);
    let ((width, blue), (_, alpha), (_, depth)) = (channel("B"), channel("A"), channel("Z"));
    assert_eq!((width, depth.len()), (64, 64 * 36));
    assert!(alpha.iter().all(|&coverage| coverage == 1.0));
    assert!(
        depth[32] == f32::INFINITY && blue[32] > 0.0,
        "sky at the top: Z {} B {}",
        depth[32],
        blue[32]
    );
    let bottom = depth[64 * 35 + 32];
    assert!(
        bottom.is_finite() && bottom > 1.0 && bottom < 1e6,
        "a surface at the bottom, metres away: {bottom}"
    );
    // Bad output names and bad overrides are refused with the accepted values.
    let bad = render(&folder.join("frame.jpg"), &[]);
    assert_eq!(bad.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&bad.stderr).contains(".png"),
        "{}",
        String::from_utf8_lossy(&bad.stderr)
    );
    // Refused before any GPU work: no adapter line, nothing baked or rendered.
    assert!(
        !String::from_utf8_lossy(&bad.stdout).contains("adapter:"),
        "{}",
        String::from_utf8_lossy(&bad.stdout)
    );
    let bad = render(&png, &["--fov-deg", "0"]);
    assert!(
        String::from_utf8_lossy(&bad.stderr).contains("--fov-deg 0: accepted"),
        "{}",
        String::from_utf8_lossy(&bad.stderr)
    );
    assert!(!folder.join("frame.jpg").exists());
    let _ = std::fs::remove_dir_all(&folder);
}

#[test]
fn the_default_run_without_a_display_shows_a_fast_picture_then_bakes_the_scenes_own_with_progress()
{
    // `cargo run --release` on a fresh machine without a display: the self-test, a picture from
    // the fast preset's tables, then the default scene's own bake with its progress on stderr.
    // The test stops the run there (the rest, half a minute of bake and a second frame, is what
    // CI's own `cargo run --release` does in full).
    use std::io::BufRead;
    let folder = common::scratch("cli", "default-run");
    std::fs::create_dir_all(&folder).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_skylut"))
        .current_dir(&folder)
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .env_remove("SKYLUT_HEADLESS")
        .env("SKYLUT_CACHE_DIR", folder.join("cache"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("run skylut");
    let stderr = child.stderr.take().unwrap();
    let (sender, progress) = std::sync::mpsc::channel();
    let reader = std::thread::spawn(move || {
        for line in std::io::BufReader::new(stderr)
            .lines()
            .map_while(Result::ok)
        {
            if sender.send(line).is_err() {
                break;
            }
        }
    });
    let mut stdout_lines = Vec::new();
    for line in std::io::BufReader::new(child.stdout.take().unwrap())
        .lines()
        .map_while(Result::ok)
    {
        let first_picture = line.starts_with("first picture (fast tables)");
        stdout_lines.push(line);
        if first_picture {
            break;
        }
    }
    let stdout = stdout_lines.join("\n");
    let self_test = stdout.find("GPU self-test passed").expect(&stdout);
    let first = stdout
        .find("first picture (fast tables)")
        .unwrap_or_else(|| panic!("no first picture before the output ended: {stdout}"));
    assert!(self_test < first, "{stdout}");
    // The picture is there, sky blue at the top, while the scene's own tables bake.
    let picture = common::Picture::open(folder.join("out/skylut-default.png")).expect("the frame");
    let sky = picture.get_pixel(picture.width() / 2, 2);
    assert!(sky[2] > sky[0] + 30, "sky at the top: {sky:?}");
    // The fast bake's last line (its whole count), then a line of the scene's own bake still
    // under way (a plain line every 5 s: stderr is a pipe here).
    let mut lines = Vec::new();
    let mut fast_bake_done = false;
    let under_way = loop {
        let Ok(line) = progress.recv() else {
            break None;
        };
        lines.push(line.clone());
        let Some((done, total)) = line
            .strip_prefix("bake: ")
            .filter(|rest| rest.contains(" steps, "))
            .and_then(|rest| rest.split(' ').next())
            .and_then(|count| count.split_once('/'))
        else {
            continue;
        };
        if done == total {
            fast_bake_done = true;
        } else if fast_bake_done {
            break Some(line);
        }
    };
    let _ = child.kill();
    let _ = child.wait();
    drop(progress);
    let _ = reader.join();
    assert!(
        under_way.is_some(),
        "no progress of the second bake after the first one's end: {lines:?}"
    );
    let _ = std::fs::remove_dir_all(&folder);
}

#[test]
fn view_without_a_display_says_so() {
    // Without XDG_RUNTIME_DIR too (a container, a CI job): skylut makes a private runtime folder
    // for the window system, which then prints no error of its own, and removes it at exit.
    let child = Command::new(env!("CARGO_BIN_EXE_skylut"))
        .args(["view", "luts/earth.toml"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .env_remove("XDG_RUNTIME_DIR")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("run skylut");
    let runtime_folder = std::env::temp_dir().join(format!("skylut-runtime-{}", child.id()));
    let output = child.wait_with_output().unwrap();
    assert_eq!(output.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("window system") && !stderr.contains("panicked"),
        "{stderr}"
    );
    assert!(
        !stderr.contains("XDG_RUNTIME_DIR"),
        "the window system complained about its runtime folder: {stderr}"
    );
    assert!(
        !runtime_folder.exists(),
        "{} was left behind",
        runtime_folder.display()
    );
    // A screenshot without --frames is refused by the argument parser.
    let output = skylut(&["view", "--screenshot", "x.png"]);
    assert_eq!(output.status.code(), Some(2));
}

#[test]
fn unwritable_outputs_and_corrupt_tables_give_clear_errors() {
    // An output folder that cannot exist: a clear error, status 1, no panic.
    let blocked = std::env::temp_dir().join(format!("skylut-blocked-{}", std::process::id()));
    std::fs::write(&blocked, b"a file, not a folder").unwrap();
    let inside = blocked.join("tables");
    let output = skylut(&["bake", "luts/earth.toml", "--out", inside.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("cannot create the folder") && !stderr.contains("panicked"),
        "{stderr}"
    );
    let frame = blocked.join("frame.png");
    let output = Command::new(env!("CARGO_BIN_EXE_skylut"))
        .args([
            "render",
            "luts/earth.toml",
            "--out",
            frame.to_str().unwrap(),
            "--width",
            "16",
            "--height",
            "9",
            "--tables",
            "luts/earth",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("cannot write")
            && stderr.contains("frame.png")
            && !stderr.contains("panicked"),
        "{stderr}"
    );
    // A corrupt table file given to diff names the file, and exits 2: it could not compare.
    let corrupt = std::env::temp_dir().join(format!("skylut-corrupt-{}.exr", std::process::id()));
    let bytes = std::fs::read("luts/earth/irradiance.exr").unwrap();
    std::fs::write(&corrupt, &bytes[..bytes.len() - 100]).unwrap();
    let output = skylut(&[
        "diff",
        corrupt.to_str().unwrap(),
        "luts/earth/irradiance.exr",
    ]);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains(corrupt.file_name().unwrap().to_str().unwrap())
            && !stderr.contains("panicked"),
        "{stderr}"
    );
    let _ = std::fs::remove_file(&blocked);
    let _ = std::fs::remove_file(&corrupt);
}

#[test]
fn bench_quick_writes_the_csv_the_report_and_the_plot() {
    let folder = std::env::temp_dir().join(format!("skylut-cli-bench-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&folder);
    let (computing, cache) = common::shared_reference_cache();
    let output = skylut(&[
        "bench",
        "--quick",
        "--runs",
        "1",
        "--width",
        "64",
        "--height",
        "36",
        "--out",
        folder.to_str().unwrap(),
        "--cache",
        cache.to_str().unwrap(),
    ]);
    drop(computing);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    // Standard error is a pipe here, so the bars are plain lines, each part's last one its
    // whole count.
    let stderr = String::from_utf8_lossy(&output.stderr);
    for (part, unit) in [
        ("sweep", "bakes"),
        ("techniques", "techniques"),
        ("aerial perspective", "techniques"),
    ] {
        let last = stderr
            .lines()
            .rfind(|line| line.starts_with(&format!("{part}: ")))
            .unwrap_or_else(|| panic!("no progress line of the {part}: {stderr}"));
        let count = last[part.len() + 2..].split(' ').next().unwrap();
        let (done, total) = count.split_once('/').unwrap();
        assert!(
            done == total && last.contains(&format!(" {unit}, ")),
            "{last}"
        );
    }
    let csv = std::fs::read_to_string(folder.join("results.csv")).unwrap();
    assert!(
        csv.starts_with("configuration,knob,technique,orders,"),
        "{csv}"
    );
    assert!(csv.lines().count() > 5, "{csv}");
    let report = std::fs::read_to_string(folder.join("report.md")).unwrap();
    assert!(
        report.contains("## The Pareto front")
            && report.contains("## Presets the front suggests")
            && report.contains("(c) march, 32 steps, Ψ"),
        "{report}"
    );
    assert!(
        csv.contains("\"march-transfer\"") && csv.contains("\"nested-samples\""),
        "{csv}"
    );
    for name in ["accuracy_vs_time.png", "techniques.png"] {
        let plot = common::Picture::open(folder.join(name)).expect("a PNG");
        assert_eq!((plot.width(), plot.height()), (1200, 800));
    }
    // The main reference, the aerial rays' and, where the shared spectra exist, the
    // 40-wavelength one.
    // (In the --cache folder, which the tiny sweep of bench.rs shares, and which starts as the
    // committed fixture of the same three sets: none was added.)
    let references = std::fs::read_dir(&cache).unwrap().count();
    assert!(references == 3, "{references} reference files");
    assert!(!folder.join("reference-cache").exists(), "--cache ignored");
    assert!(
        report.contains("## Aerial perspective")
            && csv.contains("\"aerial-volume\"")
            && csv.contains("\"bruneton-4d-to-point\""),
        "{report}"
    );
    // Bad options are named, with the accepted range.
    let bad = skylut(&[
        "bench",
        "--quick",
        "--accuracy",
        "7",
        "--out",
        folder.to_str().unwrap(),
    ]);
    assert_eq!(bad.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&bad.stderr).contains("--accuracy 7: accepted: 0 to 3"),
        "{}",
        String::from_utf8_lossy(&bad.stderr)
    );
    let both = skylut(&[
        "bench",
        "--quick",
        "--spectral-only",
        "--techniques-only",
        "--out",
        folder.to_str().unwrap(),
    ]);
    assert!(
        !both.status.success()
            && String::from_utf8_lossy(&both.stderr).contains("--techniques-only"),
        "{}",
        String::from_utf8_lossy(&both.stderr)
    );
    let ignored = skylut(&[
        "bench",
        "--quick",
        "--techniques-only",
        "--wavelengths",
        "16",
        "--out",
        folder.to_str().unwrap(),
    ]);
    assert!(
        !ignored.status.success()
            && String::from_utf8_lossy(&ignored.stderr).contains("--wavelengths"),
        "{}",
        String::from_utf8_lossy(&ignored.stderr)
    );
    let only_and_techniques = skylut(&[
        "bench",
        "--quick",
        "--only",
        "precision",
        "--techniques-only",
        "--out",
        folder.to_str().unwrap(),
    ]);
    assert!(
        !only_and_techniques.status.success()
            && String::from_utf8_lossy(&only_and_techniques.stderr).contains("--only"),
        "{}",
        String::from_utf8_lossy(&only_and_techniques.stderr)
    );
    let _ = std::fs::remove_dir_all(&folder);
}

#[test]
fn quality_presets_set_the_bake_tables() {
    let explain = |args: &[&str]| {
        let output = skylut(args);
        assert!(
            output.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&output.stderr)
        );
        String::from_utf8(output.stdout).unwrap()
    };
    let fast = explain(&["explain", "--quality", "fast"]);
    assert!(
        fast.contains("density_directions = 4")
            && fast.contains("scattering_size = [8, 16, 64, 16]"),
        "{fast}"
    );
    let reference = explain(&["explain", "--quality", "reference-grade"]);
    assert!(
        reference.contains("scattering_samples = 100")
            && reference.contains("scattering_orders = \"auto\"")
            && reference.contains("orders_tolerance = 0.0005"),
        "{reference}"
    );
    // Balanced is the default bake.
    assert_eq!(
        explain(&["explain", "--quality", "balanced"]),
        explain(&["explain"])
    );
    let bad = skylut(&["explain", "--quality", "ultra"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("reference-grade"));
}

#[test]
fn a_closed_pipe_ends_the_command_line_quietly() {
    // `skylut explain | head -1`: the reader goes away before the output is written.
    let mut child = Command::new(env!("CARGO_BIN_EXE_skylut"))
        .arg("explain")
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("run skylut");
    drop(child.stdout.take());
    let output = child.wait_with_output().expect("skylut ends");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        !stderr.contains("panicked") && output.status.code() != Some(101),
        "{:?}: {stderr}",
        output.status
    );
}

#[test]
fn bake_format_bruneton_writes_his_files_and_refuses_a_warped_mapping_before_the_gpu() {
    let folder = common::scratch("cli", "bruneton");
    let out = folder.join("bruneton");
    let output = skylut(&[
        "bake",
        "luts/earth.toml",
        "--out",
        out.to_str().unwrap(),
        "--format",
        "bruneton",
    ]);
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    for file in [
        "transmittance.bin",
        "scattering.bin",
        "single_mie_scattering.bin",
        "higher_order_scattering.bin",
        "irradiance.bin",
        "bruneton.json",
    ] {
        assert!(stdout.contains(file), "{file} not reported: {stdout}");
    }
    // The small golden sizes are not the ones three-geospatial compiles in: a note says so.
    assert!(
        String::from_utf8_lossy(&output.stderr).contains("constants.h"),
        "no note on the sizes"
    );
    // The same texels as the library's conversion of the golden set of this scene (lavapipe
    // bakes it bit for bit; another adapter within the golden's tolerance).
    let golden = skylut::lut::files::import(&common::repository("luts/earth")).unwrap();
    let reference = folder.join("from-golden");
    skylut::lut::bruneton::export(&golden, Default::default(), &reference).unwrap();
    // The transmittance in f32 (the command's default, as Bruneton's model), the rest in f16.
    assert!(stdout.contains("RGBA f32 little-endian"), "{stdout}");
    for (file, precision) in [
        ("scattering.bin", skylut::scene::Precision::F16),
        ("irradiance.bin", skylut::scene::Precision::F16),
        ("transmittance.bin", skylut::scene::Precision::F32),
    ] {
        let fresh =
            skylut::lut::bruneton::decode(&std::fs::read(out.join(file)).unwrap(), precision);
        let expected =
            skylut::lut::bruneton::decode(&std::fs::read(reference.join(file)).unwrap(), precision);
        assert_eq!(fresh.len(), expected.len(), "{file}");
        for (a, b) in fresh.iter().zip(&expected) {
            for c in 0..4 {
                assert!(
                    (a[c] - b[c]).abs() <= 2e-3 * b[c].abs() + 1e-6,
                    "{file}: {a:?} against {b:?}"
                );
            }
        }
    }
    // A μ-warped mapping is refused naming the field, before the GPU starts (no adapter line),
    // and nothing is written.
    let scene = folder.join("warped.toml");
    std::fs::write(
        &scene,
        "[atmosphere]\npreset = \"earth\"\n[bake]\nmu_warp = 2.0\n",
    )
    .unwrap();
    let refused_out = folder.join("refused");
    let output = skylut(&[
        "bake",
        scene.to_str().unwrap(),
        "--out",
        refused_out.to_str().unwrap(),
        "--format",
        "bruneton",
    ]);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("bake.mu_warp = 2"), "{stderr}");
    assert!(
        !String::from_utf8_lossy(&output.stdout).contains("adapter:"),
        "refused after the GPU started"
    );
    assert!(!refused_out.exists());
    // --format needs --out.
    let output = skylut(&["bake", "luts/earth.toml", "--format", "bruneton"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&output.stderr).contains("--out"));
    let _ = std::fs::remove_dir_all(&folder);
}

#[test]
fn soak_rebakes_with_flat_memory_and_reports_it_as_json() {
    if common::gpu_context().is_none() {
        return;
    }
    let folder = common::scratch("cli", "soak");
    std::fs::create_dir_all(&folder).unwrap();
    let scene = folder.join("small.toml");
    std::fs::write(
        &scene,
        "[atmosphere]\npreset = \"earth\"\n[render]\nwidth = 64\nheight = 36\n[bake]\ntransmittance_size = [32, 8]\nirradiance_size = [16, 4]\nscattering_size = [4, 8, 16, 4]\ndensity_directions = 4\n",
    )
    .unwrap();
    // Its own process, so that the resident memory is the soak's alone. A frame after each
    // re-bake: with the frame as a uniform, the frame's passes once kept 1.1 MiB of heap a frame
    // on lavapipe (docs/reliability.md). 200 re-bakes, so that the first 100 warm up (the
    // pipelines and the shading pass's variants compiled); 1,000 under `tools/test.sh --full`.
    let rebakes: u64 = if common::full_tests() { 1000 } else { 200 };
    let output = skylut(&[
        "soak",
        scene.to_str().unwrap(),
        "--rebakes",
        &rebakes.to_string(),
        "--frames",
        "--json",
    ]);
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let report: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(report["rebakes"], rebakes);
    // Sampled after the first bake and every 100 re-bakes; every bake timed.
    let samples: Vec<u64> = (0..=rebakes).step_by(100).collect();
    assert_eq!(report["sampled_at"], serde_json::json!(samples));
    assert_eq!(
        report["bake_ms"].as_array().unwrap().len() as u64,
        rebakes + 1
    );
    // The tables are the scene's again at the end: the same device bytes, though one re-bake in
    // ten allocated them anew at another size.
    let device = report["device_bytes"].as_array().unwrap();
    assert!(device[0].as_u64().unwrap() > 0);
    assert_eq!(device[0], device[samples.len() - 1]);
    if let Some(growth) = report["rss_growth_after_warm_up"].as_f64() {
        assert!(growth.abs() < 0.02, "resident memory grew by {growth}");
    }
    let _ = std::fs::remove_dir_all(&folder);
}
