#!/usr/bin/env bash
# Renders the README's pictures from the current build: the default scene (the earth preset over
# the default terrain, the default tables) at noon, at sunset and from orbit, and the terrain's
# ridged and warped noise (tests/scenes/terrain-*.toml), and the cloud layer of
# tests/scenes/clouds.toml from a valley at noon and at sunset, from above it and from orbit, and
# the fogs of tests/scenes/valley-fog.toml (at dawn, and from above) and haze-fog.toml, into
# docs/images/.
# The first render bakes the default tables into the table cache; the others import them.
#   tools/render-pictures.sh [WIDTH HEIGHT]     (default 960 540)
set -euo pipefail
cd "$(dirname "$0")/.."
source tools/gpu-env.sh
width="${1:-960}"
height="${2:-540}"
cargo build --locked --release --bins
skylut=target/release/skylut
mkdir -p docs/images
render() {
    local name="$1"
    shift
    echo "== docs/images/$name.png"
    "$skylut" render "${scene[@]}" --out "docs/images/$name.png" --width "$width" --height "$height" "$@" >/dev/null
}
scene=()
render noon --camera-altitude-m 400 --view-zenith-deg 80 --view-azimuth-deg 150 --sun-zenith-deg 35 --sun-azimuth-deg 0
render sunset --camera-altitude-m 400 --view-zenith-deg 84 --view-azimuth-deg 10 --sun-zenith-deg 89 --sun-azimuth-deg 0
render orbit --camera-altitude-m 400000 --view-zenith-deg 110 --view-azimuth-deg 30 --sun-zenith-deg 70 --sun-azimuth-deg 0 --fov-deg 70
for kind in ridged warped; do
    scene=("tests/scenes/terrain-$kind.toml")
    render "terrain-$kind"
done
scene=("tests/scenes/clouds.toml")
render clouds-ground
render clouds-sunset --sun-zenith-deg 88 --sun-azimuth-deg 10 --view-azimuth-deg 0 --view-zenith-deg 78
render clouds-above --camera-altitude-m 7000 --view-zenith-deg 100 --sun-zenith-deg 75
render clouds-orbit --camera-altitude-m 400000 --view-zenith-deg 160 --sun-zenith-deg 40 --fov-deg 60
scene=("tests/scenes/valley-fog.toml")
render fog-valley
render fog-above --camera-altitude-m 2500 --view-zenith-deg 105 --view-azimuth-deg 60 --sun-zenith-deg 84
scene=("tests/scenes/haze-fog.toml")
render fog-haze
