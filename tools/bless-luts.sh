#!/usr/bin/env bash
# Regenerates the golden tables in luts/: bakes every luts/NAME.toml into luts/NAME/, after
# printing the diff of the new tables against the ones they replace. Run it only when a change
# to the tables is deliberate; tests never call it.
#   tools/bless-luts.sh            every golden scene
#   tools/bless-luts.sh earth      only luts/earth.toml
set -euo pipefail
cd "$(dirname "$0")/.."
source tools/gpu-env.sh
cargo build --locked --release --bins
skylut=target/release/skylut
scratch="$(mktemp -d)"
trap 'rm -rf "$scratch"' EXIT

if [ "$#" -gt 0 ]; then names=("$@"); else names=(); for scene in luts/*.toml; do names+=("$(basename "$scene" .toml)"); done; fi
for name in "${names[@]}"; do
    scene="luts/$name.toml"
    [ -f "$scene" ] || { echo "no golden scene $scene" >&2; exit 2; }
    echo "== baking $scene"
    "$skylut" bake "$scene" --out "$scratch/$name" >/dev/null
    if [ -f "luts/$name/manifest.json" ]; then
        echo "== the new luts/$name against the one it replaces"
        "$skylut" diff "$scratch/$name" "luts/$name" || true
    else
        echo "== luts/$name is new"
    fi
    rm -rf "luts/$name.previous"
    [ -d "luts/$name" ] && mv "luts/$name" "luts/$name.previous"
    mv "$scratch/$name" "luts/$name"
    rm -rf "luts/$name.previous"
    echo "== blessed luts/$name ($(du -sh "luts/$name" | cut -f1))"
done
