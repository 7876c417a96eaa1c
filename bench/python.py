"""The Python module against the CLI and the library, in one run (`make bench-python`):

- a 4096² 16-bit map baked from a numpy array to a numpy array, against `bumpbake bake` of the
  same map as a PNG into an f16 EXR (which also decodes and encodes);
- the per-call time of a 256² float bake, against the library's own (examples/bake_calls.rs);
- `bumpbake.batch` of a scene of 512² maps, against `bumpbake batch` of a copy of it.

Medians of REPEATS runs; writes bench/python.json and bench/python.md."""

import json
import os
import pathlib
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np
from PIL import Image

import bumpbake

ROOT = pathlib.Path(__file__).resolve().parents[1]
CLI = ROOT / "target" / "release" / "bumpbake"
CALLS = ROOT / "target" / "release" / "examples" / "bake_calls"
MAKE_SCENE = ROOT / "target" / "release" / "examples" / "make_scene"
REPEATS = int(os.environ.get("REPEATS", "3"))


def median_s(f, repeats=REPEATS):
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def main():
    out = {}
    work = pathlib.Path(tempfile.mkdtemp(prefix="bench-python-"))
    try:
        baker = bumpbake.Baker()
        # 256²: per-call overhead against the library called from Rust, first (before the big
        # maps), in alternating rounds so that both see the same machine.
        y, x = np.mgrid[0:256, 0:256].astype(np.float32)
        small = (0.5 + 0.25 * np.sin(x / 8) * np.cos(y / 8)).astype(np.float32)
        for _ in range(5):
            baker.bake(small, strength=4.0)
        calls, py_rounds, rust_rounds = 50, [], []
        for _ in range(REPEATS):
            rust_rounds.append(float(subprocess.run([CALLS, str(calls), "256"], check=True, capture_output=True, text=True).stdout))
            py_rounds.append(median_s(lambda: baker.bake(small, strength=4.0), repeats=calls) * 1e3)
        py_ms, rust_ms = statistics.median(py_rounds), statistics.median(rust_rounds)
        out["call_256"] = {"python_ms": py_ms, "rust_ms": rust_ms, "overhead_ms": py_ms - rust_ms}
        # 4096²: array to array against the CLI, file to file.
        y, x = np.mgrid[0:4096, 0:4096].astype(np.float32)
        codes = np.round((0.5 + 0.2 * np.sin(x / 37.0) * np.cos(y / 23.0) + 0.1 * np.sin((x + y) / 11.0)) * 65535).astype(np.uint16)
        Image.fromarray(codes, mode="I;16").save(work / "h.png")
        baker.bake(codes, strength=4.0)  # pipelines built once, as the CLI's cache has them
        py = median_s(lambda: baker.bake(codes, strength=4.0))
        cli = median_s(lambda: subprocess.run([CLI, "bake", work / "h.png", "-o", work / "n.exr", "--strength", "4"], check=True))
        out["bake_4096"] = {"python_array_s": py, "cli_file_s": cli, "ratio": py / cli}
        # Batch: the module against the CLI on copies of one scene.
        subprocess.run([MAKE_SCENE, work / "scene", "40", "512"], check=True, capture_output=True)
        shutil.copytree(work / "scene", work / "scene_cli")
        scene = next((work / "scene").glob("*.toml"))
        scene_cli = work / "scene_cli" / scene.name
        py_b = median_s(lambda: bumpbake.batch(scene, force=True))
        cli_b = median_s(lambda: subprocess.run([CLI, "batch", scene_cli, "--force", "--quiet"], check=True))
        out["batch_40x512"] = {"python_s": py_b, "cli_s": cli_b, "ratio": py_b / cli_b}
    finally:
        shutil.rmtree(work, ignore_errors=True)
    commit = subprocess.run(["git", "-C", ROOT, "describe", "--always", "--dirty"], capture_output=True, text=True).stdout.strip()
    out["meta"] = {"commit": commit, "device": baker.device, "repeats": REPEATS, "python": sys.version.split()[0]}
    (ROOT / "bench" / "python.json").write_text(json.dumps(out, indent=2) + "\n")
    b, c, s = out["bake_4096"], out["call_256"], out["batch_40x512"]
    md = f"""| what | Python | baseline | ratio |
|---|---|---|---|
| 4096² 16-bit heights, numpy array → numpy normals, against `bumpbake bake h.png -o n.exr` | {b['python_array_s']:.2f} s | {b['cli_file_s']:.2f} s | {b['ratio']:.2f}× |
| one 256² float bake, a call, against the library from Rust | {c['python_ms']:.2f} ms | {c['rust_ms']:.2f} ms | {c['overhead_ms']:+.2f} ms |
| `bumpbake.batch` of 40 maps of 512², against `bumpbake batch` | {s['python_s']:.2f} s | {s['cli_s']:.2f} s | {s['ratio']:.3f}× |

Medians of {REPEATS} runs (for the 256² call, of {REPEATS} rounds of {calls} calls each, the library's and the module's in turn), commit `{commit}`, {baker.device}, Python {out['meta']['python']}.
"""
    (ROOT / "bench" / "python.md").write_text(md)
    print(md)


if __name__ == "__main__":
    main()
