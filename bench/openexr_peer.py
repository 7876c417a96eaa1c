#!/usr/bin/env python3
"""The OpenEXR library's own reads and writes, for `bumpbake bench --codecs`: PyPI's `OpenEXR`
bindings (OpenEXR 3, C++), kept running so that Python's start-up is never timed.

    openexr_peer.py        (reads one JSON command a line on stdin, answers one JSON line)

Commands:
    {"op": "read", "path": P}
        Reads P whole with OpenEXR.File(P, separate_channels=True), every channel's pixels as
        numpy arrays (planes, as bumpbake reads them; OpenEXR's faster form). Answers the
        seconds, and for checking: the channels by name with the f64 sum of each and the f32
        bit patterns at 64 fixed texels.
    {"op": "write", "from": S, "path": P, "compression": C, "depth": "f16"|"f32"}
        Loads S (untimed), converts its channels to the depth, then times writing them to P
        as a scan-line image with compression C (none, rle, zip, zips, piz). Answers the
        seconds and P's size.
"""

import json
import os
import sys
import time

import numpy as np
import OpenEXR

COMPRESSIONS = {
    "none": OpenEXR.NO_COMPRESSION,
    "rle": OpenEXR.RLE_COMPRESSION,
    "zips": OpenEXR.ZIPS_COMPRESSION,
    "zip": OpenEXR.ZIP_COMPRESSION,
    "piz": OpenEXR.PIZ_COMPRESSION,
}


def probe(pixels):
    """The f64 sum and the bits of 64 fixed texels of one channel."""
    flat = pixels.reshape(-1).astype(np.float32)
    at = (np.arange(64, dtype=np.int64) * 2654435761) % flat.size
    return {"sum": float(flat.astype(np.float64).sum()), "bits": flat[at].view(np.uint32).tolist()}


def read(cmd):
    start = time.perf_counter()
    f = OpenEXR.File(cmd["path"], separate_channels=True)
    planes = {name: c.pixels for name, c in f.channels().items()}
    seconds = time.perf_counter() - start
    return {"seconds": seconds, "channels": {name: probe(p) for name, p in planes.items()}}


def write(cmd):
    dtype = np.float16 if cmd["depth"] == "f16" else np.float32
    source = OpenEXR.File(cmd["from"], separate_channels=True)
    channels = {name: np.ascontiguousarray(c.pixels.astype(dtype)) for name, c in source.channels().items()}
    header = {"compression": COMPRESSIONS[cmd["compression"]], "type": OpenEXR.scanlineimage}
    start = time.perf_counter()
    OpenEXR.File(header, channels).write(cmd["path"])
    seconds = time.perf_counter() - start
    return {"seconds": seconds, "bytes": os.path.getsize(cmd["path"])}


def main() -> int:
    print(json.dumps({"ready": True, "openexr": getattr(OpenEXR, "__version__", "?")}), flush=True)
    for line in sys.stdin:
        cmd = json.loads(line)
        try:
            answer = read(cmd) if cmd["op"] == "read" else write(cmd)
        except Exception as e:  # the bench reports it in its row
            answer = {"error": f"{type(e).__name__}: {e}"}
        print(json.dumps(answer), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
