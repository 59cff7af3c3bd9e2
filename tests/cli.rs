//! The `skylut` binary: exit statuses and messages, never a panic.

use std::path::Path;
use std::process::Command;

fn skylut(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_skylut")).args(args).current_dir(env!("CARGO_MANIFEST_DIR")).output().expect("run skylut")
}

#[test]
fn explain_prints_the_parsed_scene() {
    let output = skylut(&["explain", "tests/scenes/sunset-hazy.toml"]);
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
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
    ] {
        let path = Path::new("tests/scenes/invalid").join(file);
        let output = skylut(&["explain", path.to_str().unwrap()]);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(1), "{file}: {stderr}");
        assert!(stderr.contains(needle), "{file}: {stderr}");
        assert!(!stderr.contains("panicked"), "{file}: {stderr}");
    }
    let output = skylut(&["explain", "tests/scenes/no-such-file.toml"]);
    assert_eq!(output.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&output.stderr).contains("no-such-file.toml"));
}

#[test]
fn subcommands_not_built_yet_say_so_and_exit_2() {
    for args in [vec!["view"], vec!["render", "--out", "x.png"], vec!["bench"], vec!["diff", "a", "b"]] {
        let output = skylut(&args);
        assert_eq!(output.status.code(), Some(2), "{args:?}");
        assert!(String::from_utf8_lossy(&output.stderr).contains("not built yet"), "{args:?}");
    }
}

#[test]
fn every_subcommand_has_help() {
    for subcommand in ["view", "render", "bake", "diff", "query", "bench", "explain", "adapter"] {
        let output = skylut(&[subcommand, "--help"]);
        assert!(output.status.success(), "{subcommand}");
        assert!(!output.stdout.is_empty());
    }
}
