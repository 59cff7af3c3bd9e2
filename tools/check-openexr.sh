#!/usr/bin/env bash
# Interoperability: bakes luts/earth.toml, reads every exported file with the official OpenEXR
# library (Python package `OpenEXR`, installed into target/openexr-venv), checks it against the
# manifest, writes the tables back through OpenEXR and diffs the copies against the originals
# with `skylut diff --tolerance 0`: both directions must be exact.
set -euo pipefail
cd "$(dirname "$0")/.."
source tools/gpu-env.sh
venv=target/openexr-venv
if [ ! -x "$venv/bin/python" ] || ! "$venv/bin/python" -c "import OpenEXR, numpy" 2>/dev/null; then
    echo "== installing the OpenEXR Python package into $venv"
    python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet --disable-pip-version-check "OpenEXR>=3.3,<4" "numpy>=1.24"
fi
cargo build --locked --release --bins
scratch="$(mktemp -d)"
trap 'rm -rf "$scratch"' EXIT
target/release/skylut bake luts/earth.toml --out "$scratch/skylut" >/dev/null
"$venv/bin/python" tools/check_openexr.py "$scratch/skylut" "$scratch/openexr"
target/release/skylut diff "$scratch/skylut" "$scratch/openexr" --tolerance 0 >/dev/null
echo "== OpenEXR reads skylut's tables, and skylut reads OpenEXR's copies: identical texels"
