"""`Baker.transfer` and `Baker.transfer_file`: a high mesh baked into a low mesh's layout by ray
queries, from numpy arrays and from files, against the closed form of the displaced surface and
against the CLI's files (read back with the OpenEXR bindings)."""

import os

import numpy as np
import pytest

import bumpbake
from conftest import read_exr, run_cli

A, K = 0.04, 2 * np.pi


def bumps(x, y):
    """z = A sin(Kx) sin(Ky) and its unit normal."""
    z = A * np.sin(K * x) * np.sin(K * y)
    fx, fy = A * K * np.cos(K * x) * np.sin(K * y), A * K * np.sin(K * x) * np.cos(K * y)
    n = np.stack([-fx, -fy, np.ones_like(fx)], axis=-1)
    return z, n / np.linalg.norm(n, axis=-1, keepdims=True)


def grid(cells, lo, hi, height=None):
    """A square grid over [lo, hi]², z from `height` (flat where None): a mesh dict."""
    t = np.linspace(lo, hi, cells + 1)
    x, y = np.meshgrid(t, t)
    if height is None:
        z, n = np.zeros_like(x), np.tile([0.0, 0.0, 1.0], x.shape + (1,))
    else:
        z, n = height(x, y)
    i = np.arange((cells + 1) ** 2).reshape(cells + 1, cells + 1)
    a, b, c, d = i[:-1, :-1].ravel(), i[:-1, 1:].ravel(), i[1:, :-1].ravel(), i[1:, 1:].ravel()
    tris = np.concatenate([np.stack([a, b, d], 1), np.stack([a, d, c], 1)])
    uv = np.stack([(x - lo) / (hi - lo), (y - lo) / (hi - lo)], -1).reshape(-1, 2)
    return {
        "positions": np.stack([x, y, z], -1).reshape(-1, 3).astype(np.float32),
        "normals": n.reshape(-1, 3).astype(np.float32),
        "uvs": uv.astype(np.float32),
        "indices": tris.astype(np.uint32),
    }


def write_obj(path, m):
    with open(path, "w") as f:
        for p, n, t in zip(m["positions"], m["normals"], m["uvs"]):
            f.write(f"v {p[0]!r} {p[1]!r} {p[2]!r}\nvn {n[0]!r} {n[1]!r} {n[2]!r}\nvt {t[0]!r} {t[1]!r}\n")
        for a, b, c in m["indices"] + 1:
            f.write(f"f {a}/{a}/{a} {b}/{b}/{b} {c}/{c}/{c}\n")


def write_ply(path, m):
    v = np.concatenate([m["positions"], m["normals"]], 1).astype("<f4")
    faces = np.zeros(len(m["indices"]), dtype=[("n", "u1"), ("i", "<u4", 3)])
    faces["n"], faces["i"] = 3, m["indices"]
    head = (
        f"ply\nformat binary_little_endian 1.0\nelement vertex {len(v)}\n"
        "property float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\nproperty float nz\n"
        f"element face {len(faces)}\nproperty list uchar uint vertex_indices\nend_header\n"
    )
    with open(path, "wb") as f:
        f.write(head.encode())
        f.write(v.tobytes())
        f.write(faces.tobytes())


@pytest.fixture(scope="module")
def ray_baker(baker):
    if not any(d["ray_queries"] for d in bumpbake.devices()):
        if os.environ.get("CI"):
            pytest.fail("no device with ray queries; under CI the test device must have them (make deps)")
        pytest.skip("\n*** SKIPPED: no device with ray queries (make deps installs lavapipe with them).")
    return baker


SETTINGS = dict(size=48, ray_front=0.1, ray_back=0.1, padding=4)


def angles(got, exact):
    return np.degrees(np.arccos(np.clip(np.sum(got * exact, -1), -1, 1)))


def test_arrays_transfer_the_exact_normals_and_heights_and_match_the_files(ray_baker, tmp_path):
    low, high = grid(4, 0.0, 1.0), grid(128, -1.1, 1.1, bumps)
    maps = ray_baker.transfer(low, high, outputs=["normals", "misses", "height", "position"], **SETTINGS)
    n, h, p = maps["normals"], maps["height"], maps["position"]
    assert n.shape == (48, 48, 3) and maps["misses"].shape == (48, 48) and p.shape == (48, 48, 3)
    assert maps["misses"].max() == 0
    # Texel centres, v up: row 0 is the top (v = 1).
    u = (np.arange(48) + 0.5) / 48
    x, y = np.meshgrid(u, 1 - u)
    z, exact = bumps(x, y)
    # The high mesh is a grid of flat triangles: its interpolated normals are the exact ones to
    # about its cell's curvature.
    assert angles(n, exact).mean() < 0.05, angles(n, exact).mean()
    assert np.abs(h - z).max() < 1e-3
    assert np.abs(p[..., 2] - h).max() < 1e-5
    # The same meshes as files, read by the command: the same map within f32's last bits.
    write_obj(tmp_path / "low.obj", low)
    write_ply(tmp_path / "high.ply", high)
    from_files = ray_baker.transfer(str(tmp_path / "low.obj"), tmp_path / "high.ply", **SETTINGS)
    assert np.abs(from_files - n).max() < 1e-5
    args = [f"--{k.replace('_', '-')}={v}" for k, v in SETTINGS.items()]
    run_cli("transfer", tmp_path / "low.obj", tmp_path / "high.ply", "-o", tmp_path / "cli.exr", "--depth", "f32", *args)
    cli = read_exr(tmp_path / "cli.exr")
    cli = cli["RGB"] if "RGB" in cli else np.stack([cli["R"], cli["G"], cli["B"]], -1)
    assert np.abs(cli - n).max() < 1e-5


def test_transfer_file_writes_the_bytes_the_command_writes(ray_baker, tmp_path):
    low, high = grid(4, 0.0, 1.0), grid(64, -1.1, 1.1, bumps)
    write_obj(tmp_path / "low.obj", low)
    write_ply(tmp_path / "high.ply", high)
    args = [f"--{k.replace('_', '-')}={v}" for k, v in SETTINGS.items()]
    run_cli("transfer", tmp_path / "low.obj", tmp_path / "high.ply", "-o", tmp_path / "a.png", "-o", tmp_path / "a.dds", "--misses", tmp_path / "am.png", *args)
    report = ray_baker.transfer_file(
        tmp_path / "low.obj", [tmp_path / "high.ply"], output=[str(tmp_path / "b.png"), str(tmp_path / "b.dds")], misses=str(tmp_path / "bm.png"), **SETTINGS
    )
    assert report["texels"]["missed"] == 0 and report["rays"] == 48 * 48
    for a, b in [("a.png", "b.png"), ("a.dds", "b.dds"), ("am.png", "bm.png")]:
        assert (tmp_path / a).read_bytes() == (tmp_path / b).read_bytes(), b


def test_bad_meshes_and_keys_are_one_line_errors(ray_baker):
    low, high = grid(2, 0.0, 1.0), grid(8, -1.1, 1.1, bumps)
    cases = [
        (dict(low, indices=np.array([[0, 1, 99]])), high, {}, "index 99 is past"),
        ({k: v for k, v in low.items() if k != "uvs"}, high, {}, "no texture coordinates"),
        (low, {"positions": high["positions"]}, {}, "needs 'indices'"),
        (low, dict(high, colours=1), {}, "unknown key 'colours'"),
        (low, dict(high, normals=high["normals"][:3]), {}, "3 normals for"),
        (low, high, {"output": "n.png"}, "writes none"),
        (low, high, {"samples": 5}, "5 samples"),
        (low, high, {"ray_front": -1}, "below 0"),
        (low, high, {"ao_rays": 8}, "goes with --ao"),
    ]
    for lo, hi, keys, words in cases:
        with pytest.raises(bumpbake.BumpbakeError) as e:
            ray_baker.transfer(lo, hi, **{**SETTINGS, **keys})
        assert words in str(e.value) and "\n" not in str(e.value), (words, str(e.value))
    with pytest.raises(bumpbake.UsageError, match="not a map a transfer makes"):
        ray_baker.transfer(low, high, outputs="derivatives")
    with pytest.raises(bumpbake.UsageError, match="4097 rays"):
        ray_baker.transfer(low, high, outputs="ao", ao_rays=4097, **SETTINGS)


def quads(*corners, normals):
    """Flat quads (four corners each, counter-clockwise about its normal) as a high mesh dict."""
    p = np.array(corners, dtype=np.float32).reshape(-1, 3)
    n = np.repeat(np.array(normals, dtype=np.float32), 4, axis=0)
    i = np.array([[4 * k, 4 * k + 1, 4 * k + 2, 4 * k, 4 * k + 2, 4 * k + 3] for k in range(len(normals))], dtype=np.uint32)
    return {"positions": p, "normals": n, "indices": i.reshape(-1, 3)}


def test_ao_beside_a_wall_and_a_slabs_thickness_are_their_closed_forms(ray_baker, tmp_path):
    low = grid(4, 0.0, 1.0)
    # The ground z = 0 under the low plane and a wall at x = 1.25, 1 tall, facing -x.
    wall, l = 1.25, 20.0
    high = quads(
        [[-0.1, -0.1, 0], [1.1, -0.1, 0], [1.1, 1.1, 0], [-0.1, 1.1, 0]],
        [[wall, -l, 0], [wall, l, 0], [wall, l, 1], [wall, -l, 1]],
        normals=[[0, 0, 1], [-1, 0, 0]],
    )
    keys = dict(SETTINGS, ao_rays=64, ao_distance=1000)
    maps = ray_baker.transfer(low, high, outputs=["ao", "bent_normals", "position"], **keys)
    ao, bent, x = maps["ao"], maps["bent_normals"], maps["position"][..., 0]
    assert ao.shape == (48, 48) and bent.shape == (48, 48, 3)
    d = wall - x
    exact = (1 + d / np.sqrt(d * d + 1)) / 2
    assert np.abs(ao.mean(0) - exact.mean(0)).max() < 0.01
    assert np.sqrt(((ao - exact) ** 2).mean()) <= np.sqrt((exact * (1 - exact) / 64).mean())
    assert (bent[..., 0] < 0).mean() > 0.9, "bent normals lean away from the wall"
    # A closed slab 0.1 thick, D = 0.3: the mean is 2t - t²/D.
    t, big = 0.1, 20.0
    slab = quads(
        [[-big, -big, 0], [big, -big, 0], [big, big, 0], [-big, big, 0]],
        [[-big, -big, -t], [-big, big, -t], [big, big, -t], [big, -big, -t]],
        [[-big, -big, -t], [big, -big, -t], [big, -big, 0], [-big, -big, 0]],
        [[big, big, -t], [-big, big, -t], [-big, big, 0], [big, big, 0]],
        [[big, -big, -t], [big, big, -t], [big, big, 0], [big, -big, 0]],
        [[-big, big, -t], [-big, -big, -t], [-big, -big, 0], [-big, big, 0]],
        normals=[[0, 0, 1], [0, 0, -1], [0, -1, 0], [0, 1, 0], [1, 0, 0], [-1, 0, 0]],
    )
    thick = ray_baker.transfer(low, slab, outputs="thickness", ao_rays=64, thickness_distance=0.3, **SETTINGS)
    assert abs(thick.mean() / (2 * t - t * t / 0.3) - 1) < 0.01, thick.mean()
    # transfer_file writes the command's bytes.
    write_obj(tmp_path / "low.obj", low)
    write_ply(tmp_path / "wall.ply", high)
    args = [f"--{k.replace('_', '-')}={v}" for k, v in keys.items()]
    run_cli("transfer", tmp_path / "low.obj", tmp_path / "wall.ply", "-o", tmp_path / "a.png", "--ao", tmp_path / "a_ao.png", *args)
    ray_baker.transfer_file(tmp_path / "low.obj", tmp_path / "wall.ply", output=str(tmp_path / "b.png"), ao=str(tmp_path / "b_ao.png"), **keys)
    assert (tmp_path / "a_ao.png").read_bytes() == (tmp_path / "b_ao.png").read_bytes()


def srgb_to_linear(c):
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def test_arrays_carry_colours_textures_and_ids(ray_baker, tmp_path):
    """A high mesh's colours, its material's texture through its UVs and its material ID, from
    numpy arrays, against their closed forms; the same mesh's colours as an EXR from the CLI."""
    low, high = grid(1, 0.0, 1.0), grid(32, 0.0, 1.0)
    low["positions"][:, 2] = 0.001
    x, y = high["positions"][:, 0], high["positions"][:, 1]
    high["colors"] = np.stack([x, y, np.full_like(x, 0.25)], -1)
    # A smooth sRGB texture, its top row v = 1.
    t = (np.arange(64) + 0.5) / 64
    tu, tv = np.meshgrid(t, 1 - t)
    texture = np.stack([0.5 + 0.3 * np.sin(2 * np.pi * tu), 0.5 + 0.3 * np.cos(2 * np.pi * tv), np.full_like(tu, 0.4)], -1)
    codes = np.round(np.where(texture <= 0.0031308, 12.92 * texture, 1.055 * texture ** (1 / 2.4) - 0.055) * 255).astype(np.uint8)
    high["materials"] = [{"name": "painted", "base_color": [1.0, 0.5, 1.0], "textures": {"base_color": codes}}]
    high["material_ids"] = np.zeros(len(high["indices"]), np.int32)
    maps = ray_baker.transfer(low, high, outputs=["color", "albedo", "material_id", "curvature"], size=64, padding=2)
    u = (np.arange(64) + 0.5) / 64
    cx, cy = np.meshgrid(u, 1 - u)
    want = np.stack([cx, cy, np.full_like(cx, 0.25)], -1)
    assert maps["color"].shape == (64, 64, 3) and np.abs(maps["color"] - want).max() < 1e-3
    # The texture's texels are the map's: the albedo is the decoded texture times the factor.
    albedo = srgb_to_linear(codes / 255.0) * [1.0, 0.5, 1.0]
    assert np.abs(maps["albedo"] - albedo).max() < 2e-3, np.abs(maps["albedo"] - albedo).max()
    ids = maps["material_id"].reshape(-1, 3)
    assert len(np.unique(ids, axis=0)) == 1
    assert np.abs(maps["curvature"]).max() < 1e-3
    # The CLI's EXR of the same colours, read with the OpenEXR bindings.
    write_obj(tmp_path / "low.obj", low)
    with open(tmp_path / "high.obj", "w") as f:
        for p, c in zip(high["positions"], high["colors"]):
            s = np.where(c <= 0.0031308, 12.92 * c, 1.055 * c ** (1 / 2.4) - 0.055)
            f.write(f"v {p[0]!r} {p[1]!r} {p[2]!r} {s[0]!r} {s[1]!r} {s[2]!r}\n")
        for a, b, c in high["indices"] + 1:
            f.write(f"f {a} {b} {c}\n")
    run_cli("transfer", tmp_path / "low.obj", tmp_path / "high.obj", "-o", tmp_path / "n.png", "--size=64", "--padding=2", "--color", tmp_path / "c.exr", "--depth", "f32")
    exr = read_exr(tmp_path / "c.exr")
    cli = exr["RGB"] if "RGB" in exr else np.stack([exr["R"], exr["G"], exr["B"]], -1)
    assert np.abs(cli - want).max() < 1e-3
