#!/usr/bin/env bash
# A/B of two skylut binaries on tests/scenes/clouds.toml (960 × 540, steady frames, median of 3),
# interleaved, and whether their frames are identical. Usage: docs/bench/clouds/ab.sh BEFORE AFTER
set -euo pipefail
root=$(cd "$(dirname "$0")/../../.." && pwd)
work=$(mktemp -d)
for round in 1 2; do
  for build in before after; do
    bin=$1; [ "$build" = after ] && bin=$2
    "$bin" render "$root/tests/scenes/clouds.toml" --frames 4 --out "$work/$build.png" 2>&1 | awk -v b="$build" -v r="$round" '
      /^  steady \(/ { pass[$5] = $6 }
      /^steady frame: median/ { frame = $4 }
      END { printf "round %s %-6s: render_clouds %s, render_shade %s, frame %s\n", r, b, pass["render_clouds"], pass["render_shade"], frame }'
  done
done
cmp "$work/before.png" "$work/after.png" && echo "frames identical" || echo "frames differ"
