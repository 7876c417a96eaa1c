"""Baker.bake and Baker.height on arrays, held to the CLI's f32 EXR output of the same heights,
bit for bit, with the files written by independent writers (Pillow, OpenEXR)."""

import numpy as np
import pytest
from PIL import Image

import bumpbake
from conftest import read_exr, run_cli, same_bits, terrain, write_exr

SETTINGS = dict(kernel="sobel", strength=4.0, wrap="repeat")
FLAGS = ["--kernel", "sobel", "--strength", "4", "--wrap", "repeat"]


def heights_file(tmp_path, dtype, z):
    """The array of `dtype` and the same heights as a file the CLI reads."""
    if dtype == "uint8":
        a = np.round(z * 255).astype(np.uint8)
        Image.fromarray(a, mode="L").save(tmp_path / "h.png")
        return a, tmp_path / "h.png"
    if dtype == "uint16":
        a = np.round(z * 65535).astype(np.uint16)
        Image.fromarray(a, mode="I;16").save(tmp_path / "h.png")
        return a, tmp_path / "h.png"
    a = z.astype(np.float32)
    write_exr(tmp_path / "h.exr", {"Y": a})
    return (a.astype(np.float64) if dtype == "float64" else a), tmp_path / "h.exr"


@pytest.mark.parametrize("dtype", ["uint8", "uint16", "float32", "float64"])
def test_each_dtype_bakes_the_cli_f32_exr_bit_for_bit(baker, cli, tmp_path, dtype):
    a, path = heights_file(tmp_path, dtype, terrain(40, 56))
    n = baker.bake(a, **SETTINGS)
    assert n.shape == (40, 56, 3) and n.dtype == np.float32
    run_cli("bake", path, "-o", tmp_path / "n.exr", "--depth", "f32", *FLAGS)
    assert same_bits(n, read_exr(tmp_path / "n.exr")["RGB"])


def test_every_map_is_the_cli_file_of_it_bit_for_bit(baker, cli, tmp_path):
    a, path = heights_file(tmp_path, "float32", terrain(48, 40, seed=3))
    maps = baker.bake(a, outputs=["normals", "derivatives", "ao", "curvature"], ao_radius=6, curvature_radius=4, **SETTINGS)
    assert sorted(maps) == ["ao", "curvature", "derivatives", "normals"]
    run_cli("bake", path, "-o", tmp_path / "n.exr", "--derivatives", tmp_path / "d.exr", "--ao", tmp_path / "ao.exr",
            "--ao-radius", "6", "--curvature", tmp_path / "c.exr", "--curvature-radius", "4", "--depth", "f32", *FLAGS)
    d = read_exr(tmp_path / "d.exr")
    assert same_bits(maps["normals"], read_exr(tmp_path / "n.exr")["RGB"])
    assert same_bits(maps["derivatives"], np.stack([d["B_u"], d["B_v"]], axis=-1))
    assert same_bits(maps["ao"], read_exr(tmp_path / "ao.exr")["Y"])
    assert same_bits(maps["curvature"], read_exr(tmp_path / "c.exr")["Y"])
    # One name returns that array alone.
    assert same_bits(baker.bake(a, outputs="derivatives", **SETTINGS), maps["derivatives"])


def test_a_strided_or_fortran_array_bakes_as_its_contiguous_copy(baker):
    z = terrain(64, 90).astype(np.float32)
    view = z[3::2, 1::3]
    assert not view.flags.c_contiguous
    want = baker.bake(np.ascontiguousarray(view), **SETTINGS)
    assert same_bits(baker.bake(view, **SETTINGS), want)
    assert same_bits(baker.bake(np.asfortranarray(view), **SETTINGS), want)


@pytest.mark.parametrize(
    "array, words",
    [
        (np.zeros((8, 8), np.int32), "int32"),
        (np.zeros((8, 8), bool), "bool"),
        (np.zeros((8, 8, 3), np.float32), "(8, 8, 3)"),
        (np.zeros((0, 8), np.float32), "at least one row"),
        ([[0.0, 1.0]], "list"),
    ],
)
def test_a_wrong_dtype_or_shape_is_a_usage_error_naming_the_argument(baker, array, words):
    with pytest.raises(bumpbake.UsageError, match="^height: ") as e:
        baker.bake(array)
    assert words in str(e.value)


def test_normals_of_a_wrong_shape_are_a_usage_error_naming_them(baker):
    with pytest.raises(bumpbake.UsageError, match=r"^normals: .*\(4, 4, 2\)"):
        baker.height(np.zeros((4, 4, 2), np.float32))
    with pytest.raises(bumpbake.UsageError, match="^normals: "):
        baker.height(np.zeros((4, 4), np.float32))


def test_a_setting_for_files_or_unknown_is_refused_by_name(baker):
    h = terrain(8, 8)
    for key, value in [("output", "n.png"), ("preview", "p.png"), ("depth", "f32"), ("pack", "orm.png=gltf")]:
        with pytest.raises(bumpbake.UsageError, match=f"^{key}: names a file"):
            baker.bake(h, **{key: value})
    with pytest.raises(bumpbake.UsageError, match="^strenght: unknown key"):
        baker.bake(h, strenght=2)
    with pytest.raises(bumpbake.UsageError, match="^outputs: no map 'normal'"):
        baker.bake(h, outputs=["normal"])
    with pytest.raises(bumpbake.UsageError, match="^ao_radius: goes with --ao"):
        baker.bake(h, ao_radius=4)


def test_height_solves_what_the_cli_height_solves_bit_for_bit(baker, cli, tmp_path):
    y, x = np.mgrid[0:48, 0:64]
    # Periodic, as the edge rule `repeat` reads it, so the inverse is exact.
    z = (0.5 + 0.2 * np.sin(2 * np.pi * x / 32) * np.cos(2 * np.pi * y / 48)).astype(np.float32)
    n = baker.bake(z, **SETTINGS)
    write_exr(tmp_path / "n.exr", {"R": n[..., 0], "G": n[..., 1], "B": n[..., 2]})
    h = baker.height(n, **SETTINGS)
    assert h.shape == (48, 64) and h.dtype == np.float32
    run_cli("height", tmp_path / "n.exr", "-o", tmp_path / "h.exr", *FLAGS)
    assert same_bits(h, read_exr(tmp_path / "h.exr")["Y"])
    # And it is the inverse: the heights come back (up to their mean) to the bake's precision.
    assert np.abs((h - h.mean()) - (z - z.mean())).max() < 2e-3


def test_layers_are_dicts_of_layer_keys(baker, cli, tmp_path):
    root = cli.parents[2] / "examples"
    base = np.asarray(Image.open(root / "height.png")).astype(np.uint16)  # 16-bit codes (Pillow says mode I)
    n = baker.bake(base, strength=16, layers=[{"input": root / "weave.png", "strength": 6, "uv_scale": 4, "mask": str(root / "weave_mask.png")}])
    run_cli("bake", root / "height.png", "--strength", "16", "--layer", f"{root / 'weave.png'},strength=6,uv_scale=4,mask={root / 'weave_mask.png'}",
            "-o", tmp_path / "n.exr", "--depth", "f32")
    assert same_bits(n, read_exr(tmp_path / "n.exr")["RGB"])
    with pytest.raises(bumpbake.UsageError, match=r"^layers\[0\]: "):
        baker.bake(base, layers=[{"input": root / "weave.png", "strenght": 6}])


def dds_levels(path, width, height, channels, dtype):
    """The levels of an uncompressed DX10 DDS, read here from its layout (magic, 124-byte
    header, 20-byte DX10 header, then each level's texels), not by bumpbake's reader."""
    data = open(path, "rb").read()
    assert data[:4] == b"DDS " and data[84:88] == b"DX10"
    levels, offset, w, h = [], 148, width, height
    itemsize = np.dtype(dtype).itemsize
    while offset < len(data):
        n = w * h * channels
        levels.append(np.frombuffer(data, dtype=dtype, count=n, offset=offset).reshape(h, w, channels))
        offset += n * itemsize
        w, h = max(w // 2, 1), max(h // 2, 1)
    return levels


def test_mips_are_the_chain_the_cli_writes_level_by_level(baker, cli, tmp_path):
    import subprocess

    a, path = heights_file(tmp_path, "uint16", terrain(64, 96, seed=2))
    maps = baker.bake(a, outputs=["normals", "roughness"], mips=True, base_roughness=0.25, **SETTINGS)
    normals, roughness = maps["normals"], maps["roughness"]
    assert [n.shape for n in normals] == [(64 >> k, max(96 >> k, 1), 3) for k in range(7)][:6] + [(1, 1, 3)]
    assert len(roughness) == len(normals) and roughness[0].shape == (64, 96)
    assert same_bits(normals[0], baker.bake(a, **SETTINGS))
    run_cli("bake", path, "-o", tmp_path / "n.dds", "--format", "rgba16f", "--roughness", tmp_path / "r.exr", "--base-roughness", "0.25", *FLAGS)
    halves = dds_levels(tmp_path / "n.dds", 96, 64, 4, np.float16)
    assert len(halves) == len(normals)
    for k, (ours, theirs) in enumerate(zip(normals, halves)):
        # The CLI's halves are the same chain's floats, rounded to half.
        assert np.abs(ours.astype(np.float16).astype(np.float32) - theirs[..., :3].astype(np.float32)).max() <= 2.0**-11, k
    for k, ours in enumerate(roughness):
        subprocess.run(["oiiotool", tmp_path / "r.exr", "--selectmip", str(k), "-o", tmp_path / f"r{k}.exr"], check=True)
        assert same_bits(ours, read_exr(tmp_path / f"r{k}.exr")["Y"]), k
    three = baker.bake(a, outputs=["normals", "roughness"], mips=3, base_roughness=0.25, **SETTINGS)
    assert len(three["normals"]) == len(three["roughness"]) == 3 and same_bits(three["normals"][2], normals[2])
    one = baker.bake(a, outputs="roughness", base_roughness=0.25, **SETTINGS)
    assert same_bits(one, roughness[0])
