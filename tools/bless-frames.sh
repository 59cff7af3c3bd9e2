#!/usr/bin/env bash
# Regenerates the golden frames in tests/golden/ (small tone-mapped PNGs rendered from the
# luts/earth.toml tables). Run it only when a change to the picture is deliberate, and look at
# the frames before committing them; tests never write there on their own.
set -euo pipefail
cd "$(dirname "$0")/.."
export WGPU_BACKEND="${WGPU_BACKEND:-vulkan}"
if [ -z "${XDG_RUNTIME_DIR:-}" ] || [ ! -d "${XDG_RUNTIME_DIR}" ]; then
    XDG_RUNTIME_DIR="$(mktemp -d)"
    export XDG_RUNTIME_DIR
fi
SKYLUT_BLESS_FRAMES=1 cargo test --locked --test render frames_match_their_goldens -- --exact
git status --short tests/golden || true
