#!/usr/bin/env bash
# Per-pass times of skylut against Bruneton 2017's matching phases, both with Mesa's shader cache
# off (every pass includes the driver's compile of its shader), the two engines alternating run
# by run, RUNS runs of each, as median and min–max per phase. The side-by-side harness
# (shared/peers/bruneton/side_by_side.sh) times Bruneton's phases once per configuration; this
# times them as often as skylut's, so that both columns are medians of the same number of runs.
#
#   tools/phases-side-by-side.sh [RUNS] [ORDERS]
#
# RUNS defaults to 5, ORDERS (2, 4 or 8) to 2, at f16 (the harness's scenes/bruneton_oN_f16.toml;
# Bruneton's demo defaults). Needs Bruneton's build (shared/peers/bruneton/build_bruneton.sh;
# BRUNETON_BENCH overrides its path) and target/release/skylut. Run it on an idle machine.
# Writes Markdown to stdout.
set -euo pipefail
cd "$(dirname "$0")/.."
source tools/gpu-env.sh
runs="${1:-5}"
orders="${2:-2}"
peers=../shared/peers/bruneton
scene="$peers/scenes/bruneton_o${orders}_f16.toml"
bruneton="${BRUNETON_BENCH:-${TMPDIR:-/tmp}/bruneton-build/bruneton_bench}"
skylut=target/release/skylut
for file in "$bruneton" "$skylut"; do
    [ -x "$file" ] || { echo "no $file (build it first: $peers/build_bruneton.sh, cargo build --release)" >&2; exit 1; }
done
[ -f "$scene" ] || { echo "no $scene" >&2; exit 1; }
echo "# tools/phases-side-by-side.sh $runs $orders"
echo "# at $(git rev-parse --short HEAD)$(git diff --quiet HEAD -- src shaders || echo ' (with uncommitted changes)'), $(date -u '+%Y-%m-%d %H:%M UTC'), $(nproc) cores ($(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)), load $(cut -d' ' -f1 /proc/loadavg) before the runs"
for _ in $(seq "$runs"); do
    # Bruneton: OpenGL on llvmpipe, a glFinish at each program switch (--phases).
    env -u VK_ICD_FILENAMES GALLIUM_DRIVER=llvmpipe LIBGL_ALWAYS_SOFTWARE=1 \
        __EGL_VENDOR_LIBRARY_FILENAMES=/usr/share/glvnd/egl_vendor.d/50_mesa.json \
        MESA_SHADER_CACHE_DISABLE=true "$bruneton" --orders "$orders" --phases 2>&1 \
        | awk '/^phase / { name = $2; if ($3 == "order") name = name "_" $4; for (i = 1; i <= NF; i++) if ($i ~ /^total_ms=/) { sub("total_ms=", "", $i); sum[name] += $i } }
            END { for (name in sum) printf "bruneton %s %s\n", name, sum[name] }'
    # skylut: its per-pass times (a label that occurs several times, such as publish, summed).
    MESA_SHADER_CACHE_DISABLE=true "$skylut" bake "$scene" 2>/dev/null \
        | awk '/^  [a-z_]+ +[0-9.]+ ms/ { sum[$1] += $2 } END { for (name in sum) printf "skylut %s %s\n", name, sum[name] }'
done | python3 -c '
import statistics, sys
times = {}
for line in sys.stdin:
    engine, name, ms = line.split()
    times.setdefault((engine, name), []).append(float(ms))
def cell(engine, names):
    runs = [times.get((engine, name)) for name in names]
    if not all(runs):
        return "—", "—", None
    totals = sorted(sum(values) for values in zip(*runs))
    median = statistics.median(totals)
    return "%.0f" % median, "%.0f–%.0f" % (totals[0], totals[-1]), median
print("\n| pass or phase | Bruneton: median ms | min–max | skylut: median ms | min–max | skylut / Bruneton |")
print("|---|---|---|---|---|---|")
orders = sorted({name.split("_")[-1] for engine, name in times if engine == "bruneton" and name[-1].isdigit()}, key=int)
rows = [("transmittance", ["transmittance"], ["transmittance"]),
        ("direct irradiance (skylut: none, in the incident radiance)", ["direct_irradiance"], []),
        ("single scattering", ["single_scattering"], ["single_scattering"])]
rows += [("scattering density, every order (skylut: incident radiance + density)", ["scattering_density_%s" % o for o in orders], ["incident_radiance", "scattering_density"]),
         ("indirect irradiance, every order", ["indirect_irradiance_%s" % o for o in orders], ["indirect_irradiance"]),
         ("multiple scattering, every order", ["multiple_scattering_%s" % o for o in orders], ["multiple_scattering"]),
         ("publish (skylut: the tables to f16/f32)", [], ["publish"])]
for label, a, b in rows:
    a_median, a_range, a_value = cell("bruneton", a) if a else ("—", "—", None)
    b_median, b_range, b_value = cell("skylut", b) if b else ("—", "—", None)
    ratio = "%.2f" % (b_value / a_value) if a_value and b_value else "—"
    print("| %s | %s | %s | %s | %s | %s |" % (label, a_median, a_range, b_median, b_range, ratio))
'
