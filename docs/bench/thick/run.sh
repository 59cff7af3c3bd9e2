#!/usr/bin/env bash
# The thick-atmosphere quadrature measured: docs/bake.md, "Layers thin against the steps".
# Usage: docs/bench/thick/run.sh BEFORE_BINARY AFTER_BINARY > docs/bench/thick/fog-layer.txt
# (each binary a build of skylut; progress on stderr). Timings: interleaved runs, lavapipe.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
before=$1 after=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
sed 's/^\[effects\]/[bake]\nscattering_orders = 8\n\n[effects]/' "$here/fog.toml" > "$work/fog8.toml"
echo "# fog layer, 8 fixed orders, default sizes: each order's change of the sky and ratio to the order before"
for build in before after; do
    binary=${!build}
    echo "## $build"
    "$binary" bake "$work/fog8.toml" --out "$work/$build" 2>&1 | grep -E "changed the sky|^total pass time" | sed 's/, estimated error.*//'
done
echo
echo "# pass times, interleaved (ms): single_scattering, multiple_scattering (every order's radiance), scattering_density"
for run in 1 2; do
    for scene in slab5 fog8; do
        file=$here/slab5.toml
        [ "$scene" = fog8 ] && file=$work/fog8.toml
        for build in before after; do
            binary=${!build}
            "$binary" bake "$file" --out "$work/t-$build" 2>&1 | awk -v s="$scene" -v b="$build" -v r="$run" '
                $1 == "single_scattering" && $3 == "ms" { single += $2 }
                $1 == "multiple_scattering" && $3 == "ms" { multiple += $2 }
                $1 == "scattering_density" && $3 == "ms" { density += $2 }
                /^total pass time/ { total = $4 }
                END { printf "%s run %s %s: single %.0f, multiple %.0f, density %.0f, total %s ms\n", s, r, b, single, multiple, density, total }'
        done
    done
done
echo
echo "# fog layer against the f64 reference (accuracy 0 for every order, 1 for single scattering), the after build, default sizes"
"$after" query "$here/fog.toml" --rays "$here/fog-rays.csv" --reference --accuracy 0 > "$work/reference.csv" 2> /dev/null
"$after" query "$here/fog.toml" --rays "$here/fog-rays.csv" --orders 1 --reference --accuracy 1 > "$work/reference-single.csv" 2> /dev/null
for build in before after; do
    binary=${!build}
    "$binary" query "$here/fog.toml" --rays "$here/fog-rays.csv" > "$work/$build.csv" 2> "$work/$build.err" || echo "## $build, every order: $(grep -i error "$work/$build.err" | head -1)"
    "$binary" query "$here/fog.toml" --rays "$here/fog-rays.csv" --orders 1 > "$work/$build-single.csv" 2> /dev/null
done
python3 - "$work" <<'PY'
import csv, math, sys
work = sys.argv[1]
def rows(name):
    try:
        return [r for r in csv.DictReader(open(f"{work}/{name}.csv")) if r["channel"] == "1"]
    except FileNotFoundError:
        return []
for label, reference, builds in (("single scattering", "reference-single", ("before-single", "after-single")), ("every order", "reference", ("before", "after"))):
    ref = rows(reference)
    tables = {b: rows(b) for b in builds}
    print(f"## {label} (green): altitude m, view zenith, sun zenith, reference ± error, tables before and after (relative)")
    errors = {b: [] for b in builds}
    for k, r in enumerate(ref):
        value, error = float(r["radiance"]), float(r["radiance_error"])
        if value <= 0:
            continue
        line = f"{r['altitude_m']:>5} {r['view_zenith_deg']:>4} {r['sun_zenith_deg']:>3}  {value:.4e} ± {100 * error / value:.1f} %"
        for b in builds:
            if len(tables[b]) > k:
                e = float(tables[b][k]["radiance"]) / value - 1
                errors[b].append(e)
                line += f"  {b.split('-')[0]} {100 * e:+7.1f} %"
            else:
                line += f"  {b.split('-')[0]}       —"
        print(line)
    for b in builds:
        if errors[b]:
            print(f"RMS {b}: {100 * math.sqrt(sum(e * e for e in errors[b]) / len(errors[b])):.1f} %")
PY
echo
echo "# a fog alone a tenth as dense (thin-fog.toml), the after build: orders 1 and 1 + 2 at the ground looking up, sun zenith 30°, green, against the μs columns"
ray="--altitude-m 0 --view-zenith-deg 0 --view-azimuth-deg 0 --sun-zenith-deg 30 --sun-azimuth-deg 180"
for orders in 1 2; do
    # shellcheck disable=SC2086
    echo "reference, orders to $orders: $("$after" query "$here/thin-fog.toml" $ray --orders $orders --reference --accuracy 0 2> /dev/null | awk -F, '$6 == 1 { print $8 " ± " $9 }')"
done
for columns in 32 64; do
    sed "s/^scattering_orders = 2/scattering_orders = 2\nscattering_size = [8, $columns, 128, 32]/" "$here/thin-fog.toml" > "$work/thin-$columns.toml"
    for orders in 1 2; do
        # shellcheck disable=SC2086
        echo "tables, $columns μs columns, orders to $orders: $("$after" query "$work/thin-$columns.toml" $ray --orders $orders 2> /dev/null | awk -F, '$6 == 1 { print $8 }')"
    done
done
echo
echo "# automatic orders (the scene's own [bake]: default sizes, tolerance 0.5 %), the after build"
"$after" bake "$here/fog.toml" --out "$work/auto" 2>&1 | grep -E "^orders|^total pass time"
