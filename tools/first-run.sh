#!/usr/bin/env bash
# Times what a newcomer's first `cargo run --release` does after the build, headless, with an
# empty table cache: when the first picture (from the fast preset's tables) is written, and when
# the run ends (the default tables baked and rendered). Writes docs/bench/first-run.txt, the
# source of the README's quick-start times. Run it on an idle machine.
set -euo pipefail
cd "$(dirname "$0")/.."
source tools/gpu-env.sh
cargo build --locked --release --bins
cache="$(mktemp -d)"
work="$(mktemp -d)"
out="$PWD/docs/bench/first-run.txt"
started=$(date +%s%N)
(cd "$work" && SKYLUT_CACHE_DIR="$cache" SKYLUT_HEADLESS=1 "$OLDPWD/target/release/skylut") > "$work/stdout.txt" 2> "$work/stderr.txt"
ended=$(date +%s%N)
{
    echo "# tools/first-run.sh: \`skylut\` (the quick start's \`cargo run --release\`) after the build,"
    echo "# headless, with an empty table cache; skylut $(git describe --always --dirty), $(date -u +%Y-%m-%d)"
    echo "# machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)"
    echo "## stdout"
    cat "$work/stdout.txt"
    echo "## stderr (progress)"
    cat "$work/stderr.txt"
    echo "## whole run: $(( (ended - started) / 1000000 )) ms"
} > "$out"
rm -rf "$cache" "$work"
grep -E "first picture|whole run" "$out"
