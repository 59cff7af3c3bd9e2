#!/usr/bin/env bash
# Makes tests/fixtures/reference-cache/ again: the f64 reference's answers for the default
# scene's quick ray set, its aerial rays and its 40-wavelength sunset rays at accuracy 0, which
# the bench tests (tests/suite/bench.rs, cli.rs) read instead of computing them each run.
# Needs the shared data folder (../shared/data or SKYLUT_SHARED_DATA) for the 40 wavelengths.
# Run it when `bench::the_committed_reference_answers_are_the_references_answers` fails, that is
# when the reference's answers moved, or when the default scene or the quick rays changed.
set -euo pipefail
cd "$(dirname "$0")/.."
source tools/gpu-env.sh
cargo build --locked --release --bins
fixture=tests/fixtures/reference-cache
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
target/release/skylut bench --quick --runs 1 --width 64 --height 36 --out "$scratch/bench" --cache "$scratch/cache"
count=$(ls "$scratch/cache" | wc -l)
if [ "$count" -ne 3 ]; then
    echo "expected 3 reference sets (is the shared data folder there?), got $count" >&2
    exit 1
fi
rm -rf "$fixture"
mkdir -p "$fixture"
cp "$scratch"/cache/*.json "$fixture"/
ls -l "$fixture"
