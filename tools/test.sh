#!/usr/bin/env bash
# Runs every test of skylut. Where wgpu finds no GPU adapter and apt is available, installs
# Mesa's software Vulkan driver (lavapipe) first. Tests run on wgpu's Vulkan backend: its GL
# backend on llvmpipe mishandles 3D storage textures. Everything builds in the release profile,
# the one `cargo run --release` uses, so that a fresh clone compiles the dependency tree once;
# skylut's own crates build through clippy-driver (tools/lint-env.sh), so that the same builds
# are the lint check.
#
#   tools/test.sh [--full] [CARGO TEST ARGUMENTS]   (e.g. `-- bake::`: one module of tests/suite/)
#   --full   also the slowest full-size checks (SKYLUT_FULL_TESTS=1, SKYLUT_FULL_ACCURACY=1):
#            the reference over every published slab case, the accuracy test at the default
#            tables, 10^5 random scenes, 1,000 re-bakes of the soak (docs/testing.md lists them),
#            and the `wesl` feature (its compile is ~3 min)
set -euo pipefail
cd "$(dirname "$0")/.."
full=false
if [ "${1:-}" = "--full" ]; then
    shift
    full=true
    export SKYLUT_FULL_TESTS=1 SKYLUT_FULL_ACCURACY=1
    echo "== --full: the slowest full-size checks too"
fi

source tools/gpu-env.sh
source tools/lint-env.sh

as_root() {
    if [ "$(id -u)" = 0 ]; then "$@"; elif command -v sudo >/dev/null; then sudo "$@"; else return 1; fi
}

if cargo fmt --version >/dev/null 2>&1; then
    echo "== cargo fmt --check"
    cargo fmt --all --check
else
    echo "== rustfmt missing (rustup component add rustfmt): formatting not checked"
fi

if [ "$SKYLUT_LINTS" = clippy ]; then
    echo "== clippy: every build below lints skylut's crates with -D warnings (tools/lint-env.sh)"
else
    echo "== clippy missing (rustup component add clippy): lints not checked"
fi

echo "== building skylut (release profile)"
cargo build --locked --release --bins

if ! target/release/skylut adapter --quiet; then
    if command -v apt-get >/dev/null; then
        echo "== no GPU adapter: installing Mesa's software Vulkan driver (mesa-vulkan-drivers, libvulkan1)"
        as_root apt-get update -qq
        DEBIAN_FRONTEND=noninteractive as_root apt-get install -y -qq mesa-vulkan-drivers libvulkan1
    else
        echo "== no GPU adapter and no apt-get: GPU tests will skip (or fail under CI=true)"
    fi
fi
target/release/skylut adapter || true

if ! command -v xvfb-run >/dev/null && command -v apt-get >/dev/null; then
    echo "== installing xvfb for the viewer test"
    as_root apt-get update -qq
    DEBIAN_FRONTEND=noninteractive as_root apt-get install -y -qq xvfb
fi

if ! command -v xz >/dev/null && command -v apt-get >/dev/null; then
    echo "== installing xz-utils: the fuzz corpora (fuzz/corpus/*.tar.xz) are unpacked by the suite"
    as_root apt-get update -qq
    DEBIAN_FRONTEND=noninteractive as_root apt-get install -y -qq xz-utils
fi

if command -v python3 >/dev/null; then
    echo "== OpenEXR interoperability (tools/check-openexr.sh)"
    tools/check-openexr.sh
else
    echo "== python3 missing: the OpenEXR interoperability check (tools/check-openexr.sh) cannot run"
    [ "${CI:-}" = true ] && exit 1
fi

echo "== building the fuzz targets (fuzz/; run them with tools/fuzz.sh)"
cargo build --locked --release -p skylut-fuzz

echo "== running every test"
cargo test --locked --release "$@"

# The engine alone, as a host renderer depends on it (default-features = false: no winit, egui,
# plots or command line): the library, its examples, and the tests that need none of the three.
if [ $# -eq 0 ]; then
    echo "== the engine without default features: build, examples, library tests"
    cargo build --locked --release --no-default-features --lib --examples
    cargo test --locked --release --no-default-features --test suite -- examples:: host:: shaders:: physics:: scene:: mapping::
fi

if [ "$full" = true ] && [ $# -eq 0 ]; then
    echo "== the wesl feature: skylut's host module linked by the wesl crate"
    cargo test --locked --release --features wesl --test suite -- wesl::
fi
