#!/usr/bin/env bash
# Regenerates the golden frames in tests/golden/ (small tone-mapped PNGs rendered from the
# luts/earth.toml tables). Run it only when a change to the picture is deliberate, and look at
# the frames before committing them; tests never write there on their own.
set -euo pipefail
cd "$(dirname "$0")/.."
source tools/gpu-env.sh
SKYLUT_BLESS_FRAMES=1 cargo test --locked --release --test suite render::frames_match_their_goldens -- --exact
git status --short tests/golden || true
