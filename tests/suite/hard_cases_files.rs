//! Bad input gets a clear error (tests/HARD_CASES.md): every atmosphere and scene field out of
//! its range, malformed TOML, corrupt, truncated, oversized and mixed table sets given to import
//! and to `skylut diff`, an export killed half-way. And the fuzz targets' bodies
//! (`skylut::fuzzing`) on random bytes and on mutated real files: none may panic.
#![cfg(feature = "cli")]

use crate::common;

use proptest::prelude::*;
use skylut::fuzzing;
use skylut::lut::files;
use std::path::PathBuf;
use std::process::Command;

use common::{import_error, repository};

fn scratch(name: &str) -> PathBuf {
    common::scratch("hard-files", name)
}

fn skylut(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_skylut"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run skylut")
}

/// Runs `skylut explain` on `text`, written as `name` in a folder of its own (two tests call this
/// at once, so no call may clear another's folder), and returns its status and standard error.
fn explain(text: &str, name: &str) -> (Option<i32>, String) {
    let folder = scratch(&format!("scene-{name}"));
    std::fs::create_dir_all(&folder).unwrap();
    let path = folder.join(name);
    std::fs::write(&path, text).unwrap();
    let output = skylut(&["explain", path.to_str().unwrap()]);
    let _ = std::fs::remove_dir_all(&folder);
    (
        output.status.code(),
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

/// Each field out of its range, in a scene file: status 1, the field named with what is accepted
/// (and the line), no panic.
#[test]
fn every_field_out_of_range_is_named_with_its_accepted_range() {
    let cases: [(&str, &str, &str); 25] = [
        ("[atmosphere]\nbottom_radius_m = -1.0\n", "atmosphere.bottom_radius_m", "accepted"),
        ("[atmosphere]\nbottom_radius_m = 1e13\ntop_radius_m = 2e13\n", "atmosphere.bottom_radius_m", "accepted"),
        ("[atmosphere]\ntop_radius_m = 6360000.0\n", "atmosphere.top_radius_m", "greater than bottom_radius_m"),
        ("[atmosphere]\nground_albedo = [0.1, 1.5, 0.1]\n", "atmosphere.ground_albedo[1]", "accepted: in [0, 1]"),
        ("[atmosphere]\nground_albedo = [0.1, 0.1]\n", "atmosphere.ground_albedo", "exactly 3 values"),
        ("[atmosphere]\nsolar_irradiance = [1.0, -1.0, 1.0]\n", "atmosphere.solar_irradiance[1]", "accepted"),
        ("[atmosphere]\nsun_angular_radius_rad = 2.0\n", "atmosphere.sun_angular_radius_rad", "(0, π/2)"),
        ("[atmosphere]\nwavelengths_nm = [680.0, 0.0, 440.0]\n", "atmosphere.wavelengths_nm[1]", "> 0 nm"),
        ("[atmosphere]\nturbidity = 0.5\n", "atmosphere.turbidity", "accepted"),
        ("[atmosphere]\nrayleigh_scale = -1.0\n", "atmosphere.rayleigh_scale", "accepted"),
        ("[atmosphere]\nmie_g = 1.0\n", "atmosphere.mie_g", "-1 < g < 1"),
        ("[atmosphere]\n[[atmosphere.constituents]]\nname = \"dust\"\nscattering_per_m = [1e-5, -1e-5, 1e-5]\nprofile = { kind = \"constant\" }\n", "atmosphere.constituents[0].scattering_per_m[1]", "accepted"),
        ("[atmosphere]\n[[atmosphere.constituents]]\nname = \"dust\"\nprofile = { kind = \"exponential\", scale_height_m = -5.0 }\n", "scale_height_m", "accepted"),
        ("[atmosphere]\n[[atmosphere.constituents]]\nname = \"dust\"\nprofile = { kind = \"layers\", layers = [{ width_m = -1.0, constant_term = 1.0 }, { constant_term = 1.0 }] }\n", "atmosphere.constituents[0].profile.layers[0].width_m", "accepted"),
        ("[camera]\naltitude_m = 1e13\n", "camera.altitude_m", "accepted"),
        ("[camera]\nfov_deg = 0.0\n", "camera.fov_deg", "accepted"),
        ("[sun]\nzenith_deg = 181.0\n", "sun.zenith_deg", "accepted"),
        ("[terrain]\noctaves = 0\n", "terrain.octaves", "accepted"),
        ("[render]\nwidth = 0\n", "render.width", "accepted"),
        ("[render]\nheight = 100000\n", "render.height", "accepted"),
        ("[bake]\nscattering_orders = 0\n", "bake.scattering_orders", "accepted"),
        ("[bake]\nscattering_size = [8, 32, 127, 32]\n", "bake.scattering_size[2]", "even"),
        ("[bake]\ntransmittance_size = [1, 64]\n", "bake.transmittance_size[0]", "accepted"),
        ("[bake]\nmax_sun_zenith_deg = 45.0\n", "bake.max_sun_zenith_deg", "accepted"),
        ("[bake]\nmu_warp = -1.0\n", "bake.mu_warp", "accepted"),
    ];
    for (index, (text, field, accepted)) in cases.iter().enumerate() {
        let (status, stderr) = explain(text, &format!("range-{index}.toml"));
        assert_eq!(status, Some(1), "{text}: {stderr}");
        assert!(
            stderr.contains(field) && stderr.contains(accepted),
            "{text}: the message should name {field} and say {accepted:?}: {stderr}"
        );
        assert!(!stderr.contains("panicked"), "{text}: {stderr}");
    }
}

/// Malformed TOML: a syntax error, a wrong type, a duplicate key, an unknown key in every
/// section, and the default scene cut at every 1/20 of its length: status 1 with the file and
/// line, or a valid scene; never a panic.
#[test]
fn malformed_scene_files_name_the_file_and_line() {
    let cases = [
        ("[atmosphere\npreset = \"earth\"\n", 1, "unclosed table"),
        ("[sun]\nzenith_deg = \"high\"\n", 2, "expected f64"),
        (
            "[sun]\nzenith_deg = 30.0\nzenith_deg = 40.0\n",
            3,
            "duplicate key",
        ),
        ("[atmosphere]\npreset = \"venus\"\n", 2, "venus"),
        ("[camera]\nzoom = 2\n", 2, "unknown field `zoom`"),
        ("[effects]\nclouds = true\n", 2, "unknown field `clouds`"),
        ("[terrain]\nheight = 3\n", 2, "unknown field `height`"),
        ("[render]\ngamma = 2.2\n", 2, "unknown field `gamma`"),
        ("[bake]\nquality = \"high\"\n", 2, "unknown field `quality`"),
        ("[weather]\nrain = true\n", 1, "unknown field `weather`"),
    ];
    for (index, (text, line, needle)) in cases.iter().enumerate() {
        let name = format!("malformed-{index}.toml");
        let (status, stderr) = explain(text, &name);
        assert_eq!(status, Some(1), "{text}: {stderr}");
        assert!(
            stderr.contains(&format!("{name}:{line}:")) && stderr.contains(needle),
            "{text}: should name {name}:{line}: and say {needle:?}: {stderr}"
        );
        assert!(!stderr.contains("panicked"), "{text}: {stderr}");
    }
    let full = std::fs::read_to_string(repository("tests/scenes/sunset-hazy.toml")).unwrap();
    for twentieth in 1..20 {
        let cut = full
            .char_indices()
            .map(|(index, _)| index)
            .find(|&index| index >= full.len() * twentieth / 20)
            .unwrap_or(full.len());
        let (status, stderr) = explain(&full[..cut], &format!("cut-{twentieth}.toml"));
        assert!(
            status == Some(0)
                || (status == Some(1) && stderr.contains(&format!("cut-{twentieth}.toml"))),
            "cut at {cut}: {status:?} {stderr}"
        );
        assert!(!stderr.contains("panicked"), "cut at {cut}: {stderr}");
    }
}

fn copy_of(set: &str, name: &str) -> PathBuf {
    common::copy_of_set(set, scratch(name))
}

/// Sets that must not load, each with the cause named, through import and through `skylut diff`
/// (status 1): a flipped byte inside a table (its checksum), a table file missing, a manifest cut
/// short, a manifest that points outside its folder, a manifest whose sizes overflow, and a table
/// whose header declares 10¹² pixels (refused before any pixel is allocated).
#[test]
fn corrupt_sets_are_refused_with_the_cause_named() {
    let flipped = copy_of("luts/earth", "flipped");
    let mut bytes = std::fs::read(flipped.join("multiple.exr")).unwrap();
    let middle = bytes.len() / 2;
    bytes[middle] ^= 0x40;
    std::fs::write(flipped.join("multiple.exr"), &bytes).unwrap();
    let error = import_error(&flipped);
    assert!(
        error.contains("multiple.exr") && error.contains("checksum"),
        "{error}"
    );

    let missing = copy_of("luts/earth", "missing");
    std::fs::remove_file(missing.join("irradiance.exr")).unwrap();
    let error = import_error(&missing);
    assert!(
        error.contains("irradiance.exr") && error.contains("cannot read"),
        "{error}"
    );

    let cut = copy_of("luts/earth", "cut-manifest");
    let manifest = std::fs::read_to_string(cut.join("manifest.json")).unwrap();
    std::fs::write(cut.join("manifest.json"), &manifest[..manifest.len() / 3]).unwrap();
    let error = import_error(&cut);
    assert!(
        error.contains("manifest.json") && error.contains("not a skylut manifest"),
        "{error}"
    );

    let escaping = copy_of("luts/earth", "escaping");
    std::fs::write(
        escaping.join("manifest.json"),
        manifest.replacen(
            "\"file\": \"transmittance.exr\"",
            "\"file\": \"../transmittance.exr\"",
            1,
        ),
    )
    .unwrap();
    let error = import_error(&escaping);
    assert!(
        error.contains("../transmittance.exr") && error.contains("inside the set's folder"),
        "{error}"
    );

    let huge = copy_of("luts/earth", "huge-sizes");
    let mut value: serde_json::Value = serde_json::from_str(&manifest).unwrap();
    value["lut"]["mapping"]["scattering_size"] = serde_json::json!([4096, 4096, 4096, 4096]);
    std::fs::write(
        huge.join("manifest.json"),
        serde_json::to_string(&value).unwrap(),
    )
    .unwrap();
    let error = import_error(&huge);
    assert!(
        error.contains("lut.mapping.scattering_size")
            && error.contains(&files::MAX_TABLE_TEXELS.to_string()),
        "{error}"
    );

    let warped = copy_of("luts/earth", "negative-warp");
    let mut value: serde_json::Value = serde_json::from_str(&manifest).unwrap();
    value["lut"]["mapping"]["mu_warp"] = serde_json::json!(-1.0);
    std::fs::write(
        warped.join("manifest.json"),
        serde_json::to_string(&value).unwrap(),
    )
    .unwrap();
    let error = import_error(&warped);
    assert!(
        error.contains("lut.mapping.mu_warp") && error.contains("[0, 1000]"),
        "{error}"
    );

    // A header that declares 10⁶ × 10⁶ pixels: the dataWindow box (four i32: x_min, y_min,
    // x_max, y_max) rewritten in a real file.
    let original = std::fs::read(repository("luts/earth/transmittance.exr")).unwrap();
    let oversized = with_data_window(&original, 999_999, 999_999);
    let error = format!(
        "{:#}",
        files::decode_table(&oversized).expect_err("an oversized header is refused")
    );
    assert!(
        error.contains("1000000 × 1000000") && error.contains("at most"),
        "{error}"
    );
    let path = scratch("oversized.exr");
    std::fs::write(&path, &oversized).unwrap();
    // diff exits 2 where it cannot compare (1 is "over tolerance").
    let output = skylut(&[
        "diff",
        path.to_str().unwrap(),
        "luts/earth/transmittance.exr",
    ]);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("oversized.exr")
            && stderr.contains("at most")
            && !stderr.contains("panicked"),
        "{stderr}"
    );

    for folder in [&flipped, &missing, &cut, &escaping, &huge, &warped] {
        let output = skylut(&["diff", folder.to_str().unwrap(), "luts/earth"]);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(
            output.status.code(),
            Some(2),
            "{}: {stderr}",
            folder.display()
        );
        assert!(!stderr.contains("panicked"), "{stderr}");
        let _ = std::fs::remove_dir_all(folder);
    }
    let _ = std::fs::remove_file(&path);
}

/// `bytes` of an EXR file with its dataWindow attribute set to (0, 0) – (x_max, y_max).
fn with_data_window(bytes: &[u8], x_max: i32, y_max: i32) -> Vec<u8> {
    let name = b"dataWindow\0box2i\0";
    let at = bytes
        .windows(name.len())
        .position(|window| window == name)
        .expect("a dataWindow attribute");
    let values = at + name.len() + 4; // after the attribute's size (i32)
    let mut patched = bytes.to_vec();
    for (index, value) in [0i32, 0, x_max, y_max].iter().enumerate() {
        patched[values + 4 * index..values + 4 * index + 4].copy_from_slice(&value.to_le_bytes());
    }
    patched
}

/// An export killed half-way never leaves a partial file nor a set that loads mixed: with each
/// file held for 300 ms between being written and renamed (`SKYLUT_TEST_WRITE_PAUSE_MS`), the
/// Mars bake is killed while it exports over an Earth set. Every file is then whole, either
/// Earth's or Mars', with at least one of each; import refuses the mix, naming a file; and a
/// second, uninterrupted export over it gives the complete Mars set.
#[test]
fn an_export_killed_half_way_leaves_whole_files_and_a_set_that_refuses_to_load() {
    let Some(_context) = common::gpu_context() else {
        return;
    };
    let complete = scratch("mars-complete");
    let output = skylut(&[
        "bake",
        "luts/mars.toml",
        "--out",
        complete.to_str().unwrap(),
    ]);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let target = copy_of("luts/earth", "killed-export");
    let earth_folder = repository("luts/earth");
    let mut child = Command::new(env!("CARGO_BIN_EXE_skylut"))
        .args(["bake", "luts/mars.toml", "--out", target.to_str().unwrap()])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env(skylut::files::WRITE_PAUSE_ENV, "300")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("start skylut bake");
    // Wait until two tables have been renamed into place and a third is being written.
    let started = std::time::Instant::now();
    let renamed = |name: &str| {
        std::fs::read(target.join(name)).ok() != std::fs::read(earth_folder.join(name)).ok()
    };
    loop {
        let new_files = ["transmittance.exr", "irradiance.exr"]
            .iter()
            .filter(|name| renamed(name))
            .count();
        if new_files == 2 {
            break;
        }
        assert!(
            started.elapsed().as_secs() < 300,
            "the export never started"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().expect("kill the export");
    let _ = child.wait();
    let mut from_mars = 0;
    let mut from_earth = 0;
    for entry in std::fs::read_dir(&target).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if name.ends_with(".partial") {
            continue; // the interrupted temporary file: never read by import
        }
        let bytes = std::fs::read(&path).unwrap();
        if std::fs::read(complete.join(&name)).ok().as_ref() == Some(&bytes) {
            from_mars += 1;
        } else if std::fs::read(earth_folder.join(&name)).ok().as_ref() == Some(&bytes) {
            from_earth += 1;
        } else {
            panic!("{name} is neither Earth's nor Mars' file: a partial write");
        }
    }
    assert!(
        from_mars >= 2 && from_earth >= 1,
        "killed half-way: {from_mars} files from Mars, {from_earth} from Earth"
    );
    let error = import_error(&target);
    assert!(
        error.contains(".exr")
            && (error.contains("different exports") || error.contains("another bake")),
        "{error}"
    );
    let output = skylut(&["bake", "luts/mars.toml", "--out", target.to_str().unwrap()]);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let set = files::import(&target).expect("the second export loads");
    assert_eq!(
        set.provenance.atmosphere,
        files::import(&complete).unwrap().provenance.atmosphere
    );
    let _ = std::fs::remove_dir_all(&target);
    let _ = std::fs::remove_dir_all(&complete);
}

// ---------------------------------------------------------------------------------------------
// The fuzz targets' bodies on proptest's bytes: random, and real files mutated.

fn fuzz_cases() -> u32 {
    std::env::var("SKYLUT_STRESS_CASES")
        .ok()
        .and_then(|text| text.parse().ok())
        .unwrap_or(256)
}

/// A real file with up to 8 bytes overwritten, a run of bytes removed or the tail cut off.
fn mutated(original: Vec<u8>) -> impl Strategy<Value = Vec<u8>> {
    let length = original.len();
    (
        prop::collection::vec((0..length, any::<u8>()), 0..8),
        0..length,
        0..64usize,
        0..=length,
    )
        .prop_map(move |(writes, remove_at, remove_count, keep)| {
            let mut bytes = original.clone();
            for (position, value) in writes {
                bytes[position] = value;
            }
            let end = (remove_at + remove_count).min(bytes.len());
            bytes.drain(remove_at.min(end)..end);
            bytes.truncate(keep.max(1));
            bytes
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: fuzz_cases(), failure_persistence: None, rng_seed: proptest::test_runner::RngSeed::Fixed(0xF022), ..ProptestConfig::default() })]

    #[test]
    fn scene_parsing_never_panics_on_random_or_mutated_text(bytes in prop_oneof![
        prop::collection::vec(any::<u8>(), 0..512),
        "[a-z_\\[\\]=\". 0-9\n-]{0,400}".prop_map(String::into_bytes),
        mutated(std::fs::read(repository("tests/scenes/sunset-hazy.toml")).unwrap()),
        mutated(std::fs::read(repository("tests/scenes/custom-constituents.toml")).unwrap()),
    ]) {
        fuzzing::scene_file(&bytes);
    }

    #[test]
    fn table_decoding_never_panics_on_random_or_mutated_files(bytes in prop_oneof![
        prop::collection::vec(any::<u8>(), 0..2048),
        mutated(std::fs::read(repository("luts/earth/irradiance.exr")).unwrap()),
        mutated(std::fs::read(repository("luts/earth/transfer.exr")).unwrap()),
    ]) {
        fuzzing::table_file(&bytes);
    }

    #[test]
    fn manifest_checks_never_panic_on_random_or_mutated_manifests(bytes in prop_oneof![
        prop::collection::vec(any::<u8>(), 0..512),
        mutated(std::fs::read(repository("luts/earth/manifest.json")).unwrap()),
    ]) {
        fuzzing::manifest(&bytes);
    }
}

/// The fuzz targets accept the real files: the golden tables and manifest and every example
/// scene pass their own invariants (so the targets test something).
#[test]
fn the_fuzz_targets_accept_real_inputs() {
    for name in ["transmittance", "scattering", "irradiance", "transfer"] {
        let bytes = std::fs::read(repository(&format!("luts/earth/{name}.exr"))).unwrap();
        assert!(files::decode_table(&bytes).is_ok());
        fuzzing::table_file(&bytes);
    }
    let manifest = std::fs::read(repository("luts/earth/manifest.json")).unwrap();
    assert!(files::parse_manifest(std::str::from_utf8(&manifest).unwrap()).is_ok());
    fuzzing::manifest(&manifest);
    for entry in std::fs::read_dir(repository("tests/scenes")).unwrap() {
        let path = entry.unwrap().path();
        if path
            .extension()
            .is_some_and(|extension| extension == "toml")
        {
            fuzzing::scene_file(&std::fs::read(&path).unwrap());
        }
    }
}

/// The fuzz campaigns' corpora (`fuzz/corpus/TARGET.tar.xz`, written by `tools/fuzz.sh`) replayed
/// through the targets' bodies: every input a campaign kept, the ones that reached the deepest
/// paths among them, runs on every test run without a panic, so a change that breaks what a
/// campaign once passed fails here, without nightly or cargo-fuzz. Each corpus holds inputs that
/// parse as well as ones that do not (else the campaign never got past the parser's first
/// error).
#[test]
fn the_fuzz_corpora_replay_without_a_panic() {
    let corpora: [(&str, fn(&[u8]), fn(&[u8]) -> bool); 3] = [
        ("scene_file", fuzzing::scene_file, |bytes| {
            std::str::from_utf8(bytes)
                .is_ok_and(|text| skylut::scene::Scene::parse(text, "corpus.toml").is_ok())
        }),
        ("table_file", fuzzing::table_file, |bytes| {
            files::decode_table(bytes).is_ok()
        }),
        ("manifest", fuzzing::manifest, |bytes| {
            std::str::from_utf8(bytes).is_ok_and(|text| files::parse_manifest(text).is_ok())
        }),
    ];
    for (target, body, accepted) in corpora {
        let archive = repository(&format!("fuzz/corpus/{target}.tar.xz"));
        let unpacked = common::scratch("fuzz-corpus", target);
        std::fs::create_dir_all(&unpacked).unwrap();
        let status = Command::new("tar")
            .arg("-xJf")
            .arg(&archive)
            .arg("-C")
            .arg(&unpacked)
            .status()
            .unwrap_or_else(|error| {
                panic!("tar (with xz) is needed to unpack {archive:?}: {error}")
            });
        assert!(status.success(), "tar -xJf {archive:?} failed");
        let (mut inputs, mut parsed) = (0, 0);
        for entry in std::fs::read_dir(&unpacked).unwrap() {
            let bytes = std::fs::read(entry.unwrap().path()).unwrap();
            body(&bytes);
            inputs += 1;
            parsed += accepted(&bytes) as usize;
        }
        std::fs::remove_dir_all(&unpacked).unwrap();
        println!("{target}: {inputs} inputs replayed, {parsed} of them accepted by the parser");
        assert!(
            inputs >= 10,
            "{target}: only {inputs} inputs in {archive:?}"
        );
        assert!(
            parsed > 0 && parsed < inputs,
            "{target}: {parsed} of {inputs} inputs parse: a corpus of one kind only"
        );
    }
}
