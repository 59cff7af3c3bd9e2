#!/usr/bin/env bash
# skylut's web page (web/, docs/web.md):
#   tools/web.sh build         the page into target/web/ (index.html, the wasm, its JavaScript)
#   tools/web.sh serve [PORT]  serves target/web/ on 127.0.0.1 (default port 8080)
#   tools/web.sh test          builds it, opens it in headless Chromium on WebGPU, and holds its
#                              canvas to the native render of the same scene (tools/web_test.py)
#   tools/web.sh measure       the default scene's time to ready, bake and frame in that browser
# It installs what it needs: the wasm32 target (rustup) and wasm-bindgen-cli at the exact
# version of the wasm-bindgen crate in Cargo.lock (cargo); `test` also Debian's chromium.
set -euo pipefail
cd "$(dirname "$0")/.."
out=target/web

# The version of wasm-bindgen in Cargo.lock: the CLI must be the same.
bindgen_version() {
    awk '/^name = "wasm-bindgen"$/ { getline; gsub(/version = |"/, ""); print; exit }' Cargo.lock
}

as_root() {
    if [ "$(id -u)" = 0 ]; then "$@"; elif command -v sudo >/dev/null; then sudo "$@"; else return 1; fi
}

# Says why the browser test cannot run here and ends it as a skip (never silently).
skip() {
    echo "== web test skipped: $*"
    exit 0
}

ensure_tools() {
    if ! command -v rustup >/dev/null; then
        echo "tools/web.sh: no rustup, so no wasm32-unknown-unknown target to build the page for" >&2
        return 1
    fi
    if ! rustup target list --installed 2>/dev/null | grep -qx wasm32-unknown-unknown; then
        echo "== installing the wasm32-unknown-unknown target (rustup)" >&2
        rustup target add wasm32-unknown-unknown >&2 || return 1
    fi
    local version
    version=$(bindgen_version)
    if [ "$(wasm-bindgen --version 2>/dev/null | awk '{print $2}')" != "$version" ]; then
        echo "== installing wasm-bindgen-cli $version (cargo install; a few minutes, once)" >&2
        # Not --locked: its lock file names a webpki-roots this registry lacks. Without its
        # default features (the TLS client its test runner downloads with) and at opt-level 1
        # without LTO: it runs for seconds per build, its compile is the cost.
        CARGO_PROFILE_RELEASE_OPT_LEVEL=1 CARGO_PROFILE_RELEASE_LTO=false \
            CARGO_PROFILE_RELEASE_DEBUG=0 CARGO_PROFILE_RELEASE_CODEGEN_UNITS=16 \
            cargo install wasm-bindgen-cli --version "=$version" --no-default-features >&2 \
            || return 1
    fi
}

build() {
    ensure_tools
    echo "== building the page (web/, wasm32-unknown-unknown, release)" >&2
    # Through clippy-driver where it is there, as every build of tools/test.sh: the build is
    # the page's lint check too.
    source tools/lint-env.sh
    cargo build --locked --release -p skylut-web --target wasm32-unknown-unknown >&2
    mkdir -p "$out"
    wasm-bindgen --target web --no-typescript --out-dir "$out" \
        target/wasm32-unknown-unknown/release/skylut_web.wasm
    cp web/index.html "$out/index.html"
    echo "== the page is in $out/ ($(du -sh "$out" | cut -f1)); tools/web.sh serve shows it" >&2
}

case "${1:-}" in
    build) build ;;
    serve)
        port="${2:-8080}"
        [ -f "$out/index.html" ] || build
        echo "== serving $out/ on http://127.0.0.1:$port/ (Ctrl-C stops)" >&2
        exec python3 -m http.server "$port" --bind 127.0.0.1 --directory "$out"
        ;;
    test)
        if ! command -v chromium >/dev/null && command -v apt-get >/dev/null; then
            echo "== installing Debian's chromium for the browser test" >&2
            as_root apt-get update -qq >&2 || true
            DEBIAN_FRONTEND=noninteractive as_root apt-get install -y -qq chromium >&2 \
                || skip "Debian's chromium package could not be installed"
        fi
        command -v chromium >/dev/null || skip "no chromium and no apt-get to install it"
        ensure_tools || skip "the wasm32 target or wasm-bindgen-cli could not be installed"
        build
        # The native render the page is held to, from the tests' build (tools/test.sh).
        source tools/gpu-env.sh
        source tools/lint-env.sh
        cargo build --locked --release --bin skylut >&2
        exec python3 tools/web_test.py
        ;;
    measure)
        [ -f "$out/index.html" ] || build
        exec python3 tools/web_test.py --measure
        ;;
    *)
        echo "usage: tools/web.sh build | serve [PORT] | test | measure" >&2
        exit 2
        ;;
esac
