#!/usr/bin/env python3
"""Frankot–Chellappa integration of a tangent-space normal map with numpy: the usual answer
(DeepBump's and most scripts' method), the baseline `bumpbake bench --height` runs beside
`bumpbake height` on the same 8-bit PNG.

    frankot_chellappa.py NORMALS.png HEIGHTS.f32 --strength S
    frankot_chellappa.py NORMALS.exr HEIGHTS.exr --strength S

Reads the PNG (OpenGL green, Y up), takes the slopes the normals stand for, (−n_x/n_z, −n_y/n_z)
divided by S, and integrates them with the continuous derivative's symbol: the least-squares
surface among periodic ones, H = −i (ω_x P + ω_y Q) / (ω_x² + ω_y²). Writes the heights as
little-endian f32, row-major, rows top down, and prints {"seconds": ...}: the FFTs' time,
not the decode's.

With an EXR in and out (the float pipeline, `bench --height`'s end-to-end table), the normals'
R, G, B are read with PyPI's OpenEXR bindings and the heights written as one f32 channel Y with
ZIP compression; the JSON adds "read" and "write", each stage's seconds.
"""

import argparse
import json
import sys
import time

import numpy as np
from PIL import Image


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("normals")
    ap.add_argument("heights")
    ap.add_argument("--strength", type=float, default=1.0)
    args = ap.parse_args()
    exr = args.normals.endswith(".exr")
    read_start = time.perf_counter()
    if exr:
        import OpenEXR

        channels = OpenEXR.File(args.normals, separate_channels=True).channels()
        n = np.stack([channels[c].pixels.astype(np.float64) for c in "RGB"], axis=-1)
    else:
        rgb = np.asarray(Image.open(args.normals).convert("RGB"), dtype=np.float64)
        n = rgb / 255.0 * 2.0 - 1.0
    read = time.perf_counter() - read_start
    nz = np.maximum(n[..., 2], 1.0 / 1024.0)
    # Slopes along X (right) and along the rows (down): the map's green is Y up.
    p = -n[..., 0] / nz / args.strength
    q = n[..., 1] / nz / args.strength
    start = time.perf_counter()
    rows, cols = p.shape
    wx = 2.0 * np.pi * np.fft.fftfreq(cols)[None, :]
    wy = 2.0 * np.pi * np.fft.fftfreq(rows)[:, None]
    denom = wx**2 + wy**2
    denom[0, 0] = 1.0
    spectrum = (-1j * wx * np.fft.fft2(p) - 1j * wy * np.fft.fft2(q)) / denom
    spectrum[0, 0] = 0.0
    heights = np.real(np.fft.ifft2(spectrum))
    seconds = time.perf_counter() - start
    write_start = time.perf_counter()
    if args.heights.endswith(".exr"):
        import OpenEXR

        header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
        OpenEXR.File(header, {"Y": np.ascontiguousarray(heights, dtype=np.float32)}).write(args.heights)
    else:
        heights.astype("<f4").tofile(args.heights)
    write = time.perf_counter() - write_start
    answer = {"seconds": seconds, "read": read, "write": write} if exr else {"seconds": seconds}
    json.dump(answer, sys.stdout)
    print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
