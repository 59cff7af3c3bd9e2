#!/usr/bin/env bash
# Runs one cargo-fuzz target of fuzz/ (scene_file, table_file, manifest) for SECONDS, seeded
# with the project's real scene files, tables or manifests, and prints libFuzzer's final
# statistics (executions, crashes). Needs the nightly toolchain; installs cargo-fuzz if missing.
# Builds with debug assertions and without a sanitizer (the code under test is safe Rust; the
# targets look for panics, overflows and runaway allocations).
#   tools/fuzz.sh scene_file 600
set -euo pipefail
cd "$(dirname "$0")/.."
target="${1:?usage: tools/fuzz.sh scene_file|table_file|manifest SECONDS}"
seconds="${2:-600}"
command -v cargo-fuzz >/dev/null || cargo install cargo-fuzz --locked
corpus="$(mktemp -d)"
trap 'rm -rf "$corpus"' EXIT
case "$target" in
    scene_file) cp tests/scenes/*.toml "$corpus/"; cp luts/earth.toml "$corpus/golden-earth.toml" ;;
    table_file) cp luts/earth/transmittance.exr luts/earth/irradiance.exr luts/earth/transfer.exr "$corpus/" ;;
    manifest) cp luts/earth/manifest.json "$corpus/earth.json"; cp luts/mars/manifest.json "$corpus/mars.json" ;;
    *) echo "unknown target $target: scene_file, table_file or manifest" >&2; exit 2 ;;
esac
mkdir -p target/fuzz-artifacts
cargo +nightly fuzz run -s none -a "$target" "$corpus" -- \
    -max_total_time="$seconds" -rss_limit_mb=2048 -malloc_limit_mb=1024 -print_final_stats=1 \
    -artifact_prefix="target/fuzz-artifacts/$target-"
