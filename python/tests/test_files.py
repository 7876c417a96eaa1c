"""bake_file and batch write the bytes the CLI writes; every keyword is its scene key; each
exception carries the CLI's message; two threads bake at once."""

import os
import pathlib
import shutil
import subprocess
import sys
import threading
import time
import tomllib

import numpy as np
import pytest
from PIL import Image

import bumpbake
from conftest import ROOT, run_cli, same_bits, terrain

EXAMPLES = ROOT / "examples"


def test_bake_file_writes_the_bytes_bake_writes(baker, cli, tmp_path):
    ours, theirs = tmp_path / "py", tmp_path / "cli"
    ours.mkdir(), theirs.mkdir()
    layer = f"{EXAMPLES / 'weave.png'},strength=6,uv_scale=4,mask={EXAMPLES / 'weave_mask.png'}"
    names = ["n.png", "n.dds", "n.ktx2", "n.exr"]
    report = baker.bake_file(
        EXAMPLES / "height.png",
        output=[ours / n for n in names],
        roughness=ours / "r.dds",
        derivatives=ours / "d.exr",
        strength=16,
        kernel="scharr",
        layer=layer,
    )
    run_cli("bake", EXAMPLES / "height.png", *[a for n in names for a in ("-o", theirs / n)], "--roughness", theirs / "r.dds",
            "--derivatives", theirs / "d.exr", "--strength", "16", "--kernel", "scharr", "--layer", layer)
    for name in names + ["r.dds", "d.exr"]:
        assert (ours / name).read_bytes() == (theirs / name).read_bytes(), name
    assert report["width"] == 256 and report["height"] == 256 and len(report["outputs"]) == 6
    # The AO, curvature and a packed texture, as dicts of layer keys too.
    baker.bake_file(EXAMPLES / "height.png", ao=ours / "ao.png", curvature=ours / "c.png", pack=f"{ours / 'orm.png'}=gltf", bits=8, strength=16)
    run_cli("bake", EXAMPLES / "height.png", "--ao", theirs / "ao.png", "--curvature", theirs / "c.png", "--pack", f"{theirs / 'orm.png'}=gltf",
            "--bits", "8", "--strength", "16")
    for name in ["ao.png", "c.png", "orm.png"]:
        assert (ours / name).read_bytes() == (theirs / name).read_bytes(), name


def copy_scene(dst):
    dst.mkdir()
    for name in ["scene.toml", "height.png", "weave.png", "weave_mask.png", "cube.obj"]:
        shutil.copy(EXAMPLES / name, dst / name)
    return dst / "scene.toml"


def outputs_of(folder):
    """Every file a batch wrote, its cache's stamps included (keyed by content, not by folder)."""
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted((folder / "baked").rglob("*")) if p.is_file()}


def test_batch_writes_what_the_cli_batch_writes_and_skips_what_is_up_to_date(cli, tmp_path):
    ours, theirs = copy_scene(tmp_path / "py"), copy_scene(tmp_path / "cli")
    heard = []
    report = bumpbake.batch(ours, validation=True, progress=lambda job, done, total: heard.append((job["status"], done, total)))
    run_cli("batch", theirs, "--quiet", "--json", tmp_path / "cli.json")
    got, want = outputs_of(ours.parent), outputs_of(theirs.parent)
    assert got and got.keys() == want.keys() and got == want
    assert [j["status"] for j in report["jobs"]] == ["baked"] * 3
    assert heard == [("baked", 1, 3), ("baked", 2, 3), ("baked", 3, 3)]
    import json

    cli_report = json.loads((tmp_path / "cli.json").read_text())
    assert report.keys() == cli_report.keys()
    assert [j["outputs"] for j in report["jobs"]] == [j["outputs"] for j in cli_report["jobs"]]
    again = bumpbake.batch(ours)
    assert [j["status"] for j in again["jobs"]] == ["skipped"] * 3
    forced = bumpbake.batch(ours, force=True, shard=(0, 2))
    assert forced["shard"] == {"index": 0, "count": 2} and {j["status"] for j in forced["jobs"]} == {"baked"}


def test_a_scene_as_a_dict_is_its_tables_relative_to_root(tmp_path):
    folder = copy_scene(tmp_path / "s").parent
    scene = tomllib.loads((folder / "scene.toml").read_text())
    report = bumpbake.batch(scene, root=folder, validation=True)
    assert [j["status"] for j in report["jobs"]] == ["baked"] * 3
    assert (folder / "baked" / "height_n.png").exists()
    with pytest.raises(bumpbake.UsageError, match="strength"):
        bumpbake.batch({"job": [{"input": "height.png", "strength": "x"}]}, root=folder)


def samples(table):
    """tests/keys.toml's samples, the file tests/job.rs reads: {scene key: (its TOML, the value)}."""
    data = tomllib.loads((ROOT / "tests" / "keys.toml").read_text())
    return {long.replace("-", "_"): (text, tomllib.loads(f"v = {text}")["v"]) for long, (_, text) in data[table].items()}


@pytest.mark.parametrize(
    "kind, tables, keys",
    [("bake", ["bake", "maps", "textures"], bumpbake.FILE_KEYWORDS), ("height", ["height", "maps"], bumpbake.HEIGHT_FILE_KEYWORDS)],
)
def test_every_keyword_is_its_scene_key(kind, tables, keys):
    given = {k: v for t in tables for k, v in samples(t).items()}
    assert sorted(given) == sorted(keys), "a setting without a sample in tests/keys.toml, or a sample of no setting"
    spec = bumpbake._bumpbake._spec
    default = spec(kind)
    for key, (text, value) in given.items():
        keyword = spec(kind, **{key: value})
        assert keyword == spec(kind, toml=f"{key} = {text}") != default, key
        if isinstance(value, list):
            assert spec(kind, **{key: tuple(value)}) == keyword, key
            assert spec(kind, **{key: np.array(value).tolist()}) == keyword, key
    assert set(bumpbake.BAKE_KEYWORDS) <= set(bumpbake.FILE_KEYWORDS)
    assert set(bumpbake.HEIGHT_KEYWORDS) <= set(bumpbake.HEIGHT_FILE_KEYWORDS)


def test_every_array_keyword_is_taken_by_bake(baker):
    given = {**samples("bake"), **samples("maps"), **samples("textures")}
    h = terrain(16, 16)
    for key in bumpbake.BAKE_KEYWORDS:
        try:
            outputs = ["normals", "ao", "curvature"] if key.startswith(("ao", "curvature")) else None
            baker.bake(h, outputs=outputs, **{key: given[key][1]})
        except bumpbake.BumpbakeError as e:
            assert "unknown key" not in str(e) and "names a file" not in str(e), (key, str(e))


def cli_message(*args, env=None):
    p = run_cli(*args, check=False, env=env)
    first = p.stderr.strip().splitlines()[0]
    return p.returncode, first.removeprefix("bumpbake: error: ").removeprefix("error: ")


def test_each_exception_carries_the_cli_message(baker, cli, tmp_path):
    code, words = cli_message("bake", EXAMPLES / "height.png", "-o", tmp_path / "n.png", "--strength", "x")
    with pytest.raises(bumpbake.UsageError) as e:
        baker.bake_file(EXAMPLES / "height.png", output=tmp_path / "n.png", strength="x")
    assert code == 2 and str(e.value) == f"strength: {words}"
    with pytest.raises(bumpbake.UsageError) as e:
        baker.bake(terrain(8, 8), strength="x")
    assert str(e.value) == f"strength: {words}"
    missing = tmp_path / "missing.png"
    code, words = cli_message("bake", missing, "-o", tmp_path / "n.png")
    with pytest.raises(bumpbake.BakeError) as e:
        baker.bake_file(missing, output=tmp_path / "n.png")
    assert code == 1 and str(e.value) == words
    assert not (tmp_path / "n.png").exists()


def test_no_device_is_a_no_device_error_with_the_cli_message(cli, tmp_path):
    empty = tmp_path / "icd"
    empty.mkdir()
    env = {"VK_ICD_FILENAMES": str(empty), "VK_DRIVER_FILES": str(empty)}
    code, words = cli_message("bake", EXAMPLES / "height.png", "-o", tmp_path / "n.png", env=env)
    script = "import bumpbake\ntry:\n    bumpbake.Baker()\nexcept bumpbake.NoDeviceError as e:\n    print(e)\n"
    p = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=dict(os.environ, **env))
    assert code == 3 and p.stdout.strip() == words, p.stderr


def test_two_threads_bake_at_once_and_the_interpreter_runs_meanwhile(baker):
    z = terrain(512, 512).astype(np.float32)
    want = baker.bake(z, outputs=["normals", "ao"], ao_directions=4)
    bakers = [baker, bumpbake.Baker(validation=True)]
    spans, results = [None, None], [None, None]

    def work(i):
        t = time.perf_counter()
        results[i] = bakers[i].bake(z, outputs=["normals", "ao"], ao_directions=4)
        spans[i] = (t, time.perf_counter())

    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    ticks = []
    for t in threads:
        t.start()
    while any(t.is_alive() for t in threads):
        ticks.append(time.perf_counter())
        time.sleep(0.005)
    for t in threads:
        t.join()
    (a0, a1), (b0, b1) = spans
    assert max(a0, b0) < min(a1, b1), f"the bakes did not overlap: {spans}"
    # The main thread ran all along: no gap near the bake's length (the GIL was released).
    gaps = np.diff(ticks)
    assert len(ticks) > 5 and gaps.max() < 0.5 * min(a1 - a0, b1 - b0), (gaps.max(), spans)
    for r in results:
        assert same_bits(r["normals"], want["normals"]) and same_bits(r["ao"], want["ao"])


def many_maps(folder, count, size=192):
    """A scene of `count` maps, each a PNG Pillow wrote."""
    folder.mkdir()
    for i in range(count):
        z = terrain(size, size, seed=i)
        Image.fromarray(np.round(z * 65535).astype(np.uint16), mode="I;16").save(folder / f"m{i:02}.png")
    (folder / "scene.toml").write_text('[defaults]\noutput_dir = "baked"\noutputs = ["normal_png"]\n\n[[job]]\ninput = "m*.png"\n')
    return folder / "scene.toml"


def test_an_exception_in_progress_stops_the_batch_and_is_raised(tmp_path):
    scene = many_maps(tmp_path / "s", 6)
    heard = []

    def progress(job, done, total):
        heard.append(job["input"])
        raise ValueError("stop here")

    with pytest.raises(ValueError, match="stop here"):
        bumpbake.batch(scene, progress=progress)
    written = sorted(p.name for p in (tmp_path / "s" / "baked").glob("*.png"))
    assert len(heard) == 1 and 1 <= len(written) < 6, written
    # What was written is complete and up to date: the next run bakes only the rest.
    again = bumpbake.batch(scene)
    assert sum(j["status"] == "skipped" for j in again["jobs"]) == len(written)


def test_ctrl_c_interrupts_a_batch_between_jobs(tmp_path):
    scene = many_maps(tmp_path / "s", 40, size=384)
    # Ctrl-C once the first map is written, from another thread, as a terminal's would come.
    script = f"""
import os, pathlib, signal, threading, time, bumpbake
def interrupt():
    while not list(pathlib.Path({str(tmp_path / "s" / "baked")!r}).glob("*.png")):
        time.sleep(0.01)
    os.kill(os.getpid(), signal.SIGINT)
threading.Thread(target=interrupt, daemon=True).start()
t = time.perf_counter()
try:
    bumpbake.batch({str(scene)!r})
    print("finished")
except KeyboardInterrupt:
    print("interrupted", round(time.perf_counter() - t, 2))
"""
    p = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert p.stdout.startswith("interrupted"), (p.stdout, p.stderr)
    written = list((tmp_path / "s" / "baked").glob("*.png"))
    assert 0 < len(written) < 40
    assert not list((tmp_path / "s" / "baked").glob("*.tmp*")), "a temporary file was left behind"


def test_progress_hears_each_pass_and_an_exception_stops_the_bake(baker, tmp_path):
    z = terrain(96, 96)
    heard = []
    baker.bake(z, outputs=["normals", "ao"], ao_directions=8, progress=lambda *step: heard.append(step))
    passes = [p for p, _, _ in heard]
    assert passes[0] == "bake" and passes.count("ao") == 8
    assert [d for p, d, t in heard if p == "ao"] == list(range(1, 9)) and all(t == 8 for p, _, t in heard if p == "ao")
    # Conjugate gradients report each iteration (97 is a prime above 7: no transform solve)...
    steps = []
    odd = terrain(97, 96)
    baker.height(baker.bake(odd, strength=2), strength=2, progress=lambda *step: steps.append(step))
    solve = [d for p, d, _ in steps if p == "height"]
    assert solve == list(range(1, len(solve) + 1)) and len(solve) > 1  # then the residual's bake
    # ... and a direct transform solve (96², clamped) its one step.
    steps = []
    baker.height(baker.bake(z, strength=2), strength=2, progress=lambda *step: steps.append(step))
    assert [(d, t) for p, d, t in steps if p == "height"] == [(1, 1)], steps

    def stop(pass_, done, total):
        if pass_ == "ao" and done == 2:
            raise RuntimeError("enough")

    with pytest.raises(RuntimeError, match="enough"):
        baker.bake(z, outputs=["ao"], progress=stop)
    with pytest.raises(RuntimeError, match="enough"):
        baker.bake_file(EXAMPLES / "height.png", output=tmp_path / "n.png", ao=tmp_path / "ao.png", progress=stop)
    assert not list(tmp_path.iterdir()), "a stopped bake wrote nothing"
    # The baker bakes on after a stop.
    assert baker.bake(z).shape == (96, 96, 3)


def test_ctrl_c_interrupts_a_long_bake(tmp_path):
    script = """
import os, signal, threading, time
import numpy as np, bumpbake
baker = bumpbake.Baker()
z = np.random.default_rng(0).random((1024, 1024)).astype(np.float32)
t = time.perf_counter()
baker.bake(z[:128, :128], outputs="ao", ao_directions=4, ao_radius=64)
small = time.perf_counter() - t
threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
t = time.perf_counter()
try:
    baker.bake(z, outputs="ao", ao_directions=256, ao_radius=64)
    print("finished", time.perf_counter() - t)
except KeyboardInterrupt:
    print("interrupted", time.perf_counter() - t, small)
"""
    p = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=600)
    words = p.stdout.split()
    assert words and words[0] == "interrupted", (p.stdout, p.stderr)
    # Seen within a slice or two of the signal, not at the bake's end (256 slices of 1024²).
    assert float(words[1]) < 5.0, p.stdout


def test_devices_lists_what_the_cli_lists_and_baker_opens_each(cli):
    listed = bumpbake.devices()
    lines = [l for l in run_cli("devices").stdout.splitlines() if l[:1].isdigit()]
    assert [d["index"] for d in listed] == list(range(len(lines))) and listed
    for d, line in zip(listed, lines):
        assert line.startswith(f"{d['index']}: {d['name']} ({d['type']}, Vulkan {d['api_version']})"), (d, line)
        assert d["name"] in bumpbake.Baker(device=d["index"]).device
    with pytest.raises(bumpbake.UsageError, match=f"no Vulkan device {len(listed)}"):
        bumpbake.Baker(device=len(listed))
