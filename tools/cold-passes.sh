#!/usr/bin/env bash
# Per-pass times of `skylut bake SCENE` with Mesa's shader cache off (every pipeline compiled by
# the driver at its first dispatch, as a user's first bake on a fresh machine) and warm (the
# same bake run once before), RUNS runs of each, as median, min and max per pass label (a label
# that occurs several times in a bake, such as publish, is summed within a run).
#
#   tools/cold-passes.sh [SCENE] [RUNS] [BINARY ...]
#
# SCENE defaults to docs/bench/speed/scenes/bruneton_o2_f16.toml (the side-by-side harness's
# 2-order scene), RUNS to 5, BINARY to target/release/skylut. Several binaries (builds of
# different commits) run in turn, run by run, so that the machine's drift falls on each alike;
# one table each. Run it on an idle machine: lavapipe's compile times swing by a quarter from
# run to run even then. Writes Markdown to stdout.
set -euo pipefail
cd "$(dirname "$0")/.."
source tools/gpu-env.sh
scene="${1:-docs/bench/speed/scenes/bruneton_o2_f16.toml}"
runs="${2:-5}"
shift $(( $# < 2 ? $# : 2 ))
binaries=("$@")
[ ${#binaries[@]} -gt 0 ] || binaries=(target/release/skylut)
for binary in "${binaries[@]}"; do
    [ -x "$binary" ] || { echo "no $binary: cargo build --release first" >&2; exit 1; }
done
echo "# tools/cold-passes.sh $scene $runs ${binaries[*]}"
echo "# at $(git rev-parse --short HEAD)$(git diff --quiet HEAD -- src shaders || echo ' (with uncommitted changes)'), $(date -u '+%Y-%m-%d %H:%M UTC'), $(nproc) cores, load $(cut -d' ' -f1 /proc/loadavg) before the runs"
for cache in off warm; do
    for _ in $(seq "$runs"); do
        for binary in "${binaries[@]}"; do
            if [ "$cache" = warm ]; then
                # Warm: this binary's own pipelines in Mesa's cache, from a bake just before.
                "$binary" bake "$scene" >/dev/null 2>&1
                disable=false
            else
                disable=true
            fi
            MESA_SHADER_CACHE_DISABLE=$disable "$binary" bake "$scene" 2>/dev/null \
                | awk -v binary="$binary" -v cache="$cache" '/^  [a-z_]+ +[0-9.]+ ms/ { sum[$1] += $2; if (!($1 in seen)) { seen[$1] = 1; order[++n] = $1 } }
                    END { for (i = 1; i <= n; i++) printf "%s %s %s %s\n", binary, cache, order[i], sum[order[i]] }'
        done
    done
done | python3 -c '
import statistics, sys
rows, binaries = {}, []
for line in sys.stdin:
    binary, cache, label, ms = line.split()
    if binary not in binaries:
        binaries.append(binary)
    rows.setdefault((binary, label, cache), []).append(float(ms))
for binary in binaries:
    print("\n## %s\n" % binary)
    print("| pass | cache off: median ms | min–max | cache warm: median ms | min–max |")
    print("|---|---|---|---|---|")
    labels = list(dict.fromkeys(label for b, label, _ in rows if b == binary))
    for label in labels:
        cells = []
        for cache in ("off", "warm"):
            values = sorted(rows.get((binary, label, cache), [float("nan")]))
            cells += ["%.1f" % statistics.median(values), "%.1f–%.1f" % (values[0], values[-1])]
        print("| %s | %s |" % (label, " | ".join(cells)))
'
