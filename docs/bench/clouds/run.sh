#!/usr/bin/env bash
# What the cloud layer costs in a frame: docs/clouds.md, "Cost". Renders tests/scenes/clouds.toml
# (960 × 540, the default terrain, coverage 0.45) with its clouds, with them marched once per
# 2 × 2 block (clouds.march_scale = 2) and without them (coverage 0), interleaved, each as 4
# frames of which the last 3 are steady (`render --frames 4`).
# Usage: docs/bench/clouds/run.sh [SKYLUT] > docs/bench/clouds/frame-times.txt (lavapipe here).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../../.." && pwd)
skylut=${1:-$root/target/release/skylut}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
sed 's/^coverage = .*/coverage = 0.0/' "$root/tests/scenes/clouds.toml" > "$work/no-clouds.toml"
sed 's/^\[clouds\]/[clouds]\nmarch_scale = 2/' "$root/tests/scenes/clouds.toml" > "$work/clouds-half.toml"
echo "# steady frames of tests/scenes/clouds.toml with its clouds, with them marched per 2 x 2 block (march_scale = 2) and without them, median of 3 (ms)"
"$skylut" render "$root/tests/scenes/clouds.toml" --out "$work/warm.png" 2>&1 | grep -E "^adapter|llvmpipe" | head -1 || true
for round in 1 2; do
    for scene in clouds clouds-half no-clouds; do
        file=$root/tests/scenes/clouds.toml
        [ "$scene" = no-clouds ] && file=$work/no-clouds.toml
        [ "$scene" = clouds-half ] && file=$work/clouds-half.toml
        "$skylut" render "$file" --frames 4 --out "$work/$scene.png" 2>&1 | awk -v s="$scene" -v r="$round" '
            /^  steady \(/ { pass[$5] = $6 }
            /^steady frame: median/ { frame = $4 }
            END { printf "round %s %-11s: render_march %s, render_clouds %s, render_shade %s, tonemap %s, frame %s\n", r, s, pass["render_march"], (("render_clouds" in pass) ? pass["render_clouds"] : "-"), pass["render_shade"], pass["tonemap"], frame }'
    done
done
