"""Reads a skylut table set with the official OpenEXR library (the `OpenEXR` package from PyPI)
and checks it against its manifest: every file opens, holds f32 R, G, B, A of the size the
manifest gives, carries skylut's header attributes with the same layout and atmosphere, and
samples as docs/tables.md says (the transmittance table's optical depth 0 at the top looking up). It then writes
each table again through OpenEXR into OUT, for `skylut diff SET OUT --tolerance 0` to compare.

usage: python tools/check_openexr.py SET OUT
"""
import json
import shutil
import sys
from pathlib import Path

import numpy as np
import OpenEXR


def fail(message):
    print(f"check_openexr: {message}", file=sys.stderr)
    sys.exit(1)


def main():
    if len(sys.argv) != 3:
        fail(__doc__.strip().splitlines()[-1])
    source, out = Path(sys.argv[1]), Path(sys.argv[2])
    manifest = json.loads((source / "manifest.json").read_text())
    atmosphere = manifest["provenance"]["atmosphere"]
    out.mkdir(parents=True, exist_ok=True)
    for entry in manifest["tables"]:
        layout = entry["layout"]
        path = source / entry["file"]
        with OpenEXR.File(str(path)) as exr:
            header = dict(exr.header())
            pixels = np.array(exr.channels()["RGBA"].pixels, copy=True)
        if pixels.dtype != np.float32 or pixels.shape != (layout["image_height"], layout["image_width"], 4):
            fail(f"{path}: pixels {pixels.dtype} {pixels.shape}, manifest says float32 "
                 f"({layout['image_height']}, {layout['image_width']}, 4)")
        if header["skylut.table"] != layout["table"] or header["name"] != layout["table"]:
            fail(f"{path}: table {header['skylut.table']!r}, manifest says {layout['table']!r}")
        if json.loads(header["skylut.layout"]) != layout:
            fail(f"{path}: skylut.layout differs from the manifest's")
        if json.loads(header["skylut.atmosphere"]) != atmosphere:
            fail(f"{path}: skylut.atmosphere differs from the manifest's")
        if int(header["skylut.formatVersion"]) != manifest["format_version"]:
            fail(f"{path}: format version {header['skylut.formatVersion']}")
        if not np.all(np.isfinite(pixels)) or np.any(pixels < 0):
            fail(f"{path}: a texel is negative, NaN or Inf")
        if layout["table"] == "transmittance":
            # The table stores the optical depth to the top. Last row (r = top radius), first
            # column (mu = 1: distance to the top is 0): nothing to cross.
            top_up = pixels[-1, 0, :3]
            if not np.allclose(top_up, 0.0, atol=1e-5):
                fail(f"{path}: optical depth at the top looking up is {top_up}, expected 0")
        if layout["slices"] > 1:
            # Slice k of a 4D table is rows k*H .. (k+1)*H - 1: reshape to (r, mu, nu*mu_s, rgba).
            stacked = pixels.reshape(layout["slices"], layout["slice_height"], layout["image_width"], 4)
            if stacked.shape[0] != layout["size"][3]:
                fail(f"{path}: {stacked.shape[0]} slices, {layout['size'][3]} r rows")
        copy = {key: value for key, value in header.items() if key.startswith("skylut.") or key in ("name", "software")}
        copy["compression"] = OpenEXR.ZIP_COMPRESSION
        with OpenEXR.File(copy, {"RGBA": pixels}) as written:
            written.write(str(out / entry["file"]))
        print(f"{path}: {layout['table']}, {pixels.shape[1]} x {pixels.shape[0]} f32 RGBA, attributes match the manifest")
    shutil.copy(source / "manifest.json", out / "manifest.json")


if __name__ == "__main__":
    main()
